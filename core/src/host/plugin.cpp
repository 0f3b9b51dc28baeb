#include "plugin.hpp"

#define BOOST_DLL_USE_STD_FS 1
#include <fmt/format.h>

#include <algorithm>
#include <boost/dll/runtime_symbol_info.hpp>
#include <boost/dll/shared_library.hpp>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <set>

#include "version.hpp"

namespace mrta {
namespace {

// The table size a version-1 host needs: everything up to and including the
// last required pointer (robot_turn). Optional ones after it may be missing.
constexpr std::size_t kMinimumTableSize = offsetof(mrta_policy, robot_turn) + sizeof(void*);

// Why the limits of a parameter cannot be used, or "" when they can. A
// malformed entry would make the host refuse good values or let bad ones
// through, so the whole table is refused.
std::string limits_problem(const mrta_param_spec& spec, const mrta_param_limits& l) {
  constexpr std::uint32_t kKnown = MRTA_LIMIT_MIN | MRTA_LIMIT_MAX | MRTA_LIMIT_MIN_EXCLUSIVE |
                                   MRTA_LIMIT_MAX_EXCLUSIVE | MRTA_LIMIT_NONFINITE;
  const std::uint32_t flags = l.flags;
  const bool has_min = (flags & MRTA_LIMIT_MIN) != 0;
  const bool has_max = (flags & MRTA_LIMIT_MAX) != 0;
  const bool open_min = (flags & MRTA_LIMIT_MIN_EXCLUSIVE) != 0;
  const bool open_max = (flags & MRTA_LIMIT_MAX_EXCLUSIVE) != 0;
  if ((flags & ~kKnown) != 0) {
    return fmt::format("unknown flags 0x{:x}", flags & ~kKnown);
  }
  if ((open_min && !has_min) || (open_max && !has_max)) {
    return "an exclusive bound without the bound itself";
  }
  if (spec.type == MRTA_PARAM_BOOL) {
    return flags != 0 || l.n_choices != 0 ? "a boolean takes no limits" : "";
  }
  if (spec.type == MRTA_PARAM_STRING) {
    if (flags != 0) {
      return "a string takes no bounds";
    }
    if (l.n_choices > 0 && l.choices == nullptr) {
      return "n_choices without choices";
    }
    for (std::size_t c = 0; c < l.n_choices; ++c) {
      if (l.choices[c] == nullptr) {
        return fmt::format("choice {} is null", c);
      }
    }
    return "";
  }
  if (l.n_choices != 0) {
    return "a number takes no choices";
  }
  if (spec.type == MRTA_PARAM_INT && has_min && has_max) {
    // The inclusive range [lo, hi] must not be empty.
    const bool empty =
        l.int_min > l.int_max || (l.int_min == l.int_max && (open_min || open_max)) ||
        (open_min && open_max &&
         static_cast<std::uint64_t>(l.int_max) - static_cast<std::uint64_t>(l.int_min) == 1);
    return empty ? "the range is empty" : "";
  }
  if (spec.type == MRTA_PARAM_DOUBLE) {
    if ((has_min && std::isnan(l.min)) || (has_max && std::isnan(l.max))) {
      return "a bound is nan";
    }
    if (has_min && has_max && (l.min > l.max || (l.min == l.max && (open_min || open_max)))) {
      return "the range is empty";
    }
  }
  return "";
}

}  // namespace

std::string quoted(const std::string& text) {
  std::string out = "\"";
  for (const char c : text) {
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\t': out += "\\t"; break;
      case '\r': out += "\\r"; break;
      default:
        if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) {
          out += fmt::format("\\x{:02x}", static_cast<unsigned char>(c));
        } else {
          out += c;
        }
    }
  }
  return out + "\"";
}

std::string limits_text(int type, const mrta_param_limits* limits) {
  if (limits == nullptr || type == MRTA_PARAM_BOOL) {
    return "";
  }
  if (type == MRTA_PARAM_STRING) {
    std::string text;
    for (std::size_t c = 0; c < limits->n_choices; ++c) {
      text += c == 0                       ? ""
              : c + 1 == limits->n_choices ? (limits->n_choices == 2 ? " or " : ", or ")
                                           : ", ";
      text += quoted(limits->choices[c]);
    }
    return limits->n_choices > 2 ? "one of " + text : text;
  }
  const std::uint32_t flags = limits->flags;
  const bool has_min = (flags & MRTA_LIMIT_MIN) != 0;
  const bool has_max = (flags & MRTA_LIMIT_MAX) != 0;
  const bool open_min = (flags & MRTA_LIMIT_MIN_EXCLUSIVE) != 0;
  const bool open_max = (flags & MRTA_LIMIT_MAX_EXCLUSIVE) != 0;
  const bool integer = type == MRTA_PARAM_INT;
  const std::string lo =
      integer ? fmt::format("{}", limits->int_min) : fmt::format("{}", limits->min);
  const std::string hi =
      integer ? fmt::format("{}", limits->int_max) : fmt::format("{}", limits->max);
  if (has_min && has_max) {
    if (integer && !open_min && !open_max) {
      return fmt::format("{}..{}", lo, hi);  // as the scenario's own integer keys say it
    }
    return fmt::format("in {}{}, {}{}", open_min ? "(" : "[", lo, hi, open_max ? ")" : "]");
  }
  if (has_min) {
    return fmt::format("{} {}", open_min ? ">" : ">=", lo);
  }
  if (has_max) {
    return fmt::format("{} {}", open_max ? "<" : "<=", hi);
  }
  return "";
}

PluginLibrary::~PluginLibrary() = default;

std::shared_ptr<const PluginLibrary> PluginLibrary::load(const std::filesystem::path& file) {
  const std::string name = file.string();
  if (!std::filesystem::exists(file)) {
    throw PluginError(fmt::format("{}: plugin file not found", name));
  }
  std::shared_ptr<PluginLibrary> plugin(new PluginLibrary());
  plugin->path_ = file;
  std::error_code error;
  plugin->library_ = std::make_unique<boost::dll::shared_library>();
  plugin->library_->load(file, error,
                         boost::dll::load_mode::rtld_local | boost::dll::load_mode::rtld_now);
  if (error) {
    throw PluginError(fmt::format("{}: cannot load the library: {}", name, error.message()));
  }
  if (!plugin->library_->has(MRTA_ENTRY_SYMBOL)) {
    throw PluginError(fmt::format("{}: no entry point '{}' (not an mrtasim allocator plugin?)",
                                  name, MRTA_ENTRY_SYMBOL));
  }
  const auto entry = plugin->library_->get<const mrta_policy*()>(MRTA_ENTRY_SYMBOL);
  const mrta_policy* table = entry();
  if (table == nullptr) {
    throw PluginError(fmt::format("{}: the entry point returned no table", name));
  }
  plugin->adopt(*table, name);
  return plugin;
}

std::shared_ptr<const PluginLibrary> PluginLibrary::in_process(const mrta_policy& table,
                                                               std::shared_ptr<void> context) {
  const std::string name =
      fmt::format("allocator '{}' of the program", table.name != nullptr ? table.name : "");
  std::shared_ptr<PluginLibrary> allocator(new PluginLibrary());
  allocator->path_ = "(in process) " + std::string(table.name != nullptr ? table.name : "");
  allocator->context_ = std::move(context);
  allocator->adopt(table, name);
  return allocator;
}

void PluginLibrary::adopt(const mrta_policy& given, const std::string& name) {
  if (given.abi_version != MRTA_ABI_VERSION) {
    throw PluginError(
        fmt::format("{}: built for policy ABI version {}, this mrtasim speaks version {}", name,
                    given.abi_version, MRTA_ABI_VERSION));
  }
  if (given.struct_size < kMinimumTableSize) {
    throw PluginError(
        fmt::format("{}: policy table of {} bytes is smaller than the {} bytes "
                    "ABI version {} requires",
                    name, given.struct_size, kMinimumTableSize, MRTA_ABI_VERSION));
  }
  std::memcpy(&table_, &given, std::min<std::size_t>(given.struct_size, sizeof(mrta_policy)));
  table_.struct_size = static_cast<std::uint32_t>(sizeof(mrta_policy));
  const mrta_policy& copy = table_;
  const char* missing = copy.name == nullptr                            ? "name"
                        : copy.create == nullptr                        ? "create"
                        : copy.destroy == nullptr                       ? "destroy"
                        : copy.last_error == nullptr                    ? "last_error"
                        : copy.robot_turn == nullptr                    ? "robot_turn"
                        : (copy.n_params > 0 && copy.params == nullptr) ? "params"
                                                                        : nullptr;
  if (missing != nullptr) {
    throw PluginError(fmt::format("{}: the policy table has no '{}'", name, missing));
  }
  for (std::size_t i = 0; i < copy.n_params; ++i) {
    const mrta_param_spec& spec = copy.params[i];
    if (spec.name == nullptr || spec.type < MRTA_PARAM_BOOL || spec.type > MRTA_PARAM_STRING) {
      throw PluginError(fmt::format("{}: parameter {} of the table is malformed", name, i));
    }
    if (const mrta_param_limits* declared = limits(i)) {
      if (const std::string problem = limits_problem(spec, *declared); !problem.empty()) {
        throw PluginError(fmt::format("{}: the limits of parameter {} ('{}') are malformed: {}",
                                      name, i, spec.name, problem));
      }
    }
  }
}

std::vector<std::filesystem::path> plugin_search_path() {
  std::vector<std::filesystem::path> dirs;
  std::error_code error;
  // The folder of the library holding this code (libmrtasim, wherever it is
  // installed; the build tree has the same layout), never the calling
  // program's: a Python interpreter or a user's program lives elsewhere.
  const std::filesystem::path self = boost::dll::this_line_location(error);
  if (!error) {
    dirs.push_back((self.parent_path() / kPluginDirFromLibrary).lexically_normal());
  }
  if (const char* extra = std::getenv("MRTASIM_PLUGIN_PATH")) {
    std::string text(extra);
    std::size_t start = 0;
    while (start <= text.size()) {
      const auto colon = text.find(':', start);
      const std::string dir =
          text.substr(start, colon == std::string::npos ? colon : colon - start);
      if (!dir.empty()) {
        dirs.emplace_back(dir);
      }
      if (colon == std::string::npos) {
        break;
      }
      start = colon + 1;
    }
  }
  return dirs;
}

std::string plugin_file_name(const std::string& name) {
  return "mrta_" + name + boost::dll::shared_library::suffix().string();
}

std::filesystem::path find_plugin(const std::string& name_or_path) {
  return find_plugin(name_or_path, plugin_search_path());
}

std::filesystem::path find_plugin(const std::string& name_or_path,
                                  const std::vector<std::filesystem::path>& search_path) {
  const std::string suffix = boost::dll::shared_library::suffix().string();
  const bool is_path =
      name_or_path.find('/') != std::string::npos ||
      (name_or_path.size() > suffix.size() &&
       name_or_path.compare(name_or_path.size() - suffix.size(), suffix.size(), suffix) == 0);
  if (is_path) {
    return name_or_path;
  }
  std::string looked;
  for (const auto& dir : search_path) {
    auto candidate = dir / plugin_file_name(name_or_path);
    if (std::filesystem::exists(candidate)) {
      return candidate;
    }
    looked += "\n  " + candidate.string();
  }
  throw PluginError(
      fmt::format("no plugin '{}' found; looked for:{}\n(set MRTASIM_PLUGIN_PATH "
                  "or give the path in the allocator's `plugin` key)",
                  name_or_path, looked));
}

std::vector<std::filesystem::path> discover_plugins(
    const std::vector<std::filesystem::path>& search_path) {
  const std::string suffix = boost::dll::shared_library::suffix().string();
  std::vector<std::filesystem::path> found;
  std::set<std::string> names;
  for (const auto& dir : search_path) {
    std::error_code error;
    std::vector<std::filesystem::path> here;
    for (const auto& entry : std::filesystem::directory_iterator(dir, error)) {
      const std::string file = entry.path().filename().string();
      if (file.rfind("mrta_", 0) == 0 && file.size() > suffix.size() &&
          file.compare(file.size() - suffix.size(), suffix.size(), suffix) == 0) {
        here.push_back(entry.path());
      }
    }
    std::sort(here.begin(), here.end());
    for (const auto& path : here) {
      if (names.insert(path.filename().string()).second) {
        found.push_back(path);
      }
    }
  }
  return found;
}

PluginCache::PluginCache() : PluginCache(plugin_search_path()) {}

PluginCache::PluginCache(std::vector<std::filesystem::path> search_path)
    : search_path_(std::move(search_path)) {}

std::shared_ptr<const PluginLibrary> PluginCache::load(const std::string& plugin) {
  const std::lock_guard lock(mutex_);
  if (const auto found = loaded_.find(plugin); found != loaded_.end()) {
    return found->second;
  }
  auto library = PluginLibrary::load(find_plugin(plugin, search_path_));
  loaded_.emplace(plugin, library);
  return library;
}

void PluginCache::add(const std::string& name, std::shared_ptr<const PluginLibrary> library) {
  const std::lock_guard lock(mutex_);
  loaded_[name] = std::move(library);
  if (std::find(added_.begin(), added_.end(), name) == added_.end()) {
    added_.push_back(name);
  }
}

std::vector<std::string> PluginCache::added() const {
  const std::lock_guard lock(mutex_);
  return added_;
}

}  // namespace mrta
