// Tests of the `plastic` plugin: its energy claim (albedo = E + color·(1 − E), so exactly 1
// for white and never above 1), the smooth coat's Dirac lobe and Fresnel, chi-square fits of
// the continuous part for smooth and rough coats, weight/pdf consistency and reciprocity.
#include <gtest/gtest.h>

#include <complex>

#include "core/error.h"
#include "support/bsdf_harness.h"

namespace relief::test {
namespace {

constexpr float kIncidentAngles[] = {10, 45, 80};
constexpr float kRoughnesses[] = {0.1f, 0.3f, 0.7f};

double referenceFresnel(double cosI, double n) {
  const std::complex<double> nn(n, 0);
  const std::complex<double> cosT = std::sqrt(1.0 - (1 - cosI * cosI) / (nn * nn));
  const std::complex<double> rs = (cosI - nn * cosT) / (cosI + nn * cosT);
  const std::complex<double> rp = (nn * cosI - cosT) / (nn * cosI + cosT);
  return 0.5 * (std::norm(rs) + std::norm(rp));
}

std::string plasticJson(float roughness, const std::string& color, float specular = 1) {
  return R"({"type": "plastic", "roughness": )" + std::to_string(roughness) + R"(, "color": )" +
         color + R"(, "specular": )" + std::to_string(specular) + "}";
}

TEST(Plastic, SmoothCoatMirrorsWithFresnelWeight) {
  TestScene scene;
  const vec3 n = glm::normalize(vec3(0.4f, 0.1f, 1.0f));
  const Material& m = scene.material(plasticJson(0, "0.5"));
  for (float angle : {0.0f, 30.0f, 60.0f, 85.0f}) {
    const vec3 wo = directionFromAngles(angle, 100, flatShadingPoint(n, n).frame);
    const Bsdf* b = scene.bsdf(m, flatShadingPoint(n, wo));
    EXPECT_EQ(b->flags(), uint32_t(kReflection | kDiffuse | kSpecular));
    BsdfSample s;
    ASSERT_TRUE(b->sample(wo, vec3(0.0f, 0.5f, 0.5f), &s));  // u.x = 0 picks the coat
    ASSERT_EQ(s.lobe, uint32_t(kReflection | kSpecular));
    EXPECT_LT(glm::length(s.wi - (2.0f * glm::dot(wo, n) * n - wo)), 1e-6f);
    // The integrator sees weight · probability = the coat's reflectance F(cos θo).
    EXPECT_NEAR(s.weight.x * s.pdf, referenceFresnel(glm::dot(wo, n), 1.5), 1e-5) << angle;
  }
}

TEST(Plastic, WhiteIsExactlyWhiteAndBlackIsTheCoat) {
  TestScene scene;
  for (float roughness : {0.0f, 0.05f, 0.1f, 0.3f, 0.5f, 0.7f, 1.0f}) {
    const Material& white = scene.material(plasticJson(roughness, "1"));
    const Material& black = scene.material(plasticJson(roughness, "0"));
    const Material& blackNoCoat = scene.material(plasticJson(roughness, "0", 0));
    for (float angle : {0.0f, 20.0f, 40.0f, 60.0f, 75.0f, 85.0f}) {
      const vec3 wo = directionFromAngles(angle, 0);
      const ShadingPoint sp = flatShadingPoint(vec3(0, 0, 1), wo);
      const AlbedoEstimate a = estimateAlbedo(*scene.bsdf(white, sp), wo, 20000);
      EXPECT_NEAR(a.mean.x, 1.0f, 4 * a.stdError.x + 5e-3f) << roughness << " " << angle;
      const AlbedoEstimate k = estimateAlbedo(*scene.bsdf(black, sp), wo, 20000);
      EXPECT_LE(k.mean.x, 1.0f);
      if (roughness == 0) EXPECT_NEAR(k.mean.x, referenceFresnel(wo.z, 1.5), 1e-5) << angle;
      EXPECT_EQ(estimateAlbedo(*scene.bsdf(blackNoCoat, sp), wo, 100).mean, Color(0));
    }
  }
}

TEST(Plastic, ColouredAlbedoIsBetweenCoatAndOne) {
  TestScene scene;
  for (float roughness : {0.0f, 0.3f, 0.7f}) {
    const Material& m = scene.material(plasticJson(roughness, "[0.8, 0.3, 0.05]", 0.7f));
    for (float angle : {0.0f, 45.0f, 80.0f}) {
      const vec3 wo = directionFromAngles(angle, 0);
      const Bsdf* b = scene.bsdf(m, flatShadingPoint(vec3(0, 0, 1), wo));
      const AlbedoEstimate a = estimateAlbedo(*b, wo, 40000);
      for (int c = 0; c < 3; ++c)
        EXPECT_LE(a.mean[c], 1.0f + 3 * a.stdError[c]) << roughness << " " << angle;
      // Dirac lobes are invisible to eval, so compare eval with sampling only when rough.
      if (roughness > 0) {
        const Color fromEval = evalIntegral(*b, wo);
        for (int c = 0; c < 3; ++c)
          EXPECT_NEAR(fromEval[c], a.mean[c], 4 * a.stdError[c] + 2e-3f)
              << roughness << " " << angle << " " << c;
      }
      EXPECT_NEAR(b->albedo().y, 0.3f, 1e-6f);
    }
  }
}

TEST(Plastic, SamplingMatchesPdf) {
  TestScene scene;
  const vec3 n = glm::normalize(vec3(-0.2f, -0.2f, 1.0f));
  const Frame frame = flatShadingPoint(n, n).frame;
  const int tests = (1 + std::size(kRoughnesses)) * std::size(kIncidentAngles);
  for (float roughness : {0.0f, kRoughnesses[0], kRoughnesses[1], kRoughnesses[2]}) {
    const Material& m = scene.material(plasticJson(roughness, "[0.6, 0.4, 0.2]"));
    for (float angle : kIncidentAngles) {
      const vec3 wo = directionFromAngles(angle, 300, frame);
      const Bsdf* b = scene.bsdf(m, flatShadingPoint(n, wo));
      ChiSquareOptions options;
      options.testCount = tests;
      const ChiSquareResult r = chiSquareTest(*b, wo, options);
      const std::string where =
          "r = " + std::to_string(roughness) + ", θo = " + std::to_string(angle);
      EXPECT_TRUE(r.passed) << where << ": " << r.message;
      // pdf() integrates to the probability of a continuous sample: 1 − P(coat) when smooth.
      const double continuous = double(r.continuousSamples) / options.samples;
      EXPECT_NEAR(r.pdfIntegral, continuous, 4e-3) << where << ": " << r.message;
      if (roughness == 0) EXPECT_GT(r.deltaSamples, 0) << where;

      const SampleConsistency c = checkSampleConsistency(*b, wo, 5000);
      EXPECT_GT(c.checked, 2000) << where;
      EXPECT_LT(c.maxWeightError, 1e-3) << where;
      EXPECT_LT(c.maxPdfError, 1e-3) << where;
    }
  }
}

TEST(Plastic, IsReciprocal) {
  TestScene scene;
  for (float roughness : {0.0f, 0.1f, 0.3f, 0.7f}) {
    const Bsdf& b = scene.flatBsdf(plasticJson(roughness, "[0.9, 0.5, 0.1]"));
    EXPECT_LT(worstReciprocityError(b, 8, 2000), 1e-4) << roughness;
  }
}

TEST(Plastic, OpaqueConventions) {
  TestScene scene;
  const Bsdf& b = scene.flatBsdf(plasticJson(0.3f, "0.5"));
  const vec3 below = directionFromAngles(95, 0), above = directionFromAngles(30, 180);
  EXPECT_EQ(b.eval(above, below), Color(0));
  EXPECT_EQ(b.eval(below, above), Color(0));
  EXPECT_EQ(b.pdf(below, above), 0.0f);
  BsdfSample s;
  EXPECT_FALSE(b.sample(below, vec3(0.5f), &s));
  EXPECT_THROW(scene.material(R"({"type": "plastic", "specular": 1.5})"), InputError);
  EXPECT_THROW(scene.material(R"({"type": "plastic", "ior": -2})"), InputError);
}

}  // namespace
}  // namespace relief::test
