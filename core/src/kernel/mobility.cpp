#include "mobility.hpp"

#include <algorithm>
#include <cmath>

namespace mrta {

Mobility::Mobility(const MobilitySpec& spec, int robots, std::uint64_t seed)
    : spec_(spec), random_(derive_seed(seed, "mobility")) {
  range2_ = spec.range * spec.range;
  robots_.resize(static_cast<std::size_t>(robots));
  // Start positions and first legs, robot by robot in id order (model
  // "Movement"): x, y, then the leg's waypoint and speed.
  for (MobileRobot& robot : robots_) {
    robot.x = random_.unit() * spec_.width;
    robot.y = random_.unit() * spec_.height;
    draw_leg(robot);
  }
  // The neighbour grid's cells: at least the range on each side (so a
  // query reads 3 x 3 cells), and no more cells than about twice the
  // robots (so a small range over a large rectangle does not make a grid
  // that costs more than the fleet). Larger cells stay correct, only less
  // selective.
  const double fleet_side = std::sqrt(spec_.width * spec_.height / (2.0 * std::max(1, robots)));
  const double side = std::max(spec_.range, fleet_side);
  const auto cells_along = [](double length, double cell) {
    const double count = std::floor(length / cell);
    return count < 1 ? 1 : count > 65536 ? 65536 : static_cast<int>(count);
  };
  cols_ = cells_along(spec_.width, side);
  rows_ = cells_along(spec_.height, side);
  cell_w_ = spec_.width / cols_;
  cell_h_ = spec_.height / rows_;
  rebuild();
}

void Mobility::draw_leg(MobileRobot& robot) {
  robot.wx = random_.unit() * spec_.width;
  robot.wy = random_.unit() * spec_.height;
  robot.speed = spec_.speed_min + random_.unit() * (spec_.speed_max - spec_.speed_min);
}

void Mobility::advance_to(std::int64_t cycle) {
  while (cycle_ < cycle) {
    step();
  }
}

void Mobility::step() {
  // Random waypoint (model "Movement"): a waiting robot waits one cycle
  // less; a moving one goes `speed` metres in a straight line toward its
  // waypoint, and one that reaches it (within this cycle's `speed`) stops
  // there, starts its pause and draws its next leg at once.
  for (MobileRobot& robot : robots_) {
    if (robot.pause_left > 0) {
      --robot.pause_left;
      continue;
    }
    const double dx = robot.wx - robot.x;
    const double dy = robot.wy - robot.y;
    const double d = std::hypot(dx, dy);
    if (d <= robot.speed) {
      robot.x = robot.wx;
      robot.y = robot.wy;
      robot.pause_left = spec_.pause;
      draw_leg(robot);
    } else {
      const double f = robot.speed / d;
      robot.x += dx * f;
      robot.y += dy * f;
    }
  }
  ++cycle_;
}

int Mobility::area_of(int id) const {
  // The areas are the cells of a grid_cols x grid_rows grid over the
  // rectangle, numbered row by row (model "Movement").
  const MobileRobot& r = robot(id);
  const auto cell = [](double v, double length, int count) {
    const double i = std::floor(v / length * count);
    return i < 0 ? 0 : i >= count ? count - 1 : static_cast<int>(i);
  };
  return cell(r.y, spec_.height, spec_.grid_rows) * spec_.grid_cols +
         cell(r.x, spec_.width, spec_.grid_cols);
}

double Mobility::distance(int a, int b) const {
  const MobileRobot& p = robot(a);
  const MobileRobot& q = robot(b);
  return std::hypot(p.x - q.x, p.y - q.y);
}

bool Mobility::in_range(int a, int b) const {
  // Squared distances: no square root, and the one predicate for the grid
  // query, the brute-force scan and the award check.
  const MobileRobot& p = robot(a);
  const MobileRobot& q = robot(b);
  const double dx = p.x - q.x;
  const double dy = p.y - q.y;
  return dx * dx + dy * dy <= range2_;
}

std::size_t Mobility::cell_of(double x, double y) const {
  const auto index = [](double v, double size, int count) {
    const double i = std::floor(v / size);
    return i < 0 ? 0 : i >= count ? count - 1 : static_cast<int>(i);
  };
  return static_cast<std::size_t>(index(y, cell_h_, rows_)) * static_cast<std::size_t>(cols_) +
         static_cast<std::size_t>(index(x, cell_w_, cols_));
}

void Mobility::rebuild() {
  const std::size_t cells = static_cast<std::size_t>(cols_) * static_cast<std::size_t>(rows_);
  cell_start_.assign(cells + 1, 0);
  robot_cell_.resize(robots_.size());
  for (std::size_t r = 0; r < robots_.size(); ++r) {
    const std::size_t c = cell_of(robots_[r].x, robots_[r].y);
    robot_cell_[r] = static_cast<std::uint32_t>(c);
    ++cell_start_[c + 1];
  }
  for (std::size_t c = 0; c < cells; ++c) {
    cell_start_[c + 1] += cell_start_[c];
  }
  // Robots in id order into their cells: each cell's list stays in id order.
  cell_robots_.resize(robots_.size());
  std::vector<std::uint32_t> next(cell_start_.begin(), cell_start_.end() - 1);
  for (std::size_t r = 0; r < robots_.size(); ++r) {
    cell_robots_[next[robot_cell_[r]]++] = static_cast<int>(r);
  }
}

void Mobility::robots_in_range(int id, std::vector<int>& out) const {
  out.clear();
  const auto cell = static_cast<int>(robot_cell_[static_cast<std::size_t>(id)]);
  const int cx = cell % cols_;
  const int cy = cell / cols_;
  for (int y = std::max(0, cy - 1); y <= std::min(rows_ - 1, cy + 1); ++y) {
    for (int x = std::max(0, cx - 1); x <= std::min(cols_ - 1, cx + 1); ++x) {
      const std::size_t c = static_cast<std::size_t>(y) * static_cast<std::size_t>(cols_) +
                            static_cast<std::size_t>(x);
      for (std::uint32_t k = cell_start_[c]; k < cell_start_[c + 1]; ++k) {
        const int other = cell_robots_[k];
        if (other != id && in_range(id, other)) {
          out.push_back(other);
        }
      }
    }
  }
  // Up to 9 id-ordered runs: in id order as World::robots_in_range promises.
  std::sort(out.begin(), out.end());
}

void Mobility::robots_in_range_brute(int id, std::vector<int>& out) const {
  out.clear();
  for (int other = 0; other < robot_count(); ++other) {
    if (other != id && in_range(id, other)) {
      out.push_back(other);
    }
  }
}

}  // namespace mrta
