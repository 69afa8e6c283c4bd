// Tests for shared/normal_fixes.h, the fixes for bump and normal mapping: option parsing; no
// NaN/Inf with any setting on random and degenerate input; flip_invalid keeps wo above the
// shading normal (property test) and removes the black BSDFs of grazing views; the terminator
// terms take the response to 0 continuously at the horizon; valid_reflection keeps mirror
// reflections above ng; leak_guard keeps light from below out; white furnace with every
// setting. The wrapped material is a real plugin (diffuse, plastic, conductor, dielectric).
#include "shared/normal_fixes.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <typeinfo>
#include <vector>

#include "core/error.h"
#include "plugins/json_params.h"
#include "support/bsdf_harness.h"
#include "support/relief_helpers.h"

namespace relief::test {
namespace {

using nlohmann::json;
using normalfix::Model;
using normalfix::Options;
using normalfix::Terminator;

// Every combination of the options (24 classic, 2 microfacet).
std::vector<Options> allSettings() {
  std::vector<Options> all;
  for (bool flip : {false, true})
    for (Terminator t : {Terminator::None, Terminator::Chiang, Terminator::Conty})
      for (bool valid : {false, true})
        for (bool leak : {false, true}) {
          Options o;
          o.flipInvalid = flip;
          o.terminator = t;
          o.validReflection = valid;
          o.leakGuard = leak;
          all.push_back(o);
        }
  for (mfnm::TangentFacet f : {mfnm::TangentFacet::Mirror, mfnm::TangentFacet::Same}) {
    Options o;
    o.model = Model::Microfacet;
    o.tangentFacet = f;
    all.push_back(o);
  }
  return all;
}

const char* terminatorName(Terminator t) {
  return t == Terminator::None ? "none" : t == Terminator::Chiang ? "chiang" : "conty";
}

std::string describe(const Options& o) {
  if (o.model == Model::Microfacet)
    return std::string("microfacet/") +
           (o.tangentFacet == mfnm::TangentFacet::Mirror ? "mirror" : "same");
  const char* t = terminatorName(o.terminator);
  return std::string("classic flip=") + (o.flipInvalid ? "1" : "0") + " terminator=" + t +
         " valid=" + (o.validReflection ? "1" : "0") + " leak=" + (o.leakGuard ? "1" : "0");
}

bool finiteColor(const Color& c) {
  return std::isfinite(c.x) && std::isfinite(c.y) && std::isfinite(c.z);
}

vec3 randomDirection(Pcg32& rng) {
  return bsdf::squareToUniformSphere(rng.next2());
}

class NormalFixesTest : public ::testing::Test {
 protected:
  void SetUp() override {
    for (const char* name : {"diffuse", "plastic", "conductor", "dielectric"})
      if (!loadTestPlugin(name)) FAIL() << name << ".so not built in " RELIEF_TEST_PLUGIN_DIR;
    white_ = &scene_.material(R"({"type": "diffuse", "color": 1})");
  }

  // A flat hit with normal n seen from wo, shaded with the perturbed normal p.
  const Bsdf* shade(const Material& nested, const vec3& n, const vec3& wo, const vec3& p,
                    const Options& options) {
    const ShadingPoint sp = flatShadingPoint(n, wo, vec2(0.3f, 0.6f));
    return normalfix::shadePerturbed(nested, sp, p, sp.dpdu, options, scene_.arena());
  }

  TestScene scene_;
  const Material* white_ = nullptr;
};

// ---------------------------------------------------------------------------------------
TEST_F(NormalFixesTest, OptionsParseWithDefaultsAndRejectBadValues) {
  TestContext context;
  auto parse = [&](const json& object) {
    JsonParams params(object, "test", context);
    return Options::fromParams(params);
  };
  const Options d = parse(json::object());
  EXPECT_EQ(d.model, Model::Classic);
  EXPECT_TRUE(d.flipInvalid);
  EXPECT_EQ(d.terminator, Terminator::None);
  EXPECT_TRUE(d.validReflection);
  EXPECT_TRUE(d.leakGuard);
  EXPECT_EQ(d.tangentFacet, mfnm::TangentFacet::Mirror);

  const Options o = parse({{"model", "microfacet"}, {"tangent_facet", "same"}});
  EXPECT_EQ(o.model, Model::Microfacet);
  EXPECT_EQ(o.tangentFacet, mfnm::TangentFacet::Same);
  const Options c = parse({{"flip_invalid", false},
                           {"terminator", "chiang"},
                           {"valid_reflection", false},
                           {"leak_guard", false}});
  EXPECT_FALSE(c.flipInvalid);
  EXPECT_EQ(c.terminator, Terminator::Chiang);
  EXPECT_FALSE(c.validReflection);
  EXPECT_FALSE(c.leakGuard);
  EXPECT_EQ(parse({{"terminator", "conty"}}).terminator, Terminator::Conty);

  for (const json& bad : {json{{"model", "fancy"}}, json{{"terminator", "hanika"}},
                          json{{"tangent_facet", "diffuse"}}, json{{"flip_invalid", "yes"}},
                          json{{"valid_reflection", 1}}})
    EXPECT_THROW(parse(bad), InputError) << bad.dump();
  // Classic-only keys with the microfacet model are ignored with a warning, not an error.
  EXPECT_NO_THROW(parse({{"model", "microfacet"}, {"flip_invalid", true}}));
}

// ---------------------------------------------------------------------------------------
TEST_F(NormalFixesTest, NoNanOrInfWithAnySetting) {
  const std::vector<const Material*> nested = {
      white_,
      &scene_.material(R"({"type": "plastic", "color": 0.6, "roughness": 0.3})"),
      &scene_.material(R"({"type": "plastic", "color": 0.6})"),  // smooth coat: Dirac + diffuse
      &scene_.material(R"({"type": "conductor", "roughness": 0.2})"),
      &scene_.material(R"({"type": "conductor"})"),  // mirror
      &scene_.material(R"({"type": "dielectric", "roughness": 0.3})"),
      &scene_.material(R"({"type": "dielectric"})"),
  };
  Pcg32 rng(2024);
  int checked = 0;
  for (const Options& options : allSettings()) {
    SCOPED_TRACE(describe(options));
    for (const Material* material : nested) {
      for (int c = 0; c < 24; ++c) {
        const vec3 n = randomDirection(rng);
        const Frame f = Frame::fromNormal(n);
        vec3 wo, p;
        switch (c % 8) {
          case 0:  // random, above
            wo = directionFromAngles(85.0f * rng.nextFloat(), 360.0f * rng.nextFloat(), f);
            p = directionFromAngles(80.0f * rng.nextFloat(), 360.0f * rng.nextFloat(), f);
            break;
          case 1:  // perturbed normal equal to −wo
            wo = directionFromAngles(70.0f * rng.nextFloat(), 360.0f * rng.nextFloat(), f);
            p = -wo;
            break;
          case 2:  // grazing wo
            wo = directionFromAngles(89.99f, 360.0f * rng.nextFloat(), f);
            p = directionFromAngles(60.0f * rng.nextFloat(), 360.0f * rng.nextFloat(), f);
            break;
          case 3:  // ωp at 89° from n
            wo = directionFromAngles(80.0f * rng.nextFloat(), 360.0f * rng.nextFloat(), f);
            p = directionFromAngles(89.0f, 360.0f * rng.nextFloat(), f);
            break;
          case 4:  // ωp = n exactly, and wo exactly along n
            wo = n;
            p = n;
            break;
          case 5:  // ωp = −n
            wo = directionFromAngles(50.0f * rng.nextFloat(), 360.0f * rng.nextFloat(), f);
            p = -n;
            break;
          case 6:  // seen from behind
            wo = directionFromAngles(95.0f + 80.0f * rng.nextFloat(), 360.0f * rng.nextFloat(), f);
            p = directionFromAngles(70.0f * rng.nextFloat(), 360.0f * rng.nextFloat(), f);
            break;
          default:  // wo exactly in the tangent plane, ωp at the horizon
            wo = directionFromAngles(90.0f, 360.0f * rng.nextFloat(), f);
            p = directionFromAngles(90.0f, 360.0f * rng.nextFloat(), f);
            break;
        }
        const Bsdf* b = shade(*material, n, wo, p, options);
        ASSERT_NE(b, nullptr);
        ASSERT_TRUE(isFinite(b->shadingNormal()));
        ASSERT_TRUE(finiteColor(b->albedo()));
        for (int k = 0; k < 12; ++k) {
          const vec3 wi = randomDirection(rng);
          const Color fv = b->eval(wo, wi);
          const float pv = b->pdf(wo, wi);
          ASSERT_TRUE(finiteColor(fv) && fv.x >= 0 && fv.y >= 0 && fv.z >= 0)
              << "case " << c << " eval " << fv.x;
          ASSERT_TRUE(std::isfinite(pv) && pv >= 0) << "case " << c << " pdf " << pv;
          BsdfSample s;
          if (b->sample(wo, rng.next3(), &s)) {
            ASSERT_TRUE(finiteColor(s.weight) && s.weight.x >= 0) << "case " << c;
            ASSERT_TRUE(isFinite(s.wi) && std::fabs(glm::length(s.wi) - 1.0f) < 1e-3f)
                << "case " << c;
            ASSERT_TRUE(std::isfinite(s.pdf) && s.pdf >= 0) << "case " << c;
            if (!(s.lobe & kSpecular)) ASSERT_GT(s.pdf, 0.0f) << "case " << c;
          }
          ++checked;
        }
        scene_.resetArena();
      }
    }
  }
  EXPECT_GT(checked, 40000);
}

// ---------------------------------------------------------------------------------------
// Random views (down to 89.9° from n) and perturbed normals (up to 85° from n).
struct View {
  vec3 n, wo, p;
};
std::vector<View> randomViews(int count, float maxViewDeg, float minViewDeg, float maxTiltDeg,
                              uint64_t seed) {
  Pcg32 rng(seed);
  std::vector<View> views;
  for (int i = 0; i < count; ++i) {
    const vec3 n = randomDirection(rng);
    const Frame f = Frame::fromNormal(n);
    const float view = minViewDeg + (maxViewDeg - minViewDeg) * rng.nextFloat();
    views.push_back({n, directionFromAngles(view, 360.0f * rng.nextFloat(), f),
                     directionFromAngles(maxTiltDeg * std::sqrt(rng.nextFloat()),
                                         360.0f * rng.nextFloat(), f)});
  }
  return views;
}

TEST_F(NormalFixesTest, FlipKeepsWoAboveTheShadingNormal) {
  // Property: with flip_invalid on, whatever the normal map says, the BSDF's shading normal
  // has wo above it (so the wrapped BSDF never sees wo in its lower hemisphere).
  const Material& plastic = scene_.material(R"({"type": "plastic", "roughness": 0.2})");
  int invalidBefore = 0, invalidAfter = 0, total = 0;
  for (const Material* material : {white_, &plastic}) {
    for (const View& v : randomViews(4000, 89.9f, 0.0f, 85.0f, 31)) {
      Options off = Options::none();
      Options flip = Options::none();
      flip.flipInvalid = true;
      for (const Options* o : {&off, &flip}) {
        const Bsdf* b = shade(*material, v.n, v.wo, v.p, *o);
        const bool invalid = !(glm::dot(b->shadingNormal(), v.wo) > 0);
        (o == &off ? invalidBefore : invalidAfter) += invalid;
      }
      // Every default setting too (valid_reflection bends after the flip).
      EXPECT_GT(glm::dot(shade(*material, v.n, v.wo, v.p, Options())->shadingNormal(), v.wo), 0);
      ++total;
      scene_.resetArena();
    }
  }
  std::printf(
      "flip_invalid: wo below the shading normal in %d of %d random views before, %d "
      "after\n",
      invalidBefore, total, invalidAfter);
  EXPECT_GT(invalidBefore, total / 20);  // the property is not vacuous
  EXPECT_EQ(invalidAfter, 0);
}

TEST_F(NormalFixesTest, FlipRemovesBlackBsdfsAtGrazingViews) {
  // Grazing views (80°–89.9°) of normals tilted up to 60°: the statistic is the fraction of
  // shading points whose BSDF returns nothing at all (a black pixel).
  const std::vector<View> views = randomViews(3000, 89.9f, 80.0f, 60.0f, 77);
  auto blackFraction = [&](const Options& options) {
    int black = 0;
    for (const View& v : views) {
      const Bsdf* b = shade(*white_, v.n, v.wo, v.p, options);
      if (!(estimateAlbedo(*b, v.wo, 64, 3).mean.x > 0)) ++black;
      scene_.resetArena();
    }
    return double(black) / views.size();
  };
  Options flip = Options::none();
  flip.flipInvalid = true;
  Options microfacet;
  microfacet.model = Model::Microfacet;
  const double before = blackFraction(Options::none());
  const double after = blackFraction(flip);
  const double defaults = blackFraction(Options());
  const double mf = blackFraction(microfacet);
  std::printf(
      "black BSDFs at grazing views: none %.4f, flip_invalid %.4f, defaults %.4f, "
      "microfacet %.4f\n",
      before, after, defaults, mf);
  EXPECT_GT(before, 0.2);
  EXPECT_EQ(after, 0.0);
  EXPECT_EQ(defaults, 0.0);
  EXPECT_EQ(mf, 0.0);
}

// ---------------------------------------------------------------------------------------
TEST_F(NormalFixesTest, TerminatorTakesTheResponseToZeroAtTheHorizon) {
  // Normal tilted 30° toward a light that sinks to the horizon of n.
  const vec3 n(0, 0, 1), wo = glm::normalize(vec3(-0.3f, 0.1f, 1.0f));
  const vec3 p = directionFromAngles(30.0f, 0.0f);
  for (Terminator t : {Terminator::None, Terminator::Chiang, Terminator::Conty}) {
    Options o = Options::none();
    o.terminator = t;
    o.leakGuard = true;
    const Bsdf* b = shade(*white_, n, wo, p, o);
    std::vector<double> response;
    for (float elevation : {20.0f, 10.0f, 5.0f, 2.0f, 1.0f, 0.5f, 0.1f, 0.01f}) {
      const vec3 wi = directionFromAngles(90.0f - elevation, 0.0f);
      response.push_back(b->eval(wo, wi).x);
    }
    const double justAbove = response.back();
    const double justBelow = b->eval(wo, directionFromAngles(90.01f, 0.0f)).x;
    std::printf("terminator %s: response at 20°, 1°, 0.01° elevation: %.4f %.4f %.6f\n",
                terminatorName(t), response[0], response[4], justAbove);
    if (t == Terminator::None) {
      // The classic step: sin(30°)/π just above the horizon, nothing below.
      EXPECT_NEAR(justAbove, 0.5 / M_PI, 1e-3);
      EXPECT_EQ(justBelow, 0.0);
    } else {
      EXPECT_LT(justAbove, 1e-3);  // continuous: it reaches 0 at the horizon
      for (size_t i = 1; i < response.size(); ++i) EXPECT_LE(response[i], response[i - 1] + 1e-7);
      // ...and roughly linearly: G ∝ elevation near the horizon.
      EXPECT_LT(response[6], 0.3 * response[4]);
    }
  }
  // Chiang leaves a normal tilted away from the light alone; Conty attenuates it at grazing
  // light all the same.
  const vec3 away = directionFromAngles(30.0f, 180.0f);
  const vec3 high = directionFromAngles(45.0f, 0.0f), low = directionFromAngles(75.0f, 0.0f);
  ASSERT_GT(glm::dot(away, high), 0.1f);  // the BSDF is not zero there
  EXPECT_FLOAT_EQ(normalfix::chiangShadowing(n, away, high), 1.0f);
  EXPECT_LT(normalfix::contyShadowing(n, away, low), 0.99f);
  // Neither changes an unperturbed normal, and neither ever exceeds 1.
  Pcg32 rng(9);
  for (int i = 0; i < 10000; ++i) {
    const vec3 ns = randomDirection(rng), l = randomDirection(rng);
    for (float g : {normalfix::chiangShadowing(n, ns, l), normalfix::contyShadowing(n, ns, l)})
      ASSERT_TRUE(g >= 0 && g <= 1.0f) << g;
    ASSERT_FLOAT_EQ(normalfix::contyShadowing(n, n, l), 1.0f);
    if (l.z > 0) ASSERT_FLOAT_EQ(normalfix::chiangShadowing(n, n, l), 1.0f);
  }
}

TEST_F(NormalFixesTest, TerminatorSoftensTheShadowEdgeOverASphere) {
  // The statistic of the bump-terminator scene: over a band of points around the geometric
  // terminator of a sphere lit from the side, the largest jump of the response between
  // neighbouring points. Without a term the response drops from its bumped value to 0 in one
  // step where wi crosses n's horizon.
  const vec3 light(1, 0, 0);
  for (Terminator t : {Terminator::None, Terminator::Chiang, Terminator::Conty}) {
    Options o = Options::none();
    o.terminator = t;
    o.leakGuard = true;
    double largestJump = 0, previous = -1;
    for (int i = 0; i <= 400; ++i) {
      // Around the sphere's equator from 80° to 100° away from the light.
      const float a = (80.0f + 20.0f * i / 400.0f) * kPi / 180.0f;
      const vec3 n(std::cos(a), std::sin(a), 0);
      // A fixed bump: the normal tilted 25° toward the light.
      const vec3 toLight = glm::normalize(light - n * glm::dot(light, n));
      const vec3 p = glm::normalize(n + std::tan(25.0f * kPi / 180.0f) * toLight);
      const Bsdf* b = shade(*white_, n, n, p, o);
      const double f = b->eval(n, light).x;
      if (previous >= 0) largestJump = std::max(largestJump, std::fabs(f - previous));
      previous = f;
      scene_.resetArena();
    }
    std::printf("terminator %s: largest step between neighbours across the terminator %.4f\n",
                terminatorName(t), largestJump);
    if (t == Terminator::None)
      EXPECT_GT(largestJump, 0.1);
    else
      EXPECT_LT(largestJump, 0.01);
  }
}

// ---------------------------------------------------------------------------------------
TEST_F(NormalFixesTest, ValidReflectionKeepsMirrorDirectionsAboveNg) {
  const Material& mirror = scene_.material(R"({"type": "conductor", "color": 1})");
  const std::vector<View> views = randomViews(4000, 89.5f, 40.0f, 60.0f, 12);
  int belowBefore = 0, belowAfter = 0, failedAfter = 0;
  for (const View& v : views) {
    Options off = Options::none();
    Options on = Options::none();
    on.validReflection = true;
    const Bsdf* b0 = shade(mirror, v.n, v.wo, v.p, off);
    const Bsdf* b1 = shade(mirror, v.n, v.wo, v.p, on);
    BsdfSample s0, s1;
    if (b0->sample(v.wo, vec3(0.5f), &s0) && glm::dot(s0.wi, v.n) <= 0) ++belowBefore;
    if (!b1->sample(v.wo, vec3(0.5f), &s1)) {
      ++failedAfter;
    } else {
      // At least min(0.9 wo·ng, 0.01) above the geometric surface (flat: ng = n).
      const float threshold = std::min(0.9f * glm::dot(v.wo, v.n), 0.01f);
      if (glm::dot(s1.wi, v.n) < threshold - 1e-4f) ++belowAfter;
    }
    scene_.resetArena();
  }
  std::printf(
      "valid_reflection: mirror reflections below ng in %d of %zu views before, %d "
      "after (%d failed)\n",
      belowBefore, views.size(), belowAfter, failedAfter);
  EXPECT_GT(belowBefore, int(views.size()) / 20);
  EXPECT_EQ(belowAfter, 0);
  EXPECT_EQ(failedAfter, 0);
  // A normal whose reflection is fine is left exactly as it is.
  const vec3 n(0, 0, 1), wo = glm::normalize(vec3(0.2f, 0, 1)), p = directionFromAngles(10, 90);
  EXPECT_EQ(normalfix::ensureValidReflection(n, wo, p), p);
}

TEST_F(NormalFixesTest, LeakGuardKeepsLightFromBelowOut) {
  // A normal tilted 60°: a third of its cosine lobe lies below the surface.
  const vec3 n(0, 0, 1), wo(0, 0, 1), p = directionFromAngles(60.0f, 0.0f);
  Options off = Options::none(), on = Options::none();
  on.leakGuard = true;
  for (const Options* o : {&off, &on}) {
    const Bsdf* b = shade(*white_, n, wo, p, *o);
    Pcg32 rng(8);
    int below = 0, samples = 0;
    for (int i = 0; i < 20000; ++i) {
      BsdfSample s;
      if (!b->sample(wo, rng.next3(), &s)) continue;
      ++samples;
      below += s.wi.z <= 0;
    }
    const float fromBelow = b->eval(wo, directionFromAngles(100.0f, 0.0f)).x;
    std::printf("leak_guard %d: %d of %d samples below the surface, eval from below %.4f\n",
                int(o == &on), below, samples, fromBelow);
    if (o == &off) {
      EXPECT_GT(below, samples / 10);
      EXPECT_GT(fromBelow, 0.1f);
    } else {
      EXPECT_EQ(below, 0);
      EXPECT_EQ(fromBelow, 0.0f);
      EXPECT_EQ(b->pdf(wo, directionFromAngles(100.0f, 0.0f)), 0.0f);
      const ChiSquareResult chi = chiSquareTest(*b, wo);
      EXPECT_TRUE(chi.passed) << chi.message;
    }
  }
}

TEST_F(NormalFixesTest, UnperturbedNormalReturnsTheWrappedBsdfItself) {
  const ShadingPoint sp = flatShadingPoint(vec3(0, 0, 1), vec3(0.3f, 0.1f, 1));
  const Bsdf* plain = scene_.bsdf(*white_, sp);
  const Bsdf* fixed =
      normalfix::shadePerturbed(*white_, sp, sp.n, sp.dpdu, Options(), scene_.arena());
  EXPECT_EQ(typeid(*plain), typeid(*fixed));  // no wrapper around a flat relief
  EXPECT_EQ(plain->shadingNormal(), fixed->shadingNormal());
}

// ---------------------------------------------------------------------------------------
TEST_F(NormalFixesTest, WhiteFurnaceWithEverySetting) {
  // Diffuse albedo 1: the directional albedo the integrator sees (mean sample weight) must not
  // exceed 1 + 1% with any setting, for tilts up to 70° and views up to 85°.
  const vec3 n(0, 0, 1);
  for (const Options& options : allSettings()) {
    const bool mf = options.model == Model::Microfacet;
    double highest = 0, lowest = 10;
    for (float tilt : {0.0f, 20.0f, 45.0f, 70.0f}) {
      for (float view : {0.0f, 40.0f, 70.0f, 85.0f}) {
        for (float azimuth : {0.0f, 90.0f, 180.0f}) {
          const vec3 p = directionFromAngles(tilt, 0.0f);
          const vec3 wo = directionFromAngles(view, azimuth);
          const Bsdf* b = shade(*white_, n, wo, p, options);
          const AlbedoEstimate a = estimateAlbedo(*b, wo, mf ? 40000 : 8000, 5);
          highest = std::max(highest, double(a.mean.x));
          lowest = std::min(lowest, double(a.mean.x));
          EXPECT_LE(a.mean.x - 3.0f * a.stdError.x, 1.01f)
              << describe(options) << " tilt " << tilt << " view " << view << " az " << azimuth;
          scene_.resetArena();
        }
      }
    }
    std::printf("furnace %-58s energy in [%.4f, %.4f]\n", describe(options).c_str(), lowest,
                highest);
  }
}

}  // namespace
}  // namespace relief::test
