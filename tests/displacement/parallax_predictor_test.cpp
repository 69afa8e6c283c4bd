// --relief auto's predictor against closed forms: a plane seen head-on needs no geometry, the
// same plane at grazing does; a sphere's outline band has the width sin θ = threshold / (Δh /
// (d · pixelSpread)) gives; a low sun gives a facing plane its shadow parallax Δh · tan θl.
#include "displacement/parallax_predictor.h"

#include <gtest/gtest.h>

#include <cmath>

#include "render/camera.h"

namespace relief {
namespace {

constexpr int kSide = 256;
constexpr float kFov = 40;

Camera cameraAt(const glm::vec3& position, const glm::vec3& target) {
  return Camera::lookAt(position, target, glm::vec3(0, 1, 0), kFov, kSide, kSide);
}

// World size of a pixel at distance d on the optical axis.
float footprint(const Camera& camera, float d) {
  return d * camera.pixelSpread();
}

TEST(ParallaxPredictor, AHeadOnPlaneAtTheImageCentreNeedsNoGeometry) {
  const Camera camera = cameraAt({0, 0, 5}, {0, 0, 0});
  const ParallaxPredictor predictor(camera, 0.1f, {});
  // The plane z = 0, normal +z toward the camera: relief moves the centre point along the ray.
  EXPECT_NEAR(predictor.pixels({0, 0, 0}, {0, 0, 1}), 0.0f, 1e-4f);
}

TEST(ParallaxPredictor, TheSamePlaneAtGrazingMovesByTheHeightOverThePixelFootprint) {
  const Camera camera = cameraAt({0, 0, 5}, {0, 0, 0});
  const float dh = 0.1f;
  const ParallaxPredictor predictor(camera, dh, {});
  // The plane x = 0 seen edge-on: its normal +x is perpendicular to the view.
  const float px = predictor.pixels({0, 0, 0}, {1, 0, 0});
  EXPECT_NEAR(px, dh / footprint(camera, 5), 1e-3f * px);
  EXPECT_GT(px, 0.5f);  // the default threshold: geometry
  // At 60° from the view, sin θ of that.
  const glm::vec3 n(std::sin(glm::radians(60.0f)), 0, std::cos(glm::radians(60.0f)));
  EXPECT_NEAR(predictor.pixels({0, 0, 0}, n), px * std::sin(glm::radians(60.0f)), 1e-3f * px);
}

TEST(ParallaxPredictor, ASpheresOutlineBandHasTheWidthTheFormulaGives) {
  const float d = 60, radius = 1, dh = 0.1f, threshold = 0.5f;  // 0.61 px at sin θ = 1
  const Camera camera = cameraAt({0, 0, d}, {0, 0, 0});
  const ParallaxPredictor predictor(camera, dh, {});
  // Walk the sphere's great circle in the plane y = 0 from the point facing the camera to
  // the outline; the band is where the prediction exceeds the threshold.
  int firstInBand = -1;
  constexpr int kSteps = 20000;
  float angleInBand = 0;
  for (int i = 0; i <= kSteps; ++i) {
    const float a = 0.5f * kPi * float(i) / kSteps;  // from the view axis
    const glm::vec3 n(std::sin(a), 0, std::cos(a));
    if (predictor.pixels(radius * n, n) > threshold) {
      firstInBand = i;
      angleInBand = a;
      break;
    }
  }
  ASSERT_GE(firstInBand, 0);
  // Closed form: sin θ · Δh / (|eye − p| · spread) = threshold, θ the angle between n and
  // the way to the eye, which for p = r·n on the great circle is a + asin(r sin a / |eye − p|).
  auto predicted = [&](float a) {
    const glm::vec3 n(std::sin(a), 0, std::cos(a));
    const glm::vec3 toEye = glm::vec3(0, 0, d) - radius * n;
    const float sinView = glm::length(glm::cross(n, glm::normalize(toEye)));
    return dh * sinView / (glm::length(toEye) * camera.pixelSpread());
  };
  EXPECT_LE(predicted(angleInBand - 0.5f * kPi / kSteps), threshold * 1.0001f);
  EXPECT_GE(predicted(angleInBand), threshold * 0.9999f);
  // Far from the sphere (r / d = 1/60) θ ≈ a, so the band starts near asin(0.5 / 0.61) ≈ 55°.
  const float farLimit = std::asin(threshold * d * camera.pixelSpread() / dh);
  EXPECT_NEAR(glm::degrees(angleInBand), glm::degrees(farLimit), 3.0f);
  EXPECT_GT(glm::degrees(angleInBand), 30.0f);  // the facing cap bumps, the rim displaces
}

TEST(ParallaxPredictor, ALowSunGivesAFacingPlaneItsShadowParallax) {
  const Camera camera = cameraAt({0, 0, 5}, {0, 0, 0});
  const float dh = 0.1f;
  LightDesc sun;
  sun.type = LightType::Directional;
  const float elevation = glm::radians(20.0f);  // above the plane z = 0, from +x
  sun.direction = -glm::vec3(std::cos(elevation), 0, std::sin(elevation));
  const ParallaxPredictor predictor(camera, dh, {sun});
  // Head-on the camera term is 0: what is left is the shadow, Δh · tan θl long on the plane,
  // at right angles to the view.
  const float tanLight = std::cos(elevation) / std::sin(elevation);
  EXPECT_NEAR(predictor.pixels({0, 0, 0}, {0, 0, 1}), dh * tanLight / footprint(camera, 5),
              1e-3f * dh * tanLight / footprint(camera, 5));
  // A sun behind the plane casts nothing on its front.
  LightDesc behind = sun;
  behind.direction = glm::vec3(0, 0, 1);
  EXPECT_NEAR(ParallaxPredictor(camera, dh, {behind}).pixels({0, 0, 0}, {0, 0, 1}), 0.0f, 1e-4f);
  // The environment casts no predicted shadow.
  LightDesc sky;
  sky.type = LightType::Environment;
  EXPECT_NEAR(ParallaxPredictor(camera, dh, {sky}).pixels({0, 0, 0}, {0, 0, 1}), 0.0f, 1e-4f);
}

TEST(ParallaxPredictor, PointsTheCameraDoesNotFramePredictNothing) {
  const Camera camera = cameraAt({0, 0, 5}, {0, 0, 0});
  const ParallaxPredictor predictor(camera, 0.1f, {});
  EXPECT_EQ(predictor.pixels({0, 0, 10}, {1, 0, 0}), 0.0f);  // behind the camera
  EXPECT_EQ(predictor.pixels({50, 0, 0}, {0, 0, 1}), 0.0f);  // far outside the frame
}

}  // namespace
}  // namespace relief
