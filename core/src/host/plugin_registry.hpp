// What stands behind a mrta::PluginRegistry: the plugin host's cache of
// loaded libraries for one search path.
#ifndef MRTA_PLUGIN_REGISTRY_HPP
#define MRTA_PLUGIN_REGISTRY_HPP

#include <mrta/plugins.hpp>

#include <filesystem>
#include <utility>
#include <vector>

#include "plugin.hpp"

namespace mrta {

struct PluginRegistry::Impl {
  explicit Impl(std::vector<std::filesystem::path> search_path) : cache(std::move(search_path)) {}
  PluginCache cache;
};

}  // namespace mrta

#endif  // MRTA_PLUGIN_REGISTRY_HPP
