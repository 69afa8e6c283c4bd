// Tests of the `gltf_pbr` plugin (glTF 2.0 metallic-roughness): its energy claims (a smooth
// white metal reflects exactly everything, a white dielectric is white at every roughness,
// nothing exceeds 1), the smooth lobes' Schlick weights with ior and specular, the metallic mix
// being linear in the two lobes, chi-square fits of sampling against pdf, weight/pdf
// consistency and reciprocity, and the per-texel inputs: the metallicRoughness texture's G and
// B channels, the emissive texture, vertex colours and the second UV set.
#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <filesystem>

#include "core/error.h"
#include "support/bsdf_harness.h"

namespace relief::test {
namespace {
namespace fs = std::filesystem;

constexpr float kIncidentAngles[] = {10, 45, 80};

std::string pbrJson(float metallic, float roughness, const std::string& color,
                    const std::string& extra = "") {
  return R"({"type": "gltf_pbr", "metallic": )" + std::to_string(metallic) + R"(, "roughness": )" +
         std::to_string(roughness) + R"(, "base_color": )" + color + extra + "}";
}

double schlick(double cosTheta, double f0, double f90) {
  return f0 + (f90 - f0) * std::pow(1 - cosTheta, 5);
}

// An 8-bit RGB image of `width` × 1 texels, written once per test into a temporary folder.
std::string writeRow(const std::string& name, const std::vector<unsigned char>& rgb) {
  const fs::path dir = fs::path(testing::TempDir()) / "relief-gltf-pbr-test";
  fs::create_directories(dir);
  const fs::path file = dir / name;
  auto out = OIIO::ImageOutput::create(file.string());
  EXPECT_TRUE(out);
  const OIIO::ImageSpec spec(int(rgb.size() / 3), 1, 3, OIIO::TypeDesc::UINT8);
  EXPECT_TRUE(out->open(file.string(), spec));
  EXPECT_TRUE(out->write_image(OIIO::TypeDesc::UINT8, rgb.data()));
  out->close();
  return file.string();
}

TEST(GltfPbr, SmoothWhiteMetalReflectsEverythingAndRoughMetalNoMore) {
  TestScene scene;
  for (float roughness : {0.0f, 0.2f, 0.5f, 1.0f}) {
    const Material& m = scene.material(pbrJson(1, roughness, "1"));
    for (float angle : {0.0f, 30.0f, 60.0f, 85.0f}) {
      const vec3 wo = directionFromAngles(angle, 40);
      const Bsdf* b = scene.bsdf(m, flatShadingPoint(vec3(0, 0, 1), wo));
      const AlbedoEstimate a = estimateAlbedo(*b, wo, 20000);
      if (roughness == 0) {
        EXPECT_EQ(b->flags(), uint32_t(kReflection | kSpecular));
        EXPECT_NEAR(a.mean.x, 1.0f, 1e-5f) << angle;
      } else {
        // Single scattering loses what bounces twice between microfacets: below 1, never
        // above, and exactly what the conductor plugin's Schlick metal reflects.
        EXPECT_LE(a.mean.x, 1.0f + 3 * a.stdError.x) << roughness << " " << angle;
        const Bsdf& conductor = scene.flatBsdf(
            R"({"type": "conductor", "color": 1, "roughness": )" + std::to_string(roughness) + "}",
            wo);
        EXPECT_NEAR(evalIntegral(*b, wo, 1e-5).x, evalIntegral(conductor, wo, 1e-5).x, 1e-4)
            << roughness << " " << angle;
      }
    }
  }
}

TEST(GltfPbr, WhiteDielectricIsWhiteAtEveryRoughness) {
  TestScene scene;
  for (float roughness : {0.0f, 0.05f, 0.2f, 0.5f, 0.8f, 1.0f}) {
    for (const char* extra : {"", R"(, "ior": 1.8, "specular": 0.6)"}) {
      const Material& m = scene.material(pbrJson(0, roughness, "1", extra));
      for (float angle : {0.0f, 30.0f, 60.0f, 80.0f, 88.0f}) {
        const vec3 wo = directionFromAngles(angle, 0);
        const AlbedoEstimate a =
            estimateAlbedo(*scene.bsdf(m, flatShadingPoint(vec3(0, 0, 1), wo)), wo, 20000);
        EXPECT_NEAR(a.mean.x, 1.0f, 4 * a.stdError.x + 5e-3f) << roughness << extra << angle;
      }
    }
  }
}

TEST(GltfPbr, SmoothBlackDielectricIsSchlickWithIorAndSpecular) {
  TestScene scene;
  struct Case {
    const char* extra;
    double f0, f90;
  };
  const Case cases[] = {{"", 0.04, 1.0},
                        {R"(, "ior": 2.0)", 1.0 / 9, 1.0},
                        {R"(, "ior": 2.0, "specular": 0.5)", 0.5 / 9, 0.5}};
  for (const Case& c : cases) {
    const Material& m = scene.material(pbrJson(0, 0, "0", c.extra));
    for (float angle : {0.0f, 45.0f, 75.0f, 87.0f}) {
      const vec3 wo = directionFromAngles(angle, 0);
      const Bsdf* b = scene.bsdf(m, flatShadingPoint(vec3(0, 0, 1), wo));
      BsdfSample s;
      ASSERT_TRUE(b->sample(wo, vec3(0.0f, 0.5f, 0.5f), &s));  // u.x = 0: the specular lobe
      ASSERT_EQ(s.lobe, uint32_t(kReflection | kSpecular));
      EXPECT_NEAR(s.weight.x * s.pdf, schlick(wo.z, c.f0, c.f90), 1e-5) << c.extra << angle;
      EXPECT_NEAR(estimateAlbedo(*b, wo, 2000).mean.x, schlick(wo.z, c.f0, c.f90), 1e-5);
    }
  }
}

// glTF: f = mix(dielectric, metal, metallic); with both lobes' albedos from eval alone.
TEST(GltfPbr, MetallicMixesTheTwoLobesLinearly) {
  TestScene scene;
  const std::string color = "[0.9, 0.5, 0.2]";
  for (float roughness : {0.3f, 0.7f}) {
    for (float angle : {0.0f, 60.0f}) {
      const vec3 wo = directionFromAngles(angle, 20);
      auto albedo = [&](float metallic) {
        return evalIntegral(scene.flatBsdf(pbrJson(metallic, roughness, color), wo), wo, 1e-5);
      };
      const Color dielectric = albedo(0), metal = albedo(1), mixed = albedo(0.3f);
      for (int c = 0; c < 3; ++c)
        EXPECT_NEAR(mixed[c], 0.7 * dielectric[c] + 0.3 * metal[c], 2e-3)
            << roughness << " " << angle << " " << c;
      // The metal is tinted by its base colour; the dielectric's coat is not.
      EXPECT_GT(metal.x, 2 * metal.z);
    }
  }
}

TEST(GltfPbr, ColouredMaterialsNeverReflectMoreThanComesIn) {
  TestScene scene;
  Pcg32 rng(5);
  for (int i = 0; i < 12; ++i) {
    const float metallic = rng.nextFloat(), roughness = rng.nextFloat();
    const vec3 c = rng.next3();
    const std::string color =
        "[" + std::to_string(c.x) + ", " + std::to_string(c.y) + ", " + std::to_string(c.z) + "]";
    const Material& m = scene.material(pbrJson(metallic, roughness, color));
    for (float angle : kIncidentAngles) {
      const vec3 wo = directionFromAngles(angle, 0);
      const Bsdf* b = scene.bsdf(m, flatShadingPoint(vec3(0, 0, 1), wo));
      const AlbedoEstimate a = estimateAlbedo(*b, wo, 20000);
      const Color fromEval = evalIntegral(*b, wo, 1e-5);
      for (int k = 0; k < 3; ++k) {
        EXPECT_LE(a.mean[k], 1.0f + 3 * a.stdError[k]) << i << " " << angle;
        if (roughness > 0.05f)
          EXPECT_NEAR(fromEval[k], a.mean[k], 4 * a.stdError[k] + 2e-3f) << i << " " << angle;
      }
    }
  }
}

TEST(GltfPbr, SamplingMatchesPdf) {
  TestScene scene;
  const vec3 n = glm::normalize(vec3(0.2f, -0.1f, 1.0f));
  const Frame frame = flatShadingPoint(n, n).frame;
  struct Lobes {
    float metallic, roughness;
  };
  const Lobes cases[] = {{0, 0}, {0, 0.3f}, {0.5f, 0.2f}, {0.5f, 0.7f}, {1, 0.4f}, {0.3f, 0}};
  const int tests = int(std::size(cases) * std::size(kIncidentAngles));
  for (const Lobes& c : cases) {
    const Material& m = scene.material(pbrJson(c.metallic, c.roughness, "[0.7, 0.5, 0.3]"));
    for (float angle : kIncidentAngles) {
      const vec3 wo = directionFromAngles(angle, 130, frame);
      const Bsdf* b = scene.bsdf(m, flatShadingPoint(n, wo));
      ChiSquareOptions options;
      options.testCount = tests;
      const ChiSquareResult r = chiSquareTest(*b, wo, options);
      const std::string where = "metallic " + std::to_string(c.metallic) + ", r " +
                                std::to_string(c.roughness) + ", θo " + std::to_string(angle);
      EXPECT_TRUE(r.passed) << where << ": " << r.message;
      EXPECT_NEAR(r.pdfIntegral, double(r.continuousSamples) / options.samples, 4e-3)
          << where << ": " << r.message;
      if (c.roughness == 0) EXPECT_GT(r.deltaSamples, 0) << where;
      const SampleConsistency k = checkSampleConsistency(*b, wo, 5000);
      EXPECT_GT(k.checked, 1500) << where;
      EXPECT_LT(k.maxWeightError, 1e-3) << where;
      EXPECT_LT(k.maxPdfError, 1e-3) << where;
    }
  }
}

TEST(GltfPbr, IsReciprocalAndOpaque) {
  TestScene scene;
  for (float roughness : {0.0f, 0.1f, 0.4f, 0.8f}) {
    const Bsdf& b = scene.flatBsdf(pbrJson(0.4f, roughness, "[0.9, 0.5, 0.1]"));
    EXPECT_LT(worstReciprocityError(b, 9, 2000), 1e-4) << roughness;
  }
  const Bsdf& b = scene.flatBsdf(pbrJson(0.4f, 0.3f, "0.5"));
  const vec3 below = directionFromAngles(95, 0), above = directionFromAngles(30, 180);
  EXPECT_EQ(b.eval(above, below), Color(0));
  EXPECT_EQ(b.pdf(below, above), 0.0f);
  BsdfSample s;
  EXPECT_FALSE(b.sample(below, vec3(0.5f), &s));
}

// The metallicRoughness texture per texel: a dielectric texel (B = 0, G = 255) and a smooth
// metal texel (B = 255, G = 0) behave as the constant materials with those values.
TEST(GltfPbr, MetallicRoughnessTextureIsReadPerTexel) {
  TestScene scene;
  const std::string mr = writeRow("mr.png", {0, 255, 0, 0, 0, 255});
  const Material& textured = scene.material(
      pbrJson(1, 0.6f, "[0.8, 0.6, 0.4]", R"(, "metallic_roughness": {"texture": ")" + mr + "\"}"));
  const Material& dielectric = scene.material(pbrJson(0, 0.6f, "[0.8, 0.6, 0.4]"));
  const Material& mirror = scene.material(pbrJson(1, 0, "[0.8, 0.6, 0.4]"));
  const vec3 wo = directionFromAngles(40, 10), wi = directionFromAngles(25, 200);
  const ShadingPoint left = flatShadingPoint(vec3(0, 0, 1), wo, vec2(0.25f, 0.5f));
  const ShadingPoint right = flatShadingPoint(vec3(0, 0, 1), wo, vec2(0.75f, 0.5f));
  const Color expected = scene.bsdf(dielectric, left)->eval(wo, wi);
  const Color got = scene.bsdf(textured, left)->eval(wo, wi);
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(got[c], expected[c], 1e-4f * expected[c] + 1e-6f);
  EXPECT_EQ(scene.bsdf(textured, right)->flags(), scene.bsdf(mirror, right)->flags());
  EXPECT_NEAR(estimateAlbedo(*scene.bsdf(textured, right), wo, 100).mean.x,
              estimateAlbedo(*scene.bsdf(mirror, right), wo, 100).mean.x, 1e-5);
}

TEST(GltfPbr, EmissionIsAddedPerTexel) {
  TestScene scene;
  const std::string glow = writeRow("glow.png", {0, 0, 0, 255, 255, 255});
  const Material& m = scene.material(
      pbrJson(0, 0.5f, "0.5",
              R"(, "emission": [2, 1, 0.5], "emission_texture": {"texture": ")" + glow + "\"}"));
  EXPECT_TRUE(m.isEmissive());
  const vec3 wo = directionFromAngles(30, 0);
  const ShadingPoint dark = flatShadingPoint(vec3(0, 0, 1), wo, vec2(0.25f, 0.5f));
  const ShadingPoint bright = flatShadingPoint(vec3(0, 0, 1), wo, vec2(0.75f, 0.5f));
  EXPECT_EQ(m.emission(dark), Color(0));
  EXPECT_LT(glm::length(m.emission(bright) - Color(2, 1, 0.5f)), 1e-5f);
  // Seen from the back (the BSDF is two-sided, so is the glow).
  const ShadingPoint back = flatShadingPoint(vec3(0, 0, 1), -wo, vec2(0.75f, 0.5f));
  EXPECT_LT(glm::length(m.emission(back) - Color(2, 1, 0.5f)), 1e-5f);
  // The light-selection weight: the texture's mean (half bright) times the factor.
  EXPECT_LT(glm::length(m.averageEmission() - Color(1, 0.5f, 0.25f)), 0.05f);
  // An emitter still scatters.
  EXPECT_NE(scene.bsdf(m, dark), nullptr);
  const Material& plain = scene.material(pbrJson(0, 0.5f, "0.5"));
  EXPECT_FALSE(plain.isEmissive());
  EXPECT_EQ(plain.emission(bright), Color(0));
  EXPECT_EQ(plain.averageEmission(), Color(0));
}

TEST(GltfPbr, VertexColourMultipliesTheBaseColour) {
  TestScene scene;
  const Material& m = scene.material(pbrJson(0, 0.5f, "[0.8, 0.8, 0.8]"));
  const vec3 wo = directionFromAngles(30, 0), wi = directionFromAngles(20, 180);
  ShadingPoint sp = flatShadingPoint(vec3(0, 0, 1), wo);
  const Color white = scene.bsdf(m, sp)->eval(wo, wi);
  sp.color = vec4(1, 0.5f, 0, 1);
  const Bsdf* tinted = scene.bsdf(m, sp);
  EXPECT_LT(glm::length(tinted->albedo() - Color(0.8f, 0.4f, 0)), 1e-6f);
  const Color f = tinted->eval(wo, wi);
  EXPECT_NEAR(f.x, white.x, 1e-6f);
  EXPECT_LT(f.y, white.y);  // the coat reflects alike; the base gives half
  EXPECT_GT(f.z, 0);        // the coat alone
}

TEST(GltfPbr, SecondUvSetFeedsTexturesThatAskForIt) {
  TestScene scene;
  const std::string halves = writeRow("halves.png", {0, 0, 0, 255, 255, 255});
  const Material& m =
      scene.material(pbrJson(0, 0.5f, R"({"texture": ")" + halves + R"(", "texcoord": 1})"));
  ShadingPoint sp = flatShadingPoint(vec3(0, 0, 1), vec3(0, 0, 1), vec2(0.25f, 0.5f));
  sp.uv1 = vec2(0.75f, 0.5f);
  EXPECT_NEAR(scene.bsdf(m, sp)->albedo().x, 1.0f, 1e-5f);
  sp.uv = vec2(0.75f, 0.5f);
  sp.uv1 = vec2(0.25f, 0.5f);
  EXPECT_NEAR(scene.bsdf(m, sp)->albedo().x, 0.0f, 1e-5f);
}

TEST(GltfPbr, BadParametersAreInputErrors) {
  TestScene scene;
  for (const char* bad :
       {R"({"type": "gltf_pbr", "metallic": 1.5})", R"({"type": "gltf_pbr", "roughness": -0.1})",
        R"({"type": "gltf_pbr", "ior": 0.5})", R"({"type": "gltf_pbr", "specular": 2})",
        R"({"type": "gltf_pbr", "emission": [-1, 0, 0]})"})
    EXPECT_THROW(scene.material(bad), InputError) << bad;
}

}  // namespace
}  // namespace relief::test
