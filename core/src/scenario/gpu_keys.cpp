#include "gpu_keys.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace mrta {
namespace {

// One number for every robot, or an array of robots.count numbers (as
// robots.cpu is read), each >= 0.
std::vector<double> per_robot(const GpuKeyReader& reader, const toml::node* node,
                              std::string_view key, std::size_t count) {
  std::vector<double> out;
  if (const toml::array* array = node->as_array()) {
    for (const toml::node& item : *array) {
      out.push_back(reader.number(&item, key));
    }
    if (out.size() != count) {
      reader.fail(node, key,
                  fmt::format("has {} entries but robots.count is {}", out.size(), count));
    }
  } else {
    out.assign(count, reader.number(node, key));
  }
  for (const double value : out) {
    if (value < 0) {
      reader.fail(node, key, "GPU capacities must be >= 0 (0: no GPU)");
    }
  }
  return out;
}

}  // namespace

void read_robot_gpu(const GpuKeyReader& reader, const toml::table& table,
                    std::vector<RobotSpec>& robots) {
  const toml::node* gpu_node = table.get("gpu");
  const toml::node* mem_node = table.get("gpu_mem");
  if (gpu_node == nullptr) {
    if (mem_node != nullptr) {
      reader.fail(mem_node, "robots.gpu_mem", "needs robots.gpu (which robots have a GPU)");
    }
    return;
  }
  const std::vector<double> gpu = per_robot(reader, gpu_node, "robots.gpu", robots.size());
  std::vector<double> mem;
  if (mem_node != nullptr) {
    mem = per_robot(reader, mem_node, "robots.gpu_mem", robots.size());
  }
  for (std::size_t i = 0; i < robots.size(); ++i) {
    robots[i].gpu_capacity = gpu[i];
    if (gpu[i] == 0) {
      // A single value is every GPU's memory: a robot without a GPU has none.
      if (mem_node != nullptr && mem_node->is_array() && mem[i] > 0) {
        reader.fail(mem_node, "robots.gpu_mem",
                    fmt::format("robot {} has GPU memory but no GPU (robots.gpu is 0)", i));
      }
      robots[i].gpu_mem_capacity = 0;
    } else {
      robots[i].gpu_mem_capacity = mem_node != nullptr ? mem[i] : 100;
    }
  }
}

void read_type_gpu(const GpuKeyReader& reader, const toml::table& table, TaskType& type) {
  const auto value = [&](const char* key, double fallback) {
    const toml::node* node = table.get(key);
    return node == nullptr ? fallback : reader.number(node, fmt::format("tasks.set.{}", key));
  };
  type.gpu = value("gpu", 0);
  type.gpu_mem = value("gpu_mem", 0);
  type.gpu_speedup = value("gpu_speedup", 1);
  if (const toml::node* node = table.get("gpu_only")) {
    type.gpu_only = reader.boolean(node, "tasks.set.gpu_only");
  }
  if (type.gpu < 0 || type.gpu_mem < 0) {
    reader.fail(table.get(type.gpu < 0 ? "gpu" : "gpu_mem"), "tasks.set",
                fmt::format("task type {}: gpu and gpu_mem must be >= 0", type.id));
  }
  if (type.gpu_speedup < 1) {
    reader.fail(table.get("gpu_speedup"), "tasks.set.gpu_speedup",
                fmt::format("task type {}: the speed-up must be >= 1", type.id));
  }
  if (type.gpu == 0) {
    for (const char* key : {"gpu_mem", "gpu_speedup", "gpu_only"}) {
      if (table.get(key) != nullptr) {
        reader.fail(table.get(key), fmt::format("tasks.set.{}", key),
                    fmt::format("task type {}: needs gpu > 0 (the GPU share it takes)", type.id));
      }
    }
  }
}

GpuProblem gpu_problem(const Scenario& scenario) {
  for (std::size_t i = 0; i < scenario.robots.size(); ++i) {
    const RobotSpec& r = scenario.robots[i];
    if (!std::isfinite(r.gpu_capacity) || r.gpu_capacity < 0) {
      return {fmt::format("robots.gpu[{}]", i), fmt::format("{} is not >= 0", r.gpu_capacity)};
    }
    if (!std::isfinite(r.gpu_mem_capacity) || r.gpu_mem_capacity < 0 ||
        (r.gpu_capacity == 0 && r.gpu_mem_capacity != 0)) {
      return {fmt::format("robots.gpu_mem[{}]", i),
              fmt::format("{} is not >= 0, or the robot has no GPU", r.gpu_mem_capacity)};
    }
  }
  for (std::size_t i = 0; i < scenario.task_types.size(); ++i) {
    const TaskType& t = scenario.task_types[i];
    const auto key = [&](const char* field) { return fmt::format("tasks.set[{}].{}", i, field); };
    if (!std::isfinite(t.gpu) || t.gpu < 0) {
      return {key("gpu"), fmt::format("{} is not >= 0", t.gpu)};
    }
    if (!std::isfinite(t.gpu_mem) || t.gpu_mem < 0) {
      return {key("gpu_mem"), fmt::format("{} is not >= 0", t.gpu_mem)};
    }
    if (!std::isfinite(t.gpu_speedup) || t.gpu_speedup < 1) {
      return {key("gpu_speedup"), fmt::format("{} is not >= 1", t.gpu_speedup)};
    }
    if (t.gpu == 0 && (t.gpu_mem != 0 || t.gpu_speedup != 1 || t.gpu_only)) {
      return {key("gpu"), "gpu_mem, gpu_speedup and gpu_only need gpu > 0"};
    }
    if (t.gpu_only &&
        std::none_of(scenario.robots.begin(), scenario.robots.end(), [&](const RobotSpec& r) {
          return t.cpu <= r.cpu_capacity && t.mem <= r.mem_capacity && t.gpu <= r.gpu_capacity &&
                 t.gpu_mem <= r.gpu_mem_capacity && r.gpu_capacity > 0;
        })) {
      return {"tasks.set",
              fmt::format("task type {} runs on a GPU only ({} gpu, {} gpu_mem) and fits no "
                          "robot's GPU",
                          t.id, t.gpu, t.gpu_mem)};
    }
  }
  return {};
}

bool gpu_in_use(const Scenario& scenario) {
  return std::any_of(scenario.robots.begin(), scenario.robots.end(),
                     [](const RobotSpec& r) { return r.gpu_capacity > 0; }) &&
         std::any_of(scenario.task_types.begin(), scenario.task_types.end(),
                     [](const TaskType& t) { return t.gpu > 0; });
}

}  // namespace mrta
