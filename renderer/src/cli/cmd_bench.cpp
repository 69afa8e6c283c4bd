// `relief bench SCENE`: raw Embree camera-ray throughput against the integrators' rays/s,
// measured in one run on the same scene, resolution and samples (bench/bench.h).
#include <cstdio>

#include "bench/bench.h"
#include "cli/commands.h"

namespace relief::cli {

namespace {

struct BenchCommand {
  SceneOptions scene;
  BenchOptions options;
  bool json = false;
};

int runBench(BenchCommand& cmd) {
  cmd.options.scene = cmd.scene.request();
  const BenchResult result = runBenchmark(cmd.options);
  if (cmd.json)
    std::printf("%s\n", result.report.dump(2).c_str());
  else
    std::fputs(benchTable(result).c_str(), stdout);
  return 0;
}

}  // namespace

Command addBench(CLI::App& app) {
  auto cmd = std::make_shared<BenchCommand>();
  CLI::App* sub =
      app.add_subcommand("bench", "throughput of raw Embree and of each integrator, in one run");
  cmd->scene.add(*sub, false);
  sub->add_flag("--json", cmd->json, "print JSON for scripts");
  sub->add_option("--repeats", cmd->options.repeats, "take the fastest of N runs");
  sub->add_flag("--no-speedup", cmd->options.noSpeedup,
                "skip the one-thread renders behind each method's \"speedup\"");
  sub->add_option("--dicing-rates", cmd->options.dicingRates,
                  "displacement set-up per dicing rate, comma-separated (\"\" = skip)");
  return [cmd] { return runBench(*cmd); };
}

}  // namespace relief::cli
