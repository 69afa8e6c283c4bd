// Tests for shared/microfacet_normal_mapping.h (Schüssler et al. 2017): the microsurface's
// identities, that no wrapped-BSDF query ever has wo below its facet, chi-square of the
// sampling against pdf(), weight = eval / pdf, the white furnace within 2% of the unperturbed
// material for tilts up to 70°, Dirac bases, determinism and fallbacks.
#include "shared/microfacet_normal_mapping.h"

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <vector>

#include "shared/normal_fixes.h"
#include "support/bsdf_harness.h"
#include "support/relief_helpers.h"

namespace relief::test {
namespace {

using mfnm::Microsurface;
using mfnm::TangentFacet;

vec3 randomDirection(Pcg32& rng) {
  return bsdf::squareToUniformSphere(rng.next2());
}

// A white Lambertian whose BSDFs count the queries that have wo below their own normal.
struct QueryLog {
  std::atomic<long> queries{0}, below{0}, bsdfs{0};
};
class RecordingBsdf final : public LocalBsdf {
 public:
  RecordingBsdf(const Frame& frame, QueryLog* log) : LocalBsdf(frame), log_(log) {}
  uint32_t flags() const override { return kReflection | kDiffuse; }
  Color albedo() const override { return Color(1); }

 protected:
  void note(const vec3& wo) const {
    ++log_->queries;
    if (!(wo.z > 0)) ++log_->below;
  }
  Color evalLocal(const vec3& wo, const vec3& wi) const override {
    note(wo);
    return wo.z > 0 && wi.z > 0 ? Color(wi.z * kInvPi) : Color(0);
  }
  float pdfLocal(const vec3& wo, const vec3& wi) const override {
    note(wo);
    return wo.z > 0 && wi.z > 0 ? wi.z * kInvPi : 0.0f;
  }
  bool sampleLocal(const vec3& wo, const vec3& u, BsdfSample* out) const override {
    note(wo);
    if (!(wo.z > 0)) return false;
    out->wi = bsdf::squareToCosineHemisphere(vec2(u.y, u.z));
    out->pdf = bsdf::cosineHemispherePdf(out->wi);
    out->weight = Color(1);
    out->lobe = kReflection | kDiffuse;
    return out->pdf > 0;
  }

 private:
  QueryLog* log_;
};
class RecordingMaterial final : public Material {
 public:
  const Bsdf* bsdf(const ShadingPoint& sp, Arena& arena) const override {
    ++log.bsdfs;
    return arena.make<RecordingBsdf>(bsdf::viewerSideFrame(sp), &log);
  }
  mutable QueryLog log;
};

class MicrofacetNormalMappingTest : public ::testing::Test {
 protected:
  void SetUp() override {
    for (const char* name : {"diffuse", "plastic", "conductor", "dielectric"})
      if (!loadTestPlugin(name)) FAIL() << name << ".so not built in " RELIEF_TEST_PLUGIN_DIR;
    white_ = &scene_.material(R"({"type": "diffuse", "color": 1})");
  }

  // The microfacet BSDF on a flat hit with normal +z seen from wo, perturbed normal p.
  const Bsdf* shade(const Material& nested, const vec3& wo, const vec3& p,
                    TangentFacet facet = TangentFacet::Mirror, const vec3& n = vec3(0, 0, 1)) {
    const ShadingPoint sp = flatShadingPoint(n, wo, vec2(0.4f, 0.2f));
    return mfnm::microfacetNormalBsdf(nested, sp, p, sp.dpdu, facet, scene_.arena());
  }
  static const mfnm::MicrofacetNormalBsdf* asMicrofacet(const Bsdf* b) {
    return dynamic_cast<const mfnm::MicrofacetNormalBsdf*>(b);
  }

  TestScene scene_;
  const Material* white_ = nullptr;
};

// ---------------------------------------------------------------------------------------
TEST_F(MicrofacetNormalMappingTest, MicrosurfaceIdentities) {
  Pcg32 rng(3);
  const vec3 n(0, 0, 1);
  for (int i = 0; i < 2000; ++i) {
    const float tilt = 1.0f + 78.0f * rng.nextFloat();
    const vec3 p = directionFromAngles(tilt, 360.0f * rng.nextFloat());
    Microsurface m;
    ASSERT_TRUE(Microsurface::make(n, p, &m));
    EXPECT_NEAR(glm::dot(m.t, n), 0.0f, 1e-6f);
    EXPECT_NEAR(glm::length(m.p - p), 0.0f, 1e-5f);
    // The facets' area-weighted mean normal is n: p / cos θp + t tan θp = n.
    const vec3 mean = m.p / m.cosP + m.t * (m.sinP / m.cosP);
    EXPECT_LT(glm::length(mean - n), 1e-4f);
    const vec3 w = randomDirection(rng);
    const float g = m.G1(w);
    EXPECT_TRUE(g >= 0 && g <= 1);
    const Microsurface::Split s = m.split(w);
    if (w.z > 0) {
      EXPECT_NEAR(s.p + s.t, 1.0f, 1e-5f);
      // Both facets face w: their projected areas add up to the macrosurface's.
      if (glm::dot(w, m.p) > 0 && glm::dot(w, m.t) > 0) {
        EXPECT_NEAR((m.areaP(w) + m.areaT(w)) / m.cosP, w.z, 1e-4f);
        EXPECT_NEAR(g, 1.0f, 1e-5f);
      }
    } else {
      EXPECT_EQ(g, 0.0f);
    }
    EXPECT_LT(glm::length(m.mirror(m.mirror(w)) - w), 1e-5f);
  }
  EXPECT_NEAR(Microsurface().G1(n), 1.0f, 1e-6f);
  // Steeper than 80° is clamped to 80°, a normal below the horizon too; ±n has no microsurface.
  Microsurface m;
  ASSERT_TRUE(Microsurface::make(n, directionFromAngles(89.0f, 30.0f), &m));
  EXPECT_NEAR(std::acos(m.cosP) * 180.0 / M_PI, 80.0, 1e-3);
  ASSERT_TRUE(Microsurface::make(n, directionFromAngles(120.0f, 30.0f), &m));
  EXPECT_NEAR(std::acos(m.cosP) * 180.0 / M_PI, 80.0, 1e-3);
  EXPECT_FALSE(Microsurface::make(n, n, &m));
  EXPECT_FALSE(Microsurface::make(n, -n, &m));
}

TEST_F(MicrofacetNormalMappingTest, NoWrappedQueryHasWoBelowItsFacet) {
  // Property: over random views (to 89.9°) and perturbed normals (to 89°), every eval, pdf and
  // sample the microfacet model asks of the wrapped BSDF has wo above that facet.
  for (TangentFacet facet : {TangentFacet::Mirror, TangentFacet::Same}) {
    RecordingMaterial recording;
    Pcg32 rng(17);
    for (int i = 0; i < 3000; ++i) {
      const vec3 wo = directionFromAngles(89.9f * rng.nextFloat(), 360.0f * rng.nextFloat());
      const vec3 p =
          directionFromAngles(89.0f * std::sqrt(rng.nextFloat()), 360.0f * rng.nextFloat());
      const Bsdf* b = shade(recording, wo, p, facet);
      for (int k = 0; k < 4; ++k) {
        b->eval(wo, randomDirection(rng));
        b->pdf(wo, randomDirection(rng));
        BsdfSample s;
        b->sample(wo, rng.next3(), &s);
      }
      scene_.resetArena();
    }
    std::printf("%s tangent facet: %ld wrapped queries, %ld with wo below the facet\n",
                facet == TangentFacet::Mirror ? "mirror" : "same", recording.log.queries.load(),
                recording.log.below.load());
    EXPECT_GT(recording.log.queries.load(), 100000);
    EXPECT_EQ(recording.log.below.load(), 0);
    // One wrapped BSDF per facet: two for "same", one for the mirror.
    EXPECT_EQ(recording.log.bsdfs.load(), facet == TangentFacet::Same ? 6000 : 3000);
  }
}

// ---------------------------------------------------------------------------------------
TEST_F(MicrofacetNormalMappingTest, SamplingMatchesPdfChiSquare) {
  const Material& plastic =
      scene_.material(R"({"type": "plastic", "color": 0.5, "roughness": 0.4})");
  const Material& metal = scene_.material(R"({"type": "conductor", "roughness": 0.35})");
  struct Case {
    const Material* material;
    float tilt, tiltAzimuth, view, viewAzimuth;
    TangentFacet facet;
  };
  const std::vector<Case> cases = {
      {white_, 30, 0, 20, 0, TangentFacet::Mirror},
      {white_, 60, 0, 60, 180, TangentFacet::Mirror},
      {white_, 75, 45, 80, 10, TangentFacet::Mirror},
      {white_, 50, 0, 40, 90, TangentFacet::Same},
      {&plastic, 40, 0, 50, 180, TangentFacet::Mirror},
      {&metal, 35, 0, 45, 180, TangentFacet::Mirror},
      {&metal, 60, 0, 30, 0, TangentFacet::Same},
  };
  ChiSquareOptions options;
  options.testCount = int(cases.size());
  options.samples = 100000;
  for (const Case& c : cases) {
    const vec3 p = directionFromAngles(c.tilt, c.tiltAzimuth);
    const vec3 wo = directionFromAngles(c.view, c.viewAzimuth);
    const Bsdf* b = shade(*c.material, wo, p, c.facet);
    ASSERT_NE(asMicrofacet(b), nullptr);
    const ChiSquareResult chi = chiSquareTest(*b, wo, options);
    EXPECT_TRUE(chi.passed) << "tilt " << c.tilt << " view " << c.view << ": " << chi.message;
    EXPECT_LE(chi.pdfIntegral, 1.0 + 1e-3);
    const SampleConsistency s = checkSampleConsistency(*b, wo, 3000);
    EXPECT_LT(s.maxWeightError, 1e-3) << "tilt " << c.tilt << " view " << c.view;
    EXPECT_LT(s.maxPdfError, 1e-4);
    scene_.resetArena();
  }
}

// ---------------------------------------------------------------------------------------
TEST_F(MicrofacetNormalMappingTest, WhiteFurnaceWithinTwoPercentOfTheUnperturbedMaterial) {
  // Diffuse albedo 1 conserves energy exactly (albedo 1 at every view); the microfacet model
  // must stay within 2% of it for tilts up to 70°, at every view. The explicit terms alone
  // fall far short, which is why the walk is there: printed for the record.
  const ShadingPoint flat = flatShadingPoint(vec3(0, 0, 1), vec3(0, 0, 1));
  const float unperturbed = estimateAlbedo(*scene_.bsdf(*white_, flat), flat.wo, 2000).mean.x;
  ASSERT_NEAR(unperturbed, 1.0f, 1e-5f);
  for (TangentFacet facet : {TangentFacet::Mirror, TangentFacet::Same}) {
    for (float tilt : {10.0f, 30.0f, 50.0f, 70.0f}) {
      double lowest = 10, highest = 0, singleLowest = 10, worstError = 0;
      for (float view : {0.0f, 30.0f, 60.0f, 80.0f}) {
        for (float azimuth : {0.0f, 90.0f, 180.0f}) {
          const vec3 p = directionFromAngles(tilt, 0.0f);
          const vec3 wo = directionFromAngles(view, azimuth);
          const Bsdf* b = shade(*white_, wo, p, facet);
          const AlbedoEstimate a = estimateAlbedo(*b, wo, 60000, 21);
          EXPECT_NEAR(a.mean.x, unperturbed, 0.02f)
              << "tilt " << tilt << " view " << view << " azimuth " << azimuth << " ± "
              << a.stdError.x;
          EXPECT_LT(a.stdError.x, 0.006f);  // so that 2% is more than 3 standard errors
          worstError = std::max(worstError, double(a.stdError.x));
          lowest = std::min(lowest, double(a.mean.x));
          highest = std::max(highest, double(a.mean.x));
          // ∫ of the explicit (single-scattering) part, by cosine-weighted quadrature.
          Pcg32 rng(6);
          double single = 0;
          const int n = 20000;
          for (int i = 0; i < n; ++i) {
            const vec3 wi = bsdf::squareToCosineHemisphere(rng.next2());
            single += asMicrofacet(b)->singleScattering(wo, wi).x / (wi.z * kInvPi);
          }
          singleLowest = std::min(singleLowest, single / n);
          scene_.resetArena();
        }
      }
      std::printf(
          "microfacet %s, tilt %2.0f°: energy in [%.4f, %.4f] (std error up to %.4f; "
          "explicit terms alone down to %.3f)\n",
          facet == TangentFacet::Mirror ? "mirror" : "same  ", tilt, lowest, highest, worstError,
          singleLowest);
    }
  }
}

TEST_F(MicrofacetNormalMappingTest, WhiteMirrorBaseKeepsItsEnergy) {
  // A white mirror (Schlick F0 = 1) on the perturbed facet with a mirror tangent facet: every
  // path is Dirac, followed by the walk, and all the light leaves.
  const Material& mirror = scene_.material(R"({"type": "conductor", "color": 1})");
  for (float tilt : {20.0f, 45.0f, 70.0f}) {
    for (float view : {0.0f, 45.0f, 80.0f}) {
      const vec3 wo = directionFromAngles(view, 180.0f);
      const Bsdf* b = shade(mirror, wo, directionFromAngles(tilt, 0.0f));
      const AlbedoEstimate a = estimateAlbedo(*b, wo, 20000, 2);
      EXPECT_NEAR(a.mean.x, 1.0f, 0.02f) << "tilt " << tilt << " view " << view;
      Pcg32 rng(1);
      for (int i = 0; i < 200; ++i) {
        BsdfSample s;
        if (!b->sample(wo, rng.next3(), &s)) continue;
        EXPECT_TRUE(s.lobe & kSpecular);
        EXPECT_GT(s.wi.z, 0.0f);
      }
      scene_.resetArena();
    }
  }
}

// ---------------------------------------------------------------------------------------
TEST_F(MicrofacetNormalMappingTest, EvalIsAPureFunction) {
  const vec3 wo = directionFromAngles(40, 180);
  const Bsdf* b = shade(*white_, wo, directionFromAngles(55, 0));
  Pcg32 rng(4);
  for (int i = 0; i < 200; ++i) {
    const vec3 wi = randomDirection(rng);
    EXPECT_EQ(b->eval(wo, wi), b->eval(wo, wi));
  }
}

TEST_F(MicrofacetNormalMappingTest, FallsBackWhereTheModelIsUndefined) {
  // wo below the unperturbed normal (possible with smooth normals): the wrapped material's
  // own BSDF, unperturbed.
  ShadingPoint sp = flatShadingPoint(vec3(0, 0, 1), vec3(0.3f, 0, 1));
  sp.n = glm::normalize(vec3(-1, 0, 0.2f));  // smooth normal leaning away from wo
  sp.frame = Frame::fromNormalTangent(sp.n, sp.dpdu);
  const Bsdf* below = mfnm::microfacetNormalBsdf(*white_, sp, directionFromAngles(30, 0), sp.dpdu,
                                                 TangentFacet::Mirror, scene_.arena());
  EXPECT_EQ(asMicrofacet(below), nullptr);
  EXPECT_LT(glm::length(below->shadingNormal() - sp.n), 1e-6f);
  // A perturbed normal equal to n: the plain BSDF on it; equal to −n: unperturbed.
  const vec3 wo = directionFromAngles(30, 0);
  const Bsdf* same = shade(*white_, wo, vec3(0, 0, 1));
  EXPECT_EQ(asMicrofacet(same), nullptr);
  EXPECT_LT(glm::length(same->shadingNormal() - vec3(0, 0, 1)), 1e-6f);
  const Bsdf* opposite = shade(*white_, wo, vec3(0, 0, -1));
  EXPECT_LT(glm::length(opposite->shadingNormal() - vec3(0, 0, 1)), 1e-6f);
  // Seen from behind, everything turns to the viewer's side.
  const Bsdf* back = shade(*white_, directionFromAngles(150, 0), directionFromAngles(30, 0));
  ASSERT_NE(asMicrofacet(back), nullptr);
  EXPECT_LT(asMicrofacet(back)->microsurface().n.z, -0.999f);
  EXPECT_GT(estimateAlbedo(*back, directionFromAngles(150, 0), 20000).mean.x, 0.98f);
}

}  // namespace
}  // namespace relief::test
