// White furnace tests: a sphere inside a uniform, unit-radiance environment. A lossless
// white surface must render exactly the environment's radiance, 1, whatever the paths do
// (one bounce, many bounces inside glass, Dirac or rough lobes): any deviation is an
// energy bug in a BSDF, its sampling weights, the MIS weights or Russian roulette. No
// surface may ever reflect more than it receives, so every material stays at or below 1.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <string>

#include "support/cli_helpers.h"

namespace relief::test {
namespace {

using nlohmann::json;

// The sphere (radius 1, 3 units away) fills most of the 48×48 frame; the corners see the
// environment only.
json furnaceScene(const json& material, int spp = 16) {
  return {
      {"render",
       {{"width", 48},
        {"height", 48},
        {"spp", spp},
        {"integrator", "path"},
        {"max_depth", 64},
        {"seed", 3}}},
      {"camera", {{"position", {0, 0, 3}}, {"look_at", {0, 0, 0}}, {"up", {0, 1, 0}}, {"fov", 45}}},
      {"materials", {{"probe", material}}},
      {"lights", json::array({{{"type", "environment"}, {"radiance", 1}}})},
      {"objects", json::array({{{"type", "sphere"},
                                {"radius", 1},
                                {"segments", 128},
                                {"rings", 64},
                                {"material", "probe"}}})},
  };
}

struct FurnaceResult {
  double mean = 0;            // over the pixels fully covered by the sphere, all channels
  double stdError = 0;        // of that mean, from the per-pixel variance AOV
  double maxChannelMean = 0;  // the largest of the three per-channel means
  int spherePixels = 0;
  int backgroundPixels = 0;
  int backgroundNotOne = 0;  // escaped pixels whose radiance is not exactly 1
};

FurnaceResult renderFurnace(const json& material, int spp = 16) {
  TempDir dir("relief-furnace");
  const RenderResult r = renderSceneJson(furnaceScene(material, spp), dir);
  const Image& img = r.image;
  FurnaceResult out;
  const int a = img.channelIndex("A");
  const int rgb[3] = {img.channelIndex("R"), img.channelIndex("G"), img.channelIndex("B")};
  const int var[3] = {img.channelIndex("variance.R"), img.channelIndex("variance.G"),
                      img.channelIndex("variance.B")};
  EXPECT_GE(a, 0);
  double sum[3] = {0, 0, 0}, varSum = 0;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) {
      const float alpha = img.at(x, y, a);
      if (alpha == 1.0f) {
        ++out.spherePixels;
        for (int c = 0; c < 3; ++c) {
          sum[c] += img.at(x, y, rgb[c]);
          varSum += img.at(x, y, var[c]) / 9.0;  // variance of the channel average
        }
      } else if (alpha == 0.0f) {
        ++out.backgroundPixels;
        for (int c = 0; c < 3; ++c)
          if (img.at(x, y, rgb[c]) != 1.0f) ++out.backgroundNotOne;
      }
    }
  if (out.spherePixels > 0) {
    out.mean = (sum[0] + sum[1] + sum[2]) / (3.0 * out.spherePixels);
    out.stdError = std::sqrt(varSum) / out.spherePixels;
    for (double s : sum) out.maxChannelMean = std::max(out.maxChannelMean, s / out.spherePixels);
  }
  return out;
}

std::string describe(const FurnaceResult& r) {
  return "mean " + std::to_string(r.mean) + " ± " + std::to_string(r.stdError) + " (max channel " +
         std::to_string(r.maxChannelMean) + ") over " + std::to_string(r.spherePixels) + " pixels";
}

TEST(WhiteFurnace, WhiteDiffuseSphereRendersOne) {
  const FurnaceResult r = renderFurnace(json{{"type", "diffuse"}, {"color", 1}});
  SCOPED_TRACE(describe(r));
  ASSERT_GT(r.spherePixels, 800) << "the sphere should fill most of the frame";
  ASSERT_GT(r.backgroundPixels, 50) << "the corners should see the environment";
  EXPECT_NEAR(r.mean, 1.0, 0.01);
  // The estimate is noisy, not biased: the error stays within a few standard errors.
  EXPECT_LT(std::abs(r.mean - 1.0), 5 * r.stdError + 1e-4);
  EXPECT_EQ(r.backgroundNotOne, 0) << "escaped camera rays must return the environment exactly";
}

// One material per case. Every one must stay at or below 1 + 1% (a surface cannot reflect
// more energy than it receives). Those with a known answer must match it within 1%: 1 for
// lossless ones, the albedo for a grey diffuse (a convex sphere's bounce light escapes at
// once). The others only have a floor that catches a black or broken render.
struct FurnaceCase {
  const char* name;
  const char* material;
  double expected;    // 0 = no exact answer
  double lowerBound;  // when expected == 0
};

void PrintTo(const FurnaceCase& c, std::ostream* os) {
  *os << c.name;
}

class FurnaceEnergy : public ::testing::TestWithParam<FurnaceCase> {};

TEST_P(FurnaceEnergy, NeverExceedsOne) {
  const FurnaceCase& c = GetParam();
  const FurnaceResult r = renderFurnace(json::parse(c.material));
  SCOPED_TRACE(std::string(c.material) + ": " + describe(r));
  RecordProperty("furnace_mean", std::to_string(r.mean));
  ASSERT_GT(r.spherePixels, 800);
  EXPECT_LE(r.mean, 1.01);
  EXPECT_LE(r.maxChannelMean, 1.01);
  if (c.expected > 0) {
    EXPECT_NEAR(r.mean, c.expected, 0.01 * c.expected);
  } else {
    EXPECT_GE(r.mean, c.lowerBound);
  }
  EXPECT_EQ(r.backgroundNotOne, 0);
}

INSTANTIATE_TEST_SUITE_P(
    BasePlugins, FurnaceEnergy,
    ::testing::Values(
        FurnaceCase{"DiffuseWhite", R"({"type": "diffuse", "color": 1})", 1.0, 0},
        FurnaceCase{"ConductorSmoothWhite", R"({"type": "conductor", "color": 1, "roughness": 0})",
                    1.0, 0},
        // Single-scattering GGX loses the energy of multiple bounces between microfacets:
        // integrating its albedo E(μ) numerically over this image's view angles gives about
        // 0.89 for α = 0.25 and 0.39 for α = 1 (E(1) = 1 − ln 2 ≈ 0.31 at normal incidence).
        FurnaceCase{"ConductorRoughWhite", R"({"type": "conductor", "color": 1, "roughness": 0.5})",
                    0.0, 0.85},
        FurnaceCase{"ConductorVeryRoughWhite",
                    R"({"type": "conductor", "color": 1, "roughness": 1})", 0.0, 0.35},
        FurnaceCase{"PlasticSmoothWhite", R"({"type": "plastic", "color": 1})", 1.0, 0},
        // The coat's energy loss is given to the diffuse base: white rough plastic is white.
        FurnaceCase{"PlasticRoughWhite", R"({"type": "plastic", "color": 1, "roughness": 0.4})",
                    1.0, 0},
        FurnaceCase{"DielectricSmooth", R"({"type": "dielectric", "ior": 1.5})", 1.0, 0},
        FurnaceCase{"DielectricRough", R"({"type": "dielectric", "ior": 1.5, "roughness": 0.4})",
                    0.0, 0.8},
        FurnaceCase{"DiffuseGrey", R"({"type": "diffuse", "color": 0.5})", 0.5, 0}),
    [](const ::testing::TestParamInfo<FurnaceCase>& info) { return std::string(info.param.name); });

}  // namespace
}  // namespace relief::test
