// Height fields: analytic values, exact gradients against central finite differences of
// eval, the box-filtered sines, noise periodicity and determinism, image heights at texel
// centres, scale handling, descriptions and the errors bad specs raise.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <random>

#include "core/error.h"
#include "textures/test_images.h"
#include "textures/textures.h"

namespace relief {
namespace {

using nlohmann::json;
const vec2 kPoint(0.0f);

std::unique_ptr<HeightField> make(const json& spec, float scale = 1.0f) {
  return makeHeightField(spec, scale, test::scratchDir(), "test.json: relief");
}

// Central difference of eval; the divisor is the step actually taken in float uv.
glm::dvec2 finiteDifference(const HeightField& h, vec2 uv, float step) {
  const vec2 up = uv + vec2(step, 0), um = uv - vec2(step, 0);
  const vec2 vp = uv + vec2(0, step), vm = uv - vec2(0, step);
  const double fu =
      (double(h.eval(up, kPoint, kPoint)) - h.eval(um, kPoint, kPoint)) / (double(up.x) - um.x);
  const double fv =
      (double(h.eval(vp, kPoint, kPoint)) - h.eval(vm, kPoint, kPoint)) / (double(vp.y) - vm.y);
  return {fu, fv};
}

// Compares the analytic gradient with finite differences at random points; `skip` rejects
// points where the field is not smooth. Returns the worst error relative to `slopeScale`.
double worstGradientError(const HeightField& h, float step, double slopeScale,
                          const std::function<bool(vec2)>& skip = nullptr) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> U(0.0f, 1.0f);
  double worst = 0;
  int tested = 0;
  for (int i = 0; i < 4000 && tested < 500; ++i) {
    const vec2 uv(U(rng), U(rng));
    if (skip && skip(uv)) continue;
    vec2 g;
    EXPECT_TRUE(h.gradient(uv, &g));
    const glm::dvec2 fd = finiteDifference(h, uv, step);
    worst = std::max(worst, glm::length(glm::dvec2(g) - fd) / slopeScale);
    ++tested;
  }
  EXPECT_GE(tested, 400);
  return worst;
}

TEST(SinesHeight, ValuesGradientFeatureSizeAndDescription) {
  const auto h = make(json{{"type", "sines"}, {"amplitude", 2.0}, {"frequency", 3.0}}, 0.5f);
  // Peak of sin·sin at u = v = 1/(4k): A·scale.
  EXPECT_NEAR(h->eval(vec2(1.0f / 12), kPoint, kPoint), 1.0f, 1e-6f);
  EXPECT_NEAR(h->eval(vec2(1.0f / 12, 3.0f / 12), kPoint, kPoint), -1.0f, 1e-6f);
  EXPECT_NEAR(h->eval(vec2(0.0f, 0.3f), kPoint, kPoint), 0.0f, 1e-6f);
  const double slope = 1.0 * 2 * M_PI * 3;  // A·scale·2πk
  EXPECT_LT(worstGradientError(*h, 1e-4f, slope), 2e-3);
  EXPECT_FLOAT_EQ(h->featureSize(), 1.0f / 24);
  EXPECT_STREQ(h->describe(), "sines(k=3, A=2) x 0.5");
  EXPECT_STREQ(make(json{{"type", "sines"}}, 0.02f)->describe(), "sines(k=4, A=1) x 0.02");
}

TEST(SinesHeight, FootprintGivesTheBoxAverage) {
  const auto h = make(json{{"type", "sines"}, {"frequency", 4.0}});
  const vec2 uv(0.31f, 0.77f), dx(0.03f, 0.01f), dy(-0.02f, 0.05f);
  // The box is the footprint's bounding box: half-widths (|dx.x|+|dy.x|)/2, (|dx.y|+|dy.y|)/2.
  const double wu = 0.025, wv = 0.03;
  double sum = 0;
  const int n = 400;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const double u = uv.x - wu + 2 * wu * (i + 0.5) / n, v = uv.y - wv + 2 * wv * (j + 0.5) / n;
      sum += std::sin(2 * M_PI * 4 * u) * std::sin(2 * M_PI * 4 * v);
    }
  EXPECT_NEAR(h->eval(uv, dx, dy), sum / (n * n), 1e-4);
  EXPECT_LT(std::abs(h->eval(uv, dx, dy)), std::abs(h->eval(uv, kPoint, kPoint)));
}

TEST(BumpsHeight, CapsValuesAndGradientAwayFromTheRim) {
  const float k = 8, r = 0.4f;
  const auto h = make(json{{"type", "bumps"}, {"amplitude", 3.0}}, 0.1f);
  // Cell centres peak at A·scale; cell corners are outside every cap.
  EXPECT_NEAR(h->eval(vec2(0.5f / k, 2.5f / k), kPoint, kPoint), 0.3f, 1e-6f);
  EXPECT_EQ(h->eval(vec2(1.0f / k, 3.0f / k), kPoint, kPoint), 0.0f);
  // Half way out: d = r/2 → sqrt(1 − 1/4)·A·scale.
  EXPECT_NEAR(h->eval(vec2((0.5f + r / 2) / k, 0.5f / k), kPoint, kPoint), 0.3f * std::sqrt(0.75f),
              1e-5f);
  auto cellDistance = [&](vec2 uv) {
    const vec2 c = uv * k - glm::floor(uv * k) - vec2(0.5f);
    return glm::length(c);
  };
  // The slope grows without bound at the rim: compare where it is moderate (d < 0.9 r) and
  // outside (d > r + step·k).
  const double slope = 0.3 * k / r;
  EXPECT_LT(worstGradientError(*h, 1e-4f, slope,
                               [&](vec2 uv) {
                                 const float d = cellDistance(uv);
                                 return d > 0.9f * r && d < r + 0.01f;
                               }),
            5e-3);
  // Near the rim the gradient is finite, points outward-downhill and is capped.
  vec2 g;
  ASSERT_TRUE(h->gradient(vec2((0.5f + 0.99999f * r) / k, 0.5f / k), &g));
  EXPECT_TRUE(std::isfinite(g.x) && std::isfinite(g.y));
  EXPECT_LT(g.x, 0.0f);
  EXPECT_LE(std::abs(g.x), 0.3f * k / (0.05f * r) * 1.0001f);
  EXPECT_FLOAT_EQ(h->featureSize(), 1.0f / (16 * k));
  EXPECT_STREQ(h->describe(), "bumps(k=8, r=0.4, A=3) x 0.1");
}

TEST(NoiseHeight, GradientMatchesFiniteDifferences) {
  const auto h = make(json{{"type", "noise"}, {"seed", 3}, {"frequency", 4}, {"octaves", 3}});
  // Gradients of this field reach |∇h| ≈ 12; float rounding of the finite differences
  // leaves errors near 0.006, a wrong term in the analytic gradient gives O(1).
  const double slope = 10;
  EXPECT_LT(worstGradientError(*h, 1e-4f, slope), 2e-3);
  EXPECT_FLOAT_EQ(h->featureSize(), 1.0f / (8 * 16));
}

TEST(NoiseHeight, PeriodicDeterministicBoundedAndSeeded) {
  const json spec{{"type", "noise"}, {"seed", 11}, {"frequency", 3}, {"octaves", 4}};
  const auto a = make(spec), b = make(spec);
  json other = spec;
  other["seed"] = 12;
  const auto c = make(other);
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> U(0.0f, 1.0f);
  double maxAbs = 0, sumSq = 0, differences = 0;
  for (int i = 0; i < 2000; ++i) {
    const vec2 uv(U(rng), U(rng));
    const float h = a->eval(uv, kPoint, kPoint);
    EXPECT_EQ(h, b->eval(uv, kPoint, kPoint));  // same seed, same field, bit for bit
    EXPECT_NEAR(h, a->eval(uv + vec2(1, 0), kPoint, kPoint), 1e-5f);
    EXPECT_NEAR(h, a->eval(uv + vec2(-2, 5), kPoint, kPoint), 1e-5f);
    maxAbs = std::max(maxAbs, double(std::abs(h)));
    sumSq += h * h;
    differences += std::abs(h - c->eval(uv, kPoint, kPoint));
  }
  EXPECT_LE(maxAbs, 1.0);                    // normalised into [−A, A]
  EXPECT_GT(std::sqrt(sumSq / 2000), 0.05);  // and not degenerate
  EXPECT_GT(differences / 2000, 0.05);       // another seed is another field
  // Continuous across the tile seam (periodic, not just repeated).
  for (float v : {0.1f, 0.5f, 0.9f}) {
    EXPECT_NEAR(a->eval(vec2(1e-4f, v), kPoint, kPoint),
                a->eval(vec2(1 - 1e-4f, v), kPoint, kPoint), 0.02f);
    EXPECT_NEAR(a->eval(vec2(v, 1e-4f), kPoint, kPoint),
                a->eval(vec2(v, 1 - 1e-4f), kPoint, kPoint), 0.02f);
  }
}

TEST(ConstantHeight, ValueTimesScaleAndZeroGradient) {
  const auto h = make(json{{"type", "constant"}, {"value", 0.5}}, 0.2f);
  EXPECT_FLOAT_EQ(h->eval(vec2(0.3f, 0.4f), vec2(0.1f, 0), kPoint), 0.1f);
  vec2 g(1.0f);
  EXPECT_TRUE(h->gradient(vec2(0.1f), &g));
  EXPECT_EQ(g, vec2(0.0f));
  // A "scale" inside the spec multiplies the caller's.
  EXPECT_FLOAT_EQ(make(json{{"type", "constant"}, {"value", 2}, {"scale", 3}}, 0.5f)
                      ->eval(vec2(0), kPoint, kPoint),
                  3.0f);
}

TEST(ImageHeight, TexelCentresFeatureSizeAndRelativePaths) {
  const int w = 8, hgt = 4;
  std::vector<uint16_t> codes(w * hgt);
  for (int i = 0; i < w * hgt; ++i) codes[i] = static_cast<uint16_t>(2000 * i + 7);
  std::filesystem::create_directories(test::scratchPath("maps"));
  test::writeImage(test::scratchPath("maps/height16.png"), w, hgt, 1, codes, OIIO::TypeUInt16);
  // Relative to baseDir; bilinear reproduces texel values exactly at their centres, less the
  // default midlevel of an image height (0.5 of the scale).
  const auto h =
      make(json{{"type", "image"}, {"file", "maps/height16.png"}, {"interp", "bilinear"}}, 0.01f);
  for (int y = 0; y < hgt; ++y)
    for (int x = 0; x < w; ++x)
      EXPECT_NEAR(h->eval(vec2((x + 0.5f) / w, (y + 0.5f) / hgt), kPoint, kPoint),
                  0.01f * (codes[y * w + x] / 65535.0f - 0.5f), 1e-7f);
  EXPECT_FLOAT_EQ(h->featureSize(), 1.0f / 8);
  vec2 g;
  EXPECT_FALSE(h->gradient(vec2(0.5f), &g));
  EXPECT_STREQ(h->describe(), "image('height16.png' 8x4) x 0.01, midlevel 0.5");

  // The plain-string form reads the same file (default smart bicubic: close, smoothed).
  const auto s = make(json("maps/height16.png"), 0.01f);
  EXPECT_NEAR(s->eval(vec2(3.5f / w, 1.5f / hgt), kPoint, kPoint),
              h->eval(vec2(3.5f / w, 1.5f / hgt), kPoint, kPoint), 0.01f * 0.1f);

  // A smooth image (a linear ramp in u) is reproduced by the bicubic lookup too.
  std::vector<float> ramp(32 * 32);
  for (int y = 0; y < 32; ++y)
    for (int x = 0; x < 32; ++x) ramp[y * 32 + x] = 0.25f + 0.5f * x / 31.0f;
  test::writeImage(test::scratchPath("ramp_height.exr"), 32, 32, 1, ramp, OIIO::TypeFloat);
  const auto r = make(
      json{{"type", "image"}, {"file", "ramp_height.exr"}, {"wrap", "clamp"}, {"midlevel", 0}});
  EXPECT_NEAR(r->eval(vec2(10.5f / 32, 0.5f), kPoint, kPoint), 0.25f + 0.5f * 10 / 31.0f, 1e-5f);
  EXPECT_NEAR(r->eval(vec2(10.0f / 32, 0.5f), kPoint, kPoint), 0.25f + 0.5f * 9.5f / 31.0f, 1e-5f);
}

// The derivative of the filtered lookup (bump's "derivatives": "filtered") against central
// differences of eval: on a ramp exactly the slope (also with uv_scale, which scales it), on
// a smooth 2D image the same slopes where magnified, and close to them where minified.
TEST(ImageHeight, FilteredGradientMatchesFiniteDifferences) {
  std::vector<float> ramp(32 * 32);
  for (int y = 0; y < 32; ++y)
    for (int x = 0; x < 32; ++x) ramp[y * 32 + x] = 0.25f + 0.5f * x / 31.0f;
  test::writeImage(test::scratchPath("ramp_gradient.exr"), 32, 32, 1, ramp, OIIO::TypeFloat);
  for (float uvScale : {1.0f, 3.0f}) {
    const auto r = make(json{{"type", "image"},
                             {"file", "ramp_gradient.exr"},
                             {"wrap", "clamp"},
                             {"uv_scale", {uvScale, uvScale}}},
                        2.0f);
    float h = -1;
    vec2 g(-1.0f);
    const vec2 uv(10.3f / 32 / uvScale, 0.4f / uvScale);
    ASSERT_TRUE(r->evalWithGradient(uv, kPoint, kPoint, &h, &g));
    EXPECT_NEAR(h, r->eval(uv, kPoint, kPoint), 1e-6f);
    // h = 2 (0.25 + 0.5 (32 s - 0.5) / 31), s = u * uvScale.
    EXPECT_NEAR(g.x, 2.0f * 0.5f * 32 / 31 * uvScale, 1e-3f * uvScale) << uvScale;
    EXPECT_NEAR(g.y, 0.0f, 1e-4f);
  }

  const int n = 64;
  std::vector<float> wave(n * n);
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x)
      wave[y * n + x] = 0.5f + 0.25f * std::sin(2 * M_PI * 2 * (x + 0.5) / n) *
                                   std::cos(2 * M_PI * 3 * (y + 0.5) / n);
  test::writeImage(test::scratchPath("wave_gradient.exr"), n, n, 1, wave, OIIO::TypeFloat);
  const auto h = make(json{{"type", "image"}, {"file", "wave_gradient.exr"}});
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> U(0.0f, 1.0f);
  const float slopeScale = 0.25f * 2 * M_PI * 3;  // the largest slope
  for (float footprint : {0.0f, 0.5f / n, 2.0f / n}) {
    const vec2 dx(footprint, 0), dy(0, footprint);
    const float step = std::max(footprint, 0.25f / n);
    double worst = 0, sum = 0;
    for (int i = 0; i < 300; ++i) {
      const vec2 uv(U(rng), U(rng));
      float value;
      vec2 g;
      ASSERT_TRUE(h->evalWithGradient(uv, dx, dy, &value, &g));
      const float fu =
          (h->eval(uv + vec2(step, 0), dx, dy) - h->eval(uv - vec2(step, 0), dx, dy)) / (2 * step);
      const float fv =
          (h->eval(uv + vec2(0, step), dx, dy) - h->eval(uv - vec2(0, step), dx, dy)) / (2 * step);
      worst = std::max(worst, double(glm::length(g - vec2(fu, fv))) / slopeScale);
      sum += double(glm::length(g - vec2(fu, fv))) / slopeScale;
    }
    // Magnified (bicubic): the same slopes. Minified: the interpolated slopes of the MIP
    // levels (MipSampler::addSlopes), smooth across texels (measured: mean 2.0%, worst 3.5% of
    // the largest slope at 2 texels per footprint; OpenImageIO's own derivative, of the
    // bilinear interpolation, is a staircase: mean 8%, worst 26%).
    const bool magnified = footprint * n < 1;
    EXPECT_LT(worst, magnified ? 0.01 : 0.06) << "footprint " << footprint;
    EXPECT_LT(sum / 300, magnified ? 0.005 : 0.03) << "footprint " << footprint;
  }

  // Procedural fields have no filtered lookup to differentiate: the caller falls back.
  float value;
  vec2 g;
  EXPECT_FALSE(
      make(json{{"type", "sines"}})->evalWithGradient(vec2(0.1f), kPoint, kPoint, &value, &g));
}

void expectInputError(const json& spec, const std::string& mustMention) {
  try {
    make(spec);
    ADD_FAILURE() << "no exception for " << spec.dump();
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("test.json: relief"), std::string::npos) << m;
    EXPECT_NE(m.find(mustMention), std::string::npos) << m;
  }
}

// Whether a field repeats over the unit square (normal maps bake one tile for planes then):
// checked against the values themselves, one period over in u and in v.
TEST(HeightFieldSpecs, TilesUnitSquareWhenTheValuesRepeat) {
  std::vector<float> values(16 * 8);
  for (size_t i = 0; i < values.size(); ++i) values[i] = float((i * 37) % 11) / 10.0f;
  test::writeImage(test::scratchPath("tiles_check.exr"), 16, 8, 1, values, OIIO::TypeFloat);
  auto repeats = [](const HeightField& h) {
    for (vec2 uv : {vec2(0.13f, 0.71f), vec2(0.52f, 0.08f), vec2(0.91f, 0.44f)})
      if (std::abs(h.eval(uv + vec2(1, 0), kPoint, kPoint) - h.eval(uv, kPoint, kPoint)) > 1e-4f ||
          std::abs(h.eval(uv + vec2(0, 1), kPoint, kPoint) - h.eval(uv, kPoint, kPoint)) > 1e-4f)
        return false;
    return true;
  };
  const json image = {{"type", "image"}, {"file", "tiles_check.exr"}};
  auto with = [&](const json& extra) {
    json spec = image;
    spec.update(extra);
    return spec;
  };
  struct Case {
    json spec;
    bool tiles;
  };
  const Case cases[] = {
      {json{{"type", "sines"}, {"frequency", 3}}, true},
      {json{{"type", "sines"}, {"frequency", 2.25}}, false},
      {json{{"type", "bumps"}, {"frequency", 5}}, true},
      {json{{"type", "bumps"}, {"frequency", 4.5}}, false},
      {json{{"type", "noise"}, {"frequency", 3}}, true},
      {json{{"type", "constant"}, {"value", 0.3}}, true},
      {image, true},
      {with({{"uv_scale", {2, 3}}}), true},
      {with({{"uv_scale", {1.5, 1}}}), false},
      {with({{"wrap", "clamp"}}), false},
  };
  for (const Case& c : cases) {
    const auto h = make(c.spec);
    EXPECT_EQ(heightFieldTilesUnitSquare(*h), c.tiles) << c.spec.dump();
    EXPECT_EQ(repeats(*h), c.tiles) << c.spec.dump();  // the answer is the values' own
  }
}

TEST(HeightFieldSpecs, BadSpecsThrowInputErrorNamingWhere) {
  expectInputError(json{{"type", "wobbles"}}, "wobbles");
  expectInputError(json{{"type", "sines"}, {"frequency", -2}}, "frequency");
  expectInputError(json{{"type", "sines"}, {"amplitude", NAN}}, "amplitude");
  expectInputError(json{{"type", "sines"}, {"frequency", "high"}}, "frequency");
  expectInputError(json{{"type", "bumps"}, {"radius", 0.7}}, "radius");
  expectInputError(json{{"type", "bumps"}, {"frequency", 0}}, "frequency");
  expectInputError(json{{"type", "noise"}, {"frequency", 2.5}}, "frequency");
  expectInputError(json{{"type", "noise"}, {"octaves", 0}}, "octaves");
  expectInputError(json{{"type", "noise"}, {"seed", -1}}, "seed");
  expectInputError(json{{"type", "image"}}, "file");
  expectInputError(json{{"type", "image"}, {"file", "nope.png"}}, "nope.png");
  expectInputError(json("missing_height.png"), "missing_height.png");
  expectInputError(json{{"type", "constant"}, {"value", "tall"}}, "value");
  expectInputError(json::array({1, 2}), "height");
  EXPECT_THROW(makeHeightField(json{{"type", "sines"}}, NAN, "", "w"), InputError);
}

TEST(HeightFieldSpecs, CacheKeyIsPreciseAndFollowsFileChanges) {
  const auto a = make(json{{"type", "sines"}, {"amplitude", 1.0}});
  const auto b = make(json{{"type", "sines"}, {"amplitude", 1.0000001}});
  EXPECT_STREQ(a->describe(), b->describe());                   // describe() rounds ...
  EXPECT_NE(heightFieldCacheKey(*a), heightFieldCacheKey(*b));  // ... the key does not
  const std::string path = test::scratchPath("keyed.exr");
  test::writeImage(path, 2, 2, 1, std::vector<float>(4, 0.5f), OIIO::TypeFloat);
  const std::string before = heightFieldCacheKey(*make(json("keyed.exr")));
  test::writeImage(path, 3, 3, 1, std::vector<float>(9, 0.5f), OIIO::TypeFloat);
  EXPECT_NE(before, heightFieldCacheKey(*make(json("keyed.exr"))));
}

}  // namespace
}  // namespace relief
