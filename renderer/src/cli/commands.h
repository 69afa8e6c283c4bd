// The `relief` subcommands. Each registers its options on the CLI11 app and returns the
// function that runs it; the function returns the process exit status.
#pragma once
#include <CLI/CLI.hpp>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>

#include "core/process_memory.h"  // peakMemoryBytes
#include "render/renderer.h"
#include "scene/scene.h"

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

// Options that every rendering subcommand shares (render, bench, and later compare/study).
struct SceneOptions {
  std::string scene;  // empty = the embedded default scene
  int spp = 0, threads = 0, maxDepth = 0;
  CLI::Option* sppOption = nullptr;  // given on the command line?
  CLI::Option* depthOption = nullptr;
  CLI::Option* seedOption = nullptr;
  CLI::Option* dicingOption = nullptr;
  bool sppGiven() const { return sppOption && sppOption->count() > 0; }
  long long seed = -1;
  std::string integrator, res, relief;
  float dicingRate = 0;
  std::vector<std::string> searchPaths;
  bool quiet = false;
  void add(CLI::App& cmd, bool sceneRequired);
  SceneOverrides overrides() const;  // throws InputError for a malformed --res
  Scene load() const;
  // The options as command-line arguments again (the scene first), for batch jobs.
  std::vector<std::string> toArgs() const;
};

// The keys --stats, compare.json, bench and study share for one render's memory:
// geometry_bytes, embree_bytes, dicing_peak_bytes, texture_bytes and peak_memory_bytes (their
// sum, MemoryAccount::total); with `dices` (displacement, hybrid) also dicing_rate_requested,
// dicing_edges_on_screen, dicing_edge_px_median, dicing_edge_px_p99, dicing_edge_px_max and
// dicing_edges_over_rate (the achieved edge lengths, DicingStats).
nlohmann::json memoryAndDicingKeys(const MemoryAccount& memory, const DicingStats& dicing,
                                   bool dices);

}  // namespace relief::cli
