// The fast path for image lookups: a MIP pyramid held in memory as floats and a footprint
// filter over it, where OpenImageIO's TextureSystem spends about a microsecond per call (tile
// cache, per-call options, locks). The levels are OpenImageIO's own, read back from the
// TextureSystem, and the filter follows the TextureSystem's anisotropic lookup step by step
// (OIIO 2.4, texturesys.cpp), so values do not change with the path (derivatives of heights
// do where minified: see addSlopes):
//   * the footprint is an ellipse whose diameters the pixel-to-pixel derivatives span; its
//     axes are the square roots of the eigenvalues of dx dxᵀ + dy dyᵀ;
//   * at most `maxAniso` times longer than wide (beyond, the major axis is taken halfway to
//     maxAniso × minor and the minor axis widened to match: OIIO's conservative filter);
//   * MIP levels: the first level whose shorter side makes the minor axis at most one texel,
//     blended linearly in width with the level above (level 0 alone when magnified); with
//     Options::stochasticLevels one of the two, chosen with the probability of its weight;
//   * max(1, ⌊2·aspect − 1⌋) probes along the major axis out to ±(major − minor), with
//     weights exp(−2x²) when three or more (x the position over the major axis);
//   * each probe bilinear, or with "smart bicubic" the uniform cubic B-spline on level 0 (and
//     on levels coarser than half the footprint's natural resolution);
//   * texel centres at (i + ½)/width; wrap periodic, clamp, black (0 outside) or mirror.
// Derivatives of the filtered value with respect to (s, t) come from the same weights.
// tests/textures/mip_sampler_test.cpp measures the agreement with the TextureSystem.
#pragma once
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace relief {

class MipSampler {
 public:
  enum class Wrap { Black, Clamp, Periodic, Mirror };  // OIIO::TextureOpt::Wrap's order, from 1
  enum class Interp { Bilinear, SmartBicubic };

  // Texels are kept at the file's precision, as the TextureSystem keeps them: 8- and 16-bit
  // files as integers (a quarter and half the memory and cache of floats), others as floats.
  enum class Storage { Float, UInt16, UInt8 };

  struct Level {
    int width = 0, height = 0;
    // Rows top to bottom, `channels` values per texel, in the sampler's storage.
    std::vector<float> texels;
    std::vector<uint16_t> texels16;
    std::vector<uint8_t> texels8;
    float value(size_t i) const {  // as a float in [0, 1] for integer storage
      return !texels.empty()     ? texels[i]
             : !texels16.empty() ? float(texels16[i]) * (1.0f / 65535.0f)
                                 : float(texels8[i]) * (1.0f / 255.0f);
    }
    // One-channel maps built with slopes: ∂/∂s, ∂/∂t of the level's B-spline at each texel
    // centre (two floats per texel), which minified lookups interpolate as they do the values.
    std::vector<float> slopes;
  };

  MipSampler(std::vector<Level> levels, int channels, Storage storage = Storage::Float);

  // Adds `slopes` to every level of a one-channel sampler (wrapping as `wrap` at the borders):
  // derivatives of minified lookups are then the interpolated slopes of each level, smooth
  // across texels, rather than the derivative of bilinear interpolation, which is piecewise
  // constant (a staircase around the slope). Magnified B-spline lookups differentiate the
  // spline itself either way.
  void addSlopes(Wrap wrap);
  bool hasSlopes() const { return !levels_.empty() && !levels_[0].slopes.empty(); }

  // Reads every MIP level of the file behind an OpenImageIO TextureSystem handle, channels
  // [firstChannel, firstChannel + channels). Null when the TextureSystem cannot give them.
  static std::shared_ptr<MipSampler> fromTextureSystem(void* textureSystem, void* handle,
                                                       void* perThread, const std::string& path,
                                                       int firstChannel, int channels);

  struct Options {
    Wrap wrap = Wrap::Periodic;
    Interp interp = Interp::Bilinear;
    int maxAniso = 8;
    // Between two MIP levels, look up one, chosen with the probability of its blend weight
    // (stochastic texture filtering, Pharr et al. 2024), instead of both: half the taps, the
    // same value in expectation. Off: the TextureSystem's blend of both.
    bool stochasticLevels = false;
  };
  // `channels()` filtered values at (s, t) over the footprint (dsdx, dtdx), (dsdy, dtdy); with
  // ds/dt, also their derivatives with respect to s and t. Coordinates in [0, 1] span the image.
  void lookup(const Options& opt, float s, float t, float dsdx, float dtdx, float dsdy, float dtdy,
              float* out, float* ds = nullptr, float* dt = nullptr) const;

  // Decorrelates this sampler's stochastic level choices from other samplers' (fromTextureSystem
  // sets it from a small level's texels, the size and the channels).
  void setSalt(uint32_t salt) { salt_ = salt; }

  int channels() const { return channels_; }
  Storage storage() const { return storage_; }
  int levels() const { return int(levels_.size()); }
  const Level& level(int i) const { return levels_[size_t(i)]; }
  size_t bytes() const;  // every level's texels

 private:
  // Adds weight × (the level's bilinear or bicubic value at texel coordinates x, y) to out,
  // and weight × its derivatives in those coordinates to dx, dy when given.
  void accumulate(const Level& level, const Options& opt, bool bicubic, float x, float y,
                  float weight, float* out, float* dx, float* dy) const;
  // One channel with slopes, bilinear: adds weight × the value to out and weight × the
  // interpolated slopes (∂/∂s, ∂/∂t) to ds, dt, in one pass over the four texels.
  void accumulateWithSlopes(const Level& level, const Options& opt, float x, float y, float weight,
                            float* out, float* ds, float* dt) const;

  std::vector<Level> levels_;
  int channels_;
  Storage storage_;
  uint32_t salt_ = 0;
};

}  // namespace relief
