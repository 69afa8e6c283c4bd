// glTF alphaMode and doubleSided through Embree's filter callbacks: a MASK quad lets the
// background through exactly where its texture's alpha is under the cutoff (camera and shadow
// rays, diced or not), a BLEND quad lets through 1 − alpha of the rays and renders the same on
// any thread count, and a single-sided quad seen from behind is invisible to the camera but
// still casts its shadow.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>

#include "render/renderer.h"
#include "scene/scene.h"
#include "support/cli_helpers.h"
#include "support/gltf_quad.h"

namespace relief::test {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;

// Eight columns of alpha: 0.4 (102) outside, 0.6 (153) in columns 2–4, so with the default
// cutoff 0.5 the quad is kept for u in [2/8, 5/8]. Bilinear lookups cross 0.5 half-way between
// texel centres, on the columns' edges: the kept area is exactly 3/8 of the quad.
const std::vector<unsigned char> kStripes = {102, 102, 153, 153, 153, 102, 102, 102};

// The camera at (0, 0, 3) sees exactly the quad [-1, 1]² at z = 0 (fov = 2·atan(1/3)), and a
// white sky behind it, through a box pixel filter.
json facingQuadScene(const fs::path& gltf, int size, int spp) {
  return {{"render",
           {{"width", size},
            {"height", size},
            {"spp", spp},
            {"integrator", "path"},
            {"max_depth", 2},
            {"filter", "box"}}},
          {"camera",
           {{"position", {0, 0, 3}},
            {"look_at", {0, 0, 0}},
            {"fov", 2 * std::atan(1.0 / 3.0) * 180 / M_PI}}},
          {"lights", {{{"type", "environment"}, {"radiance", 1}}}},
          {"objects", {{{"type", "gltf"}, {"file", gltf.string()}}}}};
}

// A grey floor (albedo 0.5, radiance 0.5 where the sun of irradiance π reaches it) seen
// straight down from (0, 1, 0): the view covers x, z in [-0.5, 0.5], x along the image's
// columns. The glTF hangs at y = 3, behind the camera.
json floorUnderQuadScene(const fs::path& gltf, int size) {
  return {{"render",
           {{"width", size},
            {"height", size},
            {"spp", 4},
            {"integrator", "whitted"},
            {"filter", "box"}}},
          {"camera",
           {{"position", {0, 1, 0}},
            {"look_at", {0, 0, 0}},
            {"up", {0, 0, -1}},
            {"fov", 2 * std::atan(0.5) * 180 / M_PI}}},
          {"materials", {{"floor", {{"type", "diffuse"}, {"color", 0.5}}}}},
          {"lights", {{{"type", "directional"}, {"direction", {0, -1, 0}}, {"irradiance", M_PI}}}},
          {"objects",
           {{{"type", "plane"}, {"size", {4, 4}}, {"material", "floor"}},
            {{"type", "gltf"}, {"file", gltf.string()}}}}};
}

// A horizontal quad at y = 3, its front facing up, u along +x.
GltfQuad overheadQuad() {
  GltfQuad q;
  q.corners = {glm::vec3(-1, 3, 1), glm::vec3(1, 3, 1), glm::vec3(1, 3, -1), glm::vec3(-1, 3, -1)};
  return q;
}

Image render(const json& scene, const TempDir& dir, int threads,
             const SceneOverrides& overrides = {}, RenderStats* stats = nullptr) {
  const std::string path = (dir / "scene.json").string();
  std::ofstream(path) << scene.dump(2);
  Scene loaded = loadScene(path, overrides);
  RenderOptions options;
  options.quiet = true;
  options.threads = threads;
  Renderer renderer(loaded, options);
  RenderStats s;
  Image image = renderer.render(&s);
  if (stats) *stats = s;
  return image;
}

// Pixels whose red value is over `threshold`, per column.
std::vector<int> brightPerColumn(const Image& image, float threshold) {
  std::vector<int> counts(size_t(image.width), 0);
  const int r = image.channelIndex("R");
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x) counts[size_t(x)] += image.at(x, y, r) > threshold;
  return counts;
}

int total(const std::vector<int>& counts) {
  int n = 0;
  for (int c : counts) n += c;
  return n;
}

float meanRed(const Image& image) {
  const int r = image.channelIndex("R");
  double sum = 0;
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x) sum += image.at(x, y, r);
  return float(sum / (double(image.width) * image.height));
}

class AlphaCutout : public testing::Test {
 protected:
  TempDir dir_{"relief-alpha"};
  ScopedEnv cache_{"XDG_CACHE_HOME", (dir_ / "cache").string()};

  fs::path maskQuad(const GltfQuad& base = {}, double cutoff = 0.5) {
    GltfQuad q = base;
    q.alphaMode = "MASK";
    q.alphaCutoff = cutoff;
    q.png = writeStripePng(dir_ / "stripes.png", kStripes, 8);
    const fs::path file = dir_ / "mask.glb";
    writeQuadGltf(file, q);
    return file;
  }
};

// Columns [16, 40) of 64 show the kept stripes; the other 40 columns the sky.
void expectSkyOutsideTheKeptStripes(const Image& image) {
  const std::vector<int> sky = brightPerColumn(image, 0.5f);
  for (int x = 0; x < 64; ++x) {
    const bool kept = x >= 16 && x < 40;
    EXPECT_EQ(sky[size_t(x)], kept ? 0 : 64) << "column " << x;
  }
  EXPECT_EQ(total(sky), 40 * 64);  // the texture's cut area, 5/8 of the quad
}

TEST_F(AlphaCutout, AMaskQuadShowsTheSkyWhereAlphaIsUnderTheCutoff) {
  expectSkyOutsideTheKeptStripes(render(facingQuadScene(maskQuad(), 64, 2), dir_, 0));
  // Under a cutoff of 0.3 both alphas are kept: the quad covers the frame.
  const Image whole = render(facingQuadScene(maskQuad({}, 0.3), 64, 2), dir_, 0);
  EXPECT_EQ(total(brightPerColumn(whole, 0.5f)), 0);
}

TEST_F(AlphaCutout, AnInstancedMaskQuadIsCutAlike) {
  GltfQuad q;
  q.nodeOffsets = {glm::vec3(0), glm::vec3(0, 0, -0.5f)};  // the same stripes, behind
  expectSkyOutsideTheKeptStripes(render(facingQuadScene(maskQuad(q), 64, 2), dir_, 0));
}

TEST_F(AlphaCutout, ADisplacedMaskQuadKeepsItsCutOut) {
  json scene = facingQuadScene(maskQuad(), 64, 2);
  const json relief = {{"height", {{"type", "constant"}, {"value", 0}}}};
  scene["materials"]["diced"] = {{"type", "emissive"}, {"radiance", 0.001}, {"relief", relief}};
  scene["objects"][0]["material"] = "diced";
  SceneOverrides overrides;
  overrides.relief = ReliefMethod::Displacement;
  RenderStats stats;
  expectSkyOutsideTheKeptStripes(render(scene, dir_, 0, overrides, &stats));
  EXPECT_GT(stats.dicing.trianglesAfter, 2u);  // it was diced
}

TEST_F(AlphaCutout, ABlendQuadLetsOneMinusAlphaOfTheSkyThrough) {
  GltfQuad q;
  q.alphaMode = "BLEND";
  q.alpha = 0.25;
  const fs::path file = dir_ / "blend.glb";
  writeQuadGltf(file, q);
  const json scene = facingQuadScene(file, 32, 16);
  const Image one = render(scene, dir_, 1);
  // Each of the 32·32·16 samples sees the sky (1) with probability 0.75, else the quad
  // (0.001): the mean's standard deviation is sqrt(0.75·0.25 / 16384) = 0.0034; 4.4σ allowed.
  EXPECT_NEAR(meanRed(one), 0.75 + 0.25 * 0.001, 0.015);
  // Per sample, not per pixel: pixels take values between.
  EXPECT_GT(total(brightPerColumn(one, 0.9f)), 0);
  EXPECT_LT(total(brightPerColumn(one, 0.9f)), 32 * 32);
  EXPECT_TRUE(bitIdentical(one, render(scene, dir_, 2)));
}

TEST_F(AlphaCutout, ShadowsFallThroughAMaskCutOut) {
  const Image image = render(floorUnderQuadScene(maskQuad(overheadQuad()), 48), dir_, 0);
  // The kept stripes span x in [-0.5, 0.25]: the first 36 of 48 columns are in shadow.
  const std::vector<int> lit = brightPerColumn(image, 0.25f);
  for (int x = 0; x < 48; ++x) EXPECT_EQ(lit[size_t(x)], x < 36 ? 0 : 48) << "column " << x;
  const int r = image.channelIndex("R");
  EXPECT_NEAR(image.at(44, 24, r), 0.5f, 0.02f);  // ρ E / π
  EXPECT_LT(image.at(10, 24, r), 0.01f);
}

TEST_F(AlphaCutout, ASingleSidedQuadSeenFromBehindIsInvisibleButCastsItsShadow) {
  GltfQuad back;  // its front faces -z, away from the camera
  back.corners = {glm::vec3(-1, -1, 0), glm::vec3(-1, 1, 0), glm::vec3(1, 1, 0),
                  glm::vec3(1, -1, 0)};
  back.doubleSided = false;
  for (const auto& offsets : {std::vector<glm::vec3>{glm::vec3(0)},
                              std::vector<glm::vec3>{glm::vec3(0), glm::vec3(0, 0, -0.5f)}}) {
    back.nodeOffsets = offsets;
    writeQuadGltf(dir_ / "back.glb", back);
    const Image seen = render(facingQuadScene(dir_ / "back.glb", 16, 1), dir_, 0);
    EXPECT_EQ(total(brightPerColumn(seen, 0.5f)), 16 * 16) << offsets.size() << " node(s)";
  }
  // Double-sided, the same quad hides the sky.
  back.doubleSided = true;
  back.nodeOffsets = {glm::vec3(0)};
  writeQuadGltf(dir_ / "both.glb", back);
  EXPECT_EQ(
      total(brightPerColumn(render(facingQuadScene(dir_ / "both.glb", 16, 1), dir_, 0), 0.5f)), 0);

  // Shadow rays from the floor meet the back of a quad facing up: it still shadows everything.
  GltfQuad up = overheadQuad();
  up.doubleSided = false;
  writeQuadGltf(dir_ / "up.glb", up);
  EXPECT_EQ(
      total(brightPerColumn(render(floorUnderQuadScene(dir_ / "up.glb", 16), dir_, 0), 0.25f)), 0);
}

}  // namespace
}  // namespace relief::test
