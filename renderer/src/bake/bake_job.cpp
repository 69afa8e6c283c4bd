#include "bake/bake_job.h"

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/format.h"
#include "image/image_io.h"
#include "textures/normalmap_from_height.h"

namespace fs = std::filesystem;

namespace relief {

namespace {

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

// Every output and option, before spending the time.
void checkRequest(const BakeJobOptions& options) {
  checkImagePath("-o", options.output);
  if (!options.heightMap.empty()) checkImagePath("--height-map", options.heightMap);
  if (!options.aoMap.empty()) checkImagePath("--ao-map", options.aoMap);
  if (!options.missMask.empty()) checkImagePath("--miss-mask", options.missMask);
  if (options.high.empty() == !options.highDisplaced)
    throw InputError("give HIGH as --high FILE or --high-displaced (LOW's own relief, diced)");
  if (options.size < 1 || options.size > 16384)
    throw InputError("--size must be 1..16384 texels, got " + std::to_string(options.size));
  if (options.seed < 0 || options.seed > 0xffffffffLL)
    throw InputError("--seed must be in 0..4294967295");
  if (!(options.dicingRate > 0) || !std::isfinite(options.dicingRate))
    throw InputError("--dicing-rate must be a positive number");
}

struct Models {
  Scene low, high;
};

// LOW without relief; HIGH from its file without relief, or LOW's relief diced.
Models loadModels(const BakeJobOptions& options) {
  SceneOverrides plain;
  plain.relief = ReliefMethod::None;
  Models m;
  m.low = loadScene(options.low, plain);
  if (options.highDisplaced) {
    if (!m.low.hasRelief())
      throw InputError(options.low +
                       ": --high-displaced needs a material with a \"relief\" in LOW");
    SceneOverrides displaced;
    displaced.relief = ReliefMethod::Displacement;
    displaced.dicingRate = options.dicingRate;
    m.high = loadScene(options.low, displaced);
  } else {
    m.high = loadScene(options.high, plain);
  }
  return m;
}

// No output may overwrite an input (LOW, HIGH or a file they read) or another output.
void refuseOutputCollisions(const BakeJobOptions& options, const Models& models) {
  std::vector<std::string> inputs = {options.low, options.high};
  for (const Scene* s : {&models.low, &models.high})
    if (s->resources) {
      const std::vector<std::string> files = s->resources->inputFiles();
      inputs.insert(inputs.end(), files.begin(), files.end());
    }
  const std::pair<const char*, const std::string*> outputs[] = {
      {"-o", &options.output},
      {"--height-map", &options.heightMap},
      {"--ao-map", &options.aoMap},
      {"--miss-mask", &options.missMask},
      {"--stats", &options.statsPath}};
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
  return exactNumber(v);
}

// Encoded normals, as the normalmap plugin decodes them: c = ½(n + 1).
void writeNormals(const BakeJobOptions& options, const BakeResult& r) {
  OIIO::ImageBuf normals(OIIO::ImageSpec(r.width, r.height, 3, OIIO::TypeFloat));
  std::vector<float> encoded(r.normals.size() * 3);
  for (size_t i = 0; i < r.normals.size(); ++i)
    for (int c = 0; c < 3; ++c) encoded[3 * i + c] = 0.5f * (r.normals[i][c] + 1.0f);
  normals.set_pixels(OIIO::ROI(0, r.width, 0, r.height, 0, 1, 0, 3), OIIO::TypeFloat,
                     encoded.data());
  try {
    writeNormalMap(normals, options.output, options.bits);
  } catch (const WriteError&) {
    throw;  // disk full and the like: not bad input
  } catch (const std::runtime_error& e) {
    throw InputError(options.output + ": " + e.what());
  }
}

// The height, AO and miss-mask maps asked for.
void writeDataMaps(const BakeJobOptions& options, const BakeResult& r) {
  if (!options.heightMap.empty()) {
    // EXR keeps the distances; fixed-point formats store them normalised to the range,
    // which the metadata records.
    std::vector<float> h = r.heights;
    const bool asFloat = lowerExtension(options.heightMap) == ".exr";
    const float range = r.heightMax - r.heightMin;
    if (!asFloat)
      for (auto& v : h) v = range > 0 ? (v - r.heightMin) / range : 0.5f;
    writeGray(
        options.heightMap, r.width, r.height, h, asFloat ? 32 : 16,
        {{"relief:height_min", exact(r.heightMin)}, {"relief:height_max", exact(r.heightMax)}});
  }
  if (!options.aoMap.empty())
    writeGray(options.aoMap, r.width, r.height, r.occlusion, options.bits);
  if (!options.missMask.empty()) {
    // 1 where a covered texel missed HIGH, ½ where it hit, 0 outside the UV islands.
    std::vector<float> mask(r.state.size());
    for (size_t i = 0; i < mask.size(); ++i)
      mask[i] = r.state[i] == TexelState::Miss ? 1.0f : r.state[i] == TexelState::Hit ? 0.5f : 0.0f;
    writeGray(options.missMask, r.width, r.height, mask, 8);
  }
}

nlohmann::json statsJson(const BakeJobOptions& options, const BakeOptions& o, const BakeResult& r,
                         double loadSeconds, double wall) {
  nlohmann::json j;
  j["size"] = r.width;
  j["samples"] = o.samples;
  j["space"] = options.space;
  j["cage_hit"] = options.cageHit;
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
  return j;
}

double secondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace

BakeOptions resolvedBakeOptions(const BakeJobOptions& options) {
  BakeOptions o = options.bake;
  o.width = o.height = options.size;
  o.space = options.space == "object" ? BakeOptions::Space::Object : BakeOptions::Space::Tangent;
  o.cageHit =
      options.cageHit == "outside" ? BakeOptions::CageHit::Outside : BakeOptions::CageHit::Nearest;
  o.seed = uint32_t(options.seed);
  if (o.aoSamples < 0) throw InputError("--ao-samples must be 1..4096");
  if (!options.aoMap.empty() && o.aoSamples == 0) o.aoSamples = 32;
  if (options.aoMap.empty()) o.aoSamples = 0;
  return o;
}

BakeResult bakeToFiles(const BakeJobOptions& options) {
  const auto wallStart = std::chrono::steady_clock::now();
  checkRequest(options);
  const BakeOptions o = resolvedBakeOptions(options);
  const Models models = loadModels(options);
  refuseOutputCollisions(options, models);
  const double loadSeconds = secondsSince(wallStart);

  const BakeResult r = bake(models.low, models.high, o);
  writeNormals(options, r);
  writeDataMaps(options, r);
  if (!options.statsPath.empty())
    writeFileAtomically(
        options.statsPath,
        statsJson(options, o, r, loadSeconds, secondsSince(wallStart)).dump(2) + "\n");
  if (r.trianglesOutsideUnitSquare)
    warnOnce(std::to_string(r.trianglesOutsideUnitSquare) +
             " LOW triangles have UVs outside [0,1]² (a tiling layout) and were not baked");
  if (r.missedTexels)
    warnOnce(std::to_string(r.missedTexels) + " of " + std::to_string(r.coveredTexels) +
             " covered texels found no HIGH surface within the cage distance " +
             exact(r.cageDistance) + " (filled from their neighbours; --miss-mask shows where)");
  return r;
}

}  // namespace relief
