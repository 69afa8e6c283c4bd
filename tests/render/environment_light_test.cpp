// The lat-long environment light against its own definition. The test writes a small,
// strongly non-uniform map (a latitude gradient, a ramp around the horizon so that a mirror
// image differs, a small sun off every axis, a blue spot below the horizon, a black row at
// the nadir; 30 × 12 texels, not 2:1, so a swapped width and height shows) and checks:
//  * eval: every texel centre, through the convention scenes/README.md documents (v = θ/π
//    from +Y, u = 0 along +Z, u growing toward −X, "rotation" right-handed about +Y), returns
//    that texel; a camera looking down −Z sees the map as a panorama viewer shows it, not
//    mirrored;
//  * the pdf integrates to 1 over the sphere, and the pdf a sample returns is pdf(wi);
//  * Pearson's chi-square of sampled directions against the pdf, in θ × φ bins of exact
//    solid angle (half a texel each, so the pdf's per-texel steps and its sinθ Jacobian
//    inside a texel are both resolved), low bins pooled, Šidák-corrected;
//  * furnace-style renders: a Lambertian plane of albedo ρ under the map alone renders
//    (ρ/π) ∫ L(ω) max(0, n·ω) dω, computed here by quadrature of the map, within the
//    render's own standard error, with both integrators, facing up and tilted, with the
//    map turned.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "geometry/scene_geometry.h"
#include "image/image_io.h"
#include "render/camera.h"
#include "render/lights.h"
#include "render/renderer.h"
#include "support/bsdf_harness.h"
#include "support/cli_helpers.h"

namespace relief::test {
namespace {

using nlohmann::json;

constexpr int kW = 30, kH = 12;

// What the map holds at texel (x, y), y = 0 the top row. Computed in float: the EXR stores
// exactly these values.
Color texel(int x, int y) {
  if (y == kH - 1) return Color(0);                // black at the nadir: no sample lands there
  if (x == 8 && y == 3) return Color(70, 45, 25);  // the sun: about a fifth of the power
  if (x == 21 && y == 8) return Color(1, 3, 9);    // below the horizon, toward +X
  const float u = (x + 0.5f) / kW, v = (y + 0.5f) / kH;
  const float sky = (0.2f + 1.6f * (1 - v) * (1 - v)) * (0.4f + 1.2f * u);
  return sky * Color(1.0f, 0.75f, 0.5f);
}

std::string writeMap(const TempDir& dir) {
  Image img;
  img.width = kW;
  img.height = kH;
  img.channels = {"R", "G", "B"};
  img.pixels.resize(size_t(kW) * kH * 3);
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x)
      for (int c = 0; c < 3; ++c) img.at(x, y, c) = texel(x, y)[c];
  const std::string path = (dir / "sky.exr").string();
  writeImage(img, path);
  return path;
}

// The documented convention: map direction of (u, v) is θ = πv from +Y, φ = 2πu from +Z
// toward −X; the map is then turned by `rotationDeg` about +Y (right-handed: +Z toward +X).
glm::dvec3 mapToWorld(double u, double v, double rotationDeg) {
  const double theta = M_PI * v, phi = 2 * M_PI * u;
  const glm::dvec3 m(-std::sin(theta) * std::sin(phi), std::cos(theta),
                     std::sin(theta) * std::cos(phi));
  const double r = rotationDeg * M_PI / 180, c = std::cos(r), s = std::sin(r);
  return {c * m.x + s * m.z, m.y, -s * m.x + c * m.z};
}

glm::dvec2 worldToMap(const glm::dvec3& d, double rotationDeg) {
  const double r = rotationDeg * M_PI / 180, c = std::cos(r), s = std::sin(r);
  const glm::dvec3 m = glm::normalize(glm::dvec3(c * d.x - s * d.z, d.y, s * d.x + c * d.z));
  double phi = std::atan2(-m.x, m.z);
  if (phi < 0) phi += 2 * M_PI;
  return {phi / (2 * M_PI), std::acos(std::clamp(m.y, -1.0, 1.0)) / M_PI};
}

// How far (u, v) lies from the nearest texel edge, in texels: directions closer than float
// rounding to an edge may be given to either neighbour.
double edgeDistance(const glm::dvec2& uv) {
  const double fx = uv.x * kW, fy = uv.y * kH;
  return std::min(std::abs(fx - std::round(fx)), std::abs(fy - std::round(fy)));
}

Color texelAt(const glm::dvec2& uv) {
  return texel(std::min(int(uv.x * kW), kW - 1), std::min(int(uv.y * kH), kH - 1));
}

json environment(double rotationDeg) {
  return {{"type", "environment"}, {"file", "sky.exr"}, {"rotation", rotationDeg}};
}

// The light as the renderer builds it, from a scene with the map in `dir`.
struct EnvironmentFixture {
  Scene scene;
  std::unique_ptr<SceneGeometry> geometry;
  std::unique_ptr<LightSet> lights;
  const Light* env = nullptr;

  EnvironmentFixture(const TempDir& dir, double rotationDeg) {
    const json s = {
        {"render", {{"width", 8}, {"height", 8}, {"spp", 1}}},
        {"materials", {{"grey", {{"type", "diffuse"}, {"color", 0.5}}}}},
        {"lights", json::array({environment(rotationDeg)})},
        {"objects", json::array({{{"type", "plane"}, {"size", 1}, {"material", "grey"}}})}};
    scene = loadScene(writeSceneFile(dir / "scene.json", s));
    geometry = std::make_unique<SceneGeometry>(scene, makeCamera(scene));
    lights = std::make_unique<LightSet>(scene, *geometry);
    env = lights->environment();
  }
  float pdf(const glm::dvec3& d) const {
    return env->pdf(glm::vec3(0), glm::vec3(d), 0, glm::vec3(0));
  }
};

std::string str(const Color& c) {
  return "(" + std::to_string(c.x) + ", " + std::to_string(c.y) + ", " + std::to_string(c.z) + ")";
}

// One failure per colour, naming the direction.
void expectColorEq(const Color& got, const Color& want, const std::string& where) {
  EXPECT_TRUE(got == want) << where << ": got " << str(got) << ", want " << str(want);
}

std::string describeTexel(const glm::dvec3& d, double rotationDeg) {
  const glm::dvec2 uv = worldToMap(d, rotationDeg);
  return "direction (" + std::to_string(d.x) + ", " + std::to_string(d.y) + ", " +
         std::to_string(d.z) + "), rotation " + std::to_string(rotationDeg) + ": texel (" +
         std::to_string(int(uv.x * kW)) + ", " + std::to_string(int(uv.y * kH)) + ")";
}

class EnvironmentMap : public ::testing::TestWithParam<double> {};  // the rotation

TEST_P(EnvironmentMap, EvalReturnsTheTexelAtEachDirection) {
  TempDir dir("relief-envlight");
  writeMap(dir);
  const double rotation = GetParam();
  const EnvironmentFixture f(dir, rotation);
  ASSERT_NE(f.env, nullptr);
  int wrong = 0;
  std::string firstWrong;
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) {
      const glm::dvec3 d = mapToWorld((x + 0.5) / kW, (y + 0.5) / kH, rotation);
      const Color got = f.env->escaped(glm::vec3(d));
      if (got != texel(x, y) || f.lights->escaped(glm::vec3(d)) != got) {
        if (wrong++ == 0)
          firstWrong = describeTexel(d, rotation) + " holds " + str(texel(x, y)) + ", eval gives " +
                       str(got);
      }
    }
  EXPECT_EQ(wrong, 0) << wrong << " of " << kW * kH
                      << " texel centres wrong; first: " << firstWrong;
}

// The convention in words, one direction at a time (unturned map): +Y is the top row, −Y
// the bottom; the seam u = 0 lies along +Z; u = 0.25 along −X, 0.5 along −Z, 0.75 along +X.
TEST(EnvironmentMapOrientation, DocumentedAnchors) {
  TempDir dir("relief-envlight");
  writeMap(dir);
  const EnvironmentFixture f(dir, 0);
  const float e = 0.01f;  // off the edges between texels
  struct Anchor {
    glm::vec3 d;
    int x, y;
  } anchors[] = {
      {{0, 1, e}, 0, 0},                // zenith: top row
      {{e, -1, 0.3f * e}, 0, kH - 1},   // nadir: bottom row (any column)
      {{-e, -e, 1}, 0, kH / 2},         // just past +Z toward −X: first column, below horizon
      {{e, -e, 1}, kW - 1, kH / 2},     // just before +Z: last column
      {{e, e, 1}, kW - 1, kH / 2 - 1},  // and above the horizon: the row above
      {{-1, -e, 0}, kW / 4, kH / 2},    // −X: u = 0.25
      {{e, -e, -1}, kW / 2, kH / 2},    // −Z, a little toward +X: u just above 0.5
      {{-e, -e, -1}, kW / 2 - 1, kH / 2},
      {{1, -e, 0}, 3 * kW / 4, kH / 2},  // +X: u = 0.75
  };
  for (const Anchor& a : anchors) {
    const glm::vec3 d = glm::normalize(a.d);
    const Color want = a.y == kH - 1 ? Color(0) : texel(a.x, a.y);
    expectColorEq(f.env->escaped(d), want,
                  "direction (" + std::to_string(d.x) + ", " + std::to_string(d.y) + ", " +
                      std::to_string(d.z) + ") should show texel (" + std::to_string(a.x) + ", " +
                      std::to_string(a.y) + ")");
  }
  // Turned by 90° about +Y, the seam moves from +Z to +X.
  const EnvironmentFixture turned(dir, 90);
  expectColorEq(turned.env->escaped(glm::normalize(glm::vec3(1, -e, e))), texel(0, kH / 2),
                "rotation 90: just past +X toward +Z should show the first column");
  expectColorEq(turned.env->escaped(glm::normalize(glm::vec3(1, -e, -e))), texel(kW - 1, kH / 2),
                "rotation 90: just before +X should show the last column");
}

// Through the camera: looking down −Z with +Y up, the right of the image is +X, and the map
// must read left to right as in an image viewer (u increasing to the right), top row up.
// Every pixel whose footprint lies inside one texel must show exactly that texel (box
// filter: every sample stays in its pixel).
TEST(EnvironmentMapOrientation, CameraSeesTheMapUnmirrored) {
  TempDir dir("relief-envlight");
  writeMap(dir);
  const int w = 64, h = 32;
  const float fov = 60;
  const json s = {
      {"render",
       {{"width", w}, {"height", h}, {"spp", 4}, {"filter", "box"}, {"integrator", "path"}}},
      {"camera",
       {{"position", {0, 0, 0}}, {"look_at", {0, 0, -1}}, {"up", {0, 1, 0}}, {"fov", fov}}},
      {"materials", {{"grey", {{"type", "diffuse"}, {"color", 0.5}}}}},
      {"lights", json::array({environment(0)})},
      // Behind the camera, out of view (a scene needs an object).
      {"objects",
       json::array(
           {{{"type", "plane"}, {"size", 1}, {"position", {0, 0, 50}}, {"material", "grey"}}})}};
  const RenderResult r = renderSceneJson(s, dir);
  const Camera camera =
      Camera::lookAt(glm::vec3(0), glm::vec3(0, 0, -1), glm::vec3(0, 1, 0), fov, w, h);
  const char* rgb[3] = {"R", "G", "B"};
  int checked = 0, wrong = 0;
  std::string firstWrong;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const glm::dvec2 uv0 = worldToMap(glm::dvec3(camera.generate(x + 0.5f, y + 0.5f).d), 0);
      bool oneTexel = true;
      for (float cy : {0.0f, 1.0f})
        for (float cx : {0.0f, 1.0f}) {
          const glm::dvec2 uv = worldToMap(glm::dvec3(camera.generate(x + cx, y + cy).d), 0);
          oneTexel &= int(uv.x * kW) == int(uv0.x * kW) && int(uv.y * kH) == int(uv0.y * kH);
        }
      if (!oneTexel) continue;
      ++checked;
      const Color want = texelAt(uv0);
      for (int c = 0; c < 3; ++c)
        if (std::abs(channel(r.image, x, y, rgb[c]) - want[c]) > 1e-6f * want[c]) {
          if (wrong++ == 0)
            firstWrong = "pixel (" + std::to_string(x) + ", " + std::to_string(y) + ") shows " +
                         std::to_string(channel(r.image, x, y, rgb[c])) + ", texel (" +
                         std::to_string(int(uv0.x * kW)) + ", " + std::to_string(int(uv0.y * kH)) +
                         ") holds " + std::to_string(want[c]);
          break;
        }
    }
  EXPECT_GT(checked, w * h / 2) << "most pixels should lie inside one texel";
  EXPECT_EQ(wrong, 0) << wrong << " of " << checked << " pixels wrong; first: " << firstWrong;
}

// ---------------------------------------------------------------------------------------
// The pdf and the sampling.

constexpr int kThetaBins = 2 * kH, kPhiBins = 2 * kW;  // half a texel each

// Bins in world θ (from +Y) and φ = atan2(−x, z) ∈ [0, 2π). With the map turned by a
// multiple of half a texel (12° / 2 = 6°), texel edges fall on bin edges.
int binOf(const glm::dvec3& d) {
  const double theta = std::acos(std::clamp(d.y / glm::length(d), -1.0, 1.0));
  double phi = std::atan2(-d.x, d.z);
  if (phi < 0) phi += 2 * M_PI;
  const int i = std::clamp(int(theta / M_PI * kThetaBins), 0, kThetaBins - 1);
  const int j = std::clamp(int(phi / (2 * M_PI) * kPhiBins), 0, kPhiBins - 1);
  return i * kPhiBins + j;
}

glm::dvec3 binDirection(double theta, double phi) {
  return {-std::sin(theta) * std::sin(phi), std::cos(theta), std::sin(theta) * std::cos(phi)};
}

// ∫ pdf dω over each bin: 4 × 4 Gauss-Legendre nodes of pdf · sinθ in (θ, φ). Where the
// pdf is the texel's constant over the exact solid angle (pdf · sinθ constant), any nodes
// inside the bin give the exact integral.
std::vector<double> binProbabilities(const EnvironmentFixture& f) {
  const double x[4] = {-0.8611363115940526, -0.3399810435848563, 0.3399810435848563,
                       0.8611363115940526};
  const double wgt[4] = {0.3478548451374538, 0.6521451548625461, 0.6521451548625461,
                         0.3478548451374538};
  const double dTheta = M_PI / kThetaBins, dPhi = 2 * M_PI / kPhiBins;
  std::vector<double> p(kThetaBins * kPhiBins, 0.0);
  for (int i = 0; i < kThetaBins; ++i)
    for (int j = 0; j < kPhiBins; ++j) {
      double sum = 0;
      for (int a = 0; a < 4; ++a)
        for (int b = 0; b < 4; ++b) {
          const double theta = (i + 0.5 + 0.5 * x[a]) * dTheta;
          const double phi = (j + 0.5 + 0.5 * x[b]) * dPhi;
          sum += wgt[a] * wgt[b] * f.pdf(binDirection(theta, phi)) * std::sin(theta);
        }
      p[i * kPhiBins + j] = sum * 0.25 * dTheta * dPhi;
    }
  return p;
}

TEST_P(EnvironmentMap, PdfIntegratesToOne) {
  TempDir dir("relief-envlight");
  writeMap(dir);
  const EnvironmentFixture f(dir, GetParam());
  double total = 0, black = 0;
  const std::vector<double> p = binProbabilities(f);
  for (int b = 0; b < int(p.size()); ++b) {
    total += p[b];
    if (b / kPhiBins >= kThetaBins - 2) black += p[b];  // the bottom texel row
  }
  EXPECT_NEAR(total, 1.0, 1e-4);
  EXPECT_EQ(black, 0.0) << "the black nadir row must have zero pdf";
}

TEST_P(EnvironmentMap, SampledPdfAndRadianceMatchTheDirection) {
  TempDir dir("relief-envlight");
  writeMap(dir);
  const double rotation = GetParam();
  const EnvironmentFixture f(dir, rotation);
  Pcg32 rng(21);
  int failed = 0, checked = 0, nearEdge = 0, pdfWrong = 0, radianceWrong = 0;
  double maxPdfError = 0;  // relative
  std::string firstWrong;
  for (int k = 0; k < 100000; ++k) {
    LightSample ls;
    if (!f.env->sample(glm::vec3(0), rng.next2(), &ls)) {
      ++failed;
      continue;
    }
    ASSERT_FALSE(ls.delta);
    ASSERT_TRUE(std::isinf(ls.dist));
    ASSERT_NEAR(glm::length(ls.wi), 1.0f, 1e-5f);
    const glm::dvec3 d(ls.wi);
    const glm::dvec2 uv = worldToMap(d, rotation);
    if (edgeDistance(uv) < 1e-4) {  // float rounding may pick either neighbour
      ++nearEdge;
      continue;
    }
    ++checked;
    const float pdf = f.pdf(d);
    maxPdfError = std::max(maxPdfError, std::abs(double(ls.pdf) - pdf) / pdf);
    if (!(std::abs(ls.pdf - pdf) <= 1e-4f * pdf)) {
      if (pdfWrong++ == 0)
        firstWrong = describeTexel(d, rotation) + ": sample pdf " + std::to_string(ls.pdf) +
                     ", pdf(wi) " + std::to_string(pdf);
    }
    const Color want = texelAt(uv);
    for (int c = 0; c < 3; ++c)
      if (ls.L[c] != want[c]) {
        if (radianceWrong++ == 0)
          firstWrong += "; " + describeTexel(d, rotation) + ": sample L[" + std::to_string(c) +
                        "] " + std::to_string(ls.L[c]) + ", texel " + std::to_string(want[c]);
        break;
      }
  }
  EXPECT_EQ(failed, 0);
  EXPECT_LT(nearEdge, 100);
  EXPECT_GT(checked, 99000);
  EXPECT_EQ(pdfWrong, 0) << "largest relative difference " << maxPdfError << "; " << firstWrong;
  EXPECT_EQ(radianceWrong, 0) << firstWrong;
}

TEST_P(EnvironmentMap, SampledDirectionsFollowThePdf) {
  TempDir dir("relief-envlight");
  writeMap(dir);
  const EnvironmentFixture f(dir, GetParam());
  const int samples = 400000;
  std::vector<double> observed(kThetaBins * kPhiBins, 0.0);
  Pcg32 rng(5);
  int failed = 0;
  for (int k = 0; k < samples; ++k) {
    LightSample ls;
    if (!f.env->sample(glm::vec3(0), rng.next2(), &ls)) {
      ++failed;
      continue;
    }
    observed[binOf(glm::dvec3(ls.wi))] += 1;
  }
  std::vector<double> expected = binProbabilities(f);
  for (double& e : expected) e *= samples;
  const PearsonTest t = pearsonChiSquare(observed, expected, /*minExpected=*/5,
                                         /*significance=*/0.01, /*testCount=*/3);
  RecordProperty("chi2", std::to_string(t.statistic));
  RecordProperty("dof", std::to_string(t.degreesOfFreedom));
  RecordProperty("p_value", std::to_string(t.pValue));
  EXPECT_EQ(failed, 0);
  EXPECT_EQ(t.zeroExpectedHits, 0) << "samples where the pdf is zero";
  EXPECT_GT(t.degreesOfFreedom, 500);
  EXPECT_TRUE(t.passed) << "chi2 = " << t.statistic << ", dof = " << t.degreesOfFreedom
                        << ", p = " << t.pValue << " (threshold " << t.threshold << ")";
}

// A constant sky sampled from a surface (Light::sampleFrom): cosine-weighted about the
// normal with a uniform share over the sphere. Sampled directions follow pdfFrom (chi-square
// against bins integrated by a 24 × 24 midpoint rule each), pdfFrom integrates to 1, and the
// sample's pdf is pdfFrom of its direction.
TEST(ConstantEnvironment, SurfaceSamplesFollowTheirPdf) {
  TempDir dir("relief-envlight");
  const json s = {
      {"render", {{"width", 8}, {"height", 8}, {"spp", 1}}},
      {"materials", {{"grey", {{"type", "diffuse"}, {"color", 0.5}}}}},
      {"lights", json::array({{{"type", "environment"}, {"radiance", 0.7}}})},
      {"objects", json::array({{{"type", "plane"}, {"size", 1}, {"material", "grey"}}})}};
  const Scene scene = loadScene(writeSceneFile(dir / "scene.json", s));
  SceneGeometry geometry(scene, makeCamera(scene));
  LightSet lights(scene, geometry);
  const Light* env = lights.environment();
  ASSERT_NE(env, nullptr);
  const glm::vec3 n = glm::normalize(glm::vec3(0.3f, 0.8f, -0.5f));
  auto pdf = [&](const glm::dvec3& d) {
    return double(env->pdfFrom(glm::vec3(0), n, glm::vec3(d), 0, glm::vec3(0)));
  };
  std::vector<double> expected(kThetaBins * kPhiBins, 0.0);
  const double dTheta = M_PI / kThetaBins, dPhi = 2 * M_PI / kPhiBins;
  const int q = 24;
  double total = 0;
  for (int i = 0; i < kThetaBins; ++i)
    for (int j = 0; j < kPhiBins; ++j) {
      double sum = 0;
      for (int a = 0; a < q; ++a)
        for (int b = 0; b < q; ++b) {
          const double theta = (i + (a + 0.5) / q) * dTheta, phi = (j + (b + 0.5) / q) * dPhi;
          sum += pdf(binDirection(theta, phi)) * std::sin(theta);
        }
      expected[i * kPhiBins + j] = sum * dTheta * dPhi / (q * q);
      total += expected[i * kPhiBins + j];
    }
  EXPECT_NEAR(total, 1.0, 1e-3);
  const int samples = 400000;
  std::vector<double> observed(expected.size(), 0.0);
  Pcg32 rng(17);
  int failed = 0, pdfWrong = 0, below = 0;
  for (int k = 0; k < samples; ++k) {
    LightSample ls;
    if (!env->sampleFrom(glm::vec3(0), n, rng.next2(), &ls)) {
      ++failed;
      continue;
    }
    EXPECT_EQ(ls.L, Color(0.7f));
    // The mixture's density in closed form: a quarter uniform, the rest cosine about n.
    const double want = 0.25 / (4 * M_PI) + 0.75 * std::max(0.0f, glm::dot(ls.wi, n)) / M_PI;
    if (std::abs(ls.pdf - want) > 1e-4 * want) ++pdfWrong;
    below += glm::dot(ls.wi, n) < 0;
    observed[binOf(glm::dvec3(ls.wi))] += 1;
  }
  for (double& e : expected) e *= samples;
  const PearsonTest t = pearsonChiSquare(observed, expected, 5, 0.01, 1);
  EXPECT_EQ(failed, 0);
  EXPECT_EQ(pdfWrong, 0);
  // The uniform share: a quarter of the samples are uniform, half of those below.
  EXPECT_NEAR(double(below) / samples, 0.125, 0.005);
  EXPECT_TRUE(t.passed) << "chi2 = " << t.statistic << ", dof = " << t.degreesOfFreedom
                        << ", p = " << t.pValue;
  // Without a surface: uniform over the sphere, as sample().
  EXPECT_FLOAT_EQ(env->pdfFrom(glm::vec3(0), glm::vec3(0), n, 0, glm::vec3(0)), 0.25f / kPi);
}

// Unturned, and turned by 90° and −42° (7.5 and −3.5 texels: the half-texel bins stay on
// the texel edges).
constexpr double kRotations[] = {0.0, 90.0, -42.0};
INSTANTIATE_TEST_SUITE_P(Rotations, EnvironmentMap, ::testing::ValuesIn(kRotations),
                         [](const ::testing::TestParamInfo<double>& info) {
                           const int r = int(info.param);
                           return "Rotation" + std::string(r < 0 ? "Minus" : "") +
                                  std::to_string(std::abs(r));
                         });

// ---------------------------------------------------------------------------------------
// Furnace-style renders.

const Color kAlbedo(0.9f, 0.7f, 0.5f);

// (ρ/π) ∫ L(ω) max(0, n·ω) dω over the map: per texel, a 32 × 32 midpoint rule in (θ, φ)
// of max(0, n·ω) sinθ (smooth but for the kink at the horizon of n).
glm::dvec3 planeRadiance(const glm::dvec3& n, double rotationDeg) {
  constexpr int m = 32;
  const double dTheta = M_PI / kH / m, dPhi = 2 * M_PI / kW / m;
  glm::dvec3 sum(0);
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) {
      double weight = 0;
      for (int a = 0; a < m; ++a)
        for (int b = 0; b < m; ++b) {
          const double v = (y + (a + 0.5) / m) / kH, u = (x + (b + 0.5) / m) / kW;
          const double cosine = glm::dot(n, mapToWorld(u, v, rotationDeg));
          if (cosine > 0) weight += cosine * std::sin(M_PI * v);
        }
      sum += glm::dvec3(texel(x, y)) * (weight * dTheta * dPhi);
    }
  return glm::dvec3(kAlbedo) / M_PI * sum;
}

// Two-sided normal quantile by bisection on erfc: P(|Z| > z) = alpha.
double normalQuantile(double alpha) {
  double lo = 0, hi = 40;
  for (int k = 0; k < 200; ++k) {
    const double mid = 0.5 * (lo + hi);
    (std::erfc(mid / std::sqrt(2.0)) > alpha ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

struct FurnaceCase {
  const char* name;
  const char* integrator;
  double tiltXDeg, tiltZDeg;  // the plane's "rotation" about X, then Z
  double rotationDeg;         // the map's
};

void PrintTo(const FurnaceCase& c, std::ostream* os) {
  *os << c.name;
}

constexpr int kFurnaceCases = 6;

class EnvironmentFurnace : public ::testing::TestWithParam<FurnaceCase> {};

TEST_P(EnvironmentFurnace, LambertianPlaneMatchesQuadrature) {
  const FurnaceCase& c = GetParam();
  TempDir dir("relief-envlight");
  writeMap(dir);
  // +Y turned about X by a, then about Z by b.
  const double a = c.tiltXDeg * M_PI / 180, b = c.tiltZDeg * M_PI / 180;
  const glm::dvec3 n(-std::cos(a) * std::sin(b), std::cos(a) * std::cos(b), std::sin(a));
  const glm::dvec3 eye = 3.0 * n;
  const json s = {
      {"render",
       {{"width", 24},
        {"height", 24},
        {"spp", 64},
        {"integrator", c.integrator},
        {"max_depth", 8},
        {"filter", "box"},
        {"seed", 9}}},
      {"camera",
       {{"position", {eye.x, eye.y, eye.z}},
        {"look_at", {0, 0, 0}},
        {"up", {0, 0, -1}},
        {"fov", 30}}},
      {"materials",
       {{"white", {{"type", "diffuse"}, {"color", {kAlbedo.x, kAlbedo.y, kAlbedo.z}}}}}},
      {"lights", json::array({environment(c.rotationDeg)})},
      {"objects", json::array({{{"type", "plane"},
                                {"size", {20, 20}},
                                {"rotation", {c.tiltXDeg, 0, c.tiltZDeg}},
                                {"material", "white"}}})}};
  const RenderResult r = renderSceneJson(s, dir);
  const Image& img = r.image;
  const char* rgb[3] = {"R", "G", "B"};
  const char* var[3] = {"variance.R", "variance.G", "variance.B"};
  glm::dvec3 sum(0), varSum(0);
  int pixels = 0;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) {
      ASSERT_EQ(channel(img, x, y, "A"), 1.0f) << "the plane should fill the frame";
      // The scene's plane normal is the one the quadrature uses.
      ASSERT_NEAR(channel(img, x, y, "N.X"), n.x, 1e-4);
      ASSERT_NEAR(channel(img, x, y, "N.Y"), n.y, 1e-4);
      ASSERT_NEAR(channel(img, x, y, "N.Z"), n.z, 1e-4);
      for (int k = 0; k < 3; ++k) {
        sum[k] += channel(img, x, y, rgb[k]);
        varSum[k] += channel(img, x, y, var[k]);
      }
      ++pixels;
    }
  EXPECT_EQ(r.stats.rays.nonFinite, 0u);
  // Every pixel has the same expectation (a distant map over a flat plane): the mean over
  // the pixels, with its standard error from the per-pixel variance of the mean. Šidák over
  // every channel of every case, 1% in all.
  const glm::dvec3 expected = planeRadiance(n, c.rotationDeg);
  const double z = normalQuantile(1 - std::pow(0.99, 1.0 / (3 * kFurnaceCases)));
  for (int k = 0; k < 3; ++k) {
    const double mean = sum[k] / pixels, stdError = std::sqrt(varSum[k]) / pixels;
    RecordProperty(std::string("mean_") + rgb[k], std::to_string(mean));
    RecordProperty(std::string("std_error_") + rgb[k], std::to_string(stdError));
    RecordProperty(std::string("quadrature_") + rgb[k], std::to_string(expected[k]));
    EXPECT_LT(std::abs(mean - expected[k]), z * stdError)
        << rgb[k] << ": rendered " << mean << " ± " << stdError << ", quadrature " << expected[k]
        << " (z = " << z << ")";
    EXPECT_LT(stdError, 0.02 * expected[k]) << "too noisy to tell anything";
  }
}

INSTANTIATE_TEST_SUITE_P(
    PlaneUnderMap, EnvironmentFurnace,
    // Tilted toward −X, where the sun is; then toward +Z as well under the map turned by
    // 90° (which puts the sun near +Z): a mirrored or wrongly turned map changes both a lot.
    ::testing::Values(FurnaceCase{"PathUp", "path", 0, 0, 0},
                      FurnaceCase{"PathTilted", "path", 0, 50, 0},
                      FurnaceCase{"PathTiltedTurned", "path", 30, 50, 90},
                      FurnaceCase{"WhittedUp", "whitted", 0, 0, 0},
                      FurnaceCase{"WhittedTilted", "whitted", 0, 50, 0},
                      FurnaceCase{"WhittedTiltedTurned", "whitted", 30, 50, 90}),
    [](const ::testing::TestParamInfo<FurnaceCase>& info) { return std::string(info.param.name); });

}  // namespace
}  // namespace relief::test
