// Whole-image, silhouette and interior errors, and the magma colour map for heat maps. The
// interior mask is a Chebyshev dilation of the "unsafe" pixels (outlines of both images and
// geometric mismatches), done as two 1D sliding-window passes so it costs O(pixels) for any
// margin.
#include "compare/metrics.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "compare/flip.h"

namespace relief {

namespace {

struct Rgb {
  int r, g, b;
};

Rgb rgbChannels(const Image& image, const char* who, const char* role) {
  const Rgb c{image.channelIndex("R"), image.channelIndex("G"), image.channelIndex("B")};
  if (c.r < 0 || c.g < 0 || c.b < 0)
    throw std::invalid_argument(std::string(who) + ": the " + role +
                                " image needs channels R, G and B");
  return c;
}

void checkSizes(const Image& reference, const Image& test, const char* who) {
  if (reference.width != test.width || reference.height != test.height)
    throw std::invalid_argument(
        std::string(who) + ": image sizes differ (" + std::to_string(reference.width) + "x" +
        std::to_string(reference.height) + " vs " + std::to_string(test.width) + "x" +
        std::to_string(test.height) + ")");
}

std::vector<uint8_t> coverage(const Image& image) {
  const size_t n = size_t(image.width) * image.height;
  const int a = image.channelIndex("A");
  std::vector<uint8_t> covered(n, 1);
  if (a < 0) return covered;
  const size_t stride = image.channels.size();
  for (size_t i = 0; i < n; ++i) covered[i] = image.pixels[i * stride + a] >= 0.5f;
  return covered;
}

// What each pixel's centre sees (the renderer's kSurfaceChannels); `id` empty when the image
// has none (an older render, a PNG): then coverage is all there is to compare.
struct Surfaces {
  std::vector<uint32_t> id;
  std::vector<float> u, v, footprint;
};

Surfaces surfaces(const Image& image) {
  Surfaces s;
  const int ci = image.channelIndex("id"), cu = image.channelIndex("uv.U"),
            cv = image.channelIndex("uv.V"), cf = image.channelIndex("footprint");
  if (ci < 0 || cu < 0 || cv < 0 || cf < 0) return s;
  const size_t n = size_t(image.width) * image.height, stride = image.channels.size();
  s.id.resize(n);
  s.u.resize(n);
  s.v.resize(n);
  s.footprint.resize(n);
  for (size_t i = 0; i < n; ++i) {
    const float* p = &image.pixels[i * stride];
    s.id[i] = p[ci] > 0 && std::isfinite(p[ci]) ? uint32_t(p[ci] + 0.5f) : 0u;
    s.u[i] = p[cu];
    s.v[i] = p[cv];
    s.footprint[i] = std::isfinite(p[cf]) ? std::max(p[cf], 0.0f) : 0.0f;
  }
  return s;
}

// UV distance, with a difference of more than half a unit taken across a periodic seam (a UV
// sphere's u = 0 | 1): no continuous chart puts nearby points that far apart.
float uvDistance(float u0, float v0, float u1, float v1) {
  auto wrapped = [](float d) {
    d = std::abs(d);
    return d > 0.5f ? std::abs(d - std::round(d)) : d;
  };
  return std::hypot(wrapped(u1 - u0), wrapped(v1 - v0));
}

// 1 where a pixel differs from a 4-neighbour in what its centre sees (the object, 0 for the
// background), or without surface channels in coverage.
std::vector<uint8_t> boundaryOf(const std::vector<uint8_t>& covered, const Surfaces& s, int w,
                                int h) {
  std::vector<uint8_t> boundary(covered.size(), 0);
  const bool ids = !s.id.empty();
  auto differs = [&](size_t i, size_t j) {
    return ids ? s.id[i] != s.id[j] : covered[i] != covered[j];
  };
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const size_t i = size_t(y) * w + x;
      if ((x > 0 && differs(i, i - 1)) || (x + 1 < w && differs(i, i + 1)) ||
          (y > 0 && differs(i, i - w)) || (y + 1 < h && differs(i, i + w)))
        boundary[i] = 1;
    }
  return boundary;
}

// out[i] = 1 when any `mask` pixel lies within `radius` along the line through i (stride
// `step`, `count` pixels). Sliding-window count over the line.
void dilateLine(const uint8_t* mask, uint8_t* out, int count, size_t step, int radius) {
  int inWindow = 0;
  // Window for position p is [p − radius, p + radius]; prime it with [0, radius − 1].
  for (int p = 0; p < std::min(radius, count); ++p) inWindow += mask[p * step];
  for (int p = 0; p < count; ++p) {
    const int enter = p + radius, leave = p - radius - 1;
    if (enter < count) inWindow += mask[enter * step];
    if (leave >= 0) inWindow -= mask[leave * step];
    out[p * step] = inWindow > 0;
  }
}

}  // namespace

std::vector<uint8_t> coverageBoundary(const Image& image) {
  return boundaryOf(coverage(image), surfaces(image), image.width, image.height);
}

std::vector<uint8_t> geometricMismatch(const Image& reference, const Image& test) {
  checkSizes(reference, test, "geometricMismatch");
  const std::vector<uint8_t> cr = coverage(reference), ct = coverage(test);
  const Surfaces sr = surfaces(reference), st = surfaces(test);
  const bool ids = !sr.id.empty() && !st.id.empty();
  // With surface channels, coverage too comes from the centre ray (id 0): alpha is a mean of
  // jittered samples, and at a few spp it flips at outline pixels from one seed to the next.
  std::vector<uint8_t> mismatch(cr.size());
  for (size_t i = 0; i < mismatch.size(); ++i) {
    if (!ids) {
      mismatch[i] = cr[i] != ct[i];
      continue;
    }
    bool m = sr.id[i] != st.id[i];
    if (!m && sr.id[i] != 0)
      m = uvDistance(sr.u[i], sr.v[i], st.u[i], st.v[i]) >
          std::max(sr.footprint[i], st.footprint[i]);
    mismatch[i] = m;
  }
  return mismatch;
}

std::vector<uint8_t> interiorMask(const Image& reference, const Image& test, int silhouetteMargin) {
  checkSizes(reference, test, "interiorMask");
  if (silhouetteMargin < 0)
    throw std::invalid_argument("interiorMask: the silhouette margin must be >= 0, got " +
                                std::to_string(silhouetteMargin));
  const int w = reference.width, h = reference.height;
  const std::vector<uint8_t> br = coverageBoundary(reference), bt = coverageBoundary(test);
  const std::vector<uint8_t> mismatch = geometricMismatch(reference, test);
  std::vector<uint8_t> unsafe(mismatch.size());
  for (size_t i = 0; i < unsafe.size(); ++i) unsafe[i] = br[i] || bt[i] || mismatch[i];
  std::vector<uint8_t> rows(unsafe.size()), near(unsafe.size());
  for (int y = 0; y < h; ++y)
    dilateLine(&unsafe[size_t(y) * w], &rows[size_t(y) * w], w, 1, silhouetteMargin);
  for (int x = 0; x < w; ++x) dilateLine(&rows[x], &near[x], h, size_t(w), silhouetteMargin);
  for (uint8_t& v : near) v = !v;
  return near;
}

ImageErrors compareImages(const Image& reference, const Image& test, int silhouetteMargin) {
  checkSizes(reference, test, "compareImages");
  const Rgb cr = rgbChannels(reference, "compareImages", "reference");
  const Rgb ct = rgbChannels(test, "compareImages", "test");
  const size_t n = size_t(reference.width) * reference.height;
  const size_t sr = reference.channels.size(), st = test.channels.size();
  const std::vector<uint8_t> interior = interiorMask(reference, test, silhouetteMargin);

  ImageErrors e;
  double squared = 0, relative = 0, clampedSquared = 0, interiorSquared = 0;
  for (size_t i = 0; i < n; ++i) {
    const float* pr = &reference.pixels[i * sr];
    const float* pt = &test.pixels[i * st];
    const double r[3] = {pr[cr.r], pr[cr.g], pr[cr.b]}, t[3] = {pt[ct.r], pt[ct.g], pt[ct.b]};
    double pixelSquared = 0;
    for (int c = 0; c < 3; ++c) {
      const double d = t[c] - r[c];
      pixelSquared += d * d;
      relative += d * d / (r[c] * r[c] + 1e-2);
      const double dc = std::clamp(t[c], 0.0, 1.0) - std::clamp(r[c], 0.0, 1.0);
      clampedSquared += dc * dc;
    }
    squared += pixelSquared;
    if (interior[i]) {
      interiorSquared += pixelSquared;
      ++e.interiorPixels;
    }
  }
  if (n > 0) {
    e.rmse = std::sqrt(squared / (3.0 * n));
    e.relmse = relative / (3.0 * n);
    const double mse = clampedSquared / (3.0 * n);
    e.psnr = mse > 0 ? std::min(kPsnrCap, 10.0 * std::log10(1.0 / mse)) : kPsnrCap;
  } else {
    e.psnr = kPsnrCap;
  }
  if (e.interiorPixels > 0)
    e.interiorRmse = std::sqrt(interiorSquared / (3.0 * double(e.interiorPixels)));
  e.flip = flip(reference, test).mean;

  const std::vector<uint8_t> covR = coverage(reference), covT = coverage(test);
  const std::vector<uint8_t> mismatch = geometricMismatch(reference, test);
  const Surfaces surfR = surfaces(reference), surfT = surfaces(test);
  const bool ids = !surfR.id.empty() && !surfT.id.empty();
  int64_t both = 0, either = 0, seen = 0, same = 0;
  for (size_t i = 0; i < n; ++i) {
    both += covR[i] && covT[i];
    either += covR[i] || covT[i];
    e.coveragePixels += covR[i] != covT[i];
    e.silhouettePixels += mismatch[i];
    const bool hitR = ids ? surfR.id[i] != 0 : covR[i], hitT = ids ? surfT.id[i] != 0 : covT[i];
    seen += hitR || hitT;
    same += hitR && hitT && !mismatch[i];
  }
  e.silhouetteIou = seen > 0 ? double(same) / double(seen) : 1.0;
  e.coverageIou = either > 0 ? double(both) / double(either) : 1.0;

  double lumR = 0, lumT = 0;
  auto luminance = [](const float* p, const Rgb& c) {
    return 0.2126 * p[c.r] + 0.7152 * p[c.g] + 0.0722 * p[c.b];
  };
  for (size_t i = 0; i < n; ++i) {
    const float* pr = &reference.pixels[i * sr];
    const float* pt = &test.pixels[i * st];
    const double yr = luminance(pr, cr), yt = luminance(pt, ct);
    if (!std::isfinite(yt)) {
      ++e.nanPixels;
      continue;
    }
    if (std::isfinite(yr)) {
      lumR += yr;
      lumT += yt;
    }
    if (covR[i] && covT[i] && yr >= kLitLuminance && yt < kBlackLuminance) ++e.blackPixels;
  }
  e.energy = lumR > 0 ? lumT / lumR : (lumT > 0 ? INFINITY : 1.0);
  return e;
}

std::vector<float> absoluteError(const Image& reference, const Image& test) {
  checkSizes(reference, test, "absoluteError");
  const Rgb cr = rgbChannels(reference, "absoluteError", "reference");
  const Rgb ct = rgbChannels(test, "absoluteError", "test");
  const size_t n = size_t(reference.width) * reference.height;
  const size_t sr = reference.channels.size(), st = test.channels.size();
  std::vector<float> out(n);
  for (size_t i = 0; i < n; ++i) {
    const float* pr = &reference.pixels[i * sr];
    const float* pt = &test.pixels[i * st];
    out[i] = (std::abs(pt[ct.r] - pr[cr.r]) + std::abs(pt[ct.g] - pr[cr.g]) +
              std::abs(pt[ct.b] - pr[cr.b])) /
             3.0f;
  }
  return out;
}

std::array<float, 3> magma(float t) {
  // Every 17th entry of matplotlib's 256-entry magma table (CC0), sRGB-encoded; linear
  // interpolation between 16 points stays within a few 8-bit steps of the full table.
  static constexpr float kMagma[16][3] = {
      {0.001462f, 0.000466f, 0.013866f}, {0.043830f, 0.033830f, 0.141886f},
      {0.123833f, 0.067295f, 0.295879f}, {0.232077f, 0.059889f, 0.437695f},
      {0.341482f, 0.080564f, 0.492631f}, {0.445163f, 0.122724f, 0.506901f},
      {0.550287f, 0.161158f, 0.505719f}, {0.658483f, 0.196027f, 0.490253f},
      {0.767398f, 0.233705f, 0.457755f}, {0.868793f, 0.287728f, 0.409303f},
      {0.944006f, 0.377643f, 0.365136f}, {0.981000f, 0.498428f, 0.369734f},
      {0.994738f, 0.624350f, 0.427397f}, {0.997228f, 0.747981f, 0.516859f},
      {0.993170f, 0.870024f, 0.626189f}, {0.987053f, 0.991438f, 0.749504f}};
  t = std::isnan(t) ? 1.0f : std::clamp(t, 0.0f, 1.0f);
  const float s = t * 15.0f;
  const int i = std::min(14, int(s));
  const float f = s - float(i);
  return {kMagma[i][0] + f * (kMagma[i + 1][0] - kMagma[i][0]),
          kMagma[i][1] + f * (kMagma[i + 1][1] - kMagma[i][1]),
          kMagma[i][2] + f * (kMagma[i + 1][2] - kMagma[i][2])};
}

Image errorHeatmap(const std::vector<float>& values, int w, int h, float vmax) {
  if (w < 0 || h < 0 || values.size() != size_t(w) * size_t(h))
    throw std::invalid_argument("errorHeatmap: " + std::to_string(values.size()) +
                                " values for a " + std::to_string(w) + "x" + std::to_string(h) +
                                " image");
  if (!(vmax > 0))
    throw std::invalid_argument("errorHeatmap: vmax must be positive, got " + std::to_string(vmax));
  Image img;
  img.width = w;
  img.height = h;
  img.channels = {"R", "G", "B"};
  img.pixels.resize(values.size() * 3);
  for (size_t i = 0; i < values.size(); ++i) {
    const std::array<float, 3> c = magma(values[i] / vmax);
    std::copy(c.begin(), c.end(), &img.pixels[3 * i]);
  }
  return img;
}

Image colorBar(int w, int h, float vmax) {
  if (w <= 0 || h <= 0) throw std::invalid_argument("colorBar: size must be positive");
  if (!(vmax > 0))
    throw std::invalid_argument("colorBar: vmax must be positive, got " + std::to_string(vmax));
  const bool vertical = h >= w;
  const int length = vertical ? h : w;
  std::vector<float> values(size_t(w) * h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const int along = vertical ? h - 1 - y : x;
      values[size_t(y) * w + x] = length > 1 ? vmax * float(along) / float(length - 1) : vmax;
    }
  Image bar = errorHeatmap(values, w, h, vmax);
  bar.metadata["relief:colorbar_max"] = std::to_string(vmax);
  return bar;
}

std::vector<uint8_t> mismatchClasses(const Image& reference, const Image& test) {
  std::vector<uint8_t> classes = geometricMismatch(reference, test);
  const int ar = reference.channelIndex("A"), at = test.channelIndex("A");
  for (int y = 0; y < reference.height; ++y)
    for (int x = 0; x < reference.width; ++x) {
      uint8_t& c = classes[size_t(y) * reference.width + x];
      if (!c) continue;
      const bool r = ar < 0 || reference.at(x, y, ar) >= 0.5f;
      const bool t = at < 0 || test.at(x, y, at) >= 0.5f;
      c = r == t ? 3 : r ? 1 : 2;
    }
  return classes;
}

}  // namespace relief
