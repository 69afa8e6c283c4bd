#include "shard/tiled_render.h"

#include <unistd.h>

#include <cstdio>
#include <filesystem>

#include "core/error.h"
#include "image/image_io.h"

namespace relief {

namespace {

std::string absoluteOutput(const RenderJobOptions& render) {
  return std::filesystem::absolute(render.output).lexically_normal().string();
}

// Replaces this process by the merge (what the merge job would have run).
[[noreturn]] void mergeHere(SlurmJob& job) {
  std::printf("relief: all %d tiles are rendered; merging here\n", job.count);
  std::fflush(stdout);
  std::vector<char*> argv;
  for (auto& a : job.mergeCommand) argv.push_back(a.data());
  argv.push_back(nullptr);
  execv(argv[0], argv.data());
  throw InputError(job.mergeCommand[0] + ": cannot run the merge");
}

}  // namespace

SlurmJob tiledRenderJob(const RenderJobOptions& render, int tiles) {
  const std::string out = absoluteOutput(render);
  const std::string parts = out + ".parts";
  SlurmJob job;
  job.name = "relief-render";
  job.dir = parts;
  job.count = tiles;
  job.shardCommand = {selfExecutable(), "render"};
  const std::vector<std::string> sceneArgs = render.scene.toArgs();
  job.shardCommand.insert(job.shardCommand.end(), sceneArgs.begin(), sceneArgs.end());
  job.shardCommand.insert(job.shardCommand.end(), {"-o", parts + "/part-{I}.exr", "--tile",
                                                   "{I}/" + std::to_string(tiles), "--quiet"});
  if (render.scene.threads == 0)
    job.shardCommand.insert(job.shardCommand.end(), {"--threads", "{CPUS}"});
  job.mergeCommand = {selfExecutable(), "merge"};
  for (int i = 0; i < tiles; ++i)
    job.mergeCommand.push_back(parts + "/part-" + std::to_string(i) + ".exr");
  job.mergeCommand.insert(job.mergeCommand.end(), {"-o", out});
  return job;
}

int submitTiledRender(const RenderJobOptions& render, const TiledRenderOptions& options) {
  if (options.tiles < 1) throw InputError("--tiles must be at least 1");
  if (render.part())
    throw InputError("--slurm splits the image itself: no --crop, --samples or --tile");
  const Scene scene = render.scene.load();  // bad input fails here, not on a node
  if (options.tiles > scene.render.height)
    throw InputError("--tiles " + std::to_string(options.tiles) + ": more bands than the image's " +
                     std::to_string(scene.render.height) + " rows");
  if (lowerExtension(render.output) != ".exr")
    throw InputError(render.output + ": a render merged from tiles is written as .exr");
  SlurmJob job = tiledRenderJob(render, options.tiles);
  checkWritableFolder(job.dir);
  checkNoOtherSplit(job.dir, options.tiles);
  // Bands without their done marker (never run, failed or interrupted) are submitted.
  job.indices = missingShards(job.dir, options.tiles);
  if (job.indices.empty()) mergeHere(job);
  return submitToSlurm(job, options.slurm);
}

}  // namespace relief
