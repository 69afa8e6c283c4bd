#include "render/render_job.h"

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <vector>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/output_lock.h"
#include "core/stop.h"
#include "image/image_io.h"
#include "render/render_stats.h"
#include "render/renderer.h"

namespace relief {

namespace {

// Checked before spending minutes rendering.
void checkOutputFormat(const RenderJobOptions& options) {
  const std::string ext = lowerExtension(options.output);
  if (ext != ".exr" && ext != ".png" && ext != ".jpg" && ext != ".jpeg")
    throw InputError(options.output + ": unknown output format '" + ext +
                     "' (use .exr, .png or .jpg)");
  if (options.part() && ext != ".exr")
    throw InputError(options.output + ": --crop, --tile and --samples write a part for relief " +
                     "merge, which must be .exr (all channels and the metadata to merge)");
  if (options.part() && options.half)
    throw InputError(
        "--half: parts for relief merge are written in float, so they merge "
        "into exactly the pixels of a whole render");
}

// An output over a file the scene reads (its own texture, say) would destroy it.
void refuseOutputsOverInputs(const RenderJobOptions& options, const Scene& scene) {
  std::vector<std::string> inputs = {scene.path};
  if (scene.resources) {
    const std::vector<std::string> files = scene.resources->inputFiles();
    inputs.insert(inputs.end(), files.begin(), files.end());
  }
  refuseOutputOverInput(options.output, inputs, "-o");
  if (!options.statsPath.empty()) refuseOutputOverInput(options.statsPath, inputs, "--stats");
}

// The crop and sample range of the part, checked against the scene's size and spp: the whole
// frame and all samples unless a part was asked for.
void resolvePart(const RenderJobOptions& options, const Scene& scene, PixelRect* crop,
                 SampleRange* samples) {
  const int width = scene.render.width, height = scene.render.height, spp = scene.render.spp;
  if (options.crop.empty()) *crop = {0, 0, width, height};
  if (options.bandCount > 0) {
    if (options.bandCount > height)
      throw InputError("--tile " + options.tile + ": more bands than the image's " +
                       std::to_string(height) + " rows");
    const int64_t i = options.bandIndex, n = options.bandCount;
    *crop = {0, int(int64_t(height) * i / n), width, int(int64_t(height) * (i + 1) / n)};
  }
  if (options.samples.empty()) *samples = {0, spp};
  if (!PixelRect{0, 0, width, height}.contains(*crop) || crop->empty())
    throw InputError("--crop " + options.crop + ": not inside the " + std::to_string(width) + "x" +
                     std::to_string(height) +
                     " image (need 0 <= X0 < X1 <= " + std::to_string(width) +
                     " and 0 <= Y0 < Y1 <= " + std::to_string(height) + ")");
  if (samples->begin >= samples->end || samples->end > spp)
    throw InputError("--samples " + options.samples +
                     ": need 0 <= A < B <= " + std::to_string(spp) +
                     " (the scene's spp; a part holds sample indices A..B-1 of each pixel)");
}

struct Rendered {
  Image image;
  RenderStats stats;
  size_t sceneBytes = 0;
  MemoryAccount memory;
};

Rendered renderPart(const Scene& scene, int threads, bool quiet, const PixelRect& crop,
                    const SampleRange& samples) {
  RenderOptions options;
  options.threads = threads;
  options.quiet = quiet;
  // A stop request in sampling keeps the tiles done (a partial image); in set-up (loading,
  // dicing, the BVH) it throws Interrupted, and nothing is written.
  options.cancel = &stopFlag();
  options.crop = crop;
  options.sampleBegin = samples.begin;
  options.sampleEnd = samples.end;
  Renderer renderer(scene, options);
  Rendered r;
  r.image = renderer.render(&r.stats);
  r.sceneBytes = renderer.sceneBytes();
  r.memory = renderer.memory();
  return r;
}

nlohmann::json statsJson(const Scene& scene, const Rendered& r, int threads, double wall) {
  const RenderStats& stats = r.stats;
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
  j["scene_bytes"] = r.sceneBytes;  // meshes + Embree BVH and buffers
  // peak_memory_bytes: what the render keeps (geometry, Embree, dicing, textures)
  j.update(memoryAndDicingKeys(r.memory, stats.dicing, reliefDicesGeometry(scene.render.relief)));
  j["process_peak_rss_bytes"] = peakMemoryBytes();
  j["spp"] = scene.render.spp;
  j["integrator"] = scene.render.integrator;
  j["relief"] = reliefMethodName(scene.render.relief);
  j["width"] = scene.render.width;
  j["height"] = scene.render.height;
  j["seed"] = scene.render.seed;
  j["threads"] = threads;
  j["nonfinite_samples"] = stats.rays.nonFinite;
  j["partial"] = stats.partial;
  return j;
}

}  // namespace

std::string partialPathFor(const std::string& output) {
  const std::filesystem::path p(output);
  return (p.parent_path() / (p.stem().string() + ".partial" + p.extension().string())).string();
}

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
    const std::string* value = findMetadata(image, key);
    return value ? *value : std::string();
  };
  if (meta(old, kMetaPartial) != "1") return false;
  for (const char* key : {kMetaFingerprint, kMetaCrop, kMetaSamples})
    if (meta(old, key) != meta(partial, key)) return false;
  return true;
}

RenderJobResult renderToFile(const RenderJobOptions& options) {
  const auto wallStart = std::chrono::steady_clock::now();
  checkOutputFormat(options);
  // Parts are checked against the scene's size and spp once it is loaded.
  PixelRect crop;
  SampleRange samples;
  if (!options.crop.empty() && !parseCrop(options.crop, &crop))
    throw InputError("--crop: expected X0,Y0,X1,Y1 (pixels x in [X0,X1), y in [Y0,Y1)), got '" +
                     options.crop + "'");
  if (!options.samples.empty() && !parseSampleRange(options.samples, &samples))
    throw InputError("--samples: expected A:B (sample indices A..B-1), got '" + options.samples +
                     "'");
  // Two renders onto one file refuse rather than race (a missing folder is reported later).
  const OutputLock lock(lockFileBeside(options.output), options.output,
                        OutputLock::IfUncreatable::Proceed);
  const Scene scene = options.scene.load();
  refuseOutputsOverInputs(options, scene);
  resolvePart(options, scene, &crop, &samples);

  Rendered r = renderPart(scene, options.scene.threads, options.scene.quiet, crop, samples);
  setRenderMetadata(r.image, scene);
  if (options.part()) setPartMetadata(r.image, crop, samples);

  RenderJobResult result;
  result.crop = crop;
  result.samples = samples;
  result.width = scene.render.width;
  result.height = scene.render.height;
  result.spp = scene.render.spp;
  result.renderSeconds = r.stats.renderSeconds;
  // An interrupted render never replaces a complete image: it goes to NAME.partial.EXT
  // instead (its --stats likewise), unless NAME.EXT is itself a partial of this render. One
  // interrupted before any pixel was rendered writes nothing.
  if (r.stats.partial && r.stats.rays.camera == 0) {
    result.outcome = RenderJobResult::Outcome::NothingRendered;
    return result;
  }
  result.written = options.output;
  std::string statsPath = options.statsPath;
  if (r.stats.partial && !partialMayReplace(options.output, r.image)) {
    result.written = partialPathFor(options.output);
    if (!statsPath.empty()) statsPath = partialPathFor(statsPath);
  }
  WriteOptions wo;
  wo.halfFloat = options.half;
  writeImage(r.image, result.written, wo);
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wallStart).count();
  if (r.stats.rays.nonFinite)
    warnOnce(std::to_string(r.stats.rays.nonFinite) +
             " samples had NaN/Inf radiance and were dropped");
  if (!statsPath.empty())
    writeFileAtomically(statsPath, statsJson(scene, r, options.scene.threads, wall).dump(2) + "\n");
  result.outcome =
      r.stats.partial ? RenderJobResult::Outcome::Partial : RenderJobResult::Outcome::Complete;
  return result;
}

}  // namespace relief
