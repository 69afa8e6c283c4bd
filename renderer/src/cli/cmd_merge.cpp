// `relief merge PARTS... -o OUT.exr`: the parts of one render (relief render --crop/--samples)
// put back together, as if rendered in one go.
#include <cstdio>
#include <filesystem>

#include "cli/commands.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "core/output_lock.h"
#include "render/image_io.h"
#include "shard/partial_image.h"

namespace relief::cli {

namespace {

struct MergeCommand {
  std::vector<std::string> parts;
  std::string output;
  bool allowIncomplete = false, quiet = false;
};

int runMerge(const MergeCommand& cmd) {
  if (lowerExtension(cmd.output) != ".exr")
    throw InputError(cmd.output + ": relief merge writes .exr (all channels and the metadata)");
  refuseOutputOverInput(cmd.output, cmd.parts, "-o");
  const OutputLock lock(lockFileBeside(cmd.output), cmd.output,
                        OutputLock::IfUncreatable::Proceed);
  // Headers first: every check is made before any pixels are read.
  std::vector<PartInfo> parts;
  for (const auto& file : cmd.parts) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(file, ec))
      throw InputError(file +
                       (std::filesystem::exists(file, ec) ? ": not a file" : ": no such file"));
    parts.push_back(describePart(file, readImageHeader(file)));
  }
  const Image merged = mergeParts(
      parts, [&](size_t i) { return readImage(parts[i].file); }, cmd.allowIncomplete);
  writeImage(merged, cmd.output);
  const auto missing = merged.metadata.find("relief:missing");
  if (missing != merged.metadata.end())
    std::fprintf(stderr, "relief: warning: %s is incomplete (marked relief:partial): missing: %s\n",
                 cmd.output.c_str(), missing->second.c_str());
  if (!cmd.quiet)
    std::fprintf(stderr, "relief: wrote %s (%dx%d, from %zu part%s)\n", cmd.output.c_str(),
                 merged.width, merged.height, parts.size(), parts.size() == 1 ? "" : "s");
  return 0;
}

}  // namespace

Command addMerge(CLI::App& app) {
  auto cmd = std::make_shared<MergeCommand>();
  CLI::App* sub = app.add_subcommand(
      "merge", "combine the parts of one render (relief render --crop/--samples) into one EXR");
  sub->add_option("parts", cmd->parts, "the part EXRs (crops and sample ranges, any order)")
      ->required();
  sub->add_option("-o,--output", cmd->output, "the merged image (.exr)")->required();
  sub->add_flag("--allow-incomplete", cmd->allowIncomplete,
                "write what the parts cover even if some pixels or samples are missing (marked "
                "relief:partial)");
  sub->add_flag("--quiet,-q", cmd->quiet, "no summary line");
  return [cmd] { return runMerge(*cmd); };
}

}  // namespace relief::cli
