// Tests of the `diffuse` plugin: sampling matches the pdf, energy is exactly the albedo,
// reciprocity, and the two-sided / below-horizon conventions.
#include <gtest/gtest.h>

#include "support/bsdf_harness.h"

namespace relief::test {
namespace {

constexpr float kIncidentAngles[] = {10, 45, 80};

TEST(Diffuse, SamplingMatchesPdf) {
  TestScene scene;
  // A tilted normal exercises the world <-> local frame change as well.
  const vec3 n = glm::normalize(vec3(0.3f, -0.2f, 0.9f));
  const Material& m = scene.material(R"({"type": "diffuse", "color": [0.2, 0.5, 0.8]})");
  for (float angle : kIncidentAngles) {
    const ShadingPoint sp = flatShadingPoint(n, n);
    const vec3 wo = directionFromAngles(angle, 40, sp.frame);
    const Bsdf* b = scene.bsdf(m, flatShadingPoint(n, wo));
    ASSERT_NE(b, nullptr);
    ChiSquareOptions options;
    options.testCount = std::size(kIncidentAngles);
    const ChiSquareResult r = chiSquareTest(*b, wo, options);
    EXPECT_TRUE(r.passed) << "θo = " << angle << ": " << r.message;
    EXPECT_EQ(r.failedSamples, 0);
    EXPECT_NEAR(r.pdfIntegral, 1.0, 1e-4);

    const SampleConsistency c = checkSampleConsistency(*b, wo, 5000);
    EXPECT_EQ(c.checked, 5000);
    EXPECT_LT(c.maxWeightError, 1e-4);
    EXPECT_LT(c.maxPdfError, 1e-4);
  }
}

TEST(Diffuse, WhiteAlbedoIsOne) {
  TestScene scene;
  for (float angle : {0.0f, 30.0f, 60.0f, 85.0f}) {
    const vec3 wo = directionFromAngles(angle, 0);
    const Bsdf& b = scene.flatBsdf(R"({"type": "diffuse", "color": 1})", wo);
    const Color fromEval = evalIntegral(b, wo);
    EXPECT_NEAR(fromEval.x, 1.0f, 0.01f);
    EXPECT_NEAR(fromEval.z, 1.0f, 0.01f);
    const AlbedoEstimate a = estimateAlbedo(b, wo, 20000);
    EXPECT_NEAR(a.mean.y, 1.0f, 0.01f);
    EXPECT_EQ(a.successRate, 1.0);
  }
}

TEST(Diffuse, AlbedoIsTheColourAndDefaultIsHalf) {
  TestScene scene;
  const vec3 wo = directionFromAngles(30, 0);
  const Bsdf& coloured = scene.flatBsdf(R"({"type": "diffuse", "color": [0.1, 0.4, 0.9]})", wo);
  const Color e = evalIntegral(coloured, wo);
  EXPECT_NEAR(e.x, 0.1f, 1e-3f);
  EXPECT_NEAR(e.y, 0.4f, 1e-3f);
  EXPECT_NEAR(e.z, 0.9f, 1e-3f);
  EXPECT_NEAR(coloured.albedo().y, 0.4f, 1e-6f);
  const Bsdf& plain = scene.flatBsdf(R"({"type": "diffuse"})", wo);
  EXPECT_NEAR(plain.albedo().x, 0.5f, 1e-6f);
  EXPECT_EQ(plain.flags(), uint32_t(kReflection | kDiffuse));
}

TEST(Diffuse, IsReciprocal) {
  TestScene scene;
  const Bsdf& b = scene.flatBsdf(R"({"type": "diffuse", "color": 0.7})");
  EXPECT_LT(worstReciprocityError(b, 3, 1000), 1e-5);
}

TEST(Diffuse, NothingBelowTheShadingHemisphere) {
  TestScene scene;
  const Material& m = scene.material(R"({"type": "diffuse", "color": 1})");
  const Bsdf* b = scene.bsdf(m, flatShadingPoint(vec3(0, 0, 1), vec3(0, 0, 1)));
  const vec3 below = directionFromAngles(120, 10), above = directionFromAngles(30, 50);
  EXPECT_EQ(b->eval(above, below), Color(0));
  EXPECT_EQ(b->eval(below, above), Color(0));
  EXPECT_EQ(b->pdf(above, below), 0.0f);
  BsdfSample s;
  EXPECT_FALSE(b->sample(below, vec3(0.5f), &s));
}

TEST(Diffuse, BackFaceIsMirroredToTheViewer) {
  TestScene scene;
  const Material& m = scene.material(R"({"type": "diffuse", "color": 1})");
  const vec3 wo = directionFromAngles(140, 20);  // below the geometric normal +z
  const ShadingPoint sp = flatShadingPoint(vec3(0, 0, 1), wo);
  ASSERT_FALSE(sp.frontFace);
  const Bsdf* b = scene.bsdf(m, sp);
  EXPECT_NEAR(b->shadingNormal().z, -1.0f, 1e-6f);
  BsdfSample s;
  ASSERT_TRUE(b->sample(wo, vec3(0.3f, 0.6f, 0.2f), &s));
  EXPECT_LT(s.wi.z, 0.0f);  // scattered back to the viewer's side
  EXPECT_NEAR(evalIntegral(*b, wo).x, 1.0f, 0.01f);
}

}  // namespace
}  // namespace relief::test
