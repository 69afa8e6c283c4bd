// The rest of the seed's comparison — parallax, parallax occlusion mapping (pom) and
// displacement + bump (hybrid) — rendered on one plane of bumps, against bump mapping and true
// displacement:
//  * head-on, parallax and pom shade as bump (no view shift when wo is the normal), but for
//    pom's self-shadowing, which only darkens;
//  * at a low view, away from silhouettes, pom is closer to displacement than bump, and
//    parallax lies between them;
//  * hybrid at 4 px per edge uses fewer triangles than displacement at 1, is closer to it
//    than bump, and has displacement's outline.
// The plugin-level checks (exactly bump's normal head-on, self-shadowing) are at the end.
#include <gtest/gtest.h>

#include <cstdio>
#include <nlohmann/json.hpp>

#include "compare/metrics.h"
#include "core/error.h"
#include "support/cli_helpers.h"
#include "support/relief_helpers.h"

namespace relief::test {
namespace {

using nlohmann::json;

// Round caps on a plane, lit from the side so the relief shows; `elevationDeg` of the camera
// above the plane (90: straight down). A small fov from far away keeps the view direction
// within a degree of the camera axis over the whole frame.
json bumpsPlane(double elevationDeg, double fov, double distance) {
  const double e = elevationDeg * M_PI / 180.0;
  return json{
      {"render",
       {{"width", 96}, {"height", 72}, {"spp", 8}, {"integrator", "whitted"}, {"filter", "box"}}},
      {"camera",
       {{"position", {0, distance * std::sin(e), distance * std::cos(e)}},
        {"look_at", {0, 0, 0}},
        {"up", elevationDeg > 89 ? json{0, 0, -1} : json{0, 1, 0}},
        {"fov", fov}}},
      {"materials",
       {{"ground",
         {{"type", "diffuse"},
          {"color", 0.7},
          {"relief",
           {{"height", {{"type", "bumps"}, {"frequency", 6}, {"radius", 0.4}}},
            {"scale", 0.08}}}}}}},
      {"lights",
       {{{"type", "directional"}, {"direction", {-0.7, -0.45, -0.3}}, {"irradiance", 3}},
        {{"type", "environment"}, {"radiance", 0.15}}}},
      {"objects", {{{"type", "plane"}, {"size", {3, 3}}, {"material", "ground"}}}}};
}

RenderResult render(const json& scene, ReliefMethod method, const TempDir& dir,
                    float dicingRate = 0) {
  SceneOverrides ov;
  ov.relief = method;
  if (dicingRate > 0) ov.dicingRate = dicingRate;
  return renderSceneJson(scene, dir, ov);
}

TEST(SeedMethods, HeadOnParallaxAndPomShadeAsBump) {
  TempDir dir("relief-seed");
  // 1.2° across the frame from 60 units away: |wo_t| < 0.011 everywhere.
  json scene = bumpsPlane(90, 1.2, 60);
  const RenderResult shadowed = render(scene, ReliefMethod::Pom, dir);
  scene["materials"]["ground"]["relief"]["pom"] = {{"self_shadow", false}};
  const RenderResult bump = render(scene, ReliefMethod::Bump, dir);
  const RenderResult none = render(scene, ReliefMethod::None, dir);
  const double relief = compareImages(bump.image, none.image).rmse;
  EXPECT_GT(relief, 0.03) << "the relief must show";
  for (ReliefMethod m : {ReliefMethod::Parallax, ReliefMethod::Pom}) {
    const double d = compareImages(bump.image, render(scene, m, dir).image).rmse;
    std::printf("head-on: %s vs bump RMSE %.5f (bump vs none %.4f)\n", reliefMethodName(m), d,
                relief);
    // The residual view shift is under 1.1% of a cap's height: a few per cent of the relief.
    EXPECT_LT(d, 0.05 * relief) << reliefMethodName(m);
  }
  // Self-shadowing: the caps shadow each other under the side light, so pom with it is
  // darker than bump (same samples otherwise: only the visibility factor differs).
  const ImageErrors e = compareImages(bump.image, shadowed.image);
  std::printf("head-on: pom with self-shadowing: energy %.4f of bump's\n", e.energy);
  EXPECT_LT(e.energy, 0.97);
}

// These two tests compare shading inside the plane's outline against the sky, as relief did
// before the geometric mismatch: without the centre-ray channels compareImages falls back to
// coverage, so the parallax shift of the visible points (which the mismatch counts as geometry,
// and which parallax and pom exist to imitate) stays in the interior.
Image coverageOnly(Image image) {
  std::vector<size_t> keep;
  for (size_t c = 0; c < image.channels.size(); ++c)
    if (!isSurfaceChannel(image.channels[c])) keep.push_back(c);
  Image out = image;
  out.channels.clear();
  for (size_t c : keep) out.channels.push_back(image.channels[c]);
  out.pixels.clear();
  const size_t nc = image.channels.size();
  for (size_t i = 0; i < size_t(image.width) * image.height; ++i)
    for (size_t c : keep) out.pixels.push_back(image.pixels[i * nc + c]);
  return out;
}

ImageErrors compareCoverageOnly(const Image& reference, const Image& test) {
  return compareImages(coverageOnly(reference), coverageOnly(test));
}

TEST(SeedMethods, AtALowViewPomIsClosestToDisplacementAndParallaxBetween) {
  TempDir dir("relief-seed");
  const json scene = bumpsPlane(25, 30, 4.0);
  const RenderResult truth = render(scene, ReliefMethod::Displacement, dir, 0.5f);
  double interior[3];
  const ReliefMethod methods[3] = {ReliefMethod::Bump, ReliefMethod::Parallax, ReliefMethod::Pom};
  for (int i = 0; i < 3; ++i) {
    const ImageErrors e = compareCoverageOnly(truth.image, render(scene, methods[i], dir).image);
    interior[i] = e.interiorRmse;
    std::printf("25 deg: %-8s interior RMSE %.4f over %lld pixels\n", reliefMethodName(methods[i]),
                e.interiorRmse, static_cast<long long>(e.interiorPixels));
    EXPECT_GT(e.interiorPixels, 96 * 72 / 2);
  }
  EXPECT_LT(interior[2], interior[0]) << "pom must beat bump away from silhouettes";
  EXPECT_LT(interior[1], interior[0]) << "parallax must beat bump";
  EXPECT_GT(interior[1], interior[2]) << "parallax must stay behind pom";
}

TEST(SeedMethods, HybridHasDisplacementsOutlineWithFewerTriangles) {
  TempDir dir("relief-seed");
  // Larger caps (3 per unit) so that 4 px per edge still outlines them.
  json scene = bumpsPlane(12, 30, 4.0);
  scene["render"]["width"] = 160;
  scene["render"]["height"] = 120;
  scene["materials"]["ground"]["relief"]["height"]["frequency"] = 3;
  const RenderResult truth = render(scene, ReliefMethod::Displacement, dir, 1.0f);
  const RenderResult bump = render(scene, ReliefMethod::Bump, dir);
  const RenderResult hybrid = render(scene, ReliefMethod::Hybrid, dir, 4.0f);
  const ImageErrors eb = compareCoverageOnly(truth.image, bump.image);
  const ImageErrors eh = compareCoverageOnly(truth.image, hybrid.image);
  std::printf(
      "triangles: displacement %zu, hybrid %zu; RMSE bump %.4f hybrid %.4f; IoU bump "
      "%.4f hybrid %.4f\n",
      truth.stats.triangles, hybrid.stats.triangles, eb.rmse, eh.rmse, eb.silhouetteIou,
      eh.silhouetteIou);
  EXPECT_LT(hybrid.stats.triangles * 2, truth.stats.triangles);
  EXPECT_LT(eh.rmse, eb.rmse);
  EXPECT_LT(eh.interiorRmse, eb.interiorRmse);
  // The caps stand out of the plane's far edge: bump misses them, hybrid has them.
  EXPECT_LT(eb.silhouetteIou, 0.995);
  EXPECT_GT(eh.silhouetteIou, 0.998);
  EXPECT_LT(1 - eh.silhouetteIou, 0.25 * (1 - eb.silhouetteIou));
}

// --- plugin level ------------------------------------------------------------------------

class SeedPlugins : public ::testing::Test {
 protected:
  void SetUp() override {
    for (const char* name : {"bump", "parallax", "pom"})
      if (!loadTestPlugin(name)) FAIL() << name << ".so not built in " RELIEF_TEST_PLUGIN_DIR;
    sines_ =
        static_cast<const FunctionHeight*>(context_.addHeight("sines", makeSineHeight(0.02, 2.0)));
  }
  json spec(const char* type, const json& extra = json::object()) {
    json s = {{"type", type}, {"height", "sines"}, {"material", {{"type", "probe"}}}};
    s.update(extra);
    return s;
  }
  TestContext context_;
  const FunctionHeight* sines_ = nullptr;
};

TEST_F(SeedPlugins, HeadOnEveryMethodHasBumpsNormalAndUV) {
  const Material& bump = *context_.create(spec("bump"));
  const Material& parallax = *context_.create(spec("parallax", {{"offset_limit", false}}));
  const Material& pom = *context_.create(spec("pom"));
  for (const vec2 uv : {vec2(0.1f, 0.2f), vec2(0.37f, 0.81f), vec2(0.9f, 0.05f)}) {
    ShadingPoint sp = planePoint(uv, 2.0f, 1.5f, 0.001f);
    sp.wo = vec3(0, 0, 1);
    const vec3 n = shadedNormal(bump, sp);
    EXPECT_LT(angleDegrees(shadedNormal(parallax, sp), n), 1e-3);
    EXPECT_LT(angleDegrees(shadedNormal(pom, sp), n), 1e-3);
  }
}

TEST_F(SeedPlugins, ParallaxShiftsTowardTheViewerByTheHeight) {
  // wo tilted 45° toward +u: without the offset limit the lookup moves by h / (wo·n) · wo_t,
  // i.e. by h in world units along +x, h / |P_u| in u.
  // Fixes off: the wrapped BSDF comes back as it is, with the shading point it was given.
  const Material& parallax = *context_.create(spec("parallax", {{"offset_limit", false},
                                                                {"flip_invalid", false},
                                                                {"valid_reflection", false},
                                                                {"leak_guard", false}}));
  ShadingPoint sp = planePoint(vec2(0.3f, 0.4f), 2.0f, 1.5f, 0.0f);
  sp.wo = glm::normalize(vec3(1, 0, 1));
  Arena arena;
  const auto* probe = dynamic_cast<const ProbeBsdf*>(parallax.bsdf(sp, arena));
  ASSERT_NE(probe, nullptr);
  const float h = sines_->eval(sp.uv, vec2(0), vec2(0));
  EXPECT_NEAR(probe->seen.uv.x, sp.uv.x + h / 2.0f, 1e-5f);
  EXPECT_NEAR(probe->seen.uv.y, sp.uv.y, 1e-6f);
}

TEST_F(SeedPlugins, PomWithoutARangeShadesAsBumpAndBadStepsAreRejected) {
  // The test field reports no range: nothing to march, so bump's normal at the hit.
  const Material& bump = *context_.create(spec("bump"));
  const Material& pom = *context_.create(spec("pom"));
  ShadingPoint sp = planePoint(vec2(0.3f, 0.4f), 2.0f, 1.5f, 0.001f);
  sp.wo = glm::normalize(vec3(1, 0.5f, 0.4f));
  EXPECT_LT(angleDegrees(shadedNormal(pom, sp), shadedNormal(bump, sp)), 1e-4);
  EXPECT_THROW(context_.create(spec("pom", {{"min_steps", 0}})), InputError);
  EXPECT_THROW(context_.create(spec("pom", {{"min_steps", 16}, {"max_steps", 8}})), InputError);
  EXPECT_THROW(context_.create(spec("parallax", {{"derivatives", "exact"}})), InputError);
}

// A sine field that reports its range (so pom marches) and records every footprint it is
// asked to filter over.
class RangedRecordingHeight final : public HeightField {
 public:
  float eval(const vec2& uv, const vec2& dx, const vec2& dy) const override {
    footprints.emplace_back(dx, dy);
    return 0.02f * std::sin(12.0f * uv.x) * std::sin(9.0f * uv.y);
  }
  float featureSize() const override { return 1e-3f; }
  bool range(float* lo, float* hi) const override {
    *lo = -0.02f;
    *hi = 0.02f;
    return true;
  }
  const char* describe() const override { return "ranged sines"; }
  mutable std::vector<std::pair<vec2, vec2>> footprints;
};

TEST_F(SeedPlugins, PomMarchesWithARoundFootprintOfThePixelsArea) {
  // A grazing view with a footprint 8 times longer (along v, toward the viewer) than wide.
  // The march's lookups are round with the same area: filtering each step over the whole
  // long footprint would blur the profile it searches along that same direction.
  auto* field = new RangedRecordingHeight;
  context_.addHeight("ranged", std::unique_ptr<HeightField>(field));
  const Material& pom = *context_.create({{"type", "pom"},
                                          {"height", "ranged"},
                                          {"self_shadow", false},
                                          {"derivatives", "finite"},
                                          {"material", {{"type", "probe"}}}});
  ShadingPoint sp = planePoint(vec2(0.3f, 0.4f), 1.0f, 1.0f, 0.001f);
  sp.dvdy = 0.008f;
  sp.dpdy = sp.dpdv * 0.008f;
  sp.wo = glm::normalize(vec3(0.0f, -1.0f, 0.15f));
  Arena arena;
  ASSERT_NE(pom.bsdf(sp, arena), nullptr);
  const float area = 0.001f * 0.008f;
  int round = 0, pixel = 0;
  for (const auto& [dx, dy] : field->footprints) {
    const float det = std::fabs(dx.x * dy.y - dx.y * dy.x);
    EXPECT_NEAR(det, area, 1e-3f * area);
    if (std::fabs(glm::length(dx) - glm::length(dy)) < 1e-6f * glm::length(dx)) ++round;
    if (dx == sp.duvdx() && dy == sp.duvdy()) ++pixel;
  }
  // Every march step round; the shading's central differences (4 lookups) over the pixel's.
  EXPECT_GE(round, 8);
  EXPECT_EQ(pixel, 4);
  EXPECT_EQ(round + pixel, int(field->footprints.size()));
}

}  // namespace
}  // namespace relief::test
