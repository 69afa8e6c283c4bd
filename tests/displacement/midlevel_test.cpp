// A relief's midlevel: every method uses (h − midlevel)·scale, so a height map authored around
// a grey (mean 0.6 here) displaced at midlevel 0.6 leaves the surface where the base is, and
// bump — which sees only the slopes — then agrees with displacement far better than at
// midlevel 0, where the whole plane is lifted by 0.6·scale and every pixel sees another point.
#include <OpenImageIO/imagebuf.h>
#include <gtest/gtest.h>

#include <cmath>

#include "compare/metrics.h"
#include "render/renderer.h"
#include "scene/scene.h"
#include "support/cli_helpers.h"
#include "textures/textures.h"

namespace relief {
namespace {

using nlohmann::json;
using test::TempDir;

constexpr double kMean = 0.6, kScale = 0.1;

// h = 0.6 + 0.3·sin(2π·3u)·sin(2π·3v) on 96² texels: whole periods, so its mean is 0.6.
std::string writeHeight(const TempDir& dir) {
  const int n = 96;
  OIIO::ImageBuf buf(OIIO::ImageSpec(n, n, 1, OIIO::TypeDesc::FLOAT));
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      const double u = (x + 0.5) / n, v = (y + 0.5) / n;
      const float h = float(kMean + 0.3 * std::sin(2 * M_PI * 3 * u) * std::sin(2 * M_PI * 3 * v));
      buf.setpixel(x, y, &h, 1);
    }
  const std::string path = (dir / "height.exr").string();
  EXPECT_TRUE(buf.write(path)) << buf.geterror();
  return path;
}

json planeScene(const std::string& height, std::optional<double> midlevel) {
  json relief = {{"height", height}, {"scale", kScale}};
  if (midlevel) relief["midlevel"] = *midlevel;
  return {
      {"render", {{"width", 96}, {"height", 72}, {"spp", 4}, {"integrator", "whitted"}}},
      {"camera", {{"position", {0, 1.6, 1.6}}, {"look_at", {0, 0, 0}}, {"fov", 45}}},
      {"materials", {{"floor", {{"type", "diffuse"}, {"color", 0.6}, {"relief", relief}}}}},
      {"lights", {{{"type", "directional"}, {"direction", {-0.5, -0.7, -0.3}}, {"irradiance", 3}}}},
      {"objects", {{{"type", "plane"}, {"size", {2, 2}}, {"material", "floor"}}}}};
}

// Mean height (world y) of the displaced plane, weighted by each triangle's area in x, z.
double meanDisplacedHeight(const json& sceneJson, const TempDir& dir) {
  SceneOverrides ov;
  ov.relief = ReliefMethod::Displacement;
  Scene scene = loadSceneJson(sceneJson, (dir / "scene.json").string(), dir.path().string(), ov);
  RenderOptions options;
  options.quiet = true;
  Renderer renderer(scene, options);
  const Mesh& m = *renderer.geometry().records().at(0).mesh;
  double area = 0, weighted = 0;
  for (size_t t = 0; t + 2 < m.indices.size(); t += 3) {
    const glm::vec3 a = m.positions[m.indices[t]], b = m.positions[m.indices[t + 1]],
                    c = m.positions[m.indices[t + 2]];
    const double flat = 0.5 * std::abs((b.x - a.x) * (c.z - a.z) - (c.x - a.x) * (b.z - a.z));
    area += flat;
    weighted += flat * (a.y + b.y + c.y) / 3.0;
  }
  EXPECT_GT(m.triangleCount(), 1000u);
  return weighted / area;
}

TEST(Midlevel, DisplacedPlaneStaysAtTheBase) {
  TempDir dir("relief-midlevel");
  const std::string height = writeHeight(dir);
  EXPECT_NEAR(meanDisplacedHeight(planeScene(height, 0.6), dir), 0.0, 0.01 * kScale);
  EXPECT_NEAR(meanDisplacedHeight(planeScene(height, 0.0), dir), kMean * kScale, 0.01 * kScale);
  // An image height's default midlevel is 0.5 (Blender's and Cycles' default).
  EXPECT_NEAR(meanDisplacedHeight(planeScene(height, std::nullopt), dir), (kMean - 0.5) * kScale,
              0.01 * kScale);
}

TEST(Midlevel, HeightFieldAppliesItToValuesAndRangeNotSlopes) {
  TempDir dir("relief-midlevel");
  const std::string height = writeHeight(dir);
  const auto plain = makeHeightField(json{{"type", "image"}, {"file", height}, {"midlevel", 0}},
                                     float(kScale), "", "test");
  const auto mid = makeHeightField(json{{"type", "image"}, {"file", height}, {"midlevel", 0.6}},
                                   float(kScale), "", "test");
  float lo0, hi0, lo1, hi1;
  ASSERT_TRUE(plain->range(&lo0, &hi0));
  ASSERT_TRUE(mid->range(&lo1, &hi1));
  EXPECT_NEAR(lo1, lo0 - 0.6 * kScale, 1e-6);
  EXPECT_NEAR(hi1, hi0 - 0.6 * kScale, 1e-6);
  const vec2 uv(0.23f, 0.61f), d(0.001f, 0);
  EXPECT_NEAR(mid->eval(uv, d, vec2(0, 0.001f)), plain->eval(uv, d, vec2(0, 0.001f)) - 0.06f, 1e-6);
  float h0, h1;
  vec2 g0, g1;
  ASSERT_TRUE(plain->evalWithGradient(uv, d, vec2(0, 0.001f), &h0, &g0));
  ASSERT_TRUE(mid->evalWithGradient(uv, d, vec2(0, 0.001f), &h1, &g1));
  EXPECT_NEAR(h1, h0 - 0.06f, 1e-6);
  EXPECT_EQ(g0, g1);
  // Procedural fields are signed around 0: their default midlevel is 0.
  const auto sines = makeHeightField(json{{"type", "sines"}}, 1.0f, "", "test");
  float slo, shi;
  ASSERT_TRUE(sines->range(&slo, &shi));
  EXPECT_FLOAT_EQ(slo, -shi);
}

TEST(Midlevel, BumpAgreesWithDisplacementBetterAtTheMapsMidlevel) {
  TempDir dir("relief-midlevel");
  const std::string height = writeHeight(dir);
  auto errors = [&](double midlevel) {
    const json scene = planeScene(height, midlevel);
    SceneOverrides ov;
    ov.relief = ReliefMethod::Displacement;
    const Image ref = test::renderSceneJson(scene, dir, ov).image;
    ov.relief = ReliefMethod::Bump;
    const Image bump = test::renderSceneJson(scene, dir, ov).image;
    return compareImages(ref, bump);
  };
  const ImageErrors atZero = errors(0.0), atMean = errors(kMean);
  std::printf(
      "bump vs displacement, midlevel 0 -> 0.6: RMSE %.4f -> %.4f, mismatched pixels %lld "
      "-> %lld, interior pixels %lld -> %lld\n",
      atZero.rmse, atMean.rmse, (long long)atZero.silhouettePixels,
      (long long)atMean.silhouettePixels, (long long)atZero.interiorPixels,
      (long long)atMean.interiorPixels);
  // At midlevel 0 the displaced plane floats 0.06 above the base bump shades: its outline and
  // every visible point are shifted (mismatched), which dominates the error.
  EXPECT_LT(atMean.rmse, 0.25 * atZero.rmse);
  EXPECT_LT(atMean.silhouettePixels, atZero.silhouettePixels / 4);
  EXPECT_GT(atMean.interiorPixels, 2 * atZero.interiorPixels);
}

}  // namespace
}  // namespace relief
