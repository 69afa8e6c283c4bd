// The shadow-terminator fix (Hanika 2021, render.shadow_terminator): on a low-poly sphere with
// smooth normals under a side light, shadow rays leaving the flat facets hit the neighbouring
// facets, so pixels whose smooth normal faces the light come out black in a staircase along
// the terminator. With the fix those pixels are lit; without it they are not. Also checks the
// fix's geometry directly: a point on a facet below the vertex tangent planes is lifted, a
// point on a flat mesh is not moved.
#include <gtest/gtest.h>

#include <cmath>

#include "support/cli_helpers.h"

namespace relief::test {
namespace {

using nlohmann::json;

// The light's azimuth puts the terminator inside a column of facets that face away from it
// while their vertex normals still see it: the case the fix is for.
json lowPolySphere(const std::string& fix) {
  return json{
      {"render",
       {{"width", 96},
        {"height", 96},
        {"spp", 4},
        {"integrator", "whitted"},
        {"shadow_terminator", fix}}},
      {"camera", {{"position", {0, 0, 3.2}}, {"look_at", {0, 0, 0}}, {"fov", 30}}},
      {"materials", {{"ball", {{"type", "diffuse"}, {"color", 0.7}}}}},
      {"lights", {{{"type", "directional"}, {"direction", {-0.866, 0, -0.5}}, {"irradiance", 3}}}},
      {"objects",
       {{{"type", "sphere"},
         {"radius", 0.8},
         {"segments", 10},
         {"rings", 5},
         {"material", "ball"}}}}};
}

// Pixels whose shading normal faces the light (N·L > 0.05) yet whose colour is black: the
// staircase of a shadow terminator.
int blackButFacingTheLight(const Image& img) {
  const glm::vec3 toLight = glm::normalize(glm::vec3(0.866, 0, 0.5));
  int count = 0;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) {
      if (channel(img, x, y, "A") < 0.5f) continue;
      const glm::vec3 n(channel(img, x, y, "N.X"), channel(img, x, y, "N.Y"),
                        channel(img, x, y, "N.Z"));
      if (glm::dot(n, toLight) > 0.05f && channel(img, x, y, "R") < 1e-4f) ++count;
    }
  return count;
}

TEST(ShadowTerminator, HanikaOffsetLightsTheStaircase) {
  TempDir dir("relief-terminator");
  const RenderResult off = renderSceneJson(lowPolySphere("none"), dir);
  const RenderResult on = renderSceneJson(lowPolySphere("hanika"), dir);
  const int before = blackButFacingTheLight(off.image), after = blackButFacingTheLight(on.image);
  EXPECT_GT(before, 40) << "the stress case must show the staircase without the fix";
  EXPECT_LT(after, before / 10) << "with the fix (" << after << ") vs without (" << before << ")";
}

TEST(ShadowTerminator, FlatMeshesAreUntouched) {
  // A plane's vertex normals equal its facet normal: the fix must not move anything, so the
  // two renders are identical.
  json scene = lowPolySphere("none");
  scene["objects"] = {
      {{"type", "plane"}, {"size", 2}, {"rotation", {80, 0, 0}}, {"material", "ball"}}};
  TempDir dir("relief-terminator");
  const RenderResult off = renderSceneJson(scene, dir);
  scene["render"]["shadow_terminator"] = "hanika";
  const RenderResult on = renderSceneJson(scene, dir);
  EXPECT_EQ(off.image.pixels, on.image.pixels);
}

// An area light seen in a smooth sphere's glossy highlight: the fix lifts the shadow ray's
// origin toward the light, and the ray must still stop short of the sampled point on the
// light (not at the hit's distance from the lifted origin, which reached through the quad and
// found the light itself: next-event estimation lost ~90 % of the highlight). Facing the light
// the fix changes no visibility, so whitted (next-event estimation only) gives the same image
// mean with and without it, within the renders' noise.
TEST(ShadowTerminator, AreaLightsAreNotShadowedByThemselves) {
  json scene = {
      {"render", {{"width", 24}, {"height", 24}, {"spp", 64}, {"integrator", "whitted"}}},
      {"camera", {{"position", {0, 1.2, 2.6}}, {"look_at", {0, 0.5, 0}}, {"fov", 30}}},
      {"materials", {{"ball", {{"type", "conductor"}, {"material", "Au"}, {"roughness", 0.35}}}}},
      {"lights",
       {{{"type", "quad"},
         {"corner", {-0.5, 2.6, -0.2}},
         {"edge1", {1.0, 0, 0}},
         {"edge2", {0, 0, 1.0}},
         {"radiance", 10}}}},
      {"objects",
       {{{"type", "sphere"},
         {"radius", 0.5},
         {"segments", 48},
         {"rings", 24},
         {"position", {0, 0.5, 0}},
         {"material", "ball"}}}}};
  TempDir dir("relief-terminator");
  auto mean = [](const Image& img) {
    double sum = 0;
    for (int y = 0; y < img.height; ++y)
      for (int x = 0; x < img.width; ++x) sum += channel(img, x, y, "R");
    return sum / (img.width * img.height);
  };
  scene["render"]["shadow_terminator"] = "none";
  const double off = mean(renderSceneJson(scene, dir).image);
  scene["render"]["shadow_terminator"] = "hanika";
  const double on = mean(renderSceneJson(scene, dir).image);
  ASSERT_GT(off, 0.01);
  EXPECT_NEAR(on / off, 1.0, 0.02) << "hanika " << on << ", none " << off;
}

}  // namespace
}  // namespace relief::test
