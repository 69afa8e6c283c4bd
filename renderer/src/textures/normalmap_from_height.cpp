// Normal maps from height maps (section I of the CS300 course slides "Bump Mapping & Normal
// Mapping") and their on-disk cache; see the header for the formula, the orientation
// convention and the bump-consistent strength.
#include "textures/normalmap_from_height.h"

#include <OpenImageIO/imageio.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <stdexcept>
#include <system_error>
#include <vector>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/stop.h"
#include "image/image_io.h"
#include "textures/textures.h"

namespace relief {

namespace fs = std::filesystem;

namespace {

bool isFloatFormat(const std::string& path) {
  std::string ext = fs::path(path).extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext == ".exr" || ext == ".hdr" || ext == ".pfm";
}

template <class T>
std::vector<T> quantise(const std::vector<float>& values, float maxCode) {
  std::vector<T> out(values.size());
  for (size_t i = 0; i < values.size(); ++i) {
    const float c = std::min(1.0f, std::max(0.0f, values[i]));
    out[i] = static_cast<T>(std::lround(maxCode * c));
  }
  return out;
}

}  // namespace

OIIO::ImageBuf normalMapFromHeight(const OIIO::ImageBuf& height, float a, bool wrap) {
  const OIIO::ROI roi = height.roi();
  const int w = roi.width(), h = roi.height();
  if (w <= 0 || h <= 0) throw std::runtime_error("normalMapFromHeight: empty height image");
  std::vector<float> H(static_cast<size_t>(w) * h);
  OIIO::ROI first = roi;
  first.chbegin = 0;
  first.chend = 1;
  if (!height.get_pixels(first, OIIO::TypeFloat, H.data()))
    throw std::runtime_error("normalMapFromHeight: " + height.geterror());

  // Image rows run top to bottom; the CS300 slides' j runs bottom to top: j = h − 1 − row, so
  // H(i, j+1) is the row above (row − 1).
  auto at = [&](int col, int row) {
    if (wrap) {
      col = (col % w + w) % w;
      row = (row % h + h) % h;
    } else {
      col = std::min(w - 1, std::max(0, col));
      row = std::min(h - 1, std::max(0, row));
    }
    return H[static_cast<size_t>(row) * w + col];
  };

  OIIO::ImageSpec spec(w, h, 3, OIIO::TypeFloat);
  OIIO::ImageBuf out(spec);
  std::vector<float> pixels(static_cast<size_t>(w) * h * 3);
  for (int row = 0; row < h; ++row) {
    throwIfStopRequested("making a normal map");
    for (int col = 0; col < w; ++col) {
      const float di = at(col + 1, row) - at(col - 1, row);  // H(i+1,j) − H(i−1,j)
      const float dj = at(col, row - 1) - at(col, row + 1);  // H(i,j+1) − H(i,j−1)
      // S × T with S = (1, 0, a·di), T = (0, 1, a·dj).
      const vec3 n = glm::normalize(vec3(-a * di, -a * dj, 1.0f));
      float* p = &pixels[(static_cast<size_t>(row) * w + col) * 3];
      for (int c = 0; c < 3; ++c) p[c] = 0.5f * (n[c] + 1.0f);
    }
  }
  out.set_pixels(OIIO::ROI(0, w, 0, h, 0, 1, 0, 3), OIIO::TypeFloat, pixels.data());
  return out;
}

void writeNormalMap(const OIIO::ImageBuf& normals, const std::string& path, int bits,
                    const std::string& cacheKey) {
  const OIIO::ROI roi = normals.roi();
  if (normals.nchannels() < 3) throw std::runtime_error("writeNormalMap: need 3 channels");
  if (bits != 8 && bits != 16) throw std::runtime_error("writeNormalMap: bits must be 8 or 16");
  const int w = roi.width(), h = roi.height();
  std::vector<float> values(static_cast<size_t>(w) * h * 3);
  OIIO::ROI rgb = roi;
  rgb.chbegin = 0;
  rgb.chend = 3;
  if (!normals.get_pixels(rgb, OIIO::TypeFloat, values.data()))
    throw std::runtime_error("writeNormalMap: " + normals.geterror());

  const bool asFloat = isFloatFormat(path);
  const OIIO::TypeDesc type =
      asFloat ? OIIO::TypeFloat : (bits == 8 ? OIIO::TypeUInt8 : OIIO::TypeUInt16);
  OIIO::ImageSpec spec(w, h, 3, type);
  // Normals are data: stop viewers and readers from treating the file as sRGB colour.
  spec.attribute("oiio:ColorSpace", "linear");
  // The pixels as the file stores them (what a cache entry's checksum covers).
  std::vector<unsigned char> stored;
  if (asFloat) {
    stored.resize(values.size() * sizeof(float));
    std::memcpy(stored.data(), values.data(), stored.size());
  } else if (bits == 8) {
    const auto q = quantise<uint8_t>(values, 255.0f);
    stored.assign(q.begin(), q.end());
  } else {
    const auto q = quantise<uint16_t>(values, 65535.0f);
    stored.resize(q.size() * sizeof(uint16_t));
    std::memcpy(stored.data(), q.data(), stored.size());
  }
  if (!cacheKey.empty()) {
    spec.attribute(kMetaCacheKey, hexHash(cacheKey));
    spec.attribute(kMetaChecksum, pixelChecksum(stored.data(), stored.size()));
  }
  writeEncodedImage(path, [&](OIIO::ImageOutput& out, const std::string& name) {
    return out.open(name, spec) && out.write_image(type, stored.data()) && out.close();
  });
}

OIIO::ImageBuf readHeightImage(const std::string& path) {
  auto input = OIIO::ImageInput::open(path);
  if (input && input->spec().tile_width == 0 && input->spec().deep == false) {
    const OIIO::ImageSpec spec = input->spec();
    OIIO::ImageSpec floats = spec;
    floats.set_format(OIIO::TypeDesc::FLOAT);
    OIIO::ImageBuf height(floats);
    constexpr int kBand = 64;
    for (int y = spec.y; y < spec.y + spec.height; y += kBand) {
      throwIfStopRequested("reading the height image");
      const int end = std::min(spec.y + spec.height, y + kBand);
      if (!input->read_scanlines(0, 0, y, end, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT,
                                 height.pixeladdr(spec.x, y)))
        throw InputError(path + ": cannot read height image: " + input->geterror());
    }
    return height;
  }
  OIIO::ImageBuf height(path);  // tiled or unreadable: OIIO's own read (and message)
  if (!height.read(0, 0, true, OIIO::TypeDesc::FLOAT))
    throw InputError(path + ": cannot read height image: " + height.geterror());
  return height;
}

void normalMapFileFromHeightFile(const std::string& heightPath, const std::string& output, float a,
                                 int bits, bool wrap) {
  refuseOutputOverInput(output, {heightPath}, "-o");
  const OIIO::ImageBuf height = readHeightImage(heightPath);
  if (!std::isfinite(a)) throw InputError("--scale must be finite");
  writeNormalMap(normalMapFromHeight(height, a, wrap), output, bits);
}

OIIO::ImageBuf sampleHeightField(const HeightField& height, int width, int heightPx) {
  if (width <= 0 || heightPx <= 0) throw std::runtime_error("sampleHeightField: empty grid");
  std::vector<float> values(static_cast<size_t>(width) * heightPx);
  // Each sample is filtered over its own cell, like a texel of a prefiltered image.
  const vec2 dx(1.0f / width, 0.0f), dy(0.0f, 1.0f / heightPx);
  // Rows are independent and HeightField::eval is thread-safe (it runs during rendering):
  // a 2048² map of a multi-octave noise takes seconds on one core. TBB runs the rows on the
  // caller's arena (the command's --threads); chunks of at least ~4096 samples keep a small
  // map on one thread.
  const int rowsPerChunk = std::max(1, 4096 / width);
  tbb::parallel_for(tbb::blocked_range<int>(0, heightPx, rowsPerChunk),
                    [&](const tbb::blocked_range<int>& rows) {
                      for (int y = rows.begin(); y != rows.end() && !stopRequested(); ++y)
                        for (int x = 0; x < width; ++x)
                          values[static_cast<size_t>(y) * width + x] =
                              height.eval(vec2((x + 0.5f) / width, (y + 0.5f) / heightPx), dx, dy);
                    });
  throwIfStopRequested("sampling a height field for a normal map");
  OIIO::ImageBuf out(OIIO::ImageSpec(width, heightPx, 1, OIIO::TypeFloat));
  out.set_pixels(OIIO::ROI(0, width, 0, heightPx, 0, 1, 0, 1), OIIO::TypeFloat, values.data());
  return out;
}

std::string cachedNormalMapFor(const HeightField& height, int resolution, float a, bool wrap) {
  if (resolution < 1 || resolution > 16384)
    throw InputError(std::string("normal map for ") + height.describe() +
                     ": resolution must be in [1, 16384], got " + std::to_string(resolution));
  if (!std::isfinite(a))
    throw InputError(std::string("normal map for ") + height.describe() + ": strength not finite");
  char strength[32];
  std::snprintf(strength, sizeof strength, "%.9g", a);
  const std::string key = "normalmap-v1|" + heightFieldCacheKey(height) + "|" +
                          std::to_string(resolution) + "|" + strength + "|" +
                          (wrap ? "wrap" : "clamp");
  const fs::path file = fs::path(reliefCacheDir("normalmaps")) / ("nm-" + hexHash(key) + ".png");
  // One writer per process at a time; across processes the atomic rename keeps readers safe.
  static std::mutex mutex;
  std::lock_guard<std::mutex> lock(mutex);
  std::string why;
  if (fs::exists(file)) {
    if (cacheEntryValid(file.string(), key, &why)) return file.string();
    warnOnce(file.string() + ": cached normal map of " + height.describe() + " is " + why +
             "; rebuilding it");
  }
  const OIIO::ImageBuf heights = sampleHeightField(height, resolution, resolution);
  writeNormalMap(normalMapFromHeight(heights, a, wrap), file.string(), 16, key);
  return file.string();
}

}  // namespace relief
