// `relief render SCENE -o OUT`: one image, with AOVs in EXR, and optional --stats JSON.
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "cli/commands.h"
#include "shard/shards.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "core/output_lock.h"
#include "core/stop.h"
#include "render/image_io.h"
#include "render/part_metadata.h"
#include "render/renderer.h"

namespace relief::cli {

namespace {

struct RenderCommand {
  SceneOptions scene;
  std::string output, statsPath, crop, samples;
  std::string tile;  // "I/N": band I of N equal bands of rows (a crop a scheduler can index)
  bool half = false;
  SlurmOptions slurm;
  int tiles = 4;
};

int submitRender(const RenderCommand& cmd);

void writeJson(const std::string& path, const nlohmann::json& j) {
  writeFileAtomically(path, j.dump(2) + "\n");
}

// NAME.partial.EXT beside NAME.EXT: where an interrupted render goes when NAME.EXT holds an
// image it must not replace.
std::string partialPathFor(const std::string& output) {
  const std::filesystem::path p(output);
  return (p.parent_path() / (p.stem().string() + ".partial" + p.extension().string())).string();
}

// Whether the interrupted render `partial` may replace `output`: nothing is there, or a
// partial image of the same render (relief:partial, the same fingerprint, crop and samples).
// A complete image, another render's partial or an unreadable file is kept.
bool partialMayReplace(const std::string& output, const Image& partial) {
  std::error_code ec;
  if (!std::filesystem::exists(output, ec)) return true;
  Image old;
  try {
    old = readImageHeader(output);
  } catch (const InputError&) {
    return false;
  }
  auto meta = [](const Image& image, const char* key) {
    const auto it = image.metadata.find(key);
    return it == image.metadata.end() ? std::string() : it->second;
  };
  if (meta(old, kMetaPartial) != "1") return false;
  for (const char* key : {kMetaFingerprint, kMetaCrop, kMetaSamples})
    if (meta(old, key) != meta(partial, key)) return false;
  return true;
}

int runRender(const RenderCommand& cmd) {
  if (cmd.slurm.enabled) return submitRender(cmd);
  // A part (for relief merge): a crop, a band of rows (--tile, a crop the scene's height
  // resolves) or a range of sample indices.
  const bool part = !cmd.crop.empty() || !cmd.tile.empty() || !cmd.samples.empty();
  Shard tile;
  if (!cmd.tile.empty()) {
    if (!cmd.crop.empty()) throw InputError("--tile and --crop exclude each other");
    tile = parseShard(cmd.tile, "--tile");
  }
  const auto wallStart = std::chrono::steady_clock::now();
  // Check the output before spending minutes rendering.
  {
    const std::string ext = lowerExtension(cmd.output);
    if (ext != ".exr" && ext != ".png" && ext != ".jpg" && ext != ".jpeg")
      throw InputError(cmd.output + ": unknown output format '" + ext +
                       "' (use .exr, .png or .jpg)");
    if (part && ext != ".exr")
      throw InputError(cmd.output + ": --crop, --tile and --samples write a part for relief " +
                       "merge, which must be .exr (all channels and the metadata to merge)");
    if (part && cmd.half)
      throw InputError(
          "--half: parts for relief merge are written in float, so they merge "
          "into exactly the pixels of a whole render");
  }
  // Parts are checked against the scene's size and spp once it is loaded.
  PixelRect crop;
  SampleRange samples;
  if (!cmd.crop.empty() && !parseCrop(cmd.crop, &crop))
    throw InputError("--crop: expected X0,Y0,X1,Y1 (pixels x in [X0,X1), y in [Y0,Y1)), got '" +
                     cmd.crop + "'");
  if (!cmd.samples.empty() && !parseSampleRange(cmd.samples, &samples))
    throw InputError("--samples: expected A:B (sample indices A..B-1), got '" + cmd.samples + "'");
  // Two renders onto one file refuse rather than race (a missing folder is reported later).
  const OutputLock lock(lockFileBeside(cmd.output), cmd.output,
                        OutputLock::IfUncreatable::Proceed);
  Scene scene = cmd.scene.load();
  {
    // An output over a file the scene reads (its own texture, say) would destroy it.
    std::vector<std::string> inputs = {scene.path};
    if (scene.resources) {
      const std::vector<std::string> files = scene.resources->inputFiles();
      inputs.insert(inputs.end(), files.begin(), files.end());
    }
    refuseOutputOverInput(cmd.output, inputs, "-o");
    if (!cmd.statsPath.empty()) refuseOutputOverInput(cmd.statsPath, inputs, "--stats");
  }
  const int width = scene.render.width, height = scene.render.height, spp = scene.render.spp;
  if (cmd.crop.empty()) crop = {0, 0, width, height};
  if (!cmd.tile.empty()) {
    if (tile.count > height)
      throw InputError("--tile " + cmd.tile + ": more bands than the image's " +
                       std::to_string(height) + " rows");
    crop = {0, int(int64_t(height) * tile.index / tile.count), width,
            int(int64_t(height) * (tile.index + 1) / tile.count)};
  }
  if (cmd.samples.empty()) samples = {0, spp};
  if (!PixelRect{0, 0, width, height}.contains(crop) || crop.empty())
    throw InputError("--crop " + cmd.crop + ": not inside the " + std::to_string(width) + "x" +
                     std::to_string(height) +
                     " image (need 0 <= X0 < X1 <= " + std::to_string(width) +
                     " and 0 <= Y0 < Y1 <= " + std::to_string(height) + ")");
  if (samples.begin >= samples.end || samples.end > spp)
    throw InputError("--samples " + cmd.samples + ": need 0 <= A < B <= " + std::to_string(spp) +
                     " (the scene's spp; a part holds sample indices A..B-1 of each pixel)");
  RenderOptions options;
  options.threads = cmd.scene.threads;
  options.quiet = cmd.scene.quiet;
  // A stop request in sampling keeps the tiles done (a partial image); in set-up (loading,
  // dicing, the BVH) it throws Interrupted, and nothing is written.
  options.cancel = &stopFlag();
  options.crop = crop;
  options.sampleBegin = samples.begin;
  options.sampleEnd = samples.end;
  Renderer renderer(scene, options);
  RenderStats stats;
  Image image = renderer.render(&stats);
  const size_t sceneBytes = renderer.sceneBytes();
  const MemoryAccount memory = renderer.memory();
  setRenderMetadata(image, scene);
  if (part) setPartMetadata(image, crop, samples);
  // An interrupted render never replaces a complete image: it goes to NAME.partial.EXT
  // instead (its --stats likewise), unless NAME.EXT is itself a partial of this render. One
  // interrupted before any pixel was rendered writes nothing.
  std::string output = cmd.output, statsPath = cmd.statsPath;
  if (stats.partial && stats.rays.camera == 0) {
    std::fprintf(stderr,
                 "relief: interrupted before any pixel was rendered: nothing written (%s is "
                 "untouched)\n",
                 cmd.output.c_str());
    return 130;
  }
  if (stats.partial && !partialMayReplace(cmd.output, image)) {
    output = partialPathFor(cmd.output);
    if (!statsPath.empty()) statsPath = partialPathFor(statsPath);
  }
  WriteOptions wo;
  wo.halfFloat = cmd.half;
  writeImage(image, output, wo);
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wallStart).count();
  if (stats.rays.nonFinite)
    warnOnce(std::to_string(stats.rays.nonFinite) +
             " samples had NaN/Inf radiance and were dropped");
  if (!statsPath.empty()) {
    nlohmann::json j;
    j["wall_s"] = wall;
    j["render_s"] = stats.renderSeconds;
    j["bvh_s"] = stats.bvhSeconds;
    j["setup_s"] = stats.setupSeconds;
    j["rays"] = stats.rays.total();
    j["camera_rays"] = stats.rays.camera;
    j["shadow_rays"] = stats.rays.shadow;
    j["bounce_rays"] = stats.rays.bounce;
    j["rays_per_s"] =
        stats.renderSeconds > 0 ? double(stats.rays.total()) / stats.renderSeconds : 0.0;
    j["triangles"] = stats.triangles;
    j["triangles_base"] = scene.triangleCount();
    j["dicing_s"] = stats.dicing.seconds;
    j["dicing_rate"] = stats.dicing.rateUsed > 0 ? stats.dicing.rateUsed : scene.render.dicingRate;
    j["scene_bytes"] = sceneBytes;  // meshes + Embree BVH and buffers
    // peak_memory_bytes: what the render keeps (geometry, Embree, dicing, textures)
    j.update(memoryAndDicingKeys(memory, stats.dicing, reliefDicesGeometry(scene.render.relief)));
    j["process_peak_rss_bytes"] = peakMemoryBytes();
    j["spp"] = scene.render.spp;
    j["integrator"] = scene.render.integrator;
    j["relief"] = reliefMethodName(scene.render.relief);
    j["width"] = scene.render.width;
    j["height"] = scene.render.height;
    j["seed"] = scene.render.seed;
    j["threads"] = cmd.scene.threads;
    j["nonfinite_samples"] = stats.rays.nonFinite;
    j["partial"] = stats.partial;
    writeJson(statsPath, j);
  }
  if (stats.partial) {
    const std::string kept = output == cmd.output ? "" : "; " + cmd.output + " is kept as it was";
    std::fprintf(stderr,
                 "relief: interrupted: wrote the partial image %s (marked relief:partial)%s\n",
                 output.c_str(), kept.c_str());
    return 130;
  }
  // A finished band says so next to the parts: a resubmission skips it, and only it (an
  // interrupted band's part exists but is marked partial).
  if (tile.active()) {
    const std::filesystem::path folder = std::filesystem::path(cmd.output).parent_path();
    markShardDone(folder.empty() ? "." : folder.string(), tile);
  }
  if (!cmd.scene.quiet && part)
    std::fprintf(stderr, "relief: wrote %s (crop %s of %dx%d, samples %s of %d spp, %.2f s)\n",
                 cmd.output.c_str(), formatCrop(crop).c_str(), width, height,
                 formatSampleRange(samples).c_str(), spp, stats.renderSeconds);
  else if (!cmd.scene.quiet)
    std::fprintf(stderr, "relief: wrote %s (%dx%d, %d spp, %.2f s)\n", cmd.output.c_str(),
                 scene.render.width, scene.render.height, scene.render.spp, stats.renderSeconds);
  return 0;
}

// `--slurm --tiles N`: a job array rendering the N bands as parts into OUT.parts/, and a merge
// job writing OUT from them. Bands already rendered are not submitted again.
int submitRender(const RenderCommand& cmd) {
  if (cmd.tiles < 1) throw InputError("--tiles must be at least 1");
  if (!cmd.crop.empty() || !cmd.samples.empty() || !cmd.tile.empty())
    throw InputError("--slurm splits the image itself: no --crop, --samples or --tile");
  const Scene scene = cmd.scene.load();  // bad input fails here, not on a node
  if (cmd.tiles > scene.render.height)
    throw InputError("--tiles " + std::to_string(cmd.tiles) + ": more bands than the image's " +
                     std::to_string(scene.render.height) + " rows");
  if (lowerExtension(cmd.output) != ".exr")
    throw InputError(cmd.output + ": a render merged from tiles is written as .exr");
  const std::string out = std::filesystem::absolute(cmd.output).lexically_normal().string();
  const std::string parts = out + ".parts";
  checkWritableFolder(parts);
  SlurmJob job;
  job.name = "relief-render";
  job.dir = parts;
  job.count = cmd.tiles;
  job.shardCommand = {selfExecutable(), "render"};
  const std::vector<std::string> sceneArgs = cmd.scene.toArgs();
  job.shardCommand.insert(job.shardCommand.end(), sceneArgs.begin(), sceneArgs.end());
  job.shardCommand.insert(job.shardCommand.end(), {"-o", parts + "/part-{I}.exr", "--tile",
                                                   "{I}/" + std::to_string(cmd.tiles), "--quiet"});
  if (cmd.scene.threads == 0)
    job.shardCommand.insert(job.shardCommand.end(), {"--threads", "{CPUS}"});
  job.mergeCommand = {selfExecutable(), "merge"};
  checkNoOtherSplit(parts, cmd.tiles);
  for (int i = 0; i < cmd.tiles; ++i) {
    const std::string part = parts + "/part-" + std::to_string(i) + ".exr";
    job.mergeCommand.push_back(part);
  }
  // Bands without their done marker (never run, failed or interrupted) are submitted.
  job.indices = missingShards(parts, cmd.tiles);
  job.mergeCommand.insert(job.mergeCommand.end(), {"-o", out});
  if (job.indices.empty()) {
    // Every band is there (an earlier submission whose merge failed): merge here.
    std::printf("relief: all %d tiles are rendered; merging here\n", cmd.tiles);
    std::fflush(stdout);
    std::vector<char*> argv;
    for (auto& a : job.mergeCommand) argv.push_back(a.data());
    argv.push_back(nullptr);
    execv(argv[0], argv.data());
    throw InputError(job.mergeCommand[0] + ": cannot run the merge");
  }
  return submitToSlurm(job, cmd.slurm);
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
  sub->add_flag("--slurm", cmd->slurm.enabled,
                "render as a Slurm job array of --tiles bands plus a merge job");
  sub->add_option("--tiles", cmd->tiles, "--slurm: number of bands (default 4)");
  sub->add_option("--slurm-opts", cmd->slurm.extra, "--slurm: extra sbatch options");
  sub->add_flag("--wait", cmd->slurm.wait, "--slurm: block until merged; exit with its status");
  return [cmd] {
    cmd->slurm.quiet = cmd->scene.quiet;
    return runRender(*cmd);
  };
}

}  // namespace relief::cli
