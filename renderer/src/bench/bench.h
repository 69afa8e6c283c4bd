// `relief bench`: raw Embree camera-ray throughput against the integrators' rays/s, measured
// in one run on the same scene, resolution and samples; with a scene that has relief, each
// method's cost relative to none, and displacement's set-up per dicing rate.
#pragma once
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "scene/scene_request.h"

namespace relief {

struct BenchOptions {
  SceneRequest scene;      // spp defaults to 4; integrator and relief are set per measurement
  bool noSpeedup = false;  // skip the one-thread renders behind each method's "speedup"
  int repeats = 2;         // the fastest of this many runs
  std::string dicingRates = "0.5,1,2,4";  // displacement set-up per rate ("" = none)
};

struct BenchResult {
  nlohmann::json report;  // what --json prints
  int threads = 0;        // the threads the figures were measured on
};

// "0.5,1,2": positive finite numbers; throws InputError naming a bad item (--dicing-rates).
std::vector<float> parseDicingRates(const std::string& text);

// Runs every measurement. Throws InputError for bad options (checked before any work).
BenchResult runBenchmark(const BenchOptions& options);

// The report as the table `relief bench` prints without --json.
std::string benchTable(const BenchResult& result);

}  // namespace relief
