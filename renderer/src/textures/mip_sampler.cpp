#include "textures/mip_sampler.h"

#include <OpenImageIO/imagecache.h>
#include <OpenImageIO/texture.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>
#include <type_traits>

#include "core/hash.h"
#include "core/sampler.h"
#include "core/stop.h"

namespace relief {

MipSampler::MipSampler(std::vector<Level> levels, int channels, Storage storage)
    : levels_(std::move(levels)), channels_(channels), storage_(storage) {}

size_t MipSampler::bytes() const {
  size_t total = 0;
  for (const Level& l : levels_)
    total += (l.texels.size() + l.slopes.size()) * sizeof(float) +
             l.texels16.size() * sizeof(uint16_t) + l.texels8.size();
  return total;
}

namespace {

// The stochastic level choice's salt, so that two textures of one size looked up with one
// footprint choose independently: from the texels (a level of at most 64×64, cheap to hash),
// the size and the channels — not from the path, which for a baked map is in the user's cache
// folder and would make the image depend on where that folder is.
uint32_t contentSalt(const std::vector<MipSampler::Level>& levels, int firstChannel) {
  size_t pick = 0;
  while (pick + 1 < levels.size() && size_t(levels[pick].width) * levels[pick].height > 64 * 64)
    ++pick;
  const MipSampler::Level& level = levels[pick];
  const int header[3] = {levels[0].width, levels[0].height, firstChannel};
  uint64_t h = fnv1a64Bytes(header, sizeof header);
  h = fnv1a64Bytes(level.texels.data(), level.texels.size() * sizeof(float), h);
  h = fnv1a64Bytes(level.texels16.data(), level.texels16.size() * sizeof(uint16_t), h);
  h = fnv1a64Bytes(level.texels8.data(), level.texels8.size(), h);
  return uint32_t(h ^ (h >> 32));
}

}  // namespace

std::shared_ptr<MipSampler> MipSampler::fromTextureSystem(void* textureSystem, void* handle,
                                                          void* perThread, const std::string& path,
                                                          int firstChannel, int channels) {
  auto* ts = static_cast<OIIO::TextureSystem*>(textureSystem);
  auto* h = static_cast<OIIO::TextureSystem::TextureHandle*>(handle);
  auto* pt = static_cast<OIIO::TextureSystem::Perthread*>(perThread);
  if (!ts || !h || channels < 1 || channels > 4) return nullptr;
  // Every MIP level as the TextureSystem holds it (automip builds them for plain files), its
  // size from the image cache, up to the first level it does not have.
  OIIO::ImageCache* cache = ts->imagecache();
  const OIIO::ustring name(path);
  std::vector<Level> levels;
  OIIO::TextureOpt opt;
  Storage storage = Storage::Float;
  for (int m = 0;; ++m) {
    throwIfStopRequested("reading a texture's MIP levels");
    OIIO::ImageSpec spec;
    if (!cache->get_imagespec(name, spec, 0, m)) break;
    if (m == 0)
      storage = spec.format == OIIO::TypeDesc::UINT8    ? Storage::UInt8
                : spec.format == OIIO::TypeDesc::UINT16 ? Storage::UInt16
                                                        : Storage::Float;
    Level level;
    level.width = spec.width;
    level.height = spec.height;
    const size_t count = size_t(spec.width) * size_t(spec.height) * size_t(channels);
    void* data = nullptr;
    OIIO::TypeDesc type = OIIO::TypeDesc::FLOAT;
    switch (storage) {
      case Storage::UInt8:
        level.texels8.resize(count);
        data = level.texels8.data(), type = OIIO::TypeDesc::UINT8;
        break;
      case Storage::UInt16:
        level.texels16.resize(count);
        data = level.texels16.data(), type = OIIO::TypeDesc::UINT16;
        break;
      case Storage::Float:
        level.texels.resize(count);
        data = level.texels.data();
        break;
    }
    if (!ts->get_texels(h, pt, opt, m, 0, spec.width, 0, spec.height, 0, 1, firstChannel,
                        firstChannel + channels, type, data))
      return nullptr;
    levels.push_back(std::move(level));
    if (spec.width == 1 && spec.height == 1) break;
  }
  if (levels.empty()) return nullptr;
  const uint32_t salt = contentSalt(levels, firstChannel);
  auto sampler = std::make_shared<MipSampler>(std::move(levels), channels, storage);
  sampler->setSalt(salt);
  return sampler;
}

namespace {

// Index i wrapped into [0, n); false when it falls outside a black border.
[[gnu::always_inline]] inline bool wrapIndex(int i, int n, MipSampler::Wrap wrap, int* out) {
  if (i >= 0 && i < n) {
    *out = i;
    return true;
  }
  switch (wrap) {
    case MipSampler::Wrap::Periodic:
      *out = ((i % n) + n) % n;
      return true;
    case MipSampler::Wrap::Clamp:
      *out = i < 0 ? 0 : n - 1;
      return true;
    case MipSampler::Wrap::Mirror: {
      int k = ((i % (2 * n)) + 2 * n) % (2 * n);
      *out = k < n ? k : 2 * n - 1 - k;
      return true;
    }
    case MipSampler::Wrap::Black:
    default:
      return false;
  }
}

// Uniform cubic B-spline weights at fraction f of the interval [x1, x2], and their derivatives.
[[gnu::always_inline]] inline void bsplineWeights(float f, float w[4], float dw[4]) {
  const float g = 1.0f - f, f2 = f * f, f3 = f2 * f;
  w[0] = g * g * g / 6.0f;
  w[1] = (3.0f * f3 - 6.0f * f2 + 4.0f) / 6.0f;
  w[2] = (-3.0f * f3 + 3.0f * f2 + 3.0f * f + 1.0f) / 6.0f;
  w[3] = f3 / 6.0f;
  dw[0] = -0.5f * g * g;
  dw[1] = 1.5f * f2 - 2.0f * f;
  dw[2] = -1.5f * f2 + f + 0.5f;
  dw[3] = 0.5f * f2;
}

// A number in [0, 1) from the lookup's footprint and the sampler's salt: deterministic (the
// same lookup, the same choice, whatever the thread or run) and uncorrelated between pixels,
// between a pixel's samples (their ray differentials differ) and between textures (the
// salt), but the same for the taps of one finite difference, which share a footprint: they
// then differentiate one level, not the difference of two.
float levelChoice(float dsdx, float dtdx, float dsdy, float dtdy, uint32_t salt) {
  uint32_t bits[4];
  const float f[4] = {dsdx, dtdx, dsdy, dtdy};
  std::memcpy(bits, f, sizeof bits);
  uint32_t h = 0x5bd1e995u ^ salt;
  for (uint32_t b : bits) h = hashCombine(h, b);
  return toUnitFloat(h);
}

}  // namespace

void MipSampler::addSlopes(Wrap wrap) {
  if (channels_ != 1) return;
  // At a texel centre the B-spline's weights are (1, 4, 1)/6 across and its derivative's
  // (−1, 0, 1)/2 along: a central difference smoothed across.
  for (Level& level : levels_) {
    throwIfStopRequested("computing a height texture's slopes");
    const int w = level.width, h = level.height;
    level.slopes.assign(size_t(w) * size_t(h) * 2, 0.0f);
    auto at = [&](int x, int y) {
      int ix, iy;
      if (!wrapIndex(x, w, wrap, &ix) || !wrapIndex(y, h, wrap, &iy)) return 0.0f;
      return level.value(size_t(iy) * size_t(w) + size_t(ix));
    };
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        float ds = 0, dt = 0;
        const float across[3] = {1.0f / 6, 4.0f / 6, 1.0f / 6};
        for (int k = -1; k <= 1; ++k) {
          ds += across[k + 1] * 0.5f * (at(x + 1, y + k) - at(x - 1, y + k));
          dt += across[k + 1] * 0.5f * (at(x + k, y + 1) - at(x + k, y - 1));
        }
        float* out = level.slopes.data() + (size_t(y) * size_t(w) + size_t(x)) * 2;
        out[0] = ds * float(w);  // per texel → per unit s
        out[1] = dt * float(h);
      }
  }
}

namespace {

// The taps of one probe on one level, NC channels: values (and derivatives in texel units
// when D) accumulated in registers, added to the caller's sums once.
// Texel storage: the value of a stored T in [0, 1] (integers) or as stored (floats).
template <class T>
[[gnu::always_inline]] inline float unit(T v) {
  if constexpr (std::is_same_v<T, uint8_t>) return float(v) * (1.0f / 255.0f);
  if constexpr (std::is_same_v<T, uint16_t>) return float(v) * (1.0f / 65535.0f);
  return v;
}

template <class T>
const T* texelsOf(const MipSampler::Level& level) {
  if constexpr (std::is_same_v<T, uint8_t>) return level.texels8.data();
  if constexpr (std::is_same_v<T, uint16_t>) return level.texels16.data();
  if constexpr (std::is_same_v<T, float>) return level.texels.data();
}

template <class T, int NC, int TAPS, bool D>
void accumulateTaps(const MipSampler::Level& level, MipSampler::Wrap wrap, float x, float y,
                    float weight, float* out, float* dx, float* dy) {
  const float fx0 = std::floor(x), fy0 = std::floor(y);
  const float fx = x - fx0, fy = y - fy0;
  const int x0 = int(fx0) - (TAPS == 4 ? 1 : 0), y0 = int(fy0) - (TAPS == 4 ? 1 : 0);
  float wx[4], wy[4], dwx[4], dwy[4];
  if constexpr (TAPS == 4) {
    bsplineWeights(fx, wx, dwx);
    bsplineWeights(fy, wy, dwy);
  } else {
    wx[0] = 1.0f - fx, wx[1] = fx, dwx[0] = -1.0f, dwx[1] = 1.0f;
    wy[0] = 1.0f - fy, wy[1] = fy, dwy[0] = -1.0f, dwy[1] = 1.0f;
  }
  int ix[4], iy[4];
  bool okx[4], oky[4];
  for (int k = 0; k < TAPS; ++k) {
    okx[k] = wrapIndex(x0 + k, level.width, wrap, &ix[k]);
    oky[k] = wrapIndex(y0 + k, level.height, wrap, &iy[k]);
  }
  float acc[NC] = {}, accX[NC] = {}, accY[NC] = {};
  const T* texels = texelsOf<T>(level);
  for (int j = 0; j < TAPS; ++j) {
    if (!oky[j]) continue;
    const T* row = texels + size_t(iy[j]) * size_t(level.width) * NC;
    float rowAcc[NC] = {}, rowDx[NC] = {};
    for (int i = 0; i < TAPS; ++i) {
      if (!okx[i]) continue;
      const T* texel = row + size_t(ix[i]) * NC;
      for (int c = 0; c < NC; ++c) {
        const float v = unit(texel[c]);
        rowAcc[c] += wx[i] * v;
        if constexpr (D) rowDx[c] += dwx[i] * v;
      }
    }
    for (int c = 0; c < NC; ++c) {
      acc[c] += wy[j] * rowAcc[c];
      if constexpr (D) {
        accX[c] += wy[j] * rowDx[c];
        accY[c] += dwy[j] * rowAcc[c];
      }
    }
  }
  for (int c = 0; c < NC; ++c) {
    out[c] += weight * acc[c];
    if constexpr (D) {
      dx[c] += weight * accX[c];
      dy[c] += weight * accY[c];
    }
  }
}

// Bilinear value and slopes of a one-channel level at once (heights with slopes, minified):
// the four texels' indices and weights are found once for both.
template <class T>
void accumulateValueAndSlopes(const MipSampler::Level& level, MipSampler::Wrap wrap, float x,
                              float y, float weight, float* out, float* ds, float* dt) {
  const float fx0 = std::floor(x), fy0 = std::floor(y);
  const float fx = x - fx0, fy = y - fy0;
  const int x0 = int(fx0), y0 = int(fy0);
  const float wx[2] = {1.0f - fx, fx}, wy[2] = {1.0f - fy, fy};
  int ix[2];
  bool okx[2];
  for (int i = 0; i < 2; ++i) okx[i] = wrapIndex(x0 + i, level.width, wrap, &ix[i]);
  const T* texels = texelsOf<T>(level);
  float v = 0.0f, a = 0.0f, b = 0.0f;
  for (int j = 0; j < 2; ++j) {
    int iy;
    if (!wrapIndex(y0 + j, level.height, wrap, &iy)) continue;
    const size_t row = size_t(iy) * size_t(level.width);
    for (int i = 0; i < 2; ++i) {
      if (!okx[i]) continue;
      const size_t k = row + size_t(ix[i]);
      const float w = wx[i] * wy[j];
      const float* slope = level.slopes.data() + k * 2;
      v += w * unit(texels[k]);
      a += w * slope[0];
      b += w * slope[1];
    }
  }
  *out += weight * v;
  *ds += weight * a;
  *dt += weight * b;
}

template <class T, int NC>
void accumulateChannels(const MipSampler::Level& level, MipSampler::Wrap wrap, bool bicubic,
                        float x, float y, float weight, float* out, float* dx, float* dy) {
  if (bicubic)
    dx ? accumulateTaps<T, NC, 4, true>(level, wrap, x, y, weight, out, dx, dy)
       : accumulateTaps<T, NC, 4, false>(level, wrap, x, y, weight, out, dx, dy);
  else
    dx ? accumulateTaps<T, NC, 2, true>(level, wrap, x, y, weight, out, dx, dy)
       : accumulateTaps<T, NC, 2, false>(level, wrap, x, y, weight, out, dx, dy);
}

template <class T>
void accumulateStored(int channels, const MipSampler::Level& level, MipSampler::Wrap wrap,
                      bool bicubic, float x, float y, float weight, float* out, float* dx,
                      float* dy) {
  switch (channels) {
    case 1:
      return accumulateChannels<T, 1>(level, wrap, bicubic, x, y, weight, out, dx, dy);
    case 2:
      return accumulateChannels<T, 2>(level, wrap, bicubic, x, y, weight, out, dx, dy);
    case 3:
      return accumulateChannels<T, 3>(level, wrap, bicubic, x, y, weight, out, dx, dy);
    default:
      return accumulateChannels<T, 4>(level, wrap, bicubic, x, y, weight, out, dx, dy);
  }
}

// The footprint ellipse (the pixel-to-pixel derivatives span its diameters): axis lengths
// from the eigenvalues of Σ = dx dxᵀ + dy dyᵀ, the major axis along the larger one's vector.
// The minor axis as |det J| / major (det Σ = det J²): no cancellation for thin ellipses.
struct Footprint {
  float a, b, c, large;  // Σ = [a b; b c], its larger eigenvalue
  float major, minor, aspect;
};

Footprint footprintEllipse(float dsdx, float dtdx, float dsdy, float dtdy, int maxAnisotropy) {
  Footprint f;
  f.a = dsdx * dsdx + dsdy * dsdy;
  f.b = dsdx * dtdx + dsdy * dtdy;
  f.c = dtdx * dtdx + dtdy * dtdy;
  const float root = std::sqrt((f.a - f.c) * (f.a - f.c) + 4.0f * f.b * f.b);
  f.large = 0.5f * (f.a + f.c + root);
  constexpr float kTiny = 1e-8f;  // a point lookup is a tiny, round footprint
  f.major = std::max(std::sqrt(f.large), kTiny);
  f.minor = std::max(std::fabs(dsdx * dtdy - dsdy * dtdx) / f.major, kTiny);
  f.major = std::min(f.major, 1000.0f);
  f.minor = std::min(f.minor, f.major);

  // At most maxAniso times longer than wide: beyond that the filter widens.
  const float maxAniso = float(std::max(1, maxAnisotropy));
  f.aspect = f.major / f.minor;
  if (f.aspect > maxAniso) {
    // Between widening the minor axis (blur) and shortening the major one (aliasing): the
    // major axis halfway, as OIIO's default ("conservative") filter does.
    f.major = 0.5f * (f.major + f.minor * maxAniso);
    f.minor = f.major / maxAniso;
    f.aspect = maxAniso;
  }
  return f;
}

// Levels: the first whose texels are at least as wide as the minor axis, blended with the
// one above it by how far the width is from one texel (linear in width, as OIIO). Magnified
// footprints need fewer probes: `f->aspect` shrinks to what level 0 can resolve.
void chooseLevels(const std::vector<MipSampler::Level>& levels, int maxAnisotropy, Footprint* f,
                  int lv[2], float lw[2]) {
  const float maxAniso = float(std::max(1, maxAnisotropy));
  const float major = f->major, minor = f->minor;
  const int count = int(levels.size());
  lv[0] = lv[1] = count - 1;
  lw[0] = 1.0f;
  lw[1] = 0.0f;
  for (int m = 0; m < count; ++m) {
    const float texels = minor * float(std::min(levels[size_t(m)].width, levels[size_t(m)].height));
    if (texels <= 1.0f) {
      if (m == 0) {
        lv[0] = lv[1] = 0;
        // Magnified: probes closer than half a texel of level 0 are wasted.
        const float r = float(std::max(levels[0].width, levels[0].height));
        if (minor * r < 0.5f) f->aspect = std::clamp(major * r * 2.0f, 1.0f, maxAniso);
      } else {
        lv[0] = m - 1;
        lv[1] = m;
        const float blend = std::clamp(2.0f * texels - 1.0f, 0.0f, 1.0f);
        lw[0] = 1.0f - blend;
        lw[1] = blend;
      }
      break;
    }
  }
}

// Probes along the major axis, up to ±(major − minor), Gaussian-weighted when three or more.
struct Probes {
  int n = 1;
  float pos[32], weight[32];
  float stepS = 0.0f, stepT = 0.0f;  // from the centre to the last probe, in (s, t)
};

void probesAlongMajorAxis(const Footprint& f, Probes* p) {
  const float major = f.major, minor = f.minor, aspect = f.aspect;
  const float a = f.a, b = f.b, c = f.c, large = f.large;
  const int probes = std::max(1, int(2.0f * aspect - 1.0f));
  const float reach = major - minor;
  float* pos = p->pos;
  float* weight = p->weight;
  const int n = std::min(probes, 32);
  p->n = n;
  if (n == 1) {
    pos[0] = 0.0f, weight[0] = 1.0f;
  } else if (n == 2) {
    pos[0] = -0.5f, pos[1] = 0.5f, weight[0] = weight[1] = 0.5f;
  } else {
    const float scale = major / (2.0f * reach);
    float sum = 0.0f;
    for (int i = 0; i < n; ++i) {
      pos[i] = 2.0f * (float(i) + 0.5f) / float(n) - 1.0f;
      const float x = pos[i] * scale;
      weight[i] = std::exp(-2.0f * x * x);
      sum += weight[i];
    }
    for (int i = 0; i < n; ++i) weight[i] /= sum;
  }
  // The major axis: the larger eigenvalue's vector (only needed with several probes).
  p->stepS = p->stepT = 0.0f;
  if (n > 1) {
    float ex = a >= c ? large - c : b, ey = a >= c ? b : large - a;
    const float elen = std::sqrt(ex * ex + ey * ey);
    if (elen > 0)
      ex /= elen, ey /= elen;
    else
      ex = 1, ey = 0;
    p->stepS = ex * reach;
    p->stepT = ey * reach;
  }
}

}  // namespace

void MipSampler::accumulate(const Level& level, const Options& opt, bool bicubic, float x, float y,
                            float weight, float* out, float* dx, float* dy) const {
  switch (storage_) {
    case Storage::UInt8:
      return accumulateStored<uint8_t>(channels_, level, opt.wrap, bicubic, x, y, weight, out, dx,
                                       dy);
    case Storage::UInt16:
      return accumulateStored<uint16_t>(channels_, level, opt.wrap, bicubic, x, y, weight, out, dx,
                                        dy);
    case Storage::Float:
      return accumulateStored<float>(channels_, level, opt.wrap, bicubic, x, y, weight, out, dx,
                                     dy);
  }
}

void MipSampler::accumulateWithSlopes(const Level& level, const Options& opt, float x, float y,
                                      float weight, float* out, float* ds, float* dt) const {
  switch (storage_) {
    case Storage::UInt8:
      return accumulateValueAndSlopes<uint8_t>(level, opt.wrap, x, y, weight, out, ds, dt);
    case Storage::UInt16:
      return accumulateValueAndSlopes<uint16_t>(level, opt.wrap, x, y, weight, out, ds, dt);
    case Storage::Float:
      return accumulateValueAndSlopes<float>(level, opt.wrap, x, y, weight, out, ds, dt);
  }
}

void MipSampler::lookup(const Options& opt, float s, float t, float dsdx, float dtdx, float dsdy,
                        float dtdy, float* out, float* ds, float* dt) const {
  const int nc = channels_;
  for (int c = 0; c < nc; ++c) out[c] = 0.0f;
  if (ds)
    for (int c = 0; c < nc; ++c) ds[c] = 0.0f;
  if (dt)
    for (int c = 0; c < nc; ++c) dt[c] = 0.0f;
  // Coordinates far outside the image (or not finite) cannot index texels: 0, as outside a
  // black border.
  if (!(std::fabs(s) < 1e6f) || !(std::fabs(t) < 1e6f)) return;
  float dx[4] = {0, 0, 0, 0}, dy[4] = {0, 0, 0, 0};
  const bool derivatives = ds || dt;
  // Periodic: into [0, 1) once, so that texel indices rarely need wrapping (a division).
  if (opt.wrap == Wrap::Periodic && std::isfinite(s) && std::isfinite(t)) {
    s -= std::floor(s);
    t -= std::floor(t);
  }
  if (!std::isfinite(dsdx) || !std::isfinite(dtdx) || !std::isfinite(dsdy) || !std::isfinite(dtdy))
    dsdx = dtdx = dsdy = dtdy = 0.0f;
  // When to magnify with the B-spline: OIIO's "natural resolution" of the bare derivatives.
  // (Whole texels, halved in integers, as OIIO compares them.)
  const int64_t naturalS =
      int64_t(1.0f / std::max(std::max(std::fabs(dsdx), std::fabs(dsdy)), 1e-8f));
  const int64_t naturalT =
      int64_t(1.0f / std::max(std::max(std::fabs(dtdx), std::fabs(dtdy)), 1e-8f));

  Footprint footprint = footprintEllipse(dsdx, dtdx, dsdy, dtdy, opt.maxAniso);
  int lv[2];
  float lw[2];
  chooseLevels(levels_, opt.maxAniso, &footprint, lv, lw);
  Probes probes;
  probesAlongMajorAxis(footprint, &probes);
  const int n = probes.n;
  const float* pos = probes.pos;
  const float* weight = probes.weight;
  const float stepS = probes.stepS, stepT = probes.stepT;

  if (opt.stochasticLevels && lw[0] > 0.0f && lw[1] > 0.0f) {
    // One of the two levels, with the probability of its weight (the filter's expectation).
    if (levelChoice(dsdx, dtdx, dsdy, dtdy, salt_) < lw[1]) {
      lw[0] = 0.0f, lw[1] = 1.0f;
    } else {
      lw[0] = 1.0f, lw[1] = 0.0f;
    }
  }
  for (int k = 0; k < 2; ++k) {
    if (lw[k] <= 0.0f) continue;
    const Level& level = levels_[size_t(lv[k])];
    const bool bicubic = opt.interp == Interp::SmartBicubic &&
                         (lv[k] == 0 || level.width < naturalS / 2 || level.height < naturalT / 2);
    // Derivatives from the stored slopes where the level is interpolated bilinearly.
    const bool slopes = derivatives && !bicubic && !level.slopes.empty();
    float ldx[4] = {0, 0, 0, 0}, ldy[4] = {0, 0, 0, 0};
    for (int i = 0; i < n; ++i) {
      const float ps = s + pos[i] * stepS, pt = t + pos[i] * stepT;
      const float x = ps * float(level.width) - 0.5f, y = pt * float(level.height) - 0.5f;
      if (slopes)
        accumulateWithSlopes(level, opt, x, y, lw[k] * weight[i], out, &dx[0], &dy[0]);
      else
        accumulate(level, opt, bicubic, x, y, lw[k] * weight[i], out, derivatives ? ldx : nullptr,
                   derivatives ? ldy : nullptr);
    }
    if (derivatives)
      for (int ch = 0; ch < nc; ++ch) {  // texel coordinates per unit s, t on this level
        dx[ch] += ldx[ch] * float(level.width);
        dy[ch] += ldy[ch] * float(level.height);
      }
  }
  if (ds)
    for (int ch = 0; ch < nc; ++ch) ds[ch] = dx[ch];
  if (dt)
    for (int ch = 0; ch < nc; ++ch) dt[ch] = dy[ch];
}

}  // namespace relief
