#include <filesystem>

#include "cli/commands.h"
#include "core/error.h"
#include "core/json_checks.h"

namespace relief::cli {

void SceneOptions::add(CLI::App& cmd, bool sceneRequired) {
  auto* s = cmd.add_option("scene", scene, "scene file (.json, .gltf, .glb)");
  if (sceneRequired) s->required();
  sppOption = cmd.add_option("--spp", spp, "samples per pixel (overrides the scene)");
  cmd.add_option("--threads", threads, "worker threads (0 = all cores)");
  seedOption = cmd.add_option("--seed", seed, "sampler seed (0..4294967295)");
  cmd.add_option("--integrator", integrator, "whitted or path")
      ->check(CLI::IsMember({"whitted", "path"}));
  cmd.add_option("--res", res, "resolution WxH, e.g. 640x480");
  depthOption = cmd.add_option("--max-depth", maxDepth, "path depth limit");
  cmd.add_option("--relief", relief,
                 "relief method: none, bump, normal, parallax, pom, hybrid, displacement");
  dicingOption = cmd.add_option("--dicing-rate", dicingRate,
                                "displacement and hybrid: max edge length in pixels");
  cmd.add_option("--search-path", searchPaths,
                 "folder searched (after the scene's) for relative file names; repeatable");
  cmd.add_flag("--quiet,-q", quiet, "no progress bar");
}

SceneOverrides SceneOptions::overrides() const {
  SceneOverrides o;
  if (sppGiven()) {
    if (spp < 1) throw InputError("--spp must be at least 1, got " + std::to_string(spp));
    o.spp = spp;
  }
  if (depthOption && depthOption->count()) o.maxDepth = maxDepth;
  if (seedOption && seedOption->count()) {
    if (seed < 0 || seed > 0xffffffffLL) throw InputError("--seed must be in 0..4294967295");
    o.seed = uint32_t(seed);
  }
  if (!integrator.empty()) o.integrator = integrator;
  if (!relief.empty()) o.relief = parseReliefMethod(relief);
  if (dicingOption && dicingOption->count()) o.dicingRate = dicingRate;  // the loader checks > 0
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

Scene SceneOptions::load() const {
  return loadScene(scene.empty() ? defaultScenePath() : scene, overrides());
}

std::vector<std::string> SceneOptions::toArgs() const {
  std::vector<std::string> args;
  if (!scene.empty()) args.push_back(std::filesystem::absolute(scene).string());
  auto add = [&](const char* flag, const std::string& value) {
    args.push_back(flag);
    args.push_back(value);
  };
  if (sppGiven()) add("--spp", std::to_string(spp));
  if (threads) add("--threads", std::to_string(threads));
  if (seedOption && seedOption->count()) add("--seed", std::to_string(seed));
  if (!integrator.empty()) add("--integrator", integrator);
  if (!res.empty()) add("--res", res);
  if (depthOption && depthOption->count()) add("--max-depth", std::to_string(maxDepth));
  if (!relief.empty()) add("--relief", relief);
  if (dicingOption && dicingOption->count()) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.9g", dicingRate);
    add("--dicing-rate", buf);
  }
  for (const auto& dir : searchPaths) add("--search-path", std::filesystem::absolute(dir).string());
  return args;
}

nlohmann::json memoryAndDicingKeys(const MemoryAccount& memory, const DicingStats& dicing,
                                   bool dices) {
  nlohmann::json j = {{"geometry_bytes", memory.geometry},
                      {"embree_bytes", memory.embree},
                      {"dicing_peak_bytes", memory.dicingPeak},
                      {"texture_bytes", memory.textures},
                      {"peak_memory_bytes", memory.total()}};
  if (dices) {
    j["dicing_rate_requested"] = dicing.rateRequested;
    j["dicing_edges_on_screen"] = dicing.edgesOnScreen;
    j["dicing_edge_px_median"] = dicing.edgePxMedian;
    j["dicing_edge_px_p99"] = dicing.edgePxP99;
    j["dicing_edge_px_max"] = dicing.edgePxMax;
    j["dicing_edges_over_rate"] = dicing.edgesOverRate;
    // Memory per displaced triangle at peak: the meshes, Embree's BVH and dicing's tables
    // (textures apart), over the triangles dicing made.
    if (dicing.trianglesAfter > 0)
      j["bytes_per_triangle"] = double(memory.geometry + memory.embree + memory.dicingPeak) /
                                double(dicing.trianglesAfter);
  }
  return j;
}

}  // namespace relief::cli
