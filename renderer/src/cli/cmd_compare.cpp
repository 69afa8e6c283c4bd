// `relief compare SCENE -o DIR`: the same scene once per relief method (or per variant of a
// scene's "compare" block), each measured against the reference: compare.json and compare.png
// (compare/compare_job.h).
#include <algorithm>
#include <cstdio>

#include "cli/commands.h"
#include "compare/compare_job.h"

namespace relief::cli {

namespace {

struct CompareCommand {
  SceneOptions scene;
  CompareJobOptions job;
  CLI::Option* methodsOption = nullptr;
};

int runCompare(CompareCommand& cmd) {
  cmd.job.scene = cmd.scene.request();
  cmd.job.methodsGiven = cmd.methodsOption && cmd.methodsOption->count();
  const std::vector<std::string> written = compareToFolder(cmd.job);
  if (!cmd.scene.quiet) {
    std::string names;
    for (size_t i = 0; i < written.size(); ++i)
      names += (i == 0 ? "" : i + 1 == written.size() ? " and " : ", ") + written[i];
    std::fprintf(stderr, "relief: wrote %s/%s\n", cmd.job.outDir.c_str(), names.c_str());
  }
  return 0;
}

}  // namespace

Command addCompare(CLI::App& app) {
  auto cmd = std::make_shared<CompareCommand>();
  CLI::App* sub = app.add_subcommand(
      "compare", "render once per relief method and compare against displacement");
  cmd->scene.add(*sub, true);
  sub->add_option("-o,--output", cmd->job.outDir, "output folder")->required();
  sub->add_option_function<double>(
         "--page-budget",
         [cmd](double mb) { cmd->job.pageBudgetBytes = size_t(std::max(0.0, mb) * 1048576.0); },
         "largest compare.html to write, in MB (default 256; larger pages do not load)")
      ->check(CLI::NonNegativeNumber);
  cmd->methodsOption =
      sub->add_option("--methods", cmd->job.methods,
                      "comma-separated: none,bump,normal,parallax,pom,hybrid,auto,displacement");
  return [cmd] { return runCompare(*cmd); };
}

}  // namespace relief::cli
