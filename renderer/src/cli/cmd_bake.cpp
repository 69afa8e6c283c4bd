// `relief bake --low LOW --high HIGH -o NORMAL.png`: a normal map of HIGH over LOW's UV
// layout, by casting rays from LOW (bake/baker.h); optionally height, ambient-occlusion and
// miss-mask maps from the same rays, and --stats JSON.
#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>

#include "bake/baker.h"
#include "cli/commands.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "textures/normalmap_from_height.h"
#include "image/image_io.h"

namespace fs = std::filesystem;

namespace relief::cli {

namespace {

struct BakeCommand {
  std::string low, high, output, heightMap, aoMap, missMask, statsPath;
  bool highDisplaced = false;
  float dicingRate = 1.0f;
  int size = 1024, bits = 8;
  std::string space = "tangent", cageHit = "nearest";
  BakeOptions options;
  long long seed = 0;
};

void checkImagePath(const std::string& flag, const std::string& path) {
  const std::string ext = lowerExtension(path);
  if (ext != ".png" && ext != ".exr" && ext != ".tif" && ext != ".tiff")
    throw InputError(flag + " " + path + ": unknown image format '" + ext +
                     "' (use .png, .exr or .tif)");
  const fs::path dir = fs::path(path).has_parent_path() ? fs::path(path).parent_path() : ".";
  std::error_code ec;
  if (!fs::is_directory(dir, ec))
    throw InputError(flag + " " + path + ": folder '" + dir.string() + "' does not exist");
}

// One-channel data (not colour): floats in EXR/float TIFF, else round((2^bits − 1)·v) of v
// clamped to [0, 1]. Written to a temporary file and renamed.
void writeGray(const std::string& path, int width, int height, const std::vector<float>& values,
               int bits, const std::map<std::string, std::string>& metadata = {}) {
  writeEncodedImage(path, [&](OIIO::ImageOutput& out, const std::string& name) {
    const bool asFloat = lowerExtension(path) == ".exr";
    const OIIO::TypeDesc type =
        asFloat ? OIIO::TypeFloat : (bits == 16 ? OIIO::TypeUInt16 : OIIO::TypeUInt8);
    OIIO::ImageSpec spec(width, height, 1, type);
    spec.channelnames = {"Y"};
    spec.attribute("oiio:ColorSpace", "linear");
    if (asFloat) spec.attribute("compression", "zip");
    for (const auto& [k, v] : metadata) spec.attribute(k, v);
    bool ok = out.open(name, spec);
    if (ok && asFloat) {
      ok = out.write_image(OIIO::TypeFloat, values.data());
    } else if (ok) {
      const float maxCode = bits == 16 ? 65535.0f : 255.0f;
      std::vector<uint16_t> q16(values.size());
      std::vector<uint8_t> q8(values.size());
      for (size_t i = 0; i < values.size(); ++i) {
        const float v = std::clamp(std::isfinite(values[i]) ? values[i] : 0.0f, 0.0f, 1.0f);
        q16[i] = uint16_t(std::lround(v * maxCode));
        q8[i] = uint8_t(std::lround(v * maxCode));
      }
      ok = bits == 16 ? out.write_image(OIIO::TypeUInt16, q16.data())
                      : out.write_image(OIIO::TypeUInt8, q8.data());
    }
    return ok && out.close();
  });
}

// %.9g: every float digit (std::to_string keeps six decimals, too few for small models).
std::string exact(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

int runBake(BakeCommand& cmd) {
  const auto wallStart = std::chrono::steady_clock::now();
  // Check every output before spending the time.
  checkImagePath("-o", cmd.output);
  if (!cmd.heightMap.empty()) checkImagePath("--height-map", cmd.heightMap);
  if (!cmd.aoMap.empty()) checkImagePath("--ao-map", cmd.aoMap);
  if (!cmd.missMask.empty()) checkImagePath("--miss-mask", cmd.missMask);
  if (cmd.high.empty() == !cmd.highDisplaced)
    throw InputError("give HIGH as --high FILE or --high-displaced (LOW's own relief, diced)");
  if (cmd.size < 1 || cmd.size > 16384)
    throw InputError("--size must be 1..16384 texels, got " + std::to_string(cmd.size));
  if (cmd.seed < 0 || cmd.seed > 0xffffffffLL) throw InputError("--seed must be in 0..4294967295");
  if (!(cmd.dicingRate > 0) || !std::isfinite(cmd.dicingRate))
    throw InputError("--dicing-rate must be a positive number");

  BakeOptions& o = cmd.options;
  o.width = o.height = cmd.size;
  o.space = cmd.space == "object" ? BakeOptions::Space::Object : BakeOptions::Space::Tangent;
  o.cageHit =
      cmd.cageHit == "outside" ? BakeOptions::CageHit::Outside : BakeOptions::CageHit::Nearest;
  o.seed = uint32_t(cmd.seed);
  if (o.aoSamples < 0) throw InputError("--ao-samples must be 1..4096");
  if (!cmd.aoMap.empty() && o.aoSamples == 0) o.aoSamples = 32;
  if (cmd.aoMap.empty()) o.aoSamples = 0;

  SceneOverrides plain;
  plain.relief = ReliefMethod::None;
  Scene low = loadScene(cmd.low, plain);
  Scene high;
  if (cmd.highDisplaced) {
    if (!low.hasRelief())
      throw InputError(cmd.low + ": --high-displaced needs a material with a \"relief\" in LOW");
    SceneOverrides displaced;
    displaced.relief = ReliefMethod::Displacement;
    displaced.dicingRate = cmd.dicingRate;
    high = loadScene(cmd.low, displaced);
  } else {
    high = loadScene(cmd.high, plain);
  }
  {
    // No output may overwrite an input (LOW, HIGH or a file they read) or another output.
    std::vector<std::string> inputs = {cmd.low, cmd.high};
    for (const Scene* s : {&low, &high})
      if (s->resources) {
        const std::vector<std::string> files = s->resources->inputFiles();
        inputs.insert(inputs.end(), files.begin(), files.end());
      }
    const std::pair<const char*, const std::string*> outputs[] = {
        {"-o", &cmd.output},
        {"--height-map", &cmd.heightMap},
        {"--ao-map", &cmd.aoMap},
        {"--miss-mask", &cmd.missMask},
        {"--stats", &cmd.statsPath}};
    for (size_t i = 0; i < std::size(outputs); ++i) {
      const auto& [flag, path] = outputs[i];
      if (path->empty()) continue;
      refuseOutputOverInput(*path, inputs, flag);
      for (size_t k = 0; k < i; ++k)
        if (!outputs[k].second->empty() && samePath(*path, *outputs[k].second))
          throw InputError(*path + ": both " + outputs[k].first + " and " + flag +
                           " would write this file");
    }
  }
  const double loadSeconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wallStart).count();

  const BakeResult r = bake(low, high, o);

  // Encoded normals, as the normalmap plugin decodes them: c = ½(n + 1).
  OIIO::ImageBuf normals(OIIO::ImageSpec(r.width, r.height, 3, OIIO::TypeFloat));
  {
    std::vector<float> encoded(r.normals.size() * 3);
    for (size_t i = 0; i < r.normals.size(); ++i)
      for (int c = 0; c < 3; ++c) encoded[3 * i + c] = 0.5f * (r.normals[i][c] + 1.0f);
    normals.set_pixels(OIIO::ROI(0, r.width, 0, r.height, 0, 1, 0, 3), OIIO::TypeFloat,
                       encoded.data());
  }
  try {
    writeNormalMap(normals, cmd.output, cmd.bits);
  } catch (const WriteError&) {
    throw;  // disk full and the like: not bad input
  } catch (const std::runtime_error& e) {
    throw InputError(cmd.output + ": " + e.what());
  }
  if (!cmd.heightMap.empty()) {
    // EXR keeps the distances; fixed-point formats store them normalised to the range,
    // which the metadata records.
    std::vector<float> h = r.heights;
    const bool asFloat = lowerExtension(cmd.heightMap) == ".exr";
    const float range = r.heightMax - r.heightMin;
    if (!asFloat)
      for (auto& v : h) v = range > 0 ? (v - r.heightMin) / range : 0.5f;
    writeGray(
        cmd.heightMap, r.width, r.height, h, asFloat ? 32 : 16,
        {{"relief:height_min", exact(r.heightMin)}, {"relief:height_max", exact(r.heightMax)}});
  }
  if (!cmd.aoMap.empty()) writeGray(cmd.aoMap, r.width, r.height, r.occlusion, cmd.bits);
  if (!cmd.missMask.empty()) {
    // 1 where a covered texel missed HIGH, ½ where it hit, 0 outside the UV islands.
    std::vector<float> mask(r.state.size());
    for (size_t i = 0; i < mask.size(); ++i)
      mask[i] = r.state[i] == TexelState::Miss ? 1.0f : r.state[i] == TexelState::Hit ? 0.5f : 0.0f;
    writeGray(cmd.missMask, r.width, r.height, mask, 8);
  }

  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wallStart).count();
  if (!cmd.statsPath.empty()) {
    nlohmann::json j;
    j["size"] = r.width;
    j["samples"] = o.samples;
    j["space"] = cmd.space;
    j["cage_hit"] = cmd.cageHit;
    j["cage_distance"] = r.cageDistance;
    j["texels"] = size_t(r.width) * r.height;
    j["covered_texels"] = r.coveredTexels;
    j["missed_texels"] = r.missedTexels;
    j["missed_samples"] = r.missedSamples;
    j["flipped_normals"] = r.flippedNormals;
    j["triangles_outside_unit_square"] = r.trianglesOutsideUnitSquare;
    j["low_triangles"] = r.lowTriangles;
    j["high_triangles"] = r.highTriangles;
    j["height_min"] = r.heightMin;
    j["height_max"] = r.heightMax;
    j["ao_samples"] = o.aoSamples;
    j["ao_distance"] = r.aoDistance;
    j["rays"] = r.rays;
    j["rays_per_s"] = r.seconds > 0 ? double(r.rays) / r.seconds : 0.0;
    j["bake_s"] = r.seconds;
    j["bvh_s"] = r.bvhSeconds;
    j["load_s"] = loadSeconds;
    j["wall_s"] = wall;
    j["threads"] = o.threads;
    writeFileAtomically(cmd.statsPath, j.dump(2) + "\n");
  }
  if (r.trianglesOutsideUnitSquare)
    warnOnce(std::to_string(r.trianglesOutsideUnitSquare) +
             " LOW triangles have UVs outside [0,1]² (a tiling layout) and were not baked");
  if (r.missedTexels)
    warnOnce(std::to_string(r.missedTexels) + " of " + std::to_string(r.coveredTexels) +
             " covered texels found no HIGH surface within the cage distance " +
             exact(r.cageDistance) + " (filled from their neighbours; --miss-mask shows where)");
  if (!o.quiet)
    std::fprintf(stderr,
                 "relief: baked %s (%dx%d, %zu texels covered, %zu missed, %zu LOW / %zu HIGH "
                 "triangles, %.2f s bake + %.2f s BVH, %.1f M rays/s)\n",
                 cmd.output.c_str(), r.width, r.height, r.coveredTexels, r.missedTexels,
                 r.lowTriangles, r.highTriangles, r.seconds, r.bvhSeconds,
                 r.seconds > 0 ? double(r.rays) / r.seconds * 1e-6 : 0.0);
  return 0;
}

}  // namespace

Command addBake(CLI::App& app) {
  auto cmd = std::make_shared<BakeCommand>();
  CLI::App* sub = app.add_subcommand(
      "bake", "bake a normal map of a high-polygon model over a low-polygon model's UVs");
  sub->add_option("--low", cmd->low, "LOW: glTF or relief scene, with UVs")->required();
  sub->add_option("--high", cmd->high, "HIGH: glTF or relief scene");
  sub->add_flag("--high-displaced", cmd->highDisplaced,
                "HIGH = LOW's relief as true displacement (LOW must be a scene with a relief)");
  sub->add_option("--dicing-rate", cmd->dicingRate,
                  "--high-displaced: max edge length in pixels of LOW's camera (default 1)");
  sub->add_option("-o,--output", cmd->output, "normal map: .png (8/16-bit), .exr, .tif")
      ->required();
  sub->add_option("--size", cmd->size, "map width and height in texels (default 1024)");
  sub->add_option("--bits", cmd->bits, "8 or 16: PNG/TIFF bits per channel (default 8)")
      ->check(CLI::IsMember({8, 16}));
  sub->add_option("--space", cmd->space, "tangent (default; normalmap's TBN) or object")
      ->check(CLI::IsMember({"tangent", "object"}));
  sub->add_option("--cage-distance", cmd->options.cageDistance,
                  "how far along ±N rays look for HIGH (default 5% of LOW's diagonal)");
  sub->add_option("--cage-hit", cmd->cageHit,
                  "nearest (hit closest to LOW, default) or outside (first hit from the cage)")
      ->check(CLI::IsMember({"nearest", "outside"}));
  sub->add_option("--samples", cmd->options.samples, "rays per texel (default 1)");
  sub->add_option("--padding", cmd->options.padding,
                  "texels of edge padding past the UV islands (default 16)");
  sub->add_option("--height-map", cmd->heightMap,
                  "also write the signed distance LOW→HIGH (.exr as is, .png normalised)");
  sub->add_option("--ao-map", cmd->aoMap, "also write ambient occlusion of HIGH");
  sub->add_option("--ao-samples", cmd->options.aoSamples, "AO rays per hit (default 32)");
  sub->add_option("--ao-distance", cmd->options.aoDistance,
                  "AO ray length (default 10% of HIGH's diagonal)");
  sub->add_option("--miss-mask", cmd->missMask,
                  "write where rays missed: 1 missed, 0.5 hit, 0 outside the UV islands");
  sub->add_option("--stats", cmd->statsPath, "write counts and timings as JSON");
  sub->add_option("--seed", cmd->seed, "sample pattern seed");
  sub->add_option("--threads", cmd->options.threads, "worker threads (0 = all cores)");
  sub->add_flag("--quiet,-q", cmd->options.quiet, "no progress bar or summary");
  return [cmd] { return runBake(*cmd); };
}

}  // namespace relief::cli
