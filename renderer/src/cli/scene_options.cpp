#include "cli/commands.h"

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
                 "relief method: none, bump, normal, parallax, pom, hybrid, auto, displacement");
  dicingOption = cmd.add_option("--dicing-rate", dicingRate,
                                "displacement, hybrid and auto: max edge length in pixels");
  autoThresholdOption =
      cmd.add_option("--auto-threshold", autoThreshold,
                     "auto: geometry where relief would move the image by more pixels than this");
  cmd.add_option("--search-path", searchPaths,
                 "folder searched (after the scene's) for relative file names; repeatable");
  cmd.add_flag("--quiet,-q", quiet, "no progress bar");
}

SceneRequest SceneOptions::request() const {
  SceneRequest r;
  r.scene = scene;
  if (sppOption && sppOption->count()) r.spp = spp;
  if (depthOption && depthOption->count()) r.maxDepth = maxDepth;
  if (seedOption && seedOption->count()) r.seed = seed;
  if (dicingOption && dicingOption->count()) r.dicingRate = dicingRate;
  if (autoThresholdOption && autoThresholdOption->count()) r.autoThreshold = autoThreshold;
  r.integrator = integrator;
  r.res = res;
  r.relief = relief;
  r.searchPaths = searchPaths;
  r.threads = threads;
  r.quiet = quiet;
  return r;
}

}  // namespace relief::cli
