// Allocator plugins: where they are searched, what each offers, and the
// libraries loaded once and shared by every run that uses them.
#ifndef MRTA_PLUGINS_HPP
#define MRTA_PLUGINS_HPP

#include <mrta/policy.h>
#include <mrta/export.hpp>
#include <mrta/scenario.hpp>

#include <filesystem>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace mrta {

struct ParameterInfo {
  std::string name;
  std::string type;           // "bool", "int", "number" or "string"
  bool has_default = false;   // whether the plugin declares a default
  std::string default_value;  // as the plugin declares it
  std::string limits;         // e.g. ">= 1", "in [0, 1)"; "" when anything goes
  std::string description;
};

struct PluginDescription {
  std::filesystem::path file;  // empty for an allocator of the program (add())
  bool in_process = false;     // registered by the program with add()
  // When the file is no usable plugin: why (and the fields below are empty).
  std::string error;
  std::string name;
  std::string version;
  std::string description;
  int abi_version = 0;
  bool answers_offers = false;  // has `answer`: can bid for / accept transfers
  bool coordinator = false;     // has `coordinator_turn`: decides per area
  bool events = false;          // has `on_event`
  bool state = false;           // can save and load its state (`save`, `load` keys)
  std::vector<ParameterInfo> parameters;

  [[nodiscard]] bool usable() const { return error.empty(); }
};

// Finds plugins on an explicit search path and loads each library once;
// copies share the loaded libraries. Thread-safe.
class MRTA_API PluginRegistry {
 public:
  // The default search path: the plugin folder of the installation the
  // library belongs to (<libdir>/mrtasim/plugins beside libmrtasim, in the
  // build tree as once installed), then each entry of MRTASIM_PLUGIN_PATH
  // (colon-separated). Never the calling program's folder.
  static std::vector<std::filesystem::path> default_search_path();

  // With the default search path.
  PluginRegistry();
  explicit PluginRegistry(std::vector<std::filesystem::path> search_path);

  [[nodiscard]] const std::vector<std::filesystem::path>& search_path() const;

  // The file of the plugin `name_or_path`: a path (holds '/' or ends in the
  // platform suffix) as it is, else mrta_<name>.so from the first folder of
  // the search path that has it. Throws mrta::Error (BadInput) listing the
  // places it looked.
  [[nodiscard]] std::filesystem::path find(const std::string& name_or_path) const;
  // Whether find() would succeed for `name` (a scenario's allocator table).
  [[nodiscard]] bool contains(std::string_view name) const;

  // Every mrta_*.so on the search path (the first of each name), loaded
  // (once, as for the runs) and described; one that cannot be loaded is
  // listed with its error.
  [[nodiscard]] std::vector<PluginDescription> list() const;
  // One plugin by name or path. Throws mrta::Error (BadInput).
  [[nodiscard]] PluginDescription describe(const std::string& name_or_path) const;

  // Registers an allocator that lives in the calling program instead of a
  // plugin file, under its table's `name`: from then on find(), contains(),
  // list() and every run through this registry (and its copies, which share
  // it) take it in place of any plugin file of that name. The table is
  // checked as a plugin's is (mrta/policy.h) and must outlive the registry
  // and every run; `context` reaches the table's `create` through
  // mrta_host::create_context, and is kept alive while any of its instances
  // lives. Its runs stay in this process (never a child process, whatever
  // ExperimentOptions::contain_failures says), and a Campaign refuses it: a
  // sweep's runs are plugins from files. Throws mrta::Error (BadInput), as
  // for a plugin file, for a malformed table.
  void add(const mrta_policy& table, std::shared_ptr<void> context = nullptr);

  struct Impl;
  // The shared state (the loaded libraries), for the library itself.
  [[nodiscard]] Impl& impl() const { return *impl_; }

 private:
  [[nodiscard]] bool is_added(const std::string& name) const;

  std::shared_ptr<Impl> impl_;
};

// The host's state of the allocator call in progress on this thread: which
// run its host services serve. An allocator of the program that suspends
// inside a call and lets the thread go on with other work (a fiber or a
// coroutine that switches to another run, as mrtasim.env does) takes it
// before switching away and makes it current again when it is switched
// back, so that each run's calls reach that run.
class MRTA_API HostCallState {
 public:
  // The state of this thread now.
  static HostCallState current();
  // Makes it this thread's state again.
  void make_current() const;

 private:
  void* simulation_ = nullptr;
};

// Loader options whose allocator tables are told by `plugins`: a top-level
// table named like a plugin is an allocator's (listed or not), anything
// else that is no scenario section is an error. Use it for a scenario that
// holds tables of allocators it does not list (e.g. after an
// `allocators=[...]` override), as the tool does.
MRTA_API ScenarioOptions scenario_options(const PluginRegistry& plugins,
                                          std::vector<std::string> overrides = {});

}  // namespace mrta

#endif  // MRTA_PLUGINS_HPP
