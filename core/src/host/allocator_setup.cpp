// Allocator preparation, before anything runs: finding and loading the
// plugin, checking its parameters and state files, and probing one
// instance of it.
#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <exception>
#include <filesystem>
#include <span>
#include <string>
#include <system_error>
#include <vector>

#include "child_call.hpp"
#include "simulation.hpp"
#include "simulation_run.hpp"

namespace mrta {
namespace {

using host_detail::run_info;
using host_detail::stream_seed_of;

const char* type_text(int type) {
  switch (type) {
    case MRTA_PARAM_BOOL: return "a boolean";
    case MRTA_PARAM_INT: return "an integer";
    case MRTA_PARAM_DOUBLE: return "a number";
    default: return "a string";
  }
}

bool type_matches(const Param& param, int type) {
  switch (type) {
    case MRTA_PARAM_BOOL: return param.type == Param::Type::Bool;
    case MRTA_PARAM_INT: return param.type == Param::Type::Int;
    case MRTA_PARAM_DOUBLE:
      return param.type == Param::Type::Double || param.type == Param::Type::Int;
    default: return param.type == Param::Type::String;
  }
}

// Why `param` is outside the limits declared for it, or "" when it is
// within them. A number must be finite unless the plugin says otherwise,
// also when it declares no limits (a plugin built before limits existed).
std::string limits_violation(const Param& param, int type, const mrta_param_limits* limits) {
  const std::uint32_t flags = limits != nullptr ? limits->flags : 0u;
  const bool has_min = (flags & MRTA_LIMIT_MIN) != 0;
  const bool has_max = (flags & MRTA_LIMIT_MAX) != 0;
  const bool open_min = (flags & MRTA_LIMIT_MIN_EXCLUSIVE) != 0;
  const bool open_max = (flags & MRTA_LIMIT_MAX_EXCLUSIVE) != 0;
  bool inside = true;
  std::string value;
  if (type == MRTA_PARAM_DOUBLE) {
    const double v =
        param.type == Param::Type::Int ? static_cast<double>(param.as_int) : param.as_double;
    value = param.type == Param::Type::Int ? fmt::format("{}", param.as_int) : fmt::format("{}", v);
    if (!std::isfinite(v)) {
      return (flags & MRTA_LIMIT_NONFINITE) != 0 ? "" : fmt::format("{} is not a finite number", v);
    }
    inside = (!has_min || (open_min ? v > limits->min : v >= limits->min)) &&
             (!has_max || (open_max ? v < limits->max : v <= limits->max));
  } else if (type == MRTA_PARAM_INT) {
    const std::int64_t v = param.as_int;
    value = fmt::format("{}", v);
    inside = (!has_min || (open_min ? v > limits->int_min : v >= limits->int_min)) &&
             (!has_max || (open_max ? v < limits->int_max : v <= limits->int_max));
  } else if (type == MRTA_PARAM_STRING && limits != nullptr && limits->n_choices > 0) {
    for (std::size_t c = 0; c < limits->n_choices; ++c) {
      if (param.as_string == limits->choices[c]) {
        return "";
      }
    }
    return fmt::format("{} is not a choice (must be {})", quoted(param.as_string),
                       limits_text(type, limits));
  }
  return inside ? ""
                : fmt::format("{} is out of range (must be {})", value, limits_text(type, limits));
}

}  // namespace

std::string status_name(mrta_status status) {
  switch (status) {
    case MRTA_OK: return "MRTA_OK";
    case MRTA_ERROR: return "MRTA_ERROR";
    case MRTA_E_NO_FIT: return "MRTA_E_NO_FIT";
    case MRTA_E_NOT_PENDING: return "MRTA_E_NOT_PENDING";
    case MRTA_E_OUT_OF_RANGE: return "MRTA_E_OUT_OF_RANGE";
    case MRTA_E_NOT_ALLOWED: return "MRTA_E_NOT_ALLOWED";
    case MRTA_E_ALREADY_MOVED: return "MRTA_E_ALREADY_MOVED";
    case MRTA_E_BAD_ARGUMENT: return "MRTA_E_BAD_ARGUMENT";
    case MRTA_E_NO_OFFER: return "MRTA_E_NO_OFFER";
    case MRTA_E_AT_DEADLINE: return "MRTA_E_AT_DEADLINE";
    default: return fmt::format("status {}", status);
  }
}

PreparedAllocator prepare_allocator(const AllocatorSpec& spec, PluginCache* cache) {
  PreparedAllocator prepared;
  prepared.spec = spec;
  try {
    prepared.library =
        cache != nullptr ? cache->load(spec.plugin) : PluginLibrary::load(find_plugin(spec.plugin));
  } catch (const PluginError& error) {
    // Point at the scenario: the `plugin` key, or where the allocator is named.
    if (spec.where.empty()) {
      throw;
    }
    throw PluginError(fmt::format("{}: {}: {}", spec.where,
                                  spec.plugin != spec.name ? spec.name + ".plugin" : spec.name,
                                  error.what()));
  }
  const mrta_policy& table = prepared.library->table();
  for (const Param& param : spec.params) {
    const mrta_param_spec* declared = nullptr;
    for (std::size_t i = 0; i < table.n_params; ++i) {
      if (param.key == table.params[i].name) {
        declared = &table.params[i];
      }
    }
    if (declared == nullptr) {
      std::string known;
      for (std::size_t i = 0; i < table.n_params; ++i) {
        known += (known.empty() ? "" : ", ") + std::string(table.params[i].name);
      }
      throw ScenarioError(
          fmt::format("{}: {}.{}: unknown parameter of allocator '{}' (it takes: {})", param.where,
                      spec.name, param.key, table.name, known.empty() ? "none" : known));
    }
    if (!type_matches(param, declared->type)) {
      throw ScenarioError(fmt::format("{}: {}.{}: expected {}", param.where, spec.name, param.key,
                                      type_text(declared->type)));
    }
    const auto index = static_cast<std::size_t>(declared - table.params);
    if (const std::string violation =
            limits_violation(param, declared->type, prepared.library->limits(index));
        !violation.empty()) {
      throw ScenarioError(
          fmt::format("{}: {}.{}: {}", param.where, spec.name, param.key, violation));
    }
  }
  return prepared;
}

void check_allocator_state(const PreparedAllocator& allocator, std::int64_t replications) {
  namespace fs = std::filesystem;
  const AllocatorSpec& spec = allocator.spec;
  const mrta_policy& table = allocator.library->table();
  const auto fail = [&](const std::string& where, const char* key, const std::string& what) {
    throw ScenarioError(
        fmt::format("{}{}.{}: {}", where.empty() ? "" : where + ": ", spec.name, key, what));
  };
  std::error_code error;
  if (spec.load_state) {
    const fs::path& file = *spec.load_state;
    if (table.load_state == nullptr) {
      fail(spec.load_where, "load",
           fmt::format("the plugin of allocator '{}' cannot load state (it has no load_state)",
                       spec.name));
    }
    const fs::file_status status = fs::status(file, error);
    if (!fs::exists(status)) {
      fail(spec.load_where, "load", fmt::format("{} does not exist", file.string()));
    }
    if (fs::is_directory(status)) {
      fail(spec.load_where, "load", fmt::format("{} is a directory, not a file", file.string()));
    }
    if (!fs::is_regular_file(status)) {
      fail(spec.load_where, "load", fmt::format("{} is not a regular file", file.string()));
    }
  }
  if (spec.save_state) {
    const fs::path& file = *spec.save_state;
    if (table.save_state == nullptr) {
      fail(spec.save_where, "save",
           fmt::format("the plugin of allocator '{}' cannot save state (it has no save_state)",
                       spec.name));
    }
    if (fs::is_directory(fs::status(file, error))) {
      fail(spec.save_where, "save", fmt::format("{} is a directory, not a file", file.string()));
    }
    // The plugin writes the file at the end of the run: a missing directory
    // would only show after the whole run.
    if (const fs::path dir = file.parent_path(); !dir.empty()) {
      const fs::file_status status = fs::status(dir, error);
      if (!fs::exists(status)) {
        fail(spec.save_where, "save", fmt::format("the directory {} does not exist", dir.string()));
      }
      if (!fs::is_directory(status)) {
        fail(spec.save_where, "save", fmt::format("{} is not a directory", dir.string()));
      }
    }
    if (replications > 1 && spec.load_state) {
      // Both exist (load was checked): the same file under any spelling.
      const bool same = fs::equivalent(*spec.load_state, file, error) ||
                        fs::absolute(*spec.load_state, error).lexically_normal() ==
                            fs::absolute(file, error).lexically_normal();
      if (same) {
        fail(spec.save_where, "save",
             "`load` and `save` name the same file, which replication 0 would write while the "
             "other replications read it");
      }
    }
  }
}

namespace {

// What probe_allocators' cache knows an allocator by: everything a
// constructor may judge, but the seed. A campaign varying `seed` would
// otherwise create every allocator once per point, and a plugin has no
// business refusing one seed and accepting another.
std::string probe_key(const PreparedAllocator& allocator, const mrta_run_info& info) {
  const AllocatorSpec& spec = allocator.spec;
  std::string key =
      fmt::format("{}\n{} {} {} {} {} {}\n{}\n", allocator.library->path().string(), info.n_robots,
                  info.n_areas, info.cycles, info.warmup, info.laxity, info.transfer_at_deadline,
                  spec.load_state ? spec.load_state->string() : std::string());
  for (const Param& p : spec.params) {
    key += fmt::format("{} {} {} {} {} {:a} {} {}\n", p.key.size(), p.key, static_cast<int>(p.type),
                       p.as_bool, p.as_int, p.as_double, p.as_string.size(), p.as_string);
  }
  return key;
}

std::string probe_who(const AllocatorSpec& spec) {
  return (spec.where.empty() ? "" : spec.where + ": ") + spec.name;
}

// One instance created with `info`, its state loaded, destroyed. Throws
// ScenarioError naming the allocator.
void probe_once(const PreparedAllocator& allocator, const mrta_run_info& info) {
  const AllocatorSpec& spec = allocator.spec;
  const mrta_policy& table = allocator.library->table();
  const std::string who = probe_who(spec);
  const mrta_params params{&spec.params, allocator.library->context()};
  // The plugin's calls are guarded as in a run: an exception that escapes
  // through the C ABI is the allocator's failure, not the host's.
  const auto guarded = [&](const char* what, const auto& call) {
    try {
      return call();
    } catch (const std::exception& thrown) {
      throw ScenarioError(fmt::format("{}: {} threw a C++ exception through the C ABI: {}", who,
                                      what, thrown.what()));
    } catch (...) {
      throw ScenarioError(fmt::format(
          "{}: {} threw a C++ exception (not a std::exception) through the C ABI", who, what));
    }
  };
  std::array<char, 1024> error{};
  void* self = guarded("create", [&] {
    return table.create(&host_detail::Simulation::host_table(), &params, &info, error.data(),
                        error.size());
  });
  if (self == nullptr) {
    error.back() = '\0';
    throw ScenarioError(
        fmt::format("{}: create failed: {}", who, error[0] != '\0' ? error.data() : "no message"));
  }
  std::string load_failure;
  try {
    if (spec.load_state && table.load_state != nullptr &&
        guarded("load_state", [&] { return table.load_state(self, spec.load_state->c_str()); }) !=
            MRTA_OK) {
      const char* message = guarded("last_error", [&] { return table.last_error(self); });
      load_failure = fmt::format(
          "{}{}.load: {}", spec.load_where.empty() ? "" : spec.load_where + ": ", spec.name,
          message != nullptr && *message != '\0' ? message : "load_state failed");
    }
  } catch (...) {
    guarded("destroy", [&] {
      table.destroy(self);
      return 0;
    });
    throw;
  }
  guarded("destroy", [&] {
    table.destroy(self);
    return 0;
  });
  if (!load_failure.empty()) {
    throw ScenarioError(load_failure);
  }
}

}  // namespace

void probe_allocators(const Scenario& scenario, std::span<const PreparedAllocator> allocators,
                      ProbeCache* cache, bool in_process) {
  struct Probe {
    const PreparedAllocator* allocator;
    mrta_run_info info;
    std::string key;
    bool contained;
  };
  std::vector<Probe> probes;
  for (const PreparedAllocator& allocator : allocators) {
    // Replication 0's seed: the others differ only in it.
    Probe probe{&allocator,
                run_info(scenario, stream_seed_of(scenario.seed, allocator.spec.name)),
                {},
                !in_process && !allocator.library->in_process()};
    if (cache != nullptr) {
      probe.key = probe_key(allocator, probe.info);
      if (cache->contains(probe.key) ||
          std::any_of(probes.begin(), probes.end(),
                      [&](const Probe& earlier) { return earlier.key == probe.key; })) {
        continue;
      }
    }
    probes.push_back(std::move(probe));
  }
  // The probes of plugin files share one child process
  // (call_each_in_child), with at most one allocator of each library in
  // it: two allocators of one library share its static state, so a later
  // one could pass there only thanks to what an earlier one's create did.
  // The others of a library are probed in a child each. A library is
  // known by its file, not by how the scenario spells its path: the
  // dynamic loader maps one file once, however it is named.
  std::vector<ChildCall> calls;
  std::vector<std::string> shared_files;
  std::vector<bool> shared(probes.size(), false);
  for (std::size_t i = 0; i < probes.size(); ++i) {
    const Probe& probe = probes[i];
    if (!probe.contained) {
      continue;
    }
    std::error_code error;
    const std::filesystem::path& path = probe.allocator->library->path();
    std::filesystem::path file = std::filesystem::canonical(path, error);
    if (error) {
      file = path;  // gone since it was loaded: its own name, then
    }
    if (std::find(shared_files.begin(), shared_files.end(), file.string()) == shared_files.end()) {
      shared_files.push_back(file.string());
      shared[i] = true;
      calls.push_back({[&probe] { probe_once(*probe.allocator, probe.info); },
                       probe_who(probe.allocator->spec), "create"});
    }
  }
  const ChildCallsOutcome outcome = call_each_in_child(calls);
  // In the allocators' order, as one by one: the first refusal is the one
  // reported, and an in-process allocator before it is probed first.
  std::size_t call = 0;
  bool alone = false;  // from a death in the shared child on: a child each
  for (std::size_t i = 0; i < probes.size(); ++i) {
    const Probe& probe = probes[i];
    if (!probe.contained) {
      probe_once(*probe.allocator, probe.info);
    } else if (!shared[i]) {
      call_in_child([&probe] { probe_once(*probe.allocator, probe.info); },
                    probe_who(probe.allocator->spec), "create");
    } else if (!alone && call < outcome.returned) {
      ++call;
    } else if (!alone && outcome.thrown && call == 0) {
      throw ScenarioError(*outcome.thrown);
    } else if (!alone && !outcome.thrown && !outcome.death.empty()) {
      throw ScenarioError(outcome.death);
    } else {
      // The shared child died in or after this call, or the call threw,
      // and other plugins ran there before it (a refusal may be their
      // doing: a global they changed, memory they broke): the call's own
      // child says whether it is to blame.
      alone = true;
      call_in_child(calls[call].body, calls[call].who, calls[call].what);
      ++call;
    }
    if (cache != nullptr) {
      cache->insert(probe.key);
    }
  }
}

void probe_allocator(const Scenario& scenario, const PreparedAllocator& allocator,
                     ProbeCache* cache, bool in_process) {
  probe_allocators(scenario, {&allocator, 1}, cache, in_process);
}

}  // namespace mrta
