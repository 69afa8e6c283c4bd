// `relief render SCENE -o OUT`: one image, with AOVs in EXR, and optional --stats JSON
// (render/render_job.h); with --slurm, a job array of bands and a merge (shard/tiled_render.h).
#include <cstdio>
#include <filesystem>

#include "cli/commands.h"
#include "core/error.h"
#include "render/render_job.h"
#include "shard/shards.h"
#include "shard/tiled_render.h"

namespace relief::cli {

namespace {

struct RenderCommand {
  SceneOptions scene;
  std::string output, statsPath, crop, samples;
  std::string tile;  // "I/N": band I of N equal bands of rows (a crop a scheduler can index)
  bool half = false;
  TiledRenderOptions tiled;
};

RenderJobOptions jobOptions(const RenderCommand& cmd) {
  RenderJobOptions job;
  job.scene = cmd.scene.request();
  job.output = cmd.output;
  job.statsPath = cmd.statsPath;
  job.crop = cmd.crop;
  job.samples = cmd.samples;
  job.tile = cmd.tile;
  job.half = cmd.half;
  return job;
}

int runRender(const RenderCommand& cmd) {
  RenderJobOptions job = jobOptions(cmd);
  if (cmd.tiled.slurm.enabled) return submitTiledRender(job, cmd.tiled);
  Shard band;
  if (!cmd.tile.empty()) {
    if (!cmd.crop.empty()) throw InputError("--tile and --crop exclude each other");
    band = parseShard(cmd.tile, "--tile");
    job.bandIndex = band.index;
    job.bandCount = band.count;
  }
  const RenderJobResult r = renderToFile(job);
  if (r.outcome == RenderJobResult::Outcome::NothingRendered) {
    std::fprintf(stderr,
                 "relief: interrupted before any pixel was rendered: nothing written (%s is "
                 "untouched)\n",
                 cmd.output.c_str());
    return 130;
  }
  if (r.outcome == RenderJobResult::Outcome::Partial) {
    const std::string kept =
        r.written == cmd.output ? "" : "; " + cmd.output + " is kept as it was";
    std::fprintf(stderr,
                 "relief: interrupted: wrote the partial image %s (marked relief:partial)%s\n",
                 r.written.c_str(), kept.c_str());
    return 130;
  }
  // A finished band says so next to the parts: a resubmission skips it, and only it (an
  // interrupted band's part exists but is marked partial).
  if (band.active()) {
    const std::filesystem::path folder = std::filesystem::path(cmd.output).parent_path();
    markShardDone(folder.empty() ? "." : folder.string(), band);
  }
  if (!cmd.scene.quiet && job.part())
    std::fprintf(stderr, "relief: wrote %s (crop %s of %dx%d, samples %s of %d spp, %.2f s)\n",
                 cmd.output.c_str(), formatCrop(r.crop).c_str(), r.width, r.height,
                 formatSampleRange(r.samples).c_str(), r.spp, r.renderSeconds);
  else if (!cmd.scene.quiet)
    std::fprintf(stderr, "relief: wrote %s (%dx%d, %d spp, %.2f s)\n", cmd.output.c_str(), r.width,
                 r.height, r.spp, r.renderSeconds);
  return 0;
}

}  // namespace

Command addRender(CLI::App& app) {
  auto cmd = std::make_shared<RenderCommand>();
  CLI::App* sub =
      app.add_subcommand("render", "render a scene to an image (.exr with AOVs, .png, .jpg)");
  cmd->scene.add(*sub, false);
  sub->add_option("-o,--output", cmd->output, "output image; the extension picks the format")
      ->required();
  sub->add_option("--stats", cmd->statsPath, "write timing and ray statistics as JSON");
  sub->add_flag("--half", cmd->half, "EXR: half-float channels");
  sub->add_option("--crop", cmd->crop,
                  "X0,Y0,X1,Y1: render only pixels x in [X0,X1), y in [Y0,Y1) (a part for "
                  "relief merge; .exr only)");
  sub->add_option("--samples", cmd->samples,
                  "A:B: render only sample indices A..B-1 of each pixel, 0 <= A < B <= spp (a "
                  "part for relief merge; .exr only)");
  sub->add_option("--tile", cmd->tile,
                  "I/N: render only band I of N equal bands of rows (a part, like --crop)");
  sub->add_flag("--slurm", cmd->tiled.slurm.enabled,
                "render as a Slurm job array of --tiles bands plus a merge job");
  sub->add_option("--tiles", cmd->tiled.tiles, "--slurm: number of bands (default 4)");
  sub->add_option("--slurm-opts", cmd->tiled.slurm.extra, "--slurm: extra sbatch options");
  sub->add_flag("--wait", cmd->tiled.slurm.wait,
                "--slurm: block until merged; exit with its status");
  return [cmd] {
    cmd->tiled.slurm.quiet = cmd->scene.quiet;
    return runRender(*cmd);
  };
}

}  // namespace relief::cli
