// --relief auto dices finely only where relief would move the image (parallax_predictor.h):
// a plane seen head-on keeps auto's coarse mesh, the same plane at grazing is diced like
// displacement; what it renders is closer to displacement than bump is; and the mesh is the
// same whatever the thread count. (Crack-freedom across its transitions: seam_test.cpp and
// watertight_test.cpp run auto too.)
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "render/renderer.h"
#include "support/cli_helpers.h"

namespace relief::test {
namespace {

using nlohmann::json;

// A small plane of gentle sines (Δh = 0.02) under the sky, the camera `elevation` degrees
// above it with a narrow view (a pixel is 0.0145 wide at the plane, Δh / footprint 1.4 px).
json planeScene(const std::string& method, float elevationDegrees) {
  const float e = glm::radians(elevationDegrees), d = 4;
  return json{
      {"render",
       {{"width", 64}, {"height", 48}, {"spp", 4}, {"integrator", "whitted"}, {"relief", method}}},
      {"camera",
       {{"position", {0, d * std::sin(e), d * std::cos(e)}},
        {"look_at", {0, 0, 0}},
        {"up", {0, 0, -1}},
        {"fov", 10}}},
      {"materials",
       {{"ground",
         {{"type", "diffuse"},
          {"color", 0.6},
          {"relief", {{"height", {{"type", "sines"}, {"frequency", 4}}}, {"scale", 0.01}}}}}}},
      {"lights", {{{"type", "environment"}, {"radiance", 1}}}},
      {"objects", {{{"type", "plane"}, {"size", {0.6, 0.6}}, {"material", "ground"}}}}};
}

struct Diced {
  size_t triangles = 0;
  float fineArea = 0;
};

Diced dice(const TempDir& dir, const json& scene) {
  const Scene loaded = loadScene(writeSceneFile(dir / "scene.json", scene));
  RenderOptions options;
  options.quiet = true;
  Renderer renderer(loaded, options);  // holds the scene by reference
  return {renderer.dicingStats().trianglesAfter, renderer.dicingStats().fineAreaFraction};
}

TEST(AutoRelief, APlaneSeenHeadOnKeepsTheCoarseMeshAndAtGrazingIsDiced) {
  TempDir dir("relief-auto-plane");
  // Head-on (the camera 90° above the plane), the parallax at the image's corner is
  // 1.4 px · sin 8.3° ≈ 0.2 px: under the 0.5 px threshold everywhere.
  const Diced headOnAuto = dice(dir, planeScene("auto", 90));
  const Diced headOnDisplaced = dice(dir, planeScene("displacement", 90));
  const Diced headOnHybrid = dice(dir, planeScene("hybrid", 90));
  // Grazing (10° above), sin θ ≈ 0.98: the full range would move 1.3 px, so edges along which
  // h spans more than ~40% of its range get geometry (measured: a third of the area).
  const Diced grazingAuto = dice(dir, planeScene("auto", 10));
  const Diced grazingDisplaced = dice(dir, planeScene("displacement", 10));
  std::printf(
      "head-on: auto %zu (fine %.3f), hybrid %zu, displacement %zu triangles; "
      "grazing: auto %zu (fine %.3f), displacement %zu\n",
      headOnAuto.triangles, headOnAuto.fineArea, headOnHybrid.triangles, headOnDisplaced.triangles,
      grazingAuto.triangles, grazingAuto.fineArea, grazingDisplaced.triangles);
  EXPECT_EQ(headOnAuto.fineArea, 0.0f);
  EXPECT_LT(headOnAuto.triangles, headOnDisplaced.triangles / 4);
  EXPECT_EQ(headOnAuto.triangles, headOnHybrid.triangles);  // 4x coarser: hybrid's 4 px
  EXPECT_GT(grazingAuto.fineArea, 0.25f);
  EXPECT_GT(grazingAuto.triangles, 4 * headOnAuto.triangles);
  EXPECT_LE(grazingAuto.triangles, grazingDisplaced.triangles);  // auto splits a subset
  // The threshold is the dial: high enough, and grazing needs no geometry either.
  json lenient = planeScene("auto", 10);
  lenient["render"]["auto_threshold"] = 50;
  EXPECT_EQ(dice(dir, lenient).fineArea, 0.0f);
}

// Mean squared difference of the RGB channels.
double mse(const Image& a, const Image& b) {
  double sum = 0;
  for (int y = 0; y < a.height; ++y)
    for (int x = 0; x < a.width; ++x)
      for (int c = 0; c < 3; ++c) sum += std::pow(double(a.at(x, y, c)) - b.at(x, y, c), 2);
  return sum / (3.0 * a.width * a.height);
}

Image render(const TempDir& dir, const json& scene, int threads = 0, Mesh* mesh = nullptr) {
  RenderOptions options;
  options.quiet = true;
  options.threads = threads;
  const Scene loaded = loadScene(writeSceneFile(dir / "scene.json", scene));
  Renderer renderer(loaded, options);  // holds the scene by reference
  if (mesh) *mesh = *renderer.geometry().records().front().mesh;
  RenderStats stats;
  return renderer.render(&stats);
}

// A ball of strong bumps in front of a facing wall, lit by a low sun: the ball's outline and
// its shadow need geometry, the wall's face does not.
json ballScene(const std::string& method) {
  return json{
      {"render",
       {{"width", 96}, {"height", 64}, {"spp", 4}, {"integrator", "whitted"}, {"relief", method}}},
      {"camera", {{"position", {0, 0, 4}}, {"look_at", {0, 0, 0}}, {"fov", 36}}},
      {"materials",
       {{"ball",
         {{"type", "diffuse"},
          {"color", 0.7},
          {"relief",
           {{"height", {{"type", "bumps"}, {"frequency", 8}, {"radius", 0.4}}}, {"scale", 0.08}}}}},
        {"wall", {{"type", "diffuse"}, {"color", 0.5}}}}},
      {"lights",
       {{{"type", "directional"}, {"direction", {-0.6, -0.3, -0.6}}, {"irradiance", 3}},
        {{"type", "environment"}, {"radiance", 0.2}}}},
      {"objects",
       {{{"type", "sphere"},
         {"radius", 0.8},
         {"segments", 32},
         {"rings", 16},
         {"material", "ball"}},
        {{"type", "plane"},
         {"size", {8, 8}},
         {"rotation", {90, 0, 0}},
         {"position", {0, 0, -1.5}},
         {"material", "wall"}}}}};
}

TEST(AutoRelief, RendersCloserToDisplacementThanBumpWithFewerTriangles) {
  TempDir dir("relief-auto-ball");
  const Image displaced = render(dir, ballScene("displacement"));
  const Image bumped = render(dir, ballScene("bump"));
  const Image automatic = render(dir, ballScene("auto"));
  const Diced autoDice = dice(dir, ballScene("auto"));
  const Diced displacementDice = dice(dir, ballScene("displacement"));
  const double bumpError = mse(bumped, displaced), autoError = mse(automatic, displaced);
  std::printf(
      "MSE against displacement: bump %.3g, auto %.3g; triangles auto %zu (fine %.3f) "
      "displacement %zu\n",
      bumpError, autoError, autoDice.triangles, autoDice.fineArea, displacementDice.triangles);
  EXPECT_LT(autoError, 0.25 * bumpError);
  EXPECT_LT(autoDice.triangles, displacementDice.triangles);
  EXPECT_GT(autoDice.fineArea, 0.05f);
  EXPECT_LT(autoDice.fineArea, 0.95f);
}

TEST(AutoRelief, SameMeshAndPixelsWhateverTheThreadCount) {
  TempDir dir("relief-auto-threads");
  Mesh one, two;
  const Image a = render(dir, ballScene("auto"), 1, &one);
  const Image b = render(dir, ballScene("auto"), 2, &two);
  EXPECT_EQ(one.indices, two.indices);
  EXPECT_EQ(one.positions, two.positions);
  EXPECT_TRUE(bitIdentical(a, b));
}

}  // namespace
}  // namespace relief::test
