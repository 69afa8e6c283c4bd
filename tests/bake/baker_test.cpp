// relief bake (renderer/src/bake/baker.h) through its C++ API: analytic normals of a known
// relief, LOW baked onto itself, the miss/padding fill, and the errors for bad input.
#include "bake/baker.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/error.h"
#include "image/image_io.h"
#include "scene/procedural.h"
#include "scene/tangents.h"
#include "support/cli_helpers.h"
#include "support/relief_helpers.h"
#include "textures/normalmap_from_height.h"

namespace relief::test {
namespace {

constexpr double kPiD = 3.14159265358979323846;

Scene sceneOf(Mesh mesh, const std::string& name) {
  Scene s;
  s.path = name;
  mesh.name = name;
  s.meshes.push_back(std::move(mesh));
  s.instances.push_back(MeshInstance{0, glm::mat4(1)});
  return s;
}

// The 2 × 2 quad in XZ (normal +Y), u = (x + 1)/2, v = (z + 1)/2: the slides' averaged
// tangents, as relief gives primitives.
Mesh lowQuad() {
  Mesh m;
  m.positions = {{-1, 0, -1}, {1, 0, -1}, {-1, 0, 1}, {1, 0, 1}};
  m.normals.assign(4, glm::vec3(0, 1, 0));
  for (const auto& p : m.positions) m.uvs.push_back({(p.x + 1) / 2, (p.z + 1) / 2});
  m.indices = {0, 2, 1, 1, 2, 3};
  computeTangentsAveraged(m);
  return m;
}

// y = A sin(2πk u) sin(2πk v) over the quad, on an n × n grid with the analytic normals.
struct Sines {
  double amplitude = 0.05, k = 2;
  double height(double x, double z) const {
    const double u = (x + 1) / 2, v = (z + 1) / 2;
    return amplitude * std::sin(2 * kPiD * k * u) * std::sin(2 * kPiD * k * v);
  }
  glm::dvec3 normal(double x, double z) const {
    const double u = (x + 1) / 2, v = (z + 1) / 2, w = 2 * kPiD * k;
    // d/dx = d/du · du/dx with du/dx = 1/2.
    const double hx = amplitude * w * std::cos(w * u) * std::sin(w * v) * 0.5;
    const double hz = amplitude * w * std::sin(w * u) * std::cos(w * v) * 0.5;
    return glm::normalize(glm::dvec3(-hx, 1, -hz));
  }
};

Mesh highSines(const Sines& s, int n) {
  Mesh m;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      const double x = -1 + 2.0 * i / n, z = -1 + 2.0 * j / n;
      m.positions.push_back(glm::vec3(x, s.height(x, z), z));
      m.normals.push_back(glm::vec3(s.normal(x, z)));
    }
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const uint32_t a = j * (n + 1) + i, b = a + 1, c = a + n + 1, d = c + 1;
      m.indices.insert(m.indices.end(), {a, c, b, b, c, d});
    }
  return m;
}

// The quad's tangent frame: T = +X, N = +Y, B = N × T = −Z (the glTF bitangent, toward −v).
glm::dvec3 quadTangentSpace(const glm::dvec3& n) {
  return {n.x, -n.z, n.y};
}

TEST(Bake, SinesReliefMatchesTheAnalyticNormals) {
  const Sines sines;
  const Scene low = sceneOf(lowQuad(), "low quad"), high = sceneOf(highSines(sines, 512), "high");
  BakeOptions o;
  o.width = o.height = 64;
  o.quiet = true;
  const BakeResult r = bake(low, high, o);
  EXPECT_EQ(r.coveredTexels, 64u * 64u);
  EXPECT_EQ(r.missedTexels, 0u);
  EXPECT_EQ(r.flippedNormals, 0u);
  double worst = 0, steepest = 0;
  double heightError = 0;
  std::vector<float> analytic(64 * 64 * 3);
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x) {
      const double u = (x + 0.5) / 64, v = (y + 0.5) / 64;
      const glm::dvec3 n = sines.normal(2 * u - 1, 2 * v - 1);
      const glm::dvec3 expected = quadTangentSpace(n);
      const glm::dvec3 got(r.normals[y * 64 + x]);
      worst = std::max(worst, angleDegrees(expected, got));
      steepest = std::max(steepest, angleDegrees(expected, glm::dvec3(0, 0, 1)));
      heightError = std::max(heightError,
                             std::abs(r.heights[y * 64 + x] - sines.height(2 * u - 1, 2 * v - 1)));
      for (int c = 0; c < 3; ++c) analytic[(y * 64 + x) * 3 + c] = float(expected[c]);
    }
  EXPECT_GT(steepest, 15.0) << "the relief must tilt the normals for the test to mean much";
  // The 512² mesh interpolates normals linearly: about 0.01° off the analytic surface.
  EXPECT_LT(worst, 0.05) << "degrees";
  EXPECT_LT(heightError, 1e-4);

  // Written as an 8-bit PNG and read back, every component is within the quantisation bound:
  // half a code of the encoding ½(n + 1), i.e. 1/255 of n, plus the 0.05° above.
  TempDir dir("relief-bake");
  OIIO::ImageBuf encoded(OIIO::ImageSpec(64, 64, 3, OIIO::TypeFloat));
  std::vector<float> values(64 * 64 * 3);
  for (size_t i = 0; i < r.normals.size(); ++i)
    for (int c = 0; c < 3; ++c) values[3 * i + c] = 0.5f * (r.normals[i][c] + 1);
  encoded.set_pixels(OIIO::ROI(0, 64, 0, 64, 0, 1, 0, 3), OIIO::TypeFloat, values.data());
  const std::string png = (dir / "n.png").string();
  writeNormalMap(encoded, png, 8);
  const Image back = readImage(png);
  double worstComponent = 0;
  for (size_t i = 0; i < analytic.size(); ++i)
    worstComponent = std::max(worstComponent, std::abs((2.0 * back.pixels[i] - 1) - analytic[i]));
  EXPECT_LE(worstComponent, 1.0 / 255 + 1e-3);
}

// The same relief over a quad whose UVs are turned a quarter: u runs along +Z and v along −X,
// so T = +Z, B = N × T = +X and a world normal n reads (n.z, n.x, n.y). A frame with the wrong
// bitangent sign or the axes swapped fails this where the axis-aligned layout cannot tell.
// Checked for the slides' averaged tangents, MikkTSpace and no tangents (dP/du per triangle).
TEST(Bake, TurnedUvLayoutUsesTheNormalmapFrame) {
  const Sines sines;
  const Scene high = sceneOf(highSines(sines, 512), "high");
  for (int variant = 0; variant < 3; ++variant) {
    Mesh low = lowQuad();
    for (size_t i = 0; i < low.positions.size(); ++i)
      low.uvs[i] = {(low.positions[i].z + 1) / 2, (1 - low.positions[i].x) / 2};
    low.tangents.clear();
    if (variant == 0) computeTangentsAveraged(low);
    if (variant == 1) computeTangentsMikk(low);
    BakeOptions o;
    o.width = o.height = 32;
    o.quiet = true;
    const BakeResult r = bake(sceneOf(low, "turned"), high, o);
    double worst = 0;
    for (int y = 0; y < 32; ++y)
      for (int x = 0; x < 32; ++x) {
        const double u = (x + 0.5) / 32, v = (y + 0.5) / 32;
        const glm::dvec3 n = sines.normal(1 - 2 * v, 2 * u - 1);
        worst = std::max(
            worst, angleDegrees(glm::dvec3(n.z, n.x, n.y), glm::dvec3(r.normals[y * 32 + x])));
      }
    EXPECT_LT(worst, 0.05) << "tangents variant " << variant;
  }
}

TEST(Bake, LowOntoItselfIsTheFlatMap) {
  Mesh sphere = makeSphere({{"radius", 1.0}, {"segments", 24}, {"rings", 12}}, "sphere");
  computeTangentsMikk(sphere);
  const Scene low = sceneOf(sphere, "low"), high = sceneOf(sphere, "high");
  BakeOptions o;
  o.width = o.height = 96;
  o.samples = 4;
  o.quiet = true;
  const BakeResult r = bake(low, high, o);
  EXPECT_GT(r.coveredTexels, size_t(0.85 * 96 * 96));  // the pole triangles cover half a row each
  EXPECT_EQ(r.missedTexels, 0u);
  double worst = 0, worstHeight = 0;
  for (size_t i = 0; i < r.state.size(); ++i) {
    if (r.state[i] != TexelState::Hit) continue;
    worst = std::max(worst, angleDegrees(glm::dvec3(r.normals[i]), glm::dvec3(0, 0, 1)));
    worstHeight = std::max(worstHeight, double(std::abs(r.heights[i])));
  }
  // (0.5, 0.5, 1.0) encoded, far inside one 8-bit code (0.22°).
  EXPECT_LT(worst, 0.01) << "degrees";
  EXPECT_LT(worstHeight, 1e-5);
}

TEST(Bake, ObjectSpaceGivesTheHighNormalItself) {
  const Sines sines;
  const Scene low = sceneOf(lowQuad(), "low"), high = sceneOf(highSines(sines, 256), "high");
  BakeOptions o;
  o.width = o.height = 16;
  o.space = BakeOptions::Space::Object;
  o.cageHit = BakeOptions::CageHit::Outside;
  o.quiet = true;
  const BakeResult r = bake(low, high, o);
  double worst = 0;
  for (int y = 0; y < 16; ++y)
    for (int x = 0; x < 16; ++x) {
      const glm::dvec3 n = sines.normal(2 * (x + 0.5) / 16 - 1, 2 * (y + 0.5) / 16 - 1);
      worst = std::max(worst, angleDegrees(n, glm::dvec3(r.normals[y * 16 + x])));
    }
  EXPECT_LT(worst, 0.1);
}

TEST(Bake, AmbientOcclusionDarkensOnlyWhatIsOccluded) {
  // A flat HIGH sees the whole sky (AO = 1); a box wall next to part of it darkens that part.
  Mesh flat = lowQuad();
  Mesh wall;
  wall.positions = {{0.2f, 0, -1}, {0.2f, 0, 1}, {0.2f, 2, -1}, {0.2f, 2, 1}};
  wall.indices = {0, 1, 2, 2, 1, 3};
  Scene high = sceneOf(flat, "high");
  high.meshes.push_back(wall);
  high.instances.push_back(MeshInstance{1, glm::mat4(1)});
  BakeOptions o;
  o.width = o.height = 32;
  o.aoSamples = 64;
  o.aoDistance = 10;
  o.cageDistance = 0.05f;
  o.quiet = true;
  const BakeResult r = bake(sceneOf(lowQuad(), "low"), high, o);
  ASSERT_EQ(r.occlusion.size(), 32u * 32u);
  // Columns far left of the wall (x = −0.9) vs right next to it (x just below 0.2).
  const float far = r.occlusion[16 * 32 + 1], near = r.occlusion[16 * 32 + 17];
  EXPECT_GT(far, 0.8f);    // the wall 1.1 away still takes a little of the sky
  EXPECT_LT(near, 0.65f);  // half the hemisphere is behind the wall: about 0.5
  EXPECT_GT(near, 0.35f);
}

TEST(Bake, DilationFillsMissesAndPadsIslands) {
  // 7 × 1 strip: [U U H M H U U] with values 1 and 3 at the hits.
  const std::vector<TexelState> state = {
      TexelState::Uncovered, TexelState::Uncovered, TexelState::Hit,      TexelState::Miss,
      TexelState::Hit,       TexelState::Uncovered, TexelState::Uncovered};
  std::vector<float> v = {9, 9, 1, 0, 3, 9, 9};
  dilate(7, 1, state, 1, &v);
  EXPECT_FLOAT_EQ(v[3], 2.0f);  // the miss: mean of both neighbours
  EXPECT_FLOAT_EQ(v[1], 1.0f);  // one texel of padding each side
  EXPECT_FLOAT_EQ(v[5], 3.0f);
  EXPECT_FLOAT_EQ(v[0], 9.0f);  // beyond the padding: background kept
  EXPECT_FLOAT_EQ(v[6], 9.0f);
  // A miss far inside an island is still filled, however many passes it takes.
  std::vector<TexelState> island(9, TexelState::Miss);
  island[0] = TexelState::Hit;
  std::vector<float> w(9, 0.0f);
  w[0] = 5;
  dilate(9, 1, island, 0, &w);
  for (float x : w) EXPECT_FLOAT_EQ(x, 5.0f);
}

TEST(Bake, BadInputIsNamed) {
  Mesh noUv = lowQuad();
  noUv.uvs.clear();
  noUv.tangents.clear();
  const Scene high = sceneOf(highSines(Sines{}, 8), "high");
  BakeOptions o;
  o.width = o.height = 8;
  o.quiet = true;
  try {
    bake(sceneOf(noUv, "low.gltf"), high, o);
    ADD_FAILURE() << "LOW without UVs must be refused";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("low.gltf"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("no UVs"), std::string::npos) << e.what();
  }
  Scene empty;
  empty.path = "empty.gltf";
  try {
    bake(sceneOf(lowQuad(), "low"), empty, o);
    ADD_FAILURE() << "an empty HIGH must be refused";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("empty.gltf: HIGH has no triangles"), std::string::npos)
        << e.what();
  }
  // HIGH 10 units above LOW: nothing within the cage.
  Mesh far = highSines(Sines{}, 8);
  for (auto& p : far.positions) p.y += 10;
  try {
    bake(sceneOf(lowQuad(), "low"), sceneOf(far, "far.gltf"), o);
    ADD_FAILURE() << "non-overlapping meshes must be refused";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("do not overlap"), std::string::npos) << e.what();
  }
  o.width = 0;
  EXPECT_THROW(bake(sceneOf(lowQuad(), "low"), high, o), InputError);
}

}  // namespace
}  // namespace relief::test
