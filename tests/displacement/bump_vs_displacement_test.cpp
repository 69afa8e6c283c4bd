// When does faked relief hold up? A sphere with sines relief rendered with bump, normal
// mapping and true displacement. With a tiny amplitude the surface barely moves, so bump
// mapping must shade like displacement away from the outline; with a large one the outline
// itself moves, which no shading trick can follow: bump and normal mapping keep the smooth
// sphere's silhouette and differ from displacement in many coverage pixels. And with no height
// at all, displacement must look like the smooth surface it displaces.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <nlohmann/json.hpp>

#include "compare/metrics.h"
#include "support/cli_helpers.h"

namespace relief::test {
namespace {

using nlohmann::json;

// Sines on a unit sphere in front of black: about 50 pixels across at 64×64; at frequency 8 a
// wavelength is 10-20 pixels. Lit from the side so slopes show. The base sphere is fine
// (256×128) so that its facets stay well under a pixel (see ZeroHeightDisplacement... below).
json sinesSphereScene(double scale, const std::string& method, int segments = 256,
                      double frequency = 8) {
  return json{
      {"render",
       {{"width", 64},
        {"height", 64},
        {"spp", 4},
        {"integrator", "whitted"},
        {"filter", "box"},
        {"seed", 3},
        {"dicing_rate", 1},
        {"relief", method}}},
      {"camera", {{"position", {0, 0.6, 3.4}}, {"look_at", {0, 0, 0}}, {"fov", 42}}},
      {"materials",
       {{"clay",
         {{"type", "diffuse"},
          {"color", 0.8},
          {"relief",
           {{"height", {{"type", "sines"}, {"amplitude", 1}, {"frequency", frequency}}},
            {"scale", scale}}}}}}},
      {"lights", {{{"type", "directional"}, {"direction", {-0.8, -0.3, -0.5}}, {"irradiance", 3}}}},
      {"objects",
       {{{"type", "sphere"},
         {"radius", 1},
         {"segments", segments},
         {"rings", segments / 2},
         {"material", "clay"}}}}};
}

class BumpVsDisplacement : public ::testing::Test {
 protected:
  Image render(double scale, const std::string& method, int segments = 256, double frequency = 8) {
    return renderSceneJson(sinesSphereScene(scale, method, segments, frequency), dir_).image;
  }
  TempDir dir_{"relief-bump-vs-disp"};
  TempDir cache_{"relief-cache"};
  // `normal` bakes a normal map into the cache folder: keep it in our scratch folder.
  ScopedEnv cacheHome_{"XDG_CACHE_HOME", cache_.path().string()};
};

TEST_F(BumpVsDisplacement, TinyAmplitudeBumpShadesLikeDisplacement) {
  const double scale = 0.001;
  const Image displaced = render(scale, "displacement");
  const Image bumped = render(scale, "bump");
  const Image smooth = render(scale, "none");
  const ImageErrors bump = compareImages(displaced, bumped);
  const ImageErrors none = compareImages(displaced, smooth);
  std::printf(
      "scale %.3f: bump vs displacement interior RMSE %.5f (%lld px), silhouette %lld px; "
      "none vs displacement interior RMSE %.5f\n",
      scale, bump.interiorRmse, (long long)bump.interiorPixels, (long long)bump.silhouettePixels,
      none.interiorRmse);
  ASSERT_GT(bump.interiorPixels, 2000);  // the sphere's inside and the background
  // Measured: bump 0.00017, none 0.00193 (the relief's shading is visible at all).
  EXPECT_LT(bump.interiorRmse, 5e-4);
  EXPECT_LT(bump.interiorRmse, 0.25 * none.interiorRmse);
  EXPECT_LE(bump.silhouettePixels, 8);  // measured 2: coverage rounding at the outline
}

// With no height at all the diced sphere must shade like the smooth one. Fails today: the
// dicer puts edge midpoints on the base mesh's flat facets and then takes the vertex normals
// from the displaced triangles only (dicing.cpp, displace()), so every vertex inside a base
// triangle gets that facet's normal and a coarse base mesh renders faceted. Measured on a
// 32×16 sphere with a k = 16 field (fine dicing, h ≡ 0): interior RMSE 0.0149 against
// `none`; with a 256×128 base it is 0.0001.
TEST_F(BumpVsDisplacement, ZeroHeightDisplacementShadesLikeTheSmoothSurface) {
  const Image displaced = render(0.0, "displacement", 32, 16);
  const Image smooth = render(0.0, "none", 32, 16);
  const ImageErrors e = compareImages(smooth, displaced);
  std::printf("zero height on a 32x16 sphere: displacement vs none interior RMSE %.5f\n",
              e.interiorRmse);
  EXPECT_LT(e.interiorRmse, 0.002);
}

TEST_F(BumpVsDisplacement, LargeAmplitudeMovesTheSilhouette) {
  const double scale = 0.1;
  const Image displaced = render(scale, "displacement");
  const Image again = render(scale, "displacement");
  const ImageErrors self = compareImages(displaced, again);
  EXPECT_EQ(self.silhouettePixels, 0);
  EXPECT_EQ(self.silhouetteIou, 1.0);
  EXPECT_EQ(self.rmse, 0.0);
  for (const char* method : {"bump", "normal"}) {
    SCOPED_TRACE(method);
    const ImageErrors e = compareImages(displaced, render(scale, method));
    std::printf("scale %.1f: %-6s silhouette pixels %lld, IoU %.4f, interior RMSE %.4f\n", scale,
                method, (long long)e.silhouettePixels, e.silhouetteIou, e.interiorRmse);
    // Measured: 247 pixels, IoU 0.890 for both (same smooth outline).
    EXPECT_GT(e.silhouettePixels, 150);
    EXPECT_LT(e.silhouetteIou, 0.95);
  }
}

}  // namespace
}  // namespace relief::test
