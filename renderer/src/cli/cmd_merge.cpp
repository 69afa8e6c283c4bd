// `relief merge PARTS... -o OUT.exr`: the parts of one render (relief render --crop/--samples)
// put back together, as if rendered in one go (shard/merge_files.h).
#include <cstdio>

#include "cli/commands.h"
#include "shard/merge_files.h"

namespace relief::cli {

namespace {

struct MergeCommand {
  MergeFilesOptions options;
  bool quiet = false;
};

int runMerge(const MergeCommand& cmd) {
  const MergeFilesResult r = mergePartFiles(cmd.options);
  const std::string& output = cmd.options.output;
  if (!r.missing.empty())
    std::fprintf(stderr, "relief: warning: %s is incomplete (marked relief:partial): missing: %s\n",
                 output.c_str(), r.missing.c_str());
  const size_t parts = cmd.options.parts.size();
  if (!cmd.quiet)
    std::fprintf(stderr, "relief: wrote %s (%dx%d, from %zu part%s)\n", output.c_str(), r.width,
                 r.height, parts, parts == 1 ? "" : "s");
  return 0;
}

}  // namespace

Command addMerge(CLI::App& app) {
  auto cmd = std::make_shared<MergeCommand>();
  CLI::App* sub = app.add_subcommand(
      "merge", "combine the parts of one render (relief render --crop/--samples) into one EXR");
  sub->add_option("parts", cmd->options.parts, "the part EXRs (crops and sample ranges, any order)")
      ->required();
  sub->add_option("-o,--output", cmd->options.output, "the merged image (.exr)")->required();
  sub->add_flag("--allow-incomplete", cmd->options.allowIncomplete,
                "write what the parts cover even if some pixels or samples are missing (marked "
                "relief:partial)");
  sub->add_flag("--quiet,-q", cmd->quiet, "no summary line");
  return [cmd] { return runMerge(*cmd); };
}

}  // namespace relief::cli
