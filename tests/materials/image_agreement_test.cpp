// Bump and normal mapping of the same height give nearly the same image on a plane (where one
// normal-map strength matches the bump exactly): the whole pipeline — height source, the
// on-the-fly normal map of `--relief normal`, the TextureSystem lookups, the integrator.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "compare/metrics.h"
#include "support/cli_helpers.h"

namespace relief::test {
namespace {

using nlohmann::json;

json sinesPlaneScene() {
  return json{
      {"render",
       {{"width", 64}, {"height", 64}, {"spp", 4}, {"integrator", "whitted"}, {"filter", "box"}}},
      {"camera", {{"position", {0, 1.6, 1.6}}, {"look_at", {0, 0, 0}}, {"fov", 40}}},
      {"materials",
       {{"ground",
         {{"type", "diffuse"},
          {"color", 0.7},
          {"relief", {{"height", {{"type", "sines"}, {"frequency", 3}}}, {"scale", 0.03}}}}}}},
      {"lights", {{{"type", "directional"}, {"direction", {-0.6, -0.5, -0.3}}, {"irradiance", 3}}}},
      {"objects", {{{"type", "plane"}, {"size", {4, 4}}, {"material", "ground"}}}}};
}

TEST(ReliefImageAgreement, BumpAndNormalMapOfOneHeightRenderAlike) {
  TempDir dir("relief-agreement");
  setenv("XDG_CACHE_HOME", dir.path().c_str(), 1);  // the baked normal map goes here
  SceneOverrides ov;
  ov.relief = ReliefMethod::Bump;
  const RenderResult bump = renderSceneJson(sinesPlaneScene(), dir, ov);
  ov.relief = ReliefMethod::Normal;
  const RenderResult normal = renderSceneJson(sinesPlaneScene(), dir, ov);
  ov.relief = ReliefMethod::None;
  const RenderResult none = renderSceneJson(sinesPlaneScene(), dir, ov);

  const ImageErrors agree = compareImages(bump.image, normal.image);
  const ImageErrors flat = compareImages(bump.image, none.image);
  // Metric: RMSE over RGB of the whole frame (the plane fills it: no silhouette). Bound: 2% of
  // what the relief itself changes (bump vs none), so a normal map that lost or
  // flipped the relief fails, while filtering and 16-bit quantisation differences pass
  // (measured: 0.00009 against 0.037).
  std::printf("bump vs normal RMSE %.5f, bump vs none RMSE %.5f\n", agree.rmse, flat.rmse);
  EXPECT_GT(flat.rmse, 0.02) << "the relief should show";
  EXPECT_LT(agree.rmse, 0.02 * flat.rmse);
  EXPECT_EQ(agree.silhouettePixels, 0);
}

// The normal map `--relief normal` bakes from the height lands in the user's cache folder; the
// image must not depend on where that folder is (the stochastic MIP level choice once took its
// salt from the texture's path, so two users got two images of one scene and seed).
TEST(ReliefImageAgreement, NormalMappedRenderDoesNotDependOnTheCacheFolder) {
  TempDir dir("relief-cache-place");
  SceneOverrides ov;
  ov.relief = ReliefMethod::Normal;
  const RenderResult first = [&] {
    ScopedEnv cache("XDG_CACHE_HOME", (dir.path() / "one").string());
    return renderSceneJson(sinesPlaneScene(), dir, ov);
  }();
  const RenderResult second = [&] {
    ScopedEnv cache("XDG_CACHE_HOME", (dir.path() / "another-place").string());
    return renderSceneJson(sinesPlaneScene(), dir, ov);
  }();
  EXPECT_TRUE(bitIdentical(first.image, second.image))
      << differingValues(first.image, second.image) << " values differ";
}

}  // namespace
}  // namespace relief::test
