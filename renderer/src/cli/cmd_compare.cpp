// `relief compare SCENE -o DIR`: the same scene once per relief method (or per variant of a
// scene's "compare" block), each measured against the reference: compare.json and compare.png
// (compare/compare_job.h).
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
  compareToFolder(cmd.job);
  if (!cmd.scene.quiet)
    std::fprintf(stderr,
                 "relief: wrote %s/compare.png, compare.html, compare.exr and compare.json\n",
                 cmd.job.outDir.c_str());
  return 0;
}

}  // namespace

Command addCompare(CLI::App& app) {
  auto cmd = std::make_shared<CompareCommand>();
  CLI::App* sub = app.add_subcommand(
      "compare", "render once per relief method and compare against displacement");
  cmd->scene.add(*sub, true);
  sub->add_option("-o,--output", cmd->job.outDir, "output folder")->required();
  cmd->methodsOption =
      sub->add_option("--methods", cmd->job.methods,
                      "comma-separated: none,bump,normal,parallax,pom,hybrid,displacement");
  return [cmd] { return runCompare(*cmd); };
}

}  // namespace relief::cli
