// True displacement of a flat plane by a known height field, checked against the analytic
// surface: the plane y = 0 (size 2, u = su·(x/2 + ½), v = su·(z/2 + ½)) moved by the sines
// field h = s·A·sin(2πku)·sin(2πkv) must put every diced vertex exactly on y = h(u, v) above
// the (x, z) its UV names, and the recomputed vertex normals must approach the analytic
// normalize(−∂h/∂x, 1, −∂h/∂z) as the dicing rate gets finer. Each check runs on the host's
// {"type": "sines"} field and on the same function sampled at points only, which tells a
// dicing error from a height-lookup one.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "displacement/dicing.h"
#include "render/camera.h"
#include "scene/procedural.h"
#include "support/relief_helpers.h"
#include "textures/textures.h"

namespace relief {
namespace {

using nlohmann::json;

constexpr double kAmplitude = 1.0, kFrequency = 2.0, kScale = 0.05;
// Not a power of two, so dyadic dicing does not sample only the sines' nodes and crests
// (where the normal is exactly +Y or the slope along one axis is 0 and errors hide).
constexpr double kUvScale = 1.37;
constexpr double kOmega = 2.0 * M_PI * kFrequency;

double analyticHeight(double u, double v) {
  return kScale * kAmplitude * std::sin(kOmega * u) * std::sin(kOmega * v);
}

// ∂h/∂x and ∂h/∂z: ∂u/∂x = ∂v/∂z = su/2 on the 2×2 plane.
glm::dvec3 analyticNormal(double u, double v) {
  const double hu = kScale * kAmplitude * kOmega * std::cos(kOmega * u) * std::sin(kOmega * v);
  const double hv = kScale * kAmplitude * kOmega * std::sin(kOmega * u) * std::cos(kOmega * v);
  return glm::normalize(glm::dvec3(-0.5 * kUvScale * hu, 1.0, -0.5 * kUvScale * hv));
}

std::unique_ptr<HeightField> sinesField() {
  return makeHeightField(
      json{{"type", "sines"}, {"amplitude", kAmplitude}, {"frequency", kFrequency}}, float(kScale),
      "", "analytic plane test");
}

// Looks down at the plane from above and in front, the whole plane in view.
Camera planeCamera() {
  return Camera::lookAt(glm::vec3(0, 2.2f, 2.0f), glm::vec3(0), glm::vec3(0, 1, 0), 50.0f, 64, 64);
}

struct DicedPlane {
  Mesh mesh;
  double maxPositionError = 0;  // |x, z − from uv| and |y − h(uv)|, worst over vertices
  double meanNormalErrorDeg = 0, maxNormalErrorDeg = 0;
};

// The same field sampled at points only (eval ignores the footprint), with the host field's
// feature size: separates the dicing geometry from how the dicer filters heights.
std::unique_ptr<HeightField> pointSampledSines() {
  return std::make_unique<test::FunctionHeight>(
      [](double u, double v) { return analyticHeight(u, v); }, nullptr, float(1 / (8 * kFrequency)),
      "point-sampled sines");
}

DicedPlane diceSinesPlane(int subdivisions, float rate, const HeightField& height) {
  const Mesh plane =
      makePlane(json{{"size", 2}, {"subdivisions", subdivisions}, {"uv_scale", kUvScale}}, "plane");
  DicingOptions options;
  options.rate = rate;
  DicedPlane result;
  EXPECT_TRUE(diceAndDisplace(plane, height, planeCamera(), options, 1u << 22, &result.mesh));
  const Mesh& m = result.mesh;
  EXPECT_EQ(m.uvs.size(), m.positions.size());
  EXPECT_EQ(m.normals.size(), m.positions.size());
  double normalSum = 0;
  for (size_t i = 0; i < m.positions.size(); ++i) {
    const glm::dvec3 p(m.positions[i]);
    const double u = m.uvs[i].x, v = m.uvs[i].y;
    result.maxPositionError =
        std::max({result.maxPositionError, std::abs(p.x - (2 * u / kUvScale - 1)),
                  std::abs(p.z - (2 * v / kUvScale - 1)), std::abs(p.y - analyticHeight(u, v))});
    const glm::dvec3 n = glm::normalize(glm::dvec3(m.normals[i]));
    const glm::dvec3 want = analyticNormal(u, v);
    const double angle =
        std::atan2(glm::length(glm::cross(n, want)), glm::dot(n, want)) * 180.0 / M_PI;
    normalSum += angle;
    result.maxNormalErrorDeg = std::max(result.maxNormalErrorDeg, angle);
  }
  result.meanNormalErrorDeg = normalSum / double(std::max<size_t>(1, m.positions.size()));
  return result;
}

void expectVerticesOnSurface(const HeightField& height) {
  for (int subdivisions : {1, 4}) {
    for (float rate : {8.0f, 1.0f}) {
      SCOPED_TRACE("subdivisions " + std::to_string(subdivisions) + ", rate " +
                   std::to_string(rate));
      const DicedPlane d = diceSinesPlane(subdivisions, rate, height);
      EXPECT_GT(d.mesh.vertexCount(), 100u);  // really refined
      std::printf("%s, subdivisions %d, rate %.0f: %zu vertices, worst position error %.3g\n",
                  height.describe(), subdivisions, rate, d.mesh.vertexCount(), d.maxPositionError);
      // float positions of size ~1: a few ulps of rounding, no more.
      EXPECT_LT(d.maxPositionError, 1e-5);
    }
  }
}

// The host's {"type": "sines"} field, as a scene would use it. Fails while the dicer looks
// heights up with a footprint of one feature size (dicing.cpp, displace()): the sines field
// returns its exact box-filtered mean, A·sin·sin·sinc²(ω·f/2) = 0.95·h for f = 1/(8k), so
// crests sit 5% (0.0025 here) too low.
TEST(DisplacementAnalyticPlane, EveryVertexLiesOnTheDisplacedSurface) {
  expectVerticesOnSurface(*sinesField());
}

TEST(DisplacementAnalyticPlane, EveryVertexLiesOnThePointSampledSurface) {
  expectVerticesOnSurface(*pointSampledSines());
}

// Mean angular error of the vertex normals at dicing rates 16, 8, 4 and 2 pixels: it must
// fall at every step and end below `finestBoundDeg`. Below rate 2 the dicing stops at the
// field's feature size (1/(8k) in UV, about 2 pixels here) and the count no longer grows:
// eight samples per wavelength limit how close a piecewise-linear surface's normals get.
void expectNormalsConverge(const HeightField& height, double finestBoundDeg) {
  double previousError = 1e9;
  size_t previousTriangles = 0;
  for (float rate : {16.0f, 8.0f, 4.0f, 2.0f}) {
    const DicedPlane d = diceSinesPlane(4, rate, height);
    std::printf("%s, rate %4.0f: %6zu triangles, normal error mean %.3f deg, max %.3f deg\n",
                height.describe(), rate, d.mesh.triangleCount(), d.meanNormalErrorDeg,
                d.maxNormalErrorDeg);
    EXPECT_GT(d.mesh.triangleCount(), previousTriangles) << "rate " << rate;
    EXPECT_LT(d.meanNormalErrorDeg, previousError) << "rate " << rate;
    previousError = d.meanNormalErrorDeg;
    previousTriangles = d.mesh.triangleCount();
  }
  EXPECT_LT(previousError, finestBoundDeg);
}

// Measured mean errors (degrees) at rates 16/8/4/2: host sines 18.3/12.6/5.5/2.75, point-
// sampled sines 18.5/12.5/5.0/2.20 (the host's filtered heights flatten the crests by 5%, see
// EveryVertexLiesOnTheDisplacedSurface). The slopes reach 23°.
TEST(DisplacementAnalyticPlane, VertexNormalsConvergeToTheAnalyticNormal) {
  expectNormalsConverge(*sinesField(), 3.2);
}

TEST(DisplacementAnalyticPlane, PointSampledVertexNormalsConvergeToTheAnalyticNormal) {
  expectNormalsConverge(*pointSampledSines(), 2.5);
}

}  // namespace
}  // namespace relief
