// Robots moving in a rectangle by random waypoint, and the radio range as a
// distance (docs/model.md, "Movement"). The world owns one when
// `[mobility]` is enabled; it knows nothing of tasks.
//
// The motion depends on nothing an allocator does, only on the run's seed
// (its own stream, derive_seed(seed, "mobility")), so every allocator of a
// replication meets the same positions at the same cycles.
#ifndef MRTA_MOBILITY_HPP
#define MRTA_MOBILITY_HPP

#include <cstdint>
#include <vector>

#include "random.hpp"
#include "scenario.hpp"

namespace mrta {

struct MobileRobot {
  double x = 0, y = 0;    // position, metres
  double wx = 0, wy = 0;  // the waypoint it heads for
  double speed = 1;       // metres per cycle on the current leg
  int pause_left = 0;     // cycles it still waits at the waypoint it reached
};

class Mobility {
 public:
  // Draws every robot's start position, first waypoint and speed (model
  // "Movement": per robot in id order x, y, waypoint x, waypoint y, speed).
  Mobility(const MobilitySpec& spec, int robots, std::uint64_t seed);

  [[nodiscard]] int robot_count() const { return static_cast<int>(robots_.size()); }
  [[nodiscard]] const MobileRobot& robot(int id) const {
    return robots_[static_cast<std::size_t>(id)];
  }
  // For tests: a robot placed by hand (call rebuild() after).
  void set_robot(int id, const MobileRobot& robot) {
    robots_[static_cast<std::size_t>(id)] = robot;
  }
  // The cycle the positions are of (0 at the start).
  [[nodiscard]] std::int64_t cycle() const { return cycle_; }
  // Steps every robot, one cycle at a time, until the positions are those of
  // `cycle` (nothing when they already are, or are later).
  void advance_to(std::int64_t cycle);
  // One cycle of motion for every robot, in id order.
  void step();

  // The area (grid cell, row-major) of a robot's position.
  [[nodiscard]] int area_of(int id) const;

  // Whether robots a and b are within the range (distance <= range).
  [[nodiscard]] bool in_range(int a, int b) const;
  [[nodiscard]] double distance(int a, int b) const;
  // The robots within range of `id`, itself excluded, in id order, from the
  // neighbour grid: valid for the positions of the last rebuild().
  void robots_in_range(int id, std::vector<int>& out) const;
  // The same by a scan of every robot (tests, and the reference).
  void robots_in_range_brute(int id, std::vector<int>& out) const;
  // Sorts the robots into the neighbour grid again (after the positions
  // change): a counting sort, linear in robots and cells.
  void rebuild();

 private:
  void draw_leg(MobileRobot& robot);
  [[nodiscard]] std::size_t cell_of(double x, double y) const;

  MobilitySpec spec_;
  Random random_;
  std::vector<MobileRobot> robots_;
  std::int64_t cycle_ = 0;
  double range2_ = 0;
  // The neighbour grid: cells at least `range` wide and high, so every
  // robot in range of one is in its cell or one of the 8 around it. The
  // robots of cell c are cell_robots_[cell_start_[c] .. cell_start_[c + 1]),
  // in id order.
  double cell_w_ = 1, cell_h_ = 1;
  int cols_ = 1, rows_ = 1;
  std::vector<std::uint32_t> cell_start_;
  std::vector<int> cell_robots_;
  std::vector<std::uint32_t> robot_cell_;
};

}  // namespace mrta

#endif  // MRTA_MOBILITY_HPP
