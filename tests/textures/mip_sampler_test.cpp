// The in-memory fast path for image lookups (textures/mip_sampler.h) against the
// OpenImageIO TextureSystem it stands in for, on the same files and lookups: point lookups
// in every wrap mode, magnified B-spline values and derivatives, minified isotropic and
// anisotropic footprints — the same values to float round-off (the filter follows OIIO's
// step by step; measured differences are ~1e-7 of a [0, 1] image).
#include "textures/mip_sampler.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <tuple>
#include <vector>

#include "core/stop.h"
#include "support/bsdf_harness.h"
#include "test_images.h"
#include "textures/textures.h"

namespace relief {
namespace {

using test::Pcg32;
using test::scratchPath;
using test::writeImage;

// A file of smooth structure plus texel noise, `channels` channels, values in [0, 1].
std::string noiseImage(const std::string& name, int width, int height, int channels) {
  Pcg32 rng(7);
  std::vector<float> data(size_t(width) * height * channels);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x)
      for (int c = 0; c < channels; ++c)
        data[(size_t(y) * width + x) * channels + c] =
            0.5f + 0.3f * std::sin(0.4f * x + 1.3f * c) * std::cos(0.3f * y) +
            0.2f * (rng.nextFloat() - 0.5f);
  const std::string path = scratchPath(name);
  writeImage(path, width, height, channels, data, OIIO::TypeDesc::FLOAT);
  return path;
}

struct Pair {
  ImageLookup oiio, fast;
};

Pair openBoth(const std::string& path, int channels, int wrap, int interp) {
  Pair p;
  p.oiio = ImageLookup::open(path, "test");
  p.oiio.nchannels = channels;
  p.oiio.wrap = wrap;
  p.oiio.interpMode = interp;
  p.fast = p.oiio;
  p.fast.stochasticLevels = false;  // the TextureSystem's blend of two levels
  p.fast.enableFastPath();
  EXPECT_TRUE(p.fast.fastPath);
  EXPECT_FALSE(p.oiio.fastPath);
  return p;
}

constexpr int kBlack = 1, kClamp = 2, kPeriodic = 3, kMirror = 4;
constexpr int kBilinear = 1, kSmartBicubic = 3;

TEST(MipSampler, LevelsAreTheTextureSystemsOwn) {
  const std::string path = noiseImage("levels.exr", 37, 23, 1);
  ImageLookup l = ImageLookup::open(path, "test");
  l.nchannels = 1;
  l.enableFastPath();
  float v;
  l.lookup(vec2(0.5f), vec2(0.0f), vec2(0.0f), &v);  // builds the pyramid
  const MipSampler* m = l.fastPath->sampler.get();
  ASSERT_NE(m, nullptr);
  int w, h, c;
  const std::vector<float> file = test::readImage(path, &w, &h, &c);
  ASSERT_EQ(m->level(0).width, 37);
  ASSERT_EQ(m->level(0).height, 23);
  for (size_t i = 0; i < file.size(); ++i) ASSERT_EQ(m->level(0).texels[i], file[i]);
  // Down to 1×1, each level at most half the one above.
  EXPECT_EQ(m->level(m->levels() - 1).width, 1);
  EXPECT_EQ(m->level(m->levels() - 1).height, 1);
  EXPECT_EQ(m->bytes(), [&] {
    size_t b = 0;
    for (int i = 0; i < m->levels(); ++i)
      b += size_t(m->level(i).width) * m->level(i).height * sizeof(float);
    return b;
  }());
}

// Zero footprint: both interpolate level 0 at the same point.
TEST(MipSampler, PointLookupsMatchTheTextureSystem) {
  for (int channels : {1, 3}) {
    const std::string path =
        noiseImage("point" + std::to_string(channels) + ".exr", 37, 23, channels);
    for (int wrap : {kPeriodic, kClamp, kBlack, kMirror}) {
      const Pair p = openBoth(path, channels, wrap, kBilinear);
      Pcg32 rng(3);
      double worst = 0;
      for (int i = 0; i < 2000; ++i) {
        const vec2 uv = 3.0f * rng.next2() - 1.0f;  // inside and outside [0, 1]
        float a[4] = {0}, b[4] = {0};
        p.oiio.lookup(uv, vec2(0.0f), vec2(0.0f), a);
        p.fast.lookup(uv, vec2(0.0f), vec2(0.0f), b);
        for (int c = 0; c < channels; ++c) worst = std::max(worst, double(std::fabs(a[c] - b[c])));
      }
      // Periodic lookups wrap s, t into [0, 1) first: a few ulps of s·width.
      EXPECT_LT(worst, 1e-5) << "wrap " << wrap << ", " << channels << " channels";
    }
  }
}

// Magnified (footprint under a texel): OIIO's smart bicubic is the same uniform B-spline on
// level 0, derivatives included.
TEST(MipSampler, MagnifiedBicubicMatchesTheTextureSystem) {
  const std::string path = noiseImage("bicubic.exr", 64, 48, 1);
  const Pair p = openBoth(path, 1, kPeriodic, kSmartBicubic);
  Pcg32 rng(5);
  double worstValue = 0, worstSlope = 0, largestSlope = 0;
  for (int i = 0; i < 2000; ++i) {
    const vec2 uv = rng.next2();
    const vec2 dx(0.3f / 64, 0.0f), dy(0.0f, 0.3f / 48);
    float a, ada, adb, b, bda, bdb;
    p.oiio.lookup(uv, dx, dy, &a, &ada, &adb);
    p.fast.lookup(uv, dx, dy, &b, &bda, &bdb);
    worstValue = std::max(worstValue, double(std::fabs(a - b)));
    worstSlope = std::max(worstSlope, double(std::max(std::fabs(ada - bda), std::fabs(adb - bdb))));
    largestSlope = std::max(largestSlope, double(std::max(std::fabs(ada), std::fabs(adb))));
  }
  // Measured: 2.4e-7 and 8.6e-6 of a largest slope of 12 (float round-off).
  EXPECT_LT(worstValue, 1e-6);
  EXPECT_LT(worstSlope, 1e-5 * largestSlope);
}

// The derivative a lookup returns is the derivative of its own value (bicubic, magnified).
TEST(MipSampler, DerivativesAreThoseOfTheFilteredValue) {
  const std::string path = noiseImage("slopes.exr", 64, 48, 1);
  const Pair p = openBoth(path, 1, kPeriodic, kSmartBicubic);
  Pcg32 rng(9);
  const vec2 dx(0.2f / 64, 0.0f), dy(0.0f, 0.2f / 48);
  const float e = 1e-3f / 64;
  double worst = 0, largest = 0;
  for (int i = 0; i < 500; ++i) {
    const vec2 uv = rng.next2();
    float h, du, dv, hp, hm;
    p.fast.lookup(uv, dx, dy, &h, &du, &dv);
    p.fast.lookup(uv + vec2(e, 0), dx, dy, &hp);
    p.fast.lookup(uv - vec2(e, 0), dx, dy, &hm);
    const double fd = (double(hp) - double(hm)) / (2.0 * e);
    worst = std::max(worst, std::fabs(fd - du));
    largest = std::max(largest, std::fabs(fd));
  }
  EXPECT_LT(worst, 2e-2 * largest);
}

// Minified, isotropic and anisotropic footprints (up to 12:1, past relief's anisotropy cap of 8):
// the same MIP levels, probes and weights.
TEST(MipSampler, MinifiedLookupsAgreeWithTheTextureSystemWithinFiltering) {
  const std::string path = noiseImage("minified.exr", 256, 256, 1);
  for (int interp : {kBilinear, kSmartBicubic}) {
    const Pair p = openBoth(path, 1, kPeriodic, interp);
    Pcg32 rng(11);
    double sumDiff = 0, sumSq = 0, worst = 0;
    const int n = 4000;
    for (int i = 0; i < n; ++i) {
      const vec2 uv = rng.next2();
      const float texels = std::exp2(1.0f + 5.0f * rng.nextFloat());          // 2..64 texels wide
      const float aspect = 1.0f + 11.0f * rng.nextFloat() * rng.nextFloat();  // past the cap
      const float angle = 2.0f * kPi * rng.nextFloat();
      const vec2 major = texels * aspect / 256.0f * vec2(std::cos(angle), std::sin(angle));
      const vec2 minor = texels / 256.0f * vec2(-std::sin(angle), std::cos(angle));
      float a, b;
      p.oiio.lookup(uv, major, minor, &a);
      p.fast.lookup(uv, major, minor, &b);
      sumDiff += b - a;
      sumSq += (b - a) * (b - a);
      worst = std::max(worst, double(std::fabs(b - a)));
    }
    // Texel values span ~0.8. Measured: RMS difference 1.3e-7, float round-off (the same
    // probes, weights and levels; OIIO's exp is an approximation).
    EXPECT_LT(std::fabs(sumDiff / n), 1e-6) << "interp " << interp;
    EXPECT_LT(std::sqrt(sumSq / n), 1e-6) << "interp " << interp;
    EXPECT_LT(worst, 1e-5) << "interp " << interp;
  }
}

// 8- and 16-bit files are held as integers, as the TextureSystem holds them (half and a
// quarter of the floats' memory), and filter to the same values.
TEST(MipSampler, IntegerFilesKeepTheirPrecision) {
  Pcg32 rng(13);
  const int w = 64, h = 40, channels = 3;
  std::vector<float> data(size_t(w) * h * channels);
  for (float& v : data) v = rng.nextFloat();
  for (const auto& [type, storage, bytes] :
       {std::tuple{OIIO::TypeDesc(OIIO::TypeDesc::UINT8), MipSampler::Storage::UInt8, size_t(1)},
        std::tuple{OIIO::TypeDesc(OIIO::TypeDesc::UINT16), MipSampler::Storage::UInt16,
                   size_t(2)}}) {
    const std::string path = scratchPath(std::string("integer") + type.c_str() + ".tif");
    writeImage(path, w, h, channels, data, type);
    const Pair p = openBoth(path, channels, kPeriodic, kBilinear);
    double worst = 0;
    for (int i = 0; i < 3000; ++i) {
      const vec2 uv = rng.next2();
      const float texels = i % 3 == 0 ? 0.0f : std::exp2(4.0f * rng.nextFloat());
      const vec2 dx(texels / w, 0.3f * texels / h), dy(-0.2f * texels / w, texels / h);
      float a[3], b[3];
      p.oiio.lookup(uv, dx, dy, a);
      p.fast.lookup(uv, dx, dy, b);
      for (int c = 0; c < channels; ++c) worst = std::max(worst, double(std::fabs(a[c] - b[c])));
    }
    EXPECT_LT(worst, 1e-5) << type.c_str();
    const MipSampler* m = p.fast.fastPath->sampler.get();
    ASSERT_NE(m, nullptr);
    EXPECT_EQ(m->storage(), storage);
    size_t texels = 0;
    for (int l = 0; l < m->levels(); ++l) texels += size_t(m->level(l).width) * m->level(l).height;
    EXPECT_EQ(m->bytes(), texels * channels * bytes) << type.c_str();
  }
}

// A footprint wider than the image returns the top level: the image mean, as OIIO's.
TEST(MipSampler, AWholeImageFootprintIsTheMean) {
  const std::string path = noiseImage("mean.exr", 64, 64, 1);
  const Pair p = openBoth(path, 1, kPeriodic, kBilinear);
  int w, h, c;
  const std::vector<float> file = test::readImage(path, &w, &h, &c);
  double mean = 0;
  for (float v : file) mean += v;
  mean /= double(file.size());
  float a, b;
  p.oiio.lookup(vec2(0.3f, 0.6f), vec2(4.0f, 0.0f), vec2(0.0f, 4.0f), &a);
  p.fast.lookup(vec2(0.3f, 0.6f), vec2(4.0f, 0.0f), vec2(0.0f, 4.0f), &b);
  EXPECT_NEAR(b, mean, 1e-4);
  EXPECT_NEAR(b, a, 1e-4);
}

// Between two levels, one chosen with the probability of its weight. On one bright texel the
// finer level is brighter than the coarser one at that texel, so every lookup there returns
// one of two values; the coarser one is chosen with its blend weight (binomial, 4 standard
// errors), the mean is the blend of both, and the same lookup always makes the same choice.
// The choice is a hash of the footprint, so the steps of one march share it.
TEST(MipSampler, StochasticLevelsChooseEachLevelByItsWeight) {
  const int size = 64;
  std::vector<float> data(size_t(size) * size, 0.0f);
  data[size_t(32) * size + 32] = 1.0f;
  const std::string path = scratchPath("impulse.exr");
  writeImage(path, size, size, 1, data, OIIO::TypeDesc::FLOAT);
  const Pair p = openBoth(path, 1, kPeriodic, kBilinear);
  ImageLookup stochastic = p.fast;
  stochastic.stochasticLevels = true;
  // 2.7 texels wide: level 2 (16 texels across: 0.675 texel) blended with level 1 by
  // 2 x 0.675 - 1 = 0.35.
  const vec2 uv(32.5f / size, 32.5f / size), dx(2.7f / size, 0.0f), dy(0.0f, 2.7f / size);
  const double coarseWeight = 2.0 * 0.675 - 1.0;
  float blend;
  p.fast.lookup(uv, dx, dy, &blend);
  const int n = 20000;
  int coarse = 0;
  double sum = 0, fine = -1, low = -1;
  for (int i = 0; i < n; ++i) {
    // The choice follows the footprint: up to 200 and 100 ulps wider (the same texels and
    // weights to 1e-4), another choice.
    vec2 fx = dx, fy = dy;
    for (int k = 0; k < i % 200; ++k) fx.x = std::nextafter(fx.x, 1.0f);
    for (int k = 0; k < i / 200; ++k) fy.y = std::nextafter(fy.y, 1.0f);
    float v, again;
    stochastic.lookup(uv, fx, fy, &v);
    stochastic.lookup(uv, fx, fy, &again);
    ASSERT_EQ(v, again) << "deterministic";
    sum += v;
    if (v < blend) {
      ++coarse;
      low = v;
    } else {
      fine = v;
    }
  }
  ASSERT_GT(low, 0.0);
  ASSERT_GT(fine, low * 2) << "the levels differ at the bright texel";
  const double se = std::sqrt(coarseWeight * (1 - coarseWeight) / n);
  EXPECT_NEAR(double(coarse) / n, coarseWeight, 4 * se);
  EXPECT_NEAR(sum / n, blend, 4 * se * (fine - low) + 1e-4);
}

// Off: every lookup stays with the TextureSystem.
TEST(MipSampler, CanBeTurnedOff) {
  const std::string path = noiseImage("off.exr", 16, 16, 1);
  setImageFastPath(false);
  ImageLookup l = ImageLookup::open(path, "test");
  l.enableFastPath();
  setImageFastPath(true);
  EXPECT_FALSE(l.fastPath);
}

// A stop request (Ctrl-C: core/stop.h) ends the reading of a texture's levels, which for a
// big file takes seconds, at the next level; with the request cleared the same file reads.
TEST(MipSampler, AStopRequestEndsTheLevelRead) {
  const std::string path = noiseImage("stop.exr", 64, 64, 1);
  ImageLookup l = ImageLookup::open(path, "test");
  l.nchannels = 1;
  l.enableFastPath();
  float v = -1;
  requestStop();
  try {
    l.lookup(vec2(0.5f), vec2(0.0f), vec2(0.0f), &v);  // builds the pyramid
    ADD_FAILURE() << "the level read ignored the stop request";
  } catch (const Interrupted& e) {
    EXPECT_STREQ(e.what(), "interrupted while reading a texture's MIP levels");
  }
  clearStopRequest();
  l.lookup(vec2(0.5f), vec2(0.0f), vec2(0.0f), &v);
  ASSERT_NE(l.fastPath->sampler.get(), nullptr) << "a stopped read is tried again";
  EXPECT_GT(v, 0.0f);
}

}  // namespace
}  // namespace relief
