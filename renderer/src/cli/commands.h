// The `relief` subcommands. Each registers its options on the CLI11 app and returns the
// function that runs it; the function returns the process exit status.
#pragma once
#include <CLI/CLI.hpp>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "render/render_stats.h"
#include "render/renderer.h"
#include "scene/scene_request.h"

namespace relief::cli {

using Command = std::function<int()>;

Command addRender(CLI::App& app);
Command addBench(CLI::App& app);
Command addNormalmap(CLI::App& app);
Command addPlugins(CLI::App& app);
Command addCompare(CLI::App& app);
Command addStudy(CLI::App& app);
Command addRegress(CLI::App& app);
Command addBake(CLI::App& app);
Command addMerge(CLI::App& app);

// Options that every rendering subcommand shares (render, compare, bench): they fill a
// SceneRequest, which the library checks and loads.
struct SceneOptions {
  std::string scene;  // empty = the embedded default scene
  int spp = 0, threads = 0, maxDepth = 0;
  long long seed = -1;
  std::string integrator, res, relief;
  float dicingRate = 0, autoThreshold = 0;
  std::vector<std::string> searchPaths;
  bool quiet = false;
  CLI::Option* sppOption = nullptr;  // given on the command line?
  CLI::Option* depthOption = nullptr;
  CLI::Option* seedOption = nullptr;
  CLI::Option* dicingOption = nullptr;
  CLI::Option* autoThresholdOption = nullptr;
  void add(CLI::App& cmd, bool sceneRequired);
  SceneRequest request() const;  // what was given, unchecked
};

}  // namespace relief::cli
