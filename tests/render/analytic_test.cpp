// Direct lighting against closed forms. A Lambertian plane y = 0 of albedo ρ, seen from
// straight above:
//  * under a point light of intensity I at height h, a point at horizontal distance x from
//    the foot of the light has radiance L = ρ/π · I cos θ / d² = ρ/π · I h / (h² + x²)^{3/2};
//  * under a directional light of irradiance E (normal to the beam) at angle θ from the
//    normal, L = ρ/π · E cos θ everywhere.
// Both integrators must agree with these within 1%. With nothing but the plane, every bounce
// ray escapes into black, so the path integrator's answer is the direct light too.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "render/camera.h"
#include "support/cli_helpers.h"

namespace relief::test {
namespace {

using nlohmann::json;

constexpr int kSize = 33;  // odd, so the centre pixel's centre looks straight down
const glm::vec3 kEye(0, 4, 0);
constexpr float kFov = 50;
const Color kAlbedo(0.3f, 0.5f, 0.7f);

json planeScene(const std::string& integrator, const json& light) {
  return {
      {"render",
       {{"width", kSize},
        {"height", kSize},
        {"spp", 64},
        {"integrator", integrator},
        {"max_depth", 8},
        {"filter", "box"},
        {"seed", 5}}},
      {"camera",
       {{"position", {kEye.x, kEye.y, kEye.z}},
        {"look_at", {0, 0, 0}},
        {"up", {0, 0, -1}},
        {"fov", kFov}}},
      {"materials",
       {{"floor", {{"type", "diffuse"}, {"color", {kAlbedo.x, kAlbedo.y, kAlbedo.z}}}}}},
      {"lights", json::array({light})},
      {"objects", json::array({{{"type", "plane"}, {"size", {20, 20}}, {"material", "floor"}}})},
  };
}

Camera sceneCamera() {
  return Camera::lookAt(kEye, glm::vec3(0), glm::vec3(0, 0, -1), kFov, kSize, kSize);
}

// Where the camera ray through film position (fx, fy) meets y = 0.
glm::dvec3 planeHit(const Camera& camera, double fx, double fy) {
  const Ray r = camera.generate(float(fx), float(fy));
  const double t = -double(r.o.y) / double(r.d.y);
  return glm::dvec3(r.o) + t * glm::dvec3(r.d);
}

// The pixel's exact value under a box filter: the analytic radiance averaged over the
// pixel's footprint (midpoint rule, 24×24 points; the integrand is smooth).
template <class Radiance>
double pixelAverage(const Camera& camera, int px, int py, Radiance&& radiance) {
  constexpr int n = 24;
  double sum = 0;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i)
      sum += radiance(planeHit(camera, px + (i + 0.5) / n, py + (j + 0.5) / n));
  return sum / (n * n);
}

class AnalyticLighting : public ::testing::TestWithParam<std::string> {};

TEST_P(AnalyticLighting, PointLightOverLambertianPlane) {
  const double h = 1.5, intensity = 10;
  const json light = {{"type", "point"}, {"position", {0, h, 0}}, {"intensity", intensity}};
  TempDir dir("relief-analytic");
  const RenderResult r = renderSceneJson(planeScene(GetParam(), light), dir);
  const Image& img = r.image;
  ASSERT_EQ(img.width, kSize);
  ASSERT_EQ(img.height, kSize);
  const Camera camera = sceneCamera();

  // Right below the light (the centre pixel): ρ/π · I/h², the pixel's footprint (0.11
  // units wide at h = 1.5) changes it by well under 1%.
  const int centre = kSize / 2;
  const char* rgb[3] = {"R", "G", "B"};
  for (int c = 0; c < 3; ++c) {
    const double expected = kAlbedo[c] / M_PI * intensity / (h * h);
    EXPECT_NEAR(channel(img, centre, centre, rgb[c]), expected, 0.01 * expected)
        << "channel " << rgb[c];
  }

  // Off-axis pixels, out to x ≈ 1.8 where the falloff is 4×: the pixel average of
  // ρ/π · I h / (h² + x²)^{3/2}.
  const int pixels[][2] = {{16, 16}, {20, 16}, {25, 16}, {31, 16}, {16, 3},
                           {5, 27},  {0, 0},   {32, 32}, {29, 10}};
  for (const auto& p : pixels) {
    const double falloff = pixelAverage(camera, p[0], p[1], [&](const glm::dvec3& q) {
      const double x2 = q.x * q.x + q.z * q.z;
      return intensity * h / std::pow(h * h + x2, 1.5);
    });
    for (int c = 0; c < 3; ++c) {
      const double expected = kAlbedo[c] / M_PI * falloff;
      EXPECT_NEAR(channel(img, p[0], p[1], rgb[c]), expected, 0.01 * expected)
          << "pixel (" << p[0] << ", " << p[1] << ") channel " << rgb[c];
    }
    // The AOVs at the first hit: the plane's albedo and normal, the distance to it.
    EXPECT_FLOAT_EQ(channel(img, p[0], p[1], "A"), 1.0f);
    EXPECT_NEAR(channel(img, p[0], p[1], "albedo.G"), kAlbedo.y, 1e-5);
    EXPECT_NEAR(channel(img, p[0], p[1], "N.Y"), 1.0, 1e-5);
    const double distance = pixelAverage(
        camera, p[0], p[1], [&](const glm::dvec3& q) { return glm::length(q - glm::dvec3(kEye)); });
    EXPECT_NEAR(channel(img, p[0], p[1], "Z"), distance, 1e-3 * distance);
  }
  EXPECT_EQ(r.stats.rays.nonFinite, 0u);
}

TEST_P(AnalyticLighting, DirectionalLightOverLambertianPlane) {
  const glm::dvec3 direction = glm::normalize(glm::dvec3(-0.3, -1.0, -0.5));
  const double irradiance = 2;
  const double cosTheta = -direction.y;  // against the plane's normal +Y
  const json light = {{"type", "directional"},
                      {"direction", {direction.x, direction.y, direction.z}},
                      {"irradiance", irradiance}};
  TempDir dir("relief-analytic");
  const RenderResult r = renderSceneJson(planeScene(GetParam(), light), dir);
  const Image& img = r.image;
  const char* rgb[3] = {"R", "G", "B"};
  int checked = 0;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x)
      for (int c = 0; c < 3; ++c) {
        const double expected = kAlbedo[c] / M_PI * irradiance * cosTheta;
        const float got = channel(img, x, y, rgb[c]);
        if (std::abs(got - expected) > 0.01 * expected) {
          ADD_FAILURE() << "pixel (" << x << ", " << y << ") channel " << rgb[c] << ": " << got
                        << ", expected " << expected;
          return;
        }
        ++checked;
      }
  EXPECT_EQ(checked, kSize * kSize * 3);
}

// A light below the plane lights only its underside; seen from above the plane is black.
TEST_P(AnalyticLighting, LightBehindThePlaneContributesNothing) {
  const json light = {{"type", "point"}, {"position", {0, -1, 0}}, {"intensity", 10}};
  TempDir dir("relief-analytic");
  const RenderResult r = renderSceneJson(planeScene(GetParam(), light), dir);
  double maxValue = 0;
  for (int y = 0; y < kSize; ++y)
    for (int x = 0; x < kSize; ++x)
      maxValue = std::max<double>(maxValue, channel(r.image, x, y, "G"));
  EXPECT_EQ(maxValue, 0.0);
}

INSTANTIATE_TEST_SUITE_P(Integrators, AnalyticLighting, ::testing::Values("whitted", "path"),
                         [](const ::testing::TestParamInfo<std::string>& info) {
                           return info.param;
                         });

}  // namespace
}  // namespace relief::test
