// The geometric mismatch behind silhouette_pixels, silhouette_iou and interior_rmse: a pixel
// whose visible surface differs from the reference's — the background, another object, or the
// same object farther away than the pixel's footprint — found from the centre-ray AOVs every
// render carries (id, uv.U, uv.V, footprint).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "compare/metrics.h"
#include "scene/scene.h"
#include "support/cli_helpers.h"

namespace relief {
namespace {

using nlohmann::json;
using test::TempDir;

// A w×h image with R G B A and the surface channels, every pixel covered by object 1 at
// uv (x/w, y/h) with a footprint of one pixel in UV.
Image surfaceImage(int w, int h) {
  Image img;
  img.width = w;
  img.height = h;
  img.channels = {"R", "G", "B", "A", "id", "uv.U", "uv.V", "footprint"};
  img.pixels.assign(size_t(w) * h * img.channels.size(), 0.0f);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      img.at(x, y, 0) = img.at(x, y, 1) = img.at(x, y, 2) = 0.5f;
      img.at(x, y, 3) = 1;
      img.at(x, y, 4) = 1;
      img.at(x, y, 5) = (x + 0.5f) / w;
      img.at(x, y, 6) = (y + 0.5f) / h;
      img.at(x, y, 7) = 1.0f / w;
    }
  return img;
}

size_t count(const std::vector<uint8_t>& mask) {
  size_t n = 0;
  for (uint8_t v : mask) n += v;
  return n;
}

TEST(GeometricMismatch, AnotherObjectCountsWhereCoverageCannot) {
  const Image ref = surfaceImage(32, 32);
  Image test = ref;
  for (int y = 10; y < 14; ++y)
    for (int x = 0; x < 32; ++x) test.at(x, y, 4) = 2;  // a band sees object 2 instead
  EXPECT_EQ(count(geometricMismatch(ref, test)), 4u * 32u);
  const ImageErrors e = compareImages(ref, test);
  EXPECT_EQ(e.silhouettePixels, 4 * 32);
  EXPECT_EQ(e.coveragePixels, 0);  // what relief measured before: nothing
  EXPECT_NEAR(e.silhouetteIou, 1.0 - 4.0 / 32.0, 1e-12);
  EXPECT_DOUBLE_EQ(e.coverageIou, 1.0);
  // The band and its outline (2 px margin on both sides) are not interior.
  const std::vector<uint8_t> interior = interiorMask(ref, test, 2);
  for (int y = 7; y < 17; ++y) EXPECT_FALSE(interior[size_t(y) * 32 + 16]) << y;
  EXPECT_TRUE(interior[size_t(3) * 32 + 16]);
}

TEST(GeometricMismatch, SameObjectFartherThanTheFootprint) {
  const Image ref = surfaceImage(32, 32);
  Image near = ref, far = ref;
  for (int y = 0; y < 32; ++y)
    for (int x = 0; x < 16; ++x) {
      near.at(x, y, 5) += 0.9f / 32;  // under one footprint: the same surface point
      far.at(x, y, 5) += 1.1f / 32;   // over it: one tile hides another
    }
  EXPECT_EQ(count(geometricMismatch(ref, near)), 0u);
  EXPECT_EQ(count(geometricMismatch(ref, far)), 16u * 32u);
  // Across a periodic seam u = 0 | 1 two nearby points are close.
  Image seam = ref;
  seam.at(0, 0, 5) = 0.999f;
  Image seamRef = ref;
  seamRef.at(0, 0, 5) = 0.001f;
  EXPECT_EQ(count(geometricMismatch(seamRef, seam)), 0u);
}

TEST(GeometricMismatch, WithoutSurfaceChannelsItIsCoverage) {
  Image ref = surfaceImage(16, 16), test = ref;
  ref.channels.resize(4);
  Image r, t;
  for (Image* img : {&r, &t}) {
    img->width = img->height = 16;
    img->channels = {"R", "G", "B", "A"};
    img->pixels.assign(16 * 16 * 4, 1.0f);
  }
  for (int x = 0; x < 16; ++x) t.at(x, 0, 3) = 0;
  EXPECT_EQ(count(geometricMismatch(r, t)), 16u);
  const ImageErrors e = compareImages(r, t);
  EXPECT_EQ(e.silhouettePixels, e.coveragePixels);
  EXPECT_DOUBLE_EQ(e.silhouetteIou, e.coverageIou);
}

// ---------------------------------------------------------------------------------------
// On renders.

Image render(json scene, ReliefMethod method, uint32_t seed = 1) {
  TempDir dir("relief-mismatch");
  scene["render"]["relief"] = reliefMethodName(method);
  scene["render"]["seed"] = seed;
  return test::renderSceneJson(scene, dir).image;
}

// Pixels where both renders are covered but their centres see different objects.
size_t objectMismatches(const Image& a, const Image& b) {
  size_t n = 0;
  for (int y = 0; y < a.height; ++y)
    for (int x = 0; x < a.width; ++x) {
      const float ia = test::channel(a, x, y, "id"), ib = test::channel(b, x, y, "id");
      n += ia > 0 && ib > 0 && ia != ib;
    }
  return n;
}

json flagshipFrom(double elevationDeg, int width, int height) {
  json scene = readSceneJson(test::sourcePath("scenes/flagship.json"));
  scene["materials"]["floor"]["relief"]["height"] = test::sourcePath("scenes/textures/tiles.png");
  const double d = 4.6, e = elevationDeg * 3.14159265358979 / 180;
  scene["camera"]["position"] = {0, 0.75 + d * std::sin(e), d * std::cos(e)};
  scene["camera"]["look_at"] = {0, 0.75, 0};
  scene["render"]["width"] = width;
  scene["render"]["height"] = height;
  scene["render"]["spp"] = 2;
  return scene;
}

TEST(GeometricMismatch, FlagshipLowerOutlineAgainstTheFloorCounts) {
  // From 20° above the floor the sphere's lower half stands against the floor: its displaced
  // outline there is invisible to coverage, which sees the floor as covered.
  const json scene = flagshipFrom(20, 180, 120);
  const Image ref = render(scene, ReliefMethod::Displacement);
  const Image bump = render(scene, ReliefMethod::Bump);
  const ImageErrors e = compareImages(ref, bump);
  // The sphere (radius 0.75 at 4.6) spans ~2·0.75/(2·4.6·tan 18°)·180 ≈ 90 px; the bumps stand
  // 0.07 (≈ 4 px) proud at their crests, a bump every 1/10 of u: many columns of the lower
  // outline must differ.
  const size_t objects = objectMismatches(ref, bump);
  std::printf(
      "flagship at 20 deg, bump: %zu pixels see the floor for the sphere or back; "
      "silhouette_pixels %lld (coverage alone %lld), IoU %.4f (coverage %.4f)\n",
      objects, (long long)e.silhouettePixels, (long long)e.coveragePixels, e.silhouetteIou,
      e.coverageIou);
  EXPECT_GE(objects, 60u);
  EXPECT_GE(e.silhouettePixels, e.coveragePixels + int64_t(objects));
  EXPECT_LT(e.silhouetteIou, e.coverageIou);
  // No interior pixel is one of them.
  const std::vector<uint8_t> interior = interiorMask(ref, bump, 2);
  const std::vector<uint8_t> mismatch = geometricMismatch(ref, bump);
  for (size_t i = 0; i < interior.size(); ++i) ASSERT_FALSE(interior[i] && mismatch[i]) << i;
  // Renders that differ only in their seed see the same surfaces everywhere.
  const Image bump2 = render(scene, ReliefMethod::Bump, 7);
  EXPECT_EQ(count(geometricMismatch(bump, bump2)), 0u);
  EXPECT_EQ(count(geometricMismatch(ref, render(scene, ReliefMethod::Displacement, 9))), 0u);
}

TEST(GeometricMismatch, OverlappingSpheresOneDisplaced) {
  // A bumpy sphere in front of a larger plain one that covers its whole outline: coverage
  // is identical in both renders, the outline band is all object-over-object.
  const json scene = {
      {"render", {{"width", 128}, {"height", 96}, {"spp", 2}, {"integrator", "whitted"}}},
      {"camera", {{"position", {0, 0, 5}}, {"look_at", {0, 0, 0}}, {"fov", 30}}},
      {"materials",
       {{"back", {{"type", "diffuse"}, {"color", 0.5}}},
        {"front",
         {{"type", "diffuse"},
          {"color", 0.7},
          {"relief",
           {{"height", {{"type", "bumps"}, {"frequency", 8}, {"radius", 0.4}}},
            {"scale", 0.08}}}}}}},
      {"lights", {{{"type", "directional"}, {"direction", {-0.3, -0.4, -1}}, {"irradiance", 3}}}},
      {"objects",
       {{{"type", "sphere"}, {"radius", 1.6}, {"position", {0, 0, -2.5}}, {"material", "back"}},
        {{"type", "sphere"},
         {"radius", 0.6},
         {"segments", 64},
         {"rings", 32},
         {"material", "front"}}}}};
  const Image ref = render(scene, ReliefMethod::Displacement);
  const Image bump = render(scene, ReliefMethod::Bump);
  const ImageErrors e = compareImages(ref, bump);
  EXPECT_EQ(e.coveragePixels, 0);
  // The front outline is 2π·r_px long, r_px = 0.6 / (5·tan 15°) · 48 ≈ 21.5 px: 135 px.
  std::printf("overlapping spheres, bump: %zu pixels see the other sphere; coverage: %lld\n",
              objectMismatches(ref, bump), (long long)e.coveragePixels);
  EXPECT_GE(objectMismatches(ref, bump), 40u);
  EXPECT_GE(e.silhouettePixels, 40);
  EXPECT_LT(e.silhouetteIou, 1.0);
}

TEST(GeometricMismatch, GrazingTilesHideEachOther) {
  // The tiles floor alone: at a grazing view the displaced tiles hide each other (the same
  // object, another point of it), seen from above they do not.
  auto floor = [](double elevationDeg) {
    const double d = 3, e = elevationDeg * 3.14159265358979 / 180;
    return json{
        {"render", {{"width", 120}, {"height", 80}, {"spp", 2}, {"integrator", "whitted"}}},
        {"camera",
         {{"position", {0, d * std::sin(e), d * std::cos(e)}},
          {"look_at", {0, 0, 0}},
          {"fov", 40}}},
        {"materials",
         {{"floor",
           {{"type", "diffuse"},
            {"color", 0.6},
            {"relief",
             {{"height", test::sourcePath("scenes/textures/tiles.png")}, {"scale", 0.06}}}}}}},
        {"lights",
         {{{"type", "directional"}, {"direction", {-0.5, -0.6, -0.4}}, {"irradiance", 3}}}},
        {"objects",
         {{{"type", "plane"}, {"size", {12, 12}}, {"uv_scale", {6, 6}}, {"material", "floor"}}}}};
  };
  auto sameObjectMismatches = [](const json& scene) {
    const Image ref = render(scene, ReliefMethod::Displacement);
    const Image bump = render(scene, ReliefMethod::Bump);
    const ImageErrors e = compareImages(ref, bump);
    EXPECT_EQ(objectMismatches(ref, bump), 0u);
    return e.silhouettePixels - e.coveragePixels;
  };
  const int64_t grazing = sameObjectMismatches(floor(8));
  const int64_t above = sameObjectMismatches(floor(80));
  std::printf(
      "tiles floor, bump: %lld pixels see another point of the floor at 8 deg, %lld at "
      "80 deg\n",
      (long long)grazing, (long long)above);
  EXPECT_GE(grazing, 200);
  EXPECT_GE(grazing, 5 * std::max<int64_t>(above, 1));
}

}  // namespace
}  // namespace relief
