#include "scene/scene_request.h"

#include <tbb/task_arena.h>

#include <cstdint>
#include <cstdio>
#include <filesystem>

#include "core/error.h"
#include "core/json_checks.h"

namespace relief {

SceneOverrides SceneRequest::overrides() const {
  SceneOverrides o;
  if (spp) {
    if (*spp < 1) throw InputError("--spp must be at least 1, got " + std::to_string(*spp));
    o.spp = *spp;
  }
  if (maxDepth) o.maxDepth = *maxDepth;
  if (seed) {
    if (*seed < 0 || *seed > 0xffffffffLL) throw InputError("--seed must be in 0..4294967295");
    o.seed = uint32_t(*seed);
  }
  if (!integrator.empty()) o.integrator = integrator;
  if (!relief.empty()) o.relief = parseReliefMethod(relief);
  if (dicingRate) o.dicingRate = *dicingRate;  // the loader checks > 0
  if (autoThreshold) o.autoThreshold = *autoThreshold;
  if (!res.empty()) {
    int64_t w = 0, h = 0;
    if (!parseIntegerPair(res, "xX", &w, &h))
      throw InputError("--res: expected WxH (e.g. 640x480), got '" + res + "'");
    // Beyond int the loader's range check would see a wrapped number: refuse here, as given.
    if (w > INT32_MAX || h > INT32_MAX)
      throw InputError("--res " + res + " is out of range (1..16384 per side)");
    o.width = int(w);
    o.height = int(h);
  }
  o.searchPaths = searchPaths;
  if (threads < 0) throw InputError("--threads must be >= 0");
  return o;
}

Scene SceneRequest::load() const {
  return loadWith(overrides());
}

Scene SceneRequest::loadWith(const SceneOverrides& o) const {
  const std::string path = scene.empty() ? defaultScenePath() : scene;
  if (threads == 0) return loadScene(path, o);
  Scene loaded;
  tbb::task_arena(threads).execute([&] { loaded = loadScene(path, o); });
  return loaded;
}

std::vector<std::string> SceneRequest::toArgs() const {
  std::vector<std::string> args;
  if (!scene.empty()) args.push_back(std::filesystem::absolute(scene).string());
  auto add = [&](const char* flag, const std::string& value) {
    args.push_back(flag);
    args.push_back(value);
  };
  if (spp) add("--spp", std::to_string(*spp));
  if (threads) add("--threads", std::to_string(threads));
  if (seed) add("--seed", std::to_string(*seed));
  if (!integrator.empty()) add("--integrator", integrator);
  if (!res.empty()) add("--res", res);
  if (maxDepth) add("--max-depth", std::to_string(*maxDepth));
  if (!relief.empty()) add("--relief", relief);
  if (dicingRate) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.9g", *dicingRate);
    add("--dicing-rate", buf);
  }
  if (autoThreshold) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.9g", *autoThreshold);
    add("--auto-threshold", buf);
  }
  for (const auto& dir : searchPaths) add("--search-path", std::filesystem::absolute(dir).string());
  return args;
}

}  // namespace relief
