#include "plugins/registry.h"

#include <dlfcn.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <sstream>

#include "core/error.h"
#include "core/install_layout.h"

namespace fs = std::filesystem;

namespace relief {

namespace {

const PluginInfo& openModule(const std::string& path) {
  void* handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!handle) throw InputError("cannot load plugin '" + path + "': " + dlerror());
  using Entry = const PluginInfo* (*)();
  auto entry = reinterpret_cast<Entry>(dlsym(handle, RELIEF_PLUGIN_ENTRY_NAME));
  if (!entry)
    throw InputError("'" + path + "' is not a relief plugin (no " RELIEF_PLUGIN_ENTRY_NAME ")");
  const PluginInfo* info = entry();
  if (!info || info->apiVersion != kPluginApiVersion) {
    std::ostringstream msg;
    msg << "plugin '" << path << "' was built for plugin API version "
        << (info ? info->apiVersion : -1) << ", this relief speaks version " << kPluginApiVersion
        << ": rebuild the plugin against this relief's relief/plugin.h";
    throw InputError(msg.str());
  }
  return *info;
}

}  // namespace

PluginRegistry& PluginRegistry::instance() {
  static PluginRegistry registry;
  return registry;
}

std::vector<std::string> PluginRegistry::searchPath() const {
  std::vector<std::string> dirs;
  if (const char* env = std::getenv("RELIEF_PLUGIN_PATH")) {
    std::stringstream ss(env);
    std::string item;
    while (std::getline(ss, item, ':'))
      if (!item.empty()) dirs.push_back(item);
  }
  for (const auto& d : pluginDirsBesideExecutable()) dirs.push_back(d);
#ifdef RELIEF_BUILD_PLUGIN_DIR
  dirs.push_back(RELIEF_BUILD_PLUGIN_DIR);
#endif
  dirs.push_back(RELIEF_INSTALL_PLUGIN_DIR);
  // The binary's folder and the build folder are usually the same: list each folder once.
  std::vector<std::string> unique;
  for (const auto& d : dirs) {
    const std::string canonical = fs::weakly_canonical(d).string();
    if (std::find(unique.begin(), unique.end(), canonical) == unique.end())
      unique.push_back(canonical);
  }
  return unique;
}

const PluginInfo& PluginRegistry::loadFile(const std::string& path) {
  std::lock_guard<std::mutex> lock(mutex_);
  const PluginInfo& info = openModule(path);
  loaded_.emplace(info.name, &info);
  return info;
}

const PluginInfo& PluginRegistry::find(const std::string& name) {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = loaded_.find(name);
  if (it != loaded_.end()) return *it->second;
  const auto dirs = searchPath();
  for (const auto& dir : dirs) {
    const fs::path candidate = fs::path(dir) / (name + ".so");
    std::error_code ec;
    if (!fs::exists(candidate, ec)) continue;
    const PluginInfo& info = openModule(candidate.string());
    if (name != info.name)
      throw InputError("plugin file '" + candidate.string() + "' registers itself as '" +
                       info.name + "', not '" + name + "'");
    loaded_.emplace(name, &info);
    return info;
  }
  std::ostringstream msg;
  msg << "unknown material plugin '" << name << "' (no " << name << ".so in:";
  for (const auto& d : dirs) msg << " " << d;
  msg << "; set RELIEF_PLUGIN_PATH to add folders)";
  throw InputError(msg.str());
}

MaterialPtr PluginRegistry::create(const std::string& name, const Params& params) {
  const PluginInfo& info = find(name);
  return MaterialPtr(info.create(params), MaterialDeleter{info.destroy});
}

std::vector<std::pair<std::string, std::string>> PluginRegistry::available() {
  std::vector<std::pair<std::string, std::string>> out;
  std::vector<std::string> seen;
  for (const auto& dir : searchPath()) {
    std::error_code ec;
    for (const auto& entry : fs::directory_iterator(dir, ec)) {
      if (entry.path().extension() != ".so") continue;
      const std::string name = entry.path().stem().string();
      if (std::find(seen.begin(), seen.end(), name) != seen.end()) continue;
      seen.push_back(name);
      try {
        out.emplace_back(name, find(name).summary);
      } catch (const std::exception& e) {
        out.emplace_back(name, std::string("(broken: ") + e.what() + ")");
      }
    }
  }
  return out;
}

}  // namespace relief
