// A scene as a command asks for it: the file and the settings given on the command line to
// override the scene's own. The commands that render (render, compare, bench, study) fill one
// from their options; the library checks and applies it.
#pragma once
#include <optional>
#include <string>
#include <vector>

#include "scene/scene.h"

namespace relief {

struct SceneRequest {
  std::string scene;  // empty = the embedded default scene
  std::optional<int> spp, maxDepth;
  std::optional<long long> seed;  // checked: 0..4294967295
  std::optional<float> dicingRate;
  std::optional<float> autoThreshold;   // --auto-threshold: pixels
  std::string integrator, res, relief;  // empty = the scene's
  std::vector<std::string> searchPaths;
  int threads = 0;  // 0 = all cores
  bool quiet = false;

  // Throws InputError for a malformed --res, --spp < 1, a --seed out of range, an unknown
  // --relief or --threads < 0.
  SceneOverrides overrides() const;
  // The scene with the overrides; loading (normal maps built from height fields included)
  // runs on `threads` cores.
  Scene load() const;
  // The scene file with `overrides` instead (a command's own adjustments of overrides()), on
  // `threads` cores likewise.
  Scene loadWith(const SceneOverrides& overrides) const;
  // The request as command-line arguments again (the scene first, as an absolute path), for
  // batch jobs.
  std::vector<std::string> toArgs() const;
};

}  // namespace relief
