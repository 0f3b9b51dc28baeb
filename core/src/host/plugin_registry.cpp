// mrta::PluginRegistry (mrta/plugins.hpp) over the plugin host's cache.
// In the host layer, so that the engine can use it without calling up.
#include <mrta/plugins.hpp>

#include <algorithm>

#include "errors.hpp"
#include "plugin_registry.hpp"

namespace mrta {

namespace {

const char* type_name(int type) {
  switch (type) {
    case MRTA_PARAM_BOOL: return "bool";
    case MRTA_PARAM_INT: return "int";
    case MRTA_PARAM_DOUBLE: return "number";
    default: return "string";
  }
}

// `key` is what the cache loads: the file, or the name of an allocator of
// the program.
PluginDescription describe_library(PluginCache& cache, const std::string& key,
                                   const std::filesystem::path& file) {
  PluginDescription info;
  info.file = file;
  try {
    const auto library = cache.load(key);
    info.in_process = library->in_process();
    const mrta_policy& t = library->table();
    info.name = t.name != nullptr ? t.name : "";
    info.version = t.version != nullptr ? t.version : "";
    info.description = t.description != nullptr ? t.description : "";
    info.abi_version = static_cast<int>(t.abi_version);
    info.answers_offers = t.answer != nullptr;
    info.coordinator = t.coordinator_turn != nullptr;
    info.events = t.on_event != nullptr || t.on_event_checked != nullptr;
    info.state = t.save_state != nullptr;
    for (std::size_t i = 0; i < t.n_params; ++i) {
      const mrta_param_spec& p = t.params[i];
      info.parameters.push_back(
          {p.name != nullptr ? p.name : "", type_name(p.type), p.default_value != nullptr,
           p.default_value != nullptr ? p.default_value : "",
           limits_text(p.type, library->limits(i)), p.description != nullptr ? p.description : ""});
    }
  } catch (const PluginError& error) {
    info = PluginDescription{};
    info.file = file;
    info.error = error.what();
  }
  return info;
}

}  // namespace

std::vector<std::filesystem::path> PluginRegistry::default_search_path() {
  return plugin_search_path();
}

PluginRegistry::PluginRegistry() : PluginRegistry(default_search_path()) {}

PluginRegistry::PluginRegistry(std::vector<std::filesystem::path> search_path)
    : impl_(std::make_shared<Impl>(std::move(search_path))) {}

const std::vector<std::filesystem::path>& PluginRegistry::search_path() const {
  return impl_->cache.search_path();
}

std::filesystem::path PluginRegistry::find(const std::string& name_or_path) const {
  return guarded([&]() -> std::filesystem::path {
    if (is_added(name_or_path)) {
      return impl_->cache.load(name_or_path)->path();
    }
    return find_plugin(name_or_path, search_path());
  });
}

bool PluginRegistry::is_added(const std::string& name) const {
  const std::vector<std::string> added = impl_->cache.added();
  return std::find(added.begin(), added.end(), name) != added.end();
}

void PluginRegistry::add(const mrta_policy& table, std::shared_ptr<void> context) {
  guarded([&] {
    auto allocator = PluginLibrary::in_process(table, std::move(context));
    const std::string name = allocator->table().name;
    impl_->cache.add(name, std::move(allocator));
  });
}

bool PluginRegistry::contains(std::string_view name) const {
  if (is_added(std::string(name))) {
    return true;
  }
  try {
    static_cast<void>(find(std::string(name)));
    return true;
  } catch (const PluginError&) {
    return false;
  }
}

std::vector<PluginDescription> PluginRegistry::list() const {
  return guarded([&]() -> std::vector<PluginDescription> {
    std::vector<PluginDescription> plugins;
    const std::vector<std::string> added = impl_->cache.added();
    for (const std::string& name : added) {
      plugins.push_back(describe_library(impl_->cache, name, {}));
    }
    for (const auto& file : discover_plugins(search_path())) {
      // A plugin file shadowed by an allocator of the program is not listed.
      const std::string stem = file.stem().string();
      if (stem.rfind("mrta_", 0) == 0 &&
          std::find(added.begin(), added.end(), stem.substr(5)) != added.end()) {
        continue;
      }
      plugins.push_back(describe_library(impl_->cache, file.string(), file));
    }
    return plugins;
  });
}

PluginDescription PluginRegistry::describe(const std::string& name_or_path) const {
  return guarded([&]() -> PluginDescription {
    PluginDescription info =
        is_added(name_or_path)
            ? describe_library(impl_->cache, name_or_path, {})
            : describe_library(impl_->cache, find(name_or_path).string(), find(name_or_path));
    if (!info.usable()) {
      throw PluginError(info.error);
    }
    return info;
  });
}

ScenarioOptions scenario_options(const PluginRegistry& plugins,
                                 std::vector<std::string> overrides) {
  ScenarioOptions options;
  options.overrides = std::move(overrides);
  // A copy of the registry: copies share its loaded plugins.
  options.is_allocator = [plugins](std::string_view name) { return plugins.contains(name); };
  return options;
}

}  // namespace mrta
