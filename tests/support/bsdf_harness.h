// Reusable statistical checks for relief::Bsdf implementations: chi-square goodness of fit
// of sample() against pdf(), numerical integrals of pdf() and eval(), Monte Carlo albedo,
// sample-weight consistency and reciprocity, plus the plumbing to get a BSDF out of a
// material plugin from a JSON literal. The material tests use it for the base plugins; the
// relief wrappers (bump, normalmap) reuse it by wrapping a base material.
//
// Everything is deterministic (explicit seeds), so a failure reproduces exactly.
#pragma once
#include <relief/plugin.h>

#include <cstdint>
#include <deque>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "scene/resources.h"

namespace relief::test {

// ---------------------------------------------------------------------------------------
// Deterministic random numbers (PCG32, O'Neill 2014): tiny, fast, well distributed, and the
// same stream on every platform.
class Pcg32 {
 public:
  explicit Pcg32(uint64_t seed = 1, uint64_t stream = 0x853c49e6748fea9bULL);
  uint32_t nextUint();
  float nextFloat();  // uniform in [0, 1), 24 bits
  vec2 next2() { return {nextFloat(), nextFloat()}; }
  vec3 next3() { return {nextFloat(), nextFloat(), nextFloat()}; }

 private:
  uint64_t state_ = 0, inc_ = 0;
};

// ---------------------------------------------------------------------------------------
// Geometry helpers.

// A hit on a flat surface with geometric and shading normal `normal` (normalised here),
// viewed from `wo` (normalised), with UV `uv`, dpdu along `tangent` projected into the
// plane (any non-parallel vector will do), dpdv completing the right-handed frame, no ray
// differentials, and frontFace = dot(wo, normal) > 0.
ShadingPoint flatShadingPoint(const vec3& normal, const vec3& wo, const vec2& uv = vec2(0.5f),
                              const vec3& tangent = vec3(1, 0, 0));

// Unit direction at polar angle θ from frame.n and azimuth φ from frame.s, in degrees.
vec3 directionFromAngles(float thetaDegrees, float phiDegrees, const Frame& frame = Frame());

// ---------------------------------------------------------------------------------------
// Plugins and materials from JSON literals.

// Loads `<name>.so` from the build tree's plugin folder (RELIEF_TEST_PLUGIN_DIR) into
// relief::PluginRegistry, so that scenes asking for `name` get the plugin just built.
// Throws InputError when the file is missing or is not a plugin.
const PluginInfo& loadBuiltPlugin(const std::string& name);

// Owns what a test's materials refer to (relief::SceneResources, textures resolved from
// RELIEF_SOURCE_DIR unless told otherwise) and the Arena their BSDFs live in. Every plugin
// named by a "type" anywhere in a material's JSON is loaded with loadBuiltPlugin first, and
// RELIEF_PLUGIN_PATH is pointed at the same folder, so nested materials resolve too.
class TestScene {
 public:
  explicit TestScene(std::string baseDir = RELIEF_SOURCE_DIR);
  ~TestScene();

  // Creates a material from JSON text such as R"({"type": "diffuse", "color": 0.8})".
  // Throws InputError (bad JSON, unknown plugin, bad parameters).
  const Material& material(const std::string& jsonText);
  const Material& material(const char* jsonText) { return material(std::string(jsonText)); }
  const Material& material(const nlohmann::json& spec);

  // The material's BSDF at `sp`, allocated in this scene's arena (valid until the
  // TestScene dies or resetArena()). Null for non-scattering materials.
  const Bsdf* bsdf(const Material& material, const ShadingPoint& sp);
  // Convenience: material from JSON, evaluated on a flat surface with normal +z seen from
  // `wo`; fails the calling test (via exception) when the material does not scatter.
  const Bsdf& flatBsdf(const std::string& jsonText, const vec3& wo = vec3(0, 0, 1));

  void resetArena() { arena_.reset(); }
  SceneResources& resources() { return *resources_; }
  Arena& arena() { return arena_; }

 private:
  std::unique_ptr<SceneResources> resources_;
  std::deque<nlohmann::json> specs_;  // kept alive for the materials' lifetime
  Arena arena_;
};

std::unique_ptr<TestScene> makeTestScene(const std::string& baseDir = RELIEF_SOURCE_DIR);

// ---------------------------------------------------------------------------------------
// Chi-square goodness of fit (as in Mitsuba's and pbrt's BSDF tests). The sphere around
// the BSDF's shading normal is cut into cos θ × φ bins; sample() fills a histogram, the
// expected counts come from integrating pdf() over each bin (nested adaptive Simpson),
// bins expecting fewer than `minExpected` samples are pooled, and Pearson's statistic is
// compared with the chi-square distribution. Dirac samples (lobe & kSpecular) and failed
// samples stay out of the histogram: pdf() must integrate to the fraction of continuous
// samples, which the test checks implicitly.
struct ChiSquareOptions {
  int cosThetaBins = 20;  // over cos θ in [-1, 1]: 10 per hemisphere
  int phiBins = 20;
  int samples = 200000;
  double significance = 0.01;
  int testCount = 1;       // Šidák correction: per-test level 1 − (1 − significance)^(1/n)
  double minExpected = 5;  // pooling threshold
  double integrationTolerance = 1e-6;  // absolute, per bin, in units of probability
  uint64_t seed = 7;
};

struct ChiSquareResult {
  bool passed = false;
  double statistic = 0;
  int degreesOfFreedom = 0;
  double pValue = 0;
  double threshold = 0;  // corrected significance the p-value was compared against
  int continuousSamples = 0, deltaSamples = 0, failedSamples = 0;
  int badSamples = 0;      // non-finite weight/direction or non-positive pdf
  double pdfIntegral = 0;  // ∫ pdf over the sphere (sum of the bins)
  std::string message;     // one line for the gtest failure message
};

ChiSquareResult chiSquareTest(const Bsdf& bsdf, const vec3& woWorld,
                              const ChiSquareOptions& options = {});

// Pearson's test of a histogram against expected counts (the part of chiSquareTest that
// does not know where the samples came from, for other samplers: lights, say). Bins that
// expect fewer than `minExpected` are pooled; counts in bins that expect nothing fail it.
struct PearsonTest {
  double statistic = 0;
  int degreesOfFreedom = 0;
  double pValue = 0;
  double threshold = 0;      // the Šidák-corrected level the p-value must exceed
  int zeroExpectedHits = 0;  // samples in bins whose expected count is 0
  bool passed = false;
};
PearsonTest pearsonChiSquare(const std::vector<double>& observed,
                             const std::vector<double>& expected, double minExpected,
                             double significance, int testCount = 1);

// Regularised upper incomplete gamma Q(a, x); the chi-square tail is Q(dof / 2, χ² / 2).
double incompleteGammaQ(double a, double x);

// ---------------------------------------------------------------------------------------
// Integrals and estimates.

// ∫ pdf(wo, wi) dωi over the whole sphere (adaptive quadrature on the chi-square bins).
double pdfIntegral(const Bsdf& bsdf, const vec3& woWorld, double tolerance = 1e-6);
// ∫ eval(wo, wi) dωi = directional albedo computed from eval() alone, independent of
// sample(); Dirac lobes contribute nothing.
Color evalIntegral(const Bsdf& bsdf, const vec3& woWorld, double tolerance = 1e-6);

struct AlbedoEstimate {
  Color mean{0};
  Color stdError{0};       // standard error of the mean, per channel
  double successRate = 0;  // fraction of sample() calls that returned true
};
// E[weight] over `samples` calls to sample() (failures count as zero): the directional
// albedo as the integrator sees it. undoRadianceScaling multiplies each weight by
// sample.eta², turning radiance throughput into energy throughput for transmission.
AlbedoEstimate estimateAlbedo(const Bsdf& bsdf, const vec3& woWorld, int samples,
                              uint64_t seed = 11, bool undoRadianceScaling = false);

struct SampleConsistency {
  int checked = 0;        // continuous samples compared
  int deltaSamples = 0;   // Dirac samples (not comparable, skipped)
  int failedSamples = 0;  // sample() returned false
  double maxWeightError =
      0;  // max over samples and channels of |w − eval/pdf| / max(eval/pdf, 1e-3)
  double maxPdfError = 0;  // max of |sample.pdf − pdf()| / pdf()
  vec3 worstWi{0};
};
// For continuous samples, checks weight == eval(wo, wi) / pdf(wo, wi) and sample.pdf ==
// pdf(wo, wi).
SampleConsistency checkSampleConsistency(const Bsdf& bsdf, const vec3& woWorld, int samples,
                                         uint64_t seed = 13);

// Relative violation of reciprocity for one pair of directions:
// |eval(a, b) / |cos b| − eval(b, a) / |cos a|| / max(both, floor), maximised over channels
// (cosines against the BSDF's shading normal). 0 when both values are below `floor`.
double reciprocityError(const Bsdf& bsdf, const vec3& a, const vec3& b, double floor = 1e-4);
// The largest reciprocityError over `pairs` pairs of directions drawn from Pcg32(seed), each up
// to 89° from the normal at any azimuth.
double worstReciprocityError(const Bsdf& bsdf, uint64_t seed, int pairs);

}  // namespace relief::test
