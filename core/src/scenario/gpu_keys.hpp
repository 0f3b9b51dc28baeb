// The GPU keys of a scenario (docs/scenarios.md, `[robots]` gpu and gpu_mem,
// and the gpu fields of a `tasks.set` type; docs/model.md, "Heterogeneous
// processors"). Kept apart from scenario.cpp: the loader calls these with
// its own reader, so their errors name file:line:col and the key as every
// other key's do.
#ifndef MRTA_GPU_KEYS_HPP
#define MRTA_GPU_KEYS_HPP

#include <string>
#include <string_view>
#include <vector>

#include <mrta/scenario.hpp>

#include "toml.hpp"

namespace mrta {

// What the GPU readers need of the loader's reader.
class GpuKeyReader {
 public:
  GpuKeyReader() = default;
  GpuKeyReader(const GpuKeyReader&) = delete;
  GpuKeyReader& operator=(const GpuKeyReader&) = delete;
  virtual ~GpuKeyReader() = default;
  [[noreturn]] virtual void fail(const toml::node* node, std::string_view key,
                                 std::string_view what) const = 0;
  // A finite number (an integer reads as one).
  [[nodiscard]] virtual double number(const toml::node* node, std::string_view key) const = 0;
  [[nodiscard]] virtual bool boolean(const toml::node* node, std::string_view key) const = 0;
};

// The keys a `tasks.set` type may have besides id, cpu and mem.
inline constexpr const char* kTaskTypeGpuKeys[] = {"gpu", "gpu_mem", "gpu_speedup", "gpu_only"};

// robots.gpu and robots.gpu_mem of the `[robots]` table into `robots`
// (already robots.count long). Without them every robot has no GPU.
void read_robot_gpu(const GpuKeyReader& reader, const toml::table& table,
                    std::vector<RobotSpec>& robots);
// The gpu fields of one `tasks.set` type.
void read_type_gpu(const GpuKeyReader& reader, const toml::table& table, TaskType& type);

// The first GPU rule the scenario breaks, as the key and what is wrong
// (key empty: none): capacities >= 0, GPU memory only on a robot with a
// GPU, a type's needs >= 0 and speed-up >= 1 only with gpu > 0, and a
// gpu_only type that fits (CPU, memory, GPU and GPU memory) some robot.
struct GpuProblem {
  std::string key;
  std::string what;
};
GpuProblem gpu_problem(const Scenario& scenario);

// Whether any robot has a GPU and any task type may use one: otherwise the
// GPU mechanism is off and nothing of it runs (docs/model.md).
bool gpu_in_use(const Scenario& scenario);

}  // namespace mrta

#endif  // MRTA_GPU_KEYS_HPP
