// Tests for the `bump` wrapper (materials/bump.cpp): the bumped normal against the analytic
// normal of the displaced surface, convergence orders of the finite differences, the step
// rule, identities (constant height), normal variation on a curved surface, handedness and
// degenerate input.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "core/error.h"
#include "support/relief_helpers.h"

namespace relief::test {
namespace {

using nlohmann::json;

constexpr double kAmplitude = 0.02;  // scene units
constexpr double kWaves = 2.0;       // periods per unit of u and of v
constexpr float kLu = 2.0f, kLv = 1.5f;

json bumpSpec(const json& extra = json::object()) {
  json spec = {{"type", "bump"}, {"height", "sines"}, {"material", {{"type", "probe"}}}};
  spec.update(extra);
  return spec;
}

class BumpTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!loadTestPlugin("bump")) FAIL() << "bump.so not built in " RELIEF_TEST_PLUGIN_DIR;
    sines_ = static_cast<const FunctionHeight*>(
        context_.addHeight("sines", makeSineHeight(kAmplitude, kWaves)));
  }

  // The normal of P(u, v) = (lu u, lv v, 0) + h(u, v) ẑ: normalize(−h_u / lu, −h_v / lv, 1).
  static glm::dvec3 analyticPlaneNormal(const vec2& uv, float lu, float lv) {
    const double w = 2.0 * M_PI * kWaves;
    const double u = uv.x, v = uv.y;
    const double hu = kAmplitude * w * std::cos(w * u) * std::sin(w * v);
    const double hv = kAmplitude * w * std::sin(w * u) * std::cos(w * v);
    return glm::normalize(glm::dvec3(-hu / lu, -hv / lv, 1.0));
  }

  // Mean and max angular error (degrees) of `material` against the analytic plane normal
  // over a 23 × 19 grid of points.
  std::pair<double, double> planeError(const Material& material, float lu = kLu, float lv = kLv,
                                       float footprint = 0.0f) {
    double sum = 0, worst = 0;
    int count = 0;
    for (int i = 0; i < 23; ++i) {
      for (int j = 0; j < 19; ++j) {
        const vec2 uv((i + 0.37f) / 23.0f, (j + 0.61f) / 19.0f);
        const vec3 n = shadedNormal(material, planePoint(uv, lu, lv, footprint));
        const double e = angleDegrees(glm::dvec3(n), analyticPlaneNormal(uv, lu, lv));
        sum += e;
        worst = std::max(worst, e);
        ++count;
      }
    }
    return {sum / count, worst};
  }

  TestContext context_;
  const FunctionHeight* sines_ = nullptr;
};

// Least-squares slope of log(error) against log(step).
double logLogSlope(const std::vector<double>& steps, const std::vector<double>& errors) {
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  const double n = double(steps.size());
  for (size_t i = 0; i < steps.size(); ++i) {
    const double x = std::log(steps[i]), y = std::log(errors[i]);
    sx += x;
    sy += y;
    sxx += x * x;
    sxy += x * y;
  }
  return (n * sxy - sx * sy) / (n * sxx - sx * sx);
}

TEST_F(BumpTest, MatchesAnalyticNormalOfDisplacedPlane) {
  // With the exact gradient only float round-off separates the two.
  const auto exact = planeError(*context_.create(bumpSpec({{"use_gradient", true}})));
  EXPECT_LT(exact.second, 1e-3) << "mean " << exact.first;

  // A typical pixel footprint: the plane seen 1024 pixels across (du/dx = 1/1024, so the
  // default step is Δu = Δv = 1/2048).
  const float footprint = 1.0f / 1024.0f;
  const auto central = planeError(*context_.create(bumpSpec()), kLu, kLv, footprint);
  const auto forward =
      planeError(*context_.create(bumpSpec({{"difference", "forward"}})), kLu, kLv, footprint);
  std::printf("default step (footprint 1/1024): central max %.2e deg, forward max %.2e deg\n",
              central.second, forward.second);
  // Expected: central ≈ Δ²/6 · h_uuu / |P_v| ≈ 6e-5° at most; forward ≈ Δ/2 · h_uu / |P_v|
  // ≈ 0.03° at most (h_uu ≤ A(2πk)² = 3.2, Δ = 1/2048, |P_v| = 1.5).
  EXPECT_LT(central.second, 0.002);
  EXPECT_LT(forward.second, 0.05);
  // The bumps are really there: the unperturbed normal is degrees away.
  const auto unbumped = planeError(*context_.create({{"type", "probe"}}));
  EXPECT_GT(unbumped.second, 3.0);
}

TEST_F(BumpTest, FiniteDifferenceConvergenceOrders) {
  std::vector<double> steps, forwardErrors, centralErrors;
  std::printf("%12s %22s %22s\n", "step (UV)", "forward mean err (deg)", "central mean err (deg)");
  // 0.04 .. 0.0025: above that the Taylor expansion breaks down (2πkΔ ~ 1), below it the
  // rounding of u ± Δu to float starts to rival the central truncation error.
  for (int s = 0; s <= 8; ++s) {
    const double step = 0.04 * std::pow(0.5, s / 2.0);
    const Material& forward =
        *context_.create(bumpSpec({{"step", step}, {"difference", "forward"}}));
    const Material& central = *context_.create(bumpSpec({{"step", step}}));
    steps.push_back(step);
    forwardErrors.push_back(planeError(forward).first);
    centralErrors.push_back(planeError(central).first);
    std::printf("%12.6f %22.3e %22.3e\n", step, forwardErrors.back(), centralErrors.back());
  }
  const double forwardSlope = logLogSlope(steps, forwardErrors);
  const double centralSlope = logLogSlope(steps, centralErrors);
  std::printf("log-log slope: forward %.3f, central %.3f\n", forwardSlope, centralSlope);
  EXPECT_NEAR(forwardSlope, 1.0, 0.25);
  EXPECT_NEAR(centralSlope, 2.0, 0.3);
}

TEST_F(BumpTest, StepComesFromTheFootprint) {
  const Material& bump = *context_.create(bumpSpec());
  const vec2 uv(0.3f, 0.6f);

  auto lookups = [&](const ShadingPoint& sp) {
    sines_->evaluatedAt.clear();
    shadedNormal(bump, sp);
    return sines_->evaluatedAt;
  };
  // Central differences look up u ± Δu and v ± Δv (no centre on a flat mesh). uv ± Δ is
  // rounded to float: 1.2e-7 is two ulps of uv.
  constexpr float kUlps = 1.2e-7f;
  auto expectSteps = [&](const std::vector<vec2>& at, float du, float dv) {
    ASSERT_EQ(at.size(), 4u);
    EXPECT_NEAR(at[0].x - uv.x, du, kUlps);
    EXPECT_NEAR(uv.x - at[1].x, du, kUlps);
    EXPECT_NEAR(at[2].y - uv.y, dv, kUlps);
    EXPECT_NEAR(uv.y - at[3].y, dv, kUlps);
    EXPECT_EQ(at[0].y, uv.y);
    EXPECT_EQ(at[2].x, uv.x);
  };

  ShadingPoint sp = planePoint(uv, kLu, kLv);
  sp.hasDifferentials = true;
  sp.dudx = 0.004f;
  sp.dudy = -0.002f;
  sp.dvdx = 0.001f;
  sp.dvdy = 0.0f;
  expectSteps(lookups(sp), 0.003f, 0.0005f);  // Δ = ½(|∂/∂x| + |∂/∂y|)
  // The lookups are filtered over the hit's footprint.
  EXPECT_EQ(sines_->lastDuvdx, sp.duvdx());
  EXPECT_EQ(sines_->lastDuvdy, sp.duvdy());

  // No differentials: the field's feature size.
  expectSteps(lookups(planePoint(uv, kLu, kLv)), sines_->featureSize(), sines_->featureSize());
  // Non-finite differentials: feature size, and point lookups (no NaN footprint handed on).
  sp.dudx = NAN;
  sp.dvdy = INFINITY;
  expectSteps(lookups(sp), sines_->featureSize(), sines_->featureSize());
  EXPECT_EQ(sines_->lastDuvdx, vec2(0));
  EXPECT_EQ(sines_->lastDuvdy, vec2(0));
  // Tiny footprints are clamped to the round-off limit.
  ShadingPoint tiny = planePoint(uv, kLu, kLv, 1e-9f);
  expectSteps(lookups(tiny), 1e-5f, 1e-5f);
  // An explicit step wins.
  const Material& fixed = *context_.create(bumpSpec({{"step", 0.01}}));
  sines_->evaluatedAt.clear();
  shadedNormal(fixed, sp);
  expectSteps(sines_->evaluatedAt, 0.01f, 0.01f);

  // Forward differences: centre, u + Δu, v + Δv.
  const Material& forward = *context_.create(bumpSpec({{"difference", "forward"}}));
  sines_->evaluatedAt.clear();
  shadedNormal(forward, planePoint(uv, kLu, kLv, 0.002f));
  const auto& at = sines_->evaluatedAt;
  ASSERT_EQ(at.size(), 3u);
  EXPECT_EQ(at[0], uv);
  EXPECT_NEAR(at[1].x - uv.x, 0.001f, kUlps);
  EXPECT_NEAR(at[2].y - uv.y, 0.001f, kUlps);
}

// "derivatives": "filtered" takes h and its gradient from one lookup when the field can
// differentiate its filtered lookup (image fields), and finite differences otherwise.
TEST_F(BumpTest, FilteredDerivativesUseOneLookupOrFallBack) {
  const Material& filtered = *context_.create(bumpSpec({{"derivatives", "filtered"}}));
  const Material& finite = *context_.create(bumpSpec());
  const ShadingPoint sp = planePoint(vec2(0.31f, 0.72f), kLu, kLv, 0.002f);

  // This field cannot: the same lookups and the same normal as finite differences.
  sines_->evaluatedAt.clear();
  const vec3 fallback = shadedNormal(filtered, sp);
  const size_t fallbackLookups = sines_->evaluatedAt.size();
  sines_->evaluatedAt.clear();
  EXPECT_EQ(fallback, shadedNormal(finite, sp));
  EXPECT_EQ(fallbackLookups, sines_->evaluatedAt.size());
  EXPECT_GE(fallbackLookups, 4u);

  // This one can: one lookup, at the hit, with its footprint, and the exact normal.
  sines_->filteredLookup = true;
  sines_->evaluatedAt.clear();
  const vec3 n = shadedNormal(filtered, sp);
  ASSERT_EQ(sines_->evaluatedAt.size(), 1u);
  EXPECT_EQ(sines_->evaluatedAt[0], sp.uv);
  EXPECT_NE(sines_->lastDuvdx, vec2(0.0f));
  EXPECT_LT(angleDegrees(glm::dvec3(n), analyticPlaneNormal(sp.uv, kLu, kLv)), 0.01);
  const auto [mean, worst] = planeError(filtered);
  EXPECT_LT(worst, 0.01);
  sines_->filteredLookup = false;
}

TEST_F(BumpTest, ConstantHeightLeavesTheNormalAlone) {
  context_.addHeight("flat", std::make_unique<FunctionHeight>([](double, double) { return 0.37; },
                                                              nullptr, 0.01f, "flat"));
  const Material& bump = *context_.create(bumpSpec({{"height", "flat"}}));
  const Material& forward =
      *context_.create(bumpSpec({{"height", "flat"}, {"difference", "forward"}}));
  for (float u : {0.1f, 0.5f, 0.93f}) {
    const ShadingPoint sp = planePoint(vec2(u, 1.0f - u), kLu, -kLv, 0.001f);
    EXPECT_EQ(shadedNormal(bump, sp), sp.n);  // bit-exact on an axis-aligned plane
    EXPECT_EQ(shadedNormal(forward, sp), sp.n);
  }

  // A generic orientation, with a smooth normal that differs from the geometric one
  // (dP/du × dP/dv ∥ ng ≠ n): the bumped normal is still sp.n, not ng.
  ShadingPoint sp = planePoint(vec2(0.4f, 0.2f), kLu, kLv, 0.001f);
  sp.ng = glm::normalize(vec3(0.2f, -0.3f, 0.9f));
  sp.n = glm::normalize(vec3(0.25f, -0.2f, 0.95f));
  const Frame geometric = Frame::fromNormal(sp.ng);
  sp.dpdu = geometric.toWorld(vec3(1.3f, 0.4f, 0.0f));
  sp.dpdv = geometric.toWorld(vec3(-0.2f, 0.9f, 0.0f));
  sp.frame = Frame::fromNormalTangent(sp.n, sp.dpdu);
  const vec3 n = shadedNormal(bump, sp);
  EXPECT_LT(glm::length(n - sp.n), 1e-7f);

  // Displacing a curved surface by a constant gives its offset surface, whose normals are
  // parallel to the original ones: the normal-variation terms must respect that.
  ShadingPoint cyl = planePoint(vec2(0.3f, 0.5f), kLu, kLv, 0.001f);
  const float theta = 2.0f * kPi * 0.3f;
  cyl.n = cyl.ng = vec3(std::cos(theta), std::sin(theta), 0.0f);
  cyl.dpdu = 2.0f * kPi * vec3(-std::sin(theta), std::cos(theta), 0.0f);
  cyl.dpdv = vec3(0, 0, 1.5f);
  cyl.dndu = 2.0f * kPi * vec3(-std::sin(theta), std::cos(theta), 0.0f);
  cyl.frame = Frame::fromNormalTangent(cyl.n, cyl.dpdu);
  EXPECT_LT(angleDegrees(shadedNormal(bump, cyl), cyl.n), 1e-5);
}

TEST_F(BumpTest, NormalVariationOnACylinder) {
  // P(u, v) = (R cos θ, R sin θ, L v), θ = 2πu, displaced along N = (cos θ, sin θ, 0) by
  // h = C + A sin(2πku) sin(2πkv). Exactly: P'_u = 2π(R + h)(−sin θ, cos θ, 0) + h_u N,
  // P'_v = (0, 0, L) + h_v N. The slides' N_u = 0 drops the (R + h)/R stretch of P'_u.
  const double R = 1.0, L = 1.5, C = 0.3, A = 0.05, k = 3.0, w = 2.0 * M_PI * k;
  context_.addHeight(
      "cylinder", std::make_unique<FunctionHeight>(
                      [=](double u, double v) { return C + A * std::sin(w * u) * std::sin(w * v); },
                      [=](double u, double v) {
                        return glm::dvec2(A * w * std::cos(w * u) * std::sin(w * v),
                                          A * w * std::sin(w * u) * std::cos(w * v));
                      },
                      0.01f, "cylinder"));
  const Material& full =
      *context_.create(bumpSpec({{"height", "cylinder"}, {"use_gradient", true}}));
  const Material& fullFd = *context_.create(bumpSpec({{"height", "cylinder"}}));
  const Material& slides = *context_.create(
      bumpSpec({{"height", "cylinder"}, {"use_gradient", true}, {"normal_variation", false}}));

  double worstFull = 0, worstFd = 0, worstSlides = 0;
  for (int i = 0; i < 16; ++i) {
    for (int j = 0; j < 9; ++j) {
      const double u = (i + 0.3) / 16.0, v = (j + 0.45) / 9.0, theta = 2.0 * M_PI * u;
      const glm::dvec3 N(std::cos(theta), std::sin(theta), 0.0);
      const glm::dvec3 T(-std::sin(theta), std::cos(theta), 0.0);
      const double h = C + A * std::sin(w * u) * std::sin(w * v);
      const double hu = A * w * std::cos(w * u) * std::sin(w * v);
      const double hv = A * w * std::sin(w * u) * std::cos(w * v);
      const glm::dvec3 exact = glm::normalize(
          glm::cross(2.0 * M_PI * (R + h) * T + hu * N, glm::dvec3(0, 0, L) + hv * N));

      ShadingPoint sp = planePoint(vec2(float(u), float(v)), 1.0f, 1.0f, 0.0005f);
      sp.p = vec3(R * N.x, R * N.y, L * v);
      sp.n = sp.ng = vec3(N);
      sp.dpdu = vec3(2.0 * M_PI * R * T);
      sp.dpdv = vec3(0, 0, L);
      sp.dndu = vec3(2.0 * M_PI * T);
      sp.wo = vec3(N);
      sp.frame = Frame::fromNormalTangent(sp.n, sp.dpdu);
      worstFull = std::max(worstFull, angleDegrees(glm::dvec3(shadedNormal(full, sp)), exact));
      worstFd = std::max(worstFd, angleDegrees(glm::dvec3(shadedNormal(fullFd, sp)), exact));
      worstSlides =
          std::max(worstSlides, angleDegrees(glm::dvec3(shadedNormal(slides, sp)), exact));
    }
  }
  std::printf("cylinder: max error full %.2e deg, full+FD %.2e deg, N_u = 0 %.3f deg\n", worstFull,
              worstFd, worstSlides);
  EXPECT_LT(worstFull, 1e-3);
  EXPECT_LT(worstFd, 0.01);
  EXPECT_GT(worstSlides, 0.5);  // the simplification is visibly wrong here
}

TEST_F(BumpTest, MirroredParametrisationKeepsTheSide) {
  // P = (−lu u, lv v, 0) + h ẑ: the exact normal is normalize(h_u / lu, −h_v / lv, 1), on the
  // same side as sp.n although dP/du × dP/dv points down.
  const Material& bump = *context_.create(bumpSpec({{"use_gradient", true}}));
  double worst = 0;
  for (int i = 0; i < 10; ++i) {
    const vec2 uv((i + 0.2f) / 10.0f, (i * 3 % 10 + 0.7f) / 10.0f);
    const vec3 n = shadedNormal(bump, planePoint(uv, -kLu, kLv));
    glm::dvec3 exact = analyticPlaneNormal(uv, kLu, kLv);
    exact.x = -exact.x;
    worst = std::max(worst, angleDegrees(glm::dvec3(n), exact));
    EXPECT_GT(n.z, 0.0f);
  }
  EXPECT_LT(worst, 1e-3);
}

TEST_F(BumpTest, FrameFollowsTheBumpedTangent) {
  const Material& bump = *context_.create(bumpSpec({{"use_gradient", true}}));
  Arena arena;
  const vec2 uv(0.15f, 0.4f);
  const ShadingPoint sp = planePoint(uv, kLu, kLv, 0.001f);
  const ProbeBsdf* probe = probeAt(bump, sp, arena);
  ASSERT_NE(probe, nullptr);
  const Frame& f = probe->seen.frame;
  EXPECT_EQ(f.n, probe->seen.n);
  EXPECT_NEAR(glm::dot(f.s, f.n), 0.0f, 1e-6f);
  EXPECT_NEAR(glm::dot(f.t, f.n), 0.0f, 1e-6f);
  EXPECT_NEAR(glm::dot(glm::cross(f.s, f.t), f.n), 1.0f, 1e-6f);
  // P'_u = (lu, 0, h_u) points along frame.s.
  const double w = 2.0 * M_PI * kWaves;
  const double hu = kAmplitude * w * std::cos(w * uv.x) * std::sin(w * uv.y);
  EXPECT_LT(angleDegrees(glm::dvec3(f.s), glm::dvec3(kLu, 0.0, hu)), 1e-3);
  EXPECT_GT(angleDegrees(f.s, sp.frame.s), 0.5);  // it did turn
  // The rest of the hit is handed down unchanged.
  EXPECT_EQ(probe->seen.uv, sp.uv);
  EXPECT_EQ(probe->seen.dpdu, sp.dpdu);
  EXPECT_EQ(probe->seen.ng, sp.ng);
  EXPECT_EQ(probe->seen.wo, sp.wo);
}

TEST_F(BumpTest, BelowHorizonNormalIsKeptNotHidden) {
  // A steep slope seen at a grazing angle: wo is above sp.n but below the bumped normal.
  // With the fixes off the documented behaviour is to keep N' (the classic artefact), finite
  // (tests/materials/plugin_fixes_test.cpp: the defaults flip it).
  context_.addHeight(
      "ramp", std::make_unique<FunctionHeight>([](double u, double) { return 0.8 * u; },
                                               [](double, double) { return glm::dvec2(0.8, 0.0); },
                                               0.01f, "ramp"));
  const Material& bump = *context_.create(bumpSpec({{"height", "ramp"},
                                                    {"flip_invalid", false},
                                                    {"valid_reflection", false},
                                                    {"leak_guard", false}}));
  ShadingPoint sp = planePoint(vec2(0.5f), 1.0f, 1.0f, 0.001f);
  sp.wo = glm::normalize(vec3(1.0f, 0.0f, 0.2f));
  const vec3 n = shadedNormal(bump, sp);
  ASSERT_TRUE(isFinite(n));
  EXPECT_GT(glm::dot(sp.n, sp.wo), 0.0f);
  EXPECT_LT(glm::dot(n, sp.wo), 0.0f);
  EXPECT_LT(angleDegrees(glm::dvec3(n), glm::normalize(glm::dvec3(-0.8, 0.0, 1.0))), 1e-3);
}

TEST_F(BumpTest, DegenerateInputGivesFiniteNormals) {
  const Material& bump = *context_.create(bumpSpec());
  const vec2 uv(0.3f, 0.7f);

  // dP/du = 0: cannot be bumped; unperturbed, with a warning naming the object.
  ShadingPoint sp = planePoint(uv, kLu, kLv, 0.001f);
  sp.dpdu = vec3(0);
  sp.objectId = 41;
  ::testing::internal::CaptureStderr();
  EXPECT_EQ(shadedNormal(bump, sp), sp.n);
  EXPECT_EQ(shadedNormal(bump, sp), sp.n);
  std::string warning = ::testing::internal::GetCapturedStderr();
  EXPECT_NE(warning.find("object 41"), std::string::npos) << warning;
  EXPECT_EQ(warning.find("object 41", warning.find("object 41") + 1), std::string::npos)
      << "warned twice: " << warning;

  // dP/du parallel to dP/dv, or NaN.
  sp.dpdu = sp.dpdv * 2.0f;
  EXPECT_EQ(shadedNormal(bump, sp), sp.n);
  sp.dpdu = vec3(NAN, 0, 0);
  EXPECT_EQ(shadedNormal(bump, sp), sp.n);

  // NaN differentials: a finite, bumped normal.
  sp = planePoint(uv, kLu, kLv, 0.001f);
  sp.dudx = sp.dvdy = NAN;
  vec3 n = shadedNormal(bump, sp);
  EXPECT_TRUE(isFinite(n));
  EXPECT_GT(angleDegrees(n, sp.n), 0.1);

  // A height field that returns NaN: sp.n.
  context_.addHeight("nan", std::make_unique<FunctionHeight>([](double, double) { return NAN; },
                                                             nullptr, 0.01f, "nan"));
  EXPECT_EQ(shadedNormal(*context_.create(bumpSpec({{"height", "nan"}})),
                         planePoint(uv, kLu, kLv, 0.001f)),
            vec3(0, 0, 1));

  // No UVs: passed through unperturbed, warned once naming the object.
  sp = planePoint(uv, kLu, kLv, 0.001f);
  sp.hasUV = false;
  sp.objectId = 42;
  ::testing::internal::CaptureStderr();
  Arena arena;
  const ProbeBsdf* probe = probeAt(bump, sp, arena);
  ASSERT_NE(probe, nullptr);
  EXPECT_EQ(probe->seen.n, sp.n);
  EXPECT_EQ(probe->seen.frame.s, sp.frame.s);
  warning = ::testing::internal::GetCapturedStderr();
  EXPECT_NE(warning.find("object 42"), std::string::npos) << warning;
  EXPECT_NE(warning.find("UV"), std::string::npos) << warning;
}

TEST_F(BumpTest, ForwardsEmission) {
  const Material& bump =
      *context_.create(bumpSpec({{"material", {{"type", "probe"}, {"emission", {1, 2, 3}}}}}));
  EXPECT_TRUE(bump.isEmissive());
  EXPECT_EQ(bump.emission(planePoint(vec2(0.5f))), Color(1, 2, 3));
  EXPECT_EQ(bump.averageEmission(), Color(1, 2, 3));
  EXPECT_FALSE(context_.create(bumpSpec())->isEmissive());
}

TEST_F(BumpTest, RejectsBadParameters) {
  EXPECT_THROW(context_.create({{"type", "bump"}, {"material", {{"type", "probe"}}}}), InputError);
  EXPECT_THROW(context_.create({{"type", "bump"}, {"height", "sines"}}), InputError);
  EXPECT_THROW(context_.create(bumpSpec({{"difference", "backward"}})), InputError);
  EXPECT_THROW(context_.create(bumpSpec({{"derivatives", "analytic"}})), InputError);
  EXPECT_THROW(context_.create(bumpSpec({{"step", 0.0}})), InputError);
  EXPECT_THROW(context_.create(bumpSpec({{"step", -0.01}})), InputError);
  EXPECT_THROW(context_.create(bumpSpec({{"normal_variation", "yes"}})), InputError);
  try {
    context_.create({{"type", "bump"}, {"height", "sines"}});
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("material"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace relief::test
