// Cross-checks between the relief wrappers and the rest of the renderer: wrapping `diffuse` in
// a flat bump / flat normal map changes no number, bumped BSDFs still sample their pdf
// (chi-square), the host's own height fields drive `bump` correctly, and `bump` agrees with
// `normalmap` fed a normal map made from the same heights by the slides' formula (Normal
// Mapping I), within the 8-bit quantisation bound.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>

#include "support/bsdf_harness.h"
#include "support/relief_helpers.h"
#include "textures/normalmap_from_height.h"

namespace relief::test {
namespace {

using nlohmann::json;

bool pluginsBuilt(std::initializer_list<const char*> names) {
  for (const char* name : names)
    if (!loadTestPlugin(name)) return false;
  return true;
}

void expectSameBsdf(const Bsdf& a, const Bsdf& b, const vec3& wo, const std::string& what) {
  SCOPED_TRACE(what);
  EXPECT_LT(glm::length(a.shadingNormal() - b.shadingNormal()), 1e-6f);
  EXPECT_EQ(a.flags(), b.flags());
  Pcg32 rng(5);
  auto close = [](float x, float y) {
    return std::fabs(x - y) <= 1e-5f * std::max(1.0f, std::fabs(y));
  };
  for (int i = 0; i < 300; ++i) {
    const vec3 wi = glm::normalize(rng.next3() * 2.0f - 1.0f);
    const Color fa = a.eval(wo, wi), fb = b.eval(wo, wi);
    EXPECT_TRUE(close(fa.x, fb.x) && close(fa.y, fb.y) && close(fa.z, fb.z))
        << fa.x << " vs " << fb.x << " at wi " << wi.x << " " << wi.y << " " << wi.z;
    EXPECT_TRUE(close(a.pdf(wo, wi), b.pdf(wo, wi)));
    const vec3 u = rng.next3();
    BsdfSample sa, sb;
    const bool oka = a.sample(wo, u, &sa), okb = b.sample(wo, u, &sb);
    ASSERT_EQ(oka, okb);
    if (!oka) continue;
    EXPECT_LT(glm::length(sa.wi - sb.wi), 1e-5f);
    EXPECT_TRUE(close(sa.pdf, sb.pdf));
    EXPECT_TRUE(close(sa.weight.x, sb.weight.x) && close(sa.weight.z, sb.weight.z));
    EXPECT_EQ(sa.lobe, sb.lobe);
  }
}

TEST(ReliefAgreement, FlatReliefLeavesDiffuseSamplingUnchanged) {
  if (!pluginsBuilt({"bump", "normalmap", "diffuse"})) FAIL() << "plugins not built";
  TestScene scene;
  const json diffuse = {{"type", "diffuse"}, {"color", {0.7, 0.5, 0.3}}};
  const Material& bare = scene.material(diffuse);
  const Material& bump = scene.material(json{
      {"type", "bump"}, {"height", {{"type", "constant"}, {"value", 0.2}}}, {"material", diffuse}});
  const Material& mapped = scene.material(json{{"type", "normalmap"}, {"material", diffuse}});

  struct Case {
    vec3 normal, wo;
  };
  for (const Case& c : {Case{vec3(0, 0, 1), vec3(0.3f, 0.1f, 1)},
                        Case{vec3(0.3f, -0.4f, 0.8f), vec3(0.5f, 0.2f, 0.6f)},
                        Case{vec3(0, 0, 1), vec3(0.2f, 0.1f, -1)}}) {  // seen from behind
    const ShadingPoint sp = flatShadingPoint(c.normal, c.wo, vec2(0.3f, 0.6f));
    const Bsdf* reference = scene.bsdf(bare, sp);
    const Bsdf* bumped = scene.bsdf(bump, sp);
    const Bsdf* normal = scene.bsdf(mapped, sp);
    ASSERT_TRUE(reference && bumped && normal);
    expectSameBsdf(*bumped, *reference, sp.wo, "bump");
    expectSameBsdf(*normal, *reference, sp.wo, "normalmap");
    for (const Bsdf* b : {bumped, normal}) {
      const ChiSquareResult chi = chiSquareTest(*b, sp.wo, {});
      EXPECT_TRUE(chi.passed) << chi.message;
    }
  }
}

TEST(ReliefAgreement, BumpedDiffuseStillSamplesItsPdf) {
  if (!pluginsBuilt({"bump", "normalmap", "diffuse"})) FAIL() << "plugins not built";
  TestScene scene;
  const json diffuse = {{"type", "diffuse"}, {"color", 0.8}};
  const Material& bump =
      scene.material(json{{"type", "bump"},
                          {"height", {{"type", "sines"}, {"amplitude", 0.03}, {"frequency", 2}}},
                          {"material", diffuse}});
  const ShadingPoint sp = flatShadingPoint(vec3(0, 0, 1), vec3(0.1f, 0.2f, 1), vec2(0.2f, 0.1f));
  const Bsdf* b = scene.bsdf(bump, sp);
  ASSERT_NE(b, nullptr);
  EXPECT_GT(angleDegrees(b->shadingNormal(), sp.n), 5.0);  // really perturbed
  ChiSquareOptions options;
  options.testCount = 2;
  const ChiSquareResult chi = chiSquareTest(*b, sp.wo, options);
  EXPECT_TRUE(chi.passed) << chi.message;
  const SampleConsistency consistency = checkSampleConsistency(*b, sp.wo, 2000);
  EXPECT_LT(consistency.maxWeightError, 1e-4);
  EXPECT_LT(consistency.maxPdfError, 1e-4);

  // Same for a tilted normal map.
  // A constant data texture [r, g, b] as the map.
  const Material& mapped = scene.material(
      json{{"type", "normalmap"}, {"normals", {0.7, 0.4, 0.9}}, {"material", diffuse}});
  const Bsdf* m = scene.bsdf(mapped, sp);
  ASSERT_NE(m, nullptr);
  EXPECT_GT(angleDegrees(m->shadingNormal(), sp.n), 5.0);
  const ChiSquareResult chiMapped = chiSquareTest(*m, sp.wo, options);
  EXPECT_TRUE(chiMapped.passed) << chiMapped.message;
}

TEST(ReliefAgreement, HostSinesHeightDrivesBump) {
  // The textures engineer's {"type": "sines"} through SceneResources: h = A sin(2πku)
  // sin(2πkv) in scene units, so on the plane with dP/du = x̂, dP/dv = ŷ the bumped normal is
  // normalize(−h_u, −h_v, 1).
  if (!pluginsBuilt({"bump", "diffuse"})) FAIL() << "plugins not built";
  TestScene scene;
  const double A = 0.03, k = 2, w = 2 * M_PI * k;
  const json height = {{"type", "sines"}, {"amplitude", A}, {"frequency", k}};
  const json diffuse = {{"type", "diffuse"}};
  const Material& exact = scene.material(
      json{{"type", "bump"}, {"height", height}, {"use_gradient", true}, {"material", diffuse}});
  const Material& fd =
      scene.material(json{{"type", "bump"}, {"height", height}, {"material", diffuse}});
  double worstExact = 0, worstFd = 0;
  for (int i = 0; i < 12; ++i) {
    const vec2 uv((i + 0.25f) / 12.0f, (7 * i % 12 + 0.5f) / 12.0f);
    ShadingPoint sp = planePoint(uv, 1.0f, 1.0f, 1.0f / 1024.0f);
    const double hu = A * w * std::cos(w * uv.x) * std::sin(w * uv.y);
    const double hv = A * w * std::sin(w * uv.x) * std::cos(w * uv.y);
    const glm::dvec3 expected = glm::normalize(glm::dvec3(-hu, -hv, 1.0));
    worstExact = std::max(
        worstExact, angleDegrees(glm::dvec3(scene.bsdf(exact, sp)->shadingNormal()), expected));
    worstFd =
        std::max(worstFd, angleDegrees(glm::dvec3(scene.bsdf(fd, sp)->shadingNormal()), expected));
  }
  std::printf("host sines: max error exact gradient %.2e deg, central FD %.2e deg\n", worstExact,
              worstFd);
  EXPECT_LT(worstExact, 1e-3);
  EXPECT_LT(worstFd, 0.01);
}

// ---------------------------------------------------------------------------------------
// bump vs normalmap from the same heights.
//
// A W×W height image H(i, j) (row j = 0 at the top, v down) on the plane u → x̂ Lu,
// v → −ŷ Lv. The slides' construction (Normal Mapping I):
//   S = ⟨1, 0, a(H(i+1, j) − H(i−1, j))⟩,  T = ⟨0, 1, a(H(i, j−1) − H(i, j+1))⟩,
//   N = S × T / |S × T| = normalize(−S_z, −T_z, 1),  R = 255 · ½(N_x + 1),
// where "+1 in T" is the tangent-space +Y, toward *decreasing* v (glTF), hence j−1 first.
// With bilinear heights and the bump step Δ = 1/W, at a texel centre the bump's central
// difference is h_u = (H(i+1, j) − H(i−1, j)) · W/2, and its normal is
// normalize(−h_u/Lu, +h_v/Lv, 1): the same vector as the map's when a = W / (2 Lu)
// (heights in scene units; a height image scaled by s gives a = s W / (2 Lu)).
//
// Bound: each stored channel is rounded to the nearest of 256 levels, an error of at most
// ½/255 in c, so 1/255 per component of n = 2c − 1 and |Δn| ≤ √3/255 overall. The angle
// between a unit vector and any vector within |Δn| of it is at most asin(|Δn|):
// asin(√3/255) = 0.3892°. Float round-off adds ~1e-5°.
TEST(ReliefAgreement, BumpMatchesNormalMapBuiltFromTheSameHeights) {
  if (!pluginsBuilt({"bump", "normalmap"})) FAIL() << "plugins not built";
  constexpr int W = 64;
  constexpr float L = 1.0f;
  std::vector<float> heights(W * W);
  for (int j = 0; j < W; ++j)
    for (int i = 0; i < W; ++i)
      heights[j * W + i] =
          float(0.03 * std::sin(2 * M_PI * 3 * i / W + 0.3) * std::cos(2 * M_PI * 2 * j / W) +
                0.01 * std::sin(2 * M_PI * 5 * (i + j) / W));
  auto grid = std::make_unique<GridHeight>(W, W, heights);
  const GridHeight& H = *grid;

  const float a = W / (2.0f * L);
  std::vector<vec4> quantised(W * W), exact(W * W);
  double steepest = 0;
  for (int j = 0; j < W; ++j) {
    for (int i = 0; i < W; ++i) {
      const vec3 S(1, 0, a * (H.at(i + 1, j) - H.at(i - 1, j)));
      const vec3 T(0, 1, a * (H.at(i, j - 1) - H.at(i, j + 1)));
      const vec3 N = glm::normalize(glm::cross(S, T));
      steepest = std::max(steepest, angleDegrees(N, vec3(0, 0, 1)));
      exact[j * W + i] = vec4(0.5f * (N + 1.0f), 1.0f);
      const vec3 rgb = glm::round(255.0f * 0.5f * (N + 1.0f)) / 255.0f;
      quantised[j * W + i] = vec4(rgb, 1.0f);
    }
  }

  TestContext context;
  context.addHeight("heights", std::move(grid));
  context.addTexture("8bit", std::make_unique<GridTexture>(W, W, quantised));
  context.addTexture("float", std::make_unique<GridTexture>(W, W, exact));
  const json probe = {{"type", "probe"}};
  const Material& bump = *context.create(
      {{"type", "bump"}, {"height", "heights"}, {"step", 1.0 / W}, {"material", probe}});
  const Material& map8 = *context.create(
      {{"type", "normalmap"}, {"normals", {{"test_texture", "8bit"}}}, {"material", probe}});
  const Material& mapFloat = *context.create(
      {{"type", "normalmap"}, {"normals", {{"test_texture", "float"}}}, {"material", probe}});
  const Material& mapWrongY = *context.create({{"type", "normalmap"},
                                               {"normals", {{"test_texture", "8bit"}}},
                                               {"convention", "directx"},
                                               {"material", probe}});
  // The default step from a footprint of two texels is the same Δ = 1/W.
  const Material& bumpDefault =
      *context.create({{"type", "bump"}, {"height", "heights"}, {"material", probe}});

  double worst8 = 0, worstFloat = 0, worstWrongY = 0, worstDefault = 0;
  for (int j = 0; j < W; ++j) {
    for (int i = 0; i < W; ++i) {
      const vec2 uv((i + 0.5f) / W, (j + 0.5f) / W);
      const ShadingPoint sp = planePoint(uv, L, -L, 2.0f / W);
      const vec3 nb = shadedNormal(bump, sp);
      worst8 = std::max(worst8, angleDegrees(nb, shadedNormal(map8, sp)));
      worstFloat = std::max(worstFloat, angleDegrees(nb, shadedNormal(mapFloat, sp)));
      worstWrongY = std::max(worstWrongY, angleDegrees(nb, shadedNormal(mapWrongY, sp)));
      worstDefault = std::max(worstDefault, angleDegrees(nb, shadedNormal(bumpDefault, sp)));
    }
  }
  const double bound = std::asin(std::sqrt(3.0) / 255.0) * 180.0 / M_PI;
  std::printf(
      "bump vs normalmap over %d texel centres (slopes up to %.1f deg): 8-bit max %.3f "
      "deg (bound %.4f), float max %.2e deg, wrong Y convention %.2f deg\n",
      W * W, steepest, worst8, bound, worstFloat, worstWrongY);
  EXPECT_LT(worstFloat, 1e-3);
  EXPECT_LT(worst8, bound + 1e-3);
  EXPECT_GT(worst8, 0.05);  // quantisation is visible: the comparison is not vacuous
  EXPECT_GT(worstWrongY, 1.0);
  EXPECT_EQ(worstDefault, 0.0);
  EXPECT_GT(steepest, 10.0);
}

// The same comparison through the host's own pipeline: the textures engineer's sines field,
// sampled per texel (sampleHeightField, each texel the mean over its cell),
// normalMapFromHeight with a = normalMapStrengthFor(1, W, L), written as an 8- and a 16-bit
// PNG and read back through OpenImageIO by `normalmap`. The bump looks its heights up with a
// one-texel footprint (the same cell mean) and a step of one texel, so both see identical
// height values; what is left is the quantisation, bounded as above by asin(√3 / (2^bits − 1)).
TEST(ReliefAgreement, BumpMatchesHostNormalMapFromHeight) {
  if (!pluginsBuilt({"bump", "normalmap", "diffuse"})) FAIL() << "plugins not built";
  namespace fs = std::filesystem;
  const fs::path dir =
      fs::temp_directory_path() / ("relief_agreement_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  constexpr int W = 64;
  constexpr float L = 1.0f;
  const json heightSpec = {{"type", "sines"}, {"amplitude", 0.02}, {"frequency", 3}};

  TestScene scene;
  const HeightField* field = scene.resources().height(heightSpec, "test height");
  const OIIO::ImageBuf normals =
      normalMapFromHeight(sampleHeightField(*field, W, W), normalMapStrengthFor(1.0f, W, L), true);
  const std::string png8 = (dir / "normals8.png").string(),
                    png16 = (dir / "normals16.png").string();
  writeNormalMap(normals, png8, 8);
  writeNormalMap(normals, png16, 16);

  const json diffuse = {{"type", "diffuse"}};
  const Material& bump = scene.material(
      json{{"type", "bump"}, {"height", heightSpec}, {"step", 1.0 / W}, {"material", diffuse}});
  const Material& map8 = scene.material(
      json{{"type", "normalmap"}, {"normals", {{"texture", png8}}}, {"material", diffuse}});
  const Material& map16 = scene.material(
      json{{"type", "normalmap"}, {"normals", {{"texture", png16}}}, {"material", diffuse}});

  double worst8 = 0, worst16 = 0, steepest = 0;
  for (int j = 0; j < W; ++j) {
    for (int i = 0; i < W; ++i) {
      const vec2 uv((i + 0.5f) / W, (j + 0.5f) / W);
      const vec3 nb = scene.bsdf(bump, planePoint(uv, L, -L, 1.0f / W))->shadingNormal();
      const ShadingPoint point = planePoint(uv, L, -L);  // unfiltered texel value
      worst8 = std::max(worst8, angleDegrees(nb, scene.bsdf(map8, point)->shadingNormal()));
      worst16 = std::max(worst16, angleDegrees(nb, scene.bsdf(map16, point)->shadingNormal()));
      steepest = std::max(steepest, angleDegrees(nb, vec3(0, 0, 1)));
      scene.resetArena();
    }
  }
  fs::remove_all(dir);
  const double bound8 = std::asin(std::sqrt(3.0) / 255.0) * 180.0 / M_PI;
  const double bound16 = std::asin(std::sqrt(3.0) / 65535.0) * 180.0 / M_PI;
  std::printf(
      "bump vs host normal map (slopes up to %.1f deg): 8-bit max %.3f deg (bound %.4f), "
      "16-bit max %.5f deg (bound %.5f)\n",
      steepest, worst8, bound8, worst16, bound16);
  EXPECT_LT(worst8, bound8 + 1e-3);
  EXPECT_LT(worst16, bound16 + 1e-4);  // float round-off is ~1e-5°
  EXPECT_GT(worst8, 0.05);
  EXPECT_GT(steepest, 10.0);
}

}  // namespace
}  // namespace relief::test
