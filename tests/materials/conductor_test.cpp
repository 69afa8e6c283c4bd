// Tests of the `conductor` plugin: the smooth mirror against an independent complex-number
// Fresnel, presets and Schlick, and for the GGX lobe chi-square fits, weight/pdf
// consistency, energy bounds and reciprocity over angles and roughnesses.
#include <gtest/gtest.h>

#include <complex>

#include "core/error.h"
#include "support/bsdf_harness.h"

namespace relief::test {
namespace {

constexpr float kIncidentAngles[] = {10, 45, 80};
constexpr float kRoughnesses[] = {0.1f, 0.3f, 0.7f};

// Fresnel reflectance from the textbook amplitude coefficients, in complex arithmetic: a
// reference independent of the closed form in bsdf_math.h.
double referenceFresnel(double cosI, std::complex<double> n) {
  const double sin2I = 1 - cosI * cosI;
  const std::complex<double> cosT = std::sqrt(1.0 - sin2I / (n * n));
  const std::complex<double> rs = (cosI - n * cosT) / (cosI + n * cosT);
  const std::complex<double> rp = (n * cosI - cosT) / (n * cosI + cosT);
  return 0.5 * (std::norm(rs) + std::norm(rp));
}

std::string roughJson(float roughness, const std::string& extra = R"("material": "Au")") {
  return R"({"type": "conductor", "roughness": )" + std::to_string(roughness) + ", " + extra + "}";
}

TEST(Conductor, SmoothMirrorDirectionAndFresnel) {
  TestScene scene;
  const Color eta(0.2f, 0.9f, 1.1f), k(3.9f, 2.4f, 2.1f);
  const Material& m =
      scene.material(R"({"type": "conductor", "eta": [0.2, 0.9, 1.1], "k": [3.9, 2.4, 2.1]})");
  const vec3 n = glm::normalize(vec3(-0.3f, 0.1f, 1.0f));
  for (float angle : {0.0f, 20.0f, 45.0f, 70.0f, 85.0f}) {
    const ShadingPoint sp0 = flatShadingPoint(n, n);
    const vec3 wo = directionFromAngles(angle, 70, sp0.frame);
    const Bsdf* b = scene.bsdf(m, flatShadingPoint(n, wo));
    EXPECT_EQ(b->flags(), uint32_t(kReflection | kSpecular));
    BsdfSample s;
    ASSERT_TRUE(b->sample(wo, vec3(0.3f, 0.4f, 0.5f), &s));
    const vec3 mirror = 2.0f * glm::dot(wo, n) * n - wo;
    EXPECT_LT(glm::length(s.wi - mirror), 1e-6f) << angle;
    EXPECT_EQ(s.lobe, uint32_t(kReflection | kSpecular));
    const double cosI = glm::dot(wo, n);
    for (int c = 0; c < 3; ++c)
      EXPECT_NEAR(s.weight[c], referenceFresnel(cosI, {eta[c], k[c]}), 2e-5) << angle << " " << c;
    // A Dirac lobe has no density: eval and pdf are zero for every pair.
    EXPECT_EQ(b->eval(wo, s.wi), Color(0));
    EXPECT_EQ(b->pdf(wo, s.wi), 0.0f);
  }
}

TEST(Conductor, PresetsGiveTheirNormalIncidenceReflectance) {
  TestScene scene;
  // F0 = ((n − 1)² + k²) / ((n + 1)² + k²): gold is red-yellow, silver and aluminium grey.
  struct Case {
    const char* name;
    Color minF0, maxF0;
  } cases[] = {{"Au", {0.9f, 0.7f, 0.25f}, {1.0f, 0.9f, 0.45f}},
               {"Ag", {0.85f, 0.85f, 0.8f}, {1.0f, 1.0f, 1.0f}},
               {"Cu", {0.9f, 0.5f, 0.4f}, {1.0f, 0.75f, 0.65f}},
               {"Al", {0.85f, 0.85f, 0.85f}, {0.97f, 0.97f, 0.97f}}};
  for (const Case& c : cases) {
    const Bsdf& b =
        scene.flatBsdf(std::string(R"({"type": "conductor", "material": ")") + c.name + "\"}");
    BsdfSample s;
    ASSERT_TRUE(b.sample(vec3(0, 0, 1), vec3(0.5f), &s));
    for (int ch = 0; ch < 3; ++ch) {
      EXPECT_GE(s.weight[ch], c.minF0[ch]) << c.name << ch;
      EXPECT_LE(s.weight[ch], c.maxF0[ch]) << c.name << ch;
      EXPECT_NEAR(b.albedo()[ch], s.weight[ch], 1e-6f);
    }
  }
  // The default is gold.
  BsdfSample au, def;
  scene.flatBsdf(R"({"type": "conductor", "material": "Au"})")
      .sample(vec3(0, 0, 1), vec3(0.5f), &au);
  scene.flatBsdf(R"({"type": "conductor"})").sample(vec3(0, 0, 1), vec3(0.5f), &def);
  EXPECT_EQ(au.weight, def.weight);
}

TEST(Conductor, SchlickColour) {
  TestScene scene;
  const Bsdf& b = scene.flatBsdf(R"({"type": "conductor", "color": [0.9, 0.6, 0.2]})");
  BsdfSample s;
  ASSERT_TRUE(b.sample(vec3(0, 0, 1), vec3(0.5f), &s));
  EXPECT_NEAR(s.weight.x, 0.9f, 1e-6f);
  EXPECT_NEAR(s.weight.z, 0.2f, 1e-6f);
  const vec3 wo = directionFromAngles(60, 0);
  ASSERT_TRUE(b.sample(wo, vec3(0.5f), &s));
  EXPECT_NEAR(s.weight.z, 0.2f + 0.8f * std::pow(0.5f, 5.0f), 1e-5f);
  const vec3 grazing = directionFromAngles(89.99f, 0);
  ASSERT_TRUE(b.sample(grazing, vec3(0.5f), &s));
  EXPECT_GT(s.weight.z, 0.999f);
}

TEST(Conductor, BadParametersAreInputErrors) {
  TestScene scene;
  EXPECT_THROW(scene.material(R"({"type": "conductor", "material": "Unobtainium"})"), InputError);
  EXPECT_THROW(scene.material(R"({"type": "conductor", "color": 0.5, "material": "Au"})"),
               InputError);
  EXPECT_THROW(scene.material(R"({"type": "conductor", "eta": [1, 1, 1]})"), InputError);
  EXPECT_THROW(scene.material(R"({"type": "conductor", "eta": -1, "k": 1})"), InputError);
}

TEST(Conductor, RoughSamplingMatchesPdf) {
  TestScene scene;
  const vec3 n = glm::normalize(vec3(0.1f, 0.25f, 1.0f));
  for (float roughness : kRoughnesses) {
    const Material& m = scene.material(roughJson(roughness));
    for (float angle : kIncidentAngles) {
      const ShadingPoint sp0 = flatShadingPoint(n, n);
      const vec3 wo = directionFromAngles(angle, 200, sp0.frame);
      const Bsdf* b = scene.bsdf(m, flatShadingPoint(n, wo));
      ASSERT_EQ(b->flags(), uint32_t(kReflection | kGlossy));
      ChiSquareOptions options;
      options.testCount = std::size(kRoughnesses) * std::size(kIncidentAngles);
      const ChiSquareResult r = chiSquareTest(*b, wo, options);
      EXPECT_TRUE(r.passed) << "r = " << roughness << ", θo = " << angle << ": " << r.message;
      // Samples reflected below the horizon fail; the pdf must miss exactly that mass.
      const double continuous = double(r.continuousSamples) / options.samples;
      EXPECT_LE(r.pdfIntegral, 1.0 + 1e-3);
      EXPECT_NEAR(r.pdfIntegral, continuous, 4e-3) << r.message;

      const SampleConsistency c = checkSampleConsistency(*b, wo, 5000);
      EXPECT_GT(c.checked, 4000);
      EXPECT_LT(c.maxWeightError, 2e-3) << "r = " << roughness << ", θo = " << angle;
      EXPECT_LT(c.maxPdfError, 2e-3) << "r = " << roughness << ", θo = " << angle;
    }
  }
}

TEST(Conductor, RoughEnergyIsBoundedAndMatchesEval) {
  TestScene scene;
  for (float roughness : {0.05f, 0.1f, 0.3f, 0.5f, 0.7f, 1.0f}) {
    // F = 1 everywhere: the albedo is the microfacet lobe's own energy (< 1 by shadowing).
    const Material& m = scene.material(roughJson(roughness, R"("color": 1)"));
    for (float angle : {0.0f, 20.0f, 40.0f, 60.0f, 75.0f, 85.0f}) {
      const vec3 wo = directionFromAngles(angle, 10);
      const Bsdf* b = scene.bsdf(m, flatShadingPoint(vec3(0, 0, 1), wo));
      const AlbedoEstimate a = estimateAlbedo(*b, wo, 20000);
      EXPECT_LE(a.mean.x, 1.0f + 3 * a.stdError.x + 1e-4f) << roughness << " " << angle;
      if (roughness <= 0.3f && angle <= 60)  // little shadowing: nearly all is reflected
        EXPECT_GT(a.mean.x, 0.95f) << roughness << " " << angle;
      const Color fromEval = evalIntegral(*b, wo, 1e-6);
      EXPECT_NEAR(fromEval.x, a.mean.x, 4 * a.stdError.x + 2e-3f) << roughness << " " << angle;
    }
  }
}

TEST(Conductor, RoughIsReciprocal) {
  TestScene scene;
  for (float roughness : kRoughnesses) {
    const Bsdf& b = scene.flatBsdf(roughJson(roughness, R"("material": "Cu")"));
    EXPECT_LT(worstReciprocityError(b, 5, 2000), 1e-4) << roughness;
  }
}

TEST(Conductor, NothingBelowTheShadingHemisphere) {
  TestScene scene;
  const Bsdf& b = scene.flatBsdf(roughJson(0.5f));
  const vec3 below = directionFromAngles(100, 0), above = directionFromAngles(30, 180);
  EXPECT_EQ(b.eval(below, above), Color(0));
  EXPECT_EQ(b.eval(above, below), Color(0));
  EXPECT_EQ(b.pdf(above, below), 0.0f);
  BsdfSample s;
  EXPECT_FALSE(b.sample(below, vec3(0.5f), &s));
  const Bsdf& smooth = scene.flatBsdf(R"({"type": "conductor"})");
  EXPECT_FALSE(smooth.sample(below, vec3(0.5f), &s));
}

TEST(Conductor, TinyRoughnessIsTheMirror) {
  TestScene scene;
  EXPECT_EQ(scene.flatBsdf(roughJson(0.01f)).flags(), uint32_t(kReflection | kSpecular));
  EXPECT_EQ(scene.flatBsdf(roughJson(0.05f)).flags(), uint32_t(kReflection | kGlossy));
}

}  // namespace
}  // namespace relief::test
