// Loading allocator plugins (Boost.DLL) and checking their ABI table.
#ifndef MRTA_PLUGIN_HPP
#define MRTA_PLUGIN_HPP

#include <mrta/policy.h>

#include <cstddef>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <vector>

#include "errors.hpp"

namespace boost::dll {
class shared_library;
}

namespace mrta {

// A loaded plugin library and its checked table. Shared by every instance
// made from it, so the code stays mapped while any instance lives.
class PluginLibrary {
 public:
  // Loads the file and validates its table. Throws PluginError naming the
  // file and the reason (missing entry point, ABI version, table size, ...).
  static std::shared_ptr<const PluginLibrary> load(const std::filesystem::path& file);
  // An allocator that lives in the calling program (PluginRegistry::add):
  // `table` checked as a plugin's is, `context` handed to its `create`
  // (mrta_host::create_context) and kept alive while any instance lives.
  // The table (and the strings and arrays it points to) must outlive the
  // returned library. Throws PluginError.
  static std::shared_ptr<const PluginLibrary> in_process(const mrta_policy& table,
                                                         std::shared_ptr<void> context);

  [[nodiscard]] const mrta_policy& table() const { return table_; }
  // The declared limits of params[i]; null when the plugin declares none.
  [[nodiscard]] const mrta_param_limits* limits(std::size_t i) const {
    return table_.param_limits != nullptr && i < table_.n_params ? &table_.param_limits[i]
                                                                 : nullptr;
  }
  // The file; for an allocator of the calling program, "(in process) <name>".
  [[nodiscard]] const std::filesystem::path& path() const { return path_; }
  // Lives in the calling program: its runs stay in this process (no child
  // can call back into the program's interpreter or objects).
  [[nodiscard]] bool in_process() const { return library_ == nullptr; }
  [[nodiscard]] void* context() const { return context_.get(); }

  PluginLibrary(const PluginLibrary&) = delete;
  PluginLibrary& operator=(const PluginLibrary&) = delete;
  ~PluginLibrary();

 private:
  PluginLibrary() = default;
  // Copies and checks the table (ABI version, size, required entries,
  // parameters and their limits); `name` starts the messages.
  void adopt(const mrta_policy& table, const std::string& name);

  std::unique_ptr<boost::dll::shared_library> library_;
  // A host-side copy of the table, zero-filled past the plugin's struct_size
  // so that capabilities the plugin predates read as absent.
  mrta_policy table_{};
  std::filesystem::path path_;
  std::shared_ptr<void> context_;
};

// What a parameter of `type` with `limits` (may be null) accepts, as the
// text after "must be" in messages and listings: ">= 1", "1..65536",
// "in [0, 1)", "\"mse\" or \"huber\"". Empty when anything goes.
std::string limits_text(int type, const mrta_param_limits* limits);
// A string value as it is quoted in messages: "x", with escapes.
std::string quoted(const std::string& text);

// Directories searched for plugins by default, in order: the plugin folder
// of the installation the library belongs to (<libdir>/mrtasim/plugins,
// relative to the library file), then each entry of MRTASIM_PLUGIN_PATH.
std::vector<std::filesystem::path> plugin_search_path();
// File name of a plugin called `name`: mrta_<name> + the platform suffix.
std::string plugin_file_name(const std::string& name);
// A path (contains '/' or ends in the suffix) as is; else the first match on
// `search_path`. Throws PluginError listing the places it looked.
std::filesystem::path find_plugin(const std::string& name_or_path,
                                  const std::vector<std::filesystem::path>& search_path);
std::filesystem::path find_plugin(const std::string& name_or_path);  // default search path
// Every mrta_*.<suffix> file on `search_path` (first of each name wins).
std::vector<std::filesystem::path> discover_plugins(
    const std::vector<std::filesystem::path>& search_path);

// Plugins loaded once, by the `plugin` text of an allocator spec, from one
// search path: a sweep prepares the same allocators for every point, a
// registry (mrta::PluginRegistry) serves many experiments. Thread-safe.
class PluginCache {
 public:
  PluginCache();  // the default search path
  explicit PluginCache(std::vector<std::filesystem::path> search_path);

  [[nodiscard]] const std::vector<std::filesystem::path>& search_path() const {
    return search_path_;
  }
  // The loaded library of `plugin` (a name or a path), loaded at the first
  // call. Throws PluginError.
  std::shared_ptr<const PluginLibrary> load(const std::string& plugin);
  // Makes load(name) return `library` (an allocator of the calling
  // program), in place of any plugin file of that name.
  void add(const std::string& name, std::shared_ptr<const PluginLibrary> library);
  // The names given to add(), in order.
  [[nodiscard]] std::vector<std::string> added() const;

 private:
  std::vector<std::filesystem::path> search_path_;
  mutable std::mutex mutex_;
  std::map<std::string, std::shared_ptr<const PluginLibrary>> loaded_;
  std::vector<std::string> added_;
};

}  // namespace mrta

#endif  // MRTA_PLUGIN_HPP
