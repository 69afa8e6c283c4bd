// Implementation of the BSDF test harness (see bsdf_harness.h).
#include "support/bsdf_harness.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <mutex>
#include <set>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "core/error.h"
#include "plugins/registry.h"

namespace relief::test {

// ---------------------------------------------------------------------------------------
// PCG32 (XSH-RR variant).

Pcg32::Pcg32(uint64_t seed, uint64_t stream) {
  inc_ = (stream << 1u) | 1u;
  nextUint();
  state_ += seed;
  nextUint();
}

uint32_t Pcg32::nextUint() {
  const uint64_t old = state_;
  state_ = old * 6364136223846793005ULL + inc_;
  const uint32_t xorshifted = uint32_t(((old >> 18u) ^ old) >> 27u);
  const uint32_t rot = uint32_t(old >> 59u);
  return (xorshifted >> rot) | (xorshifted << ((~rot + 1u) & 31u));
}

float Pcg32::nextFloat() {
  return float(nextUint() >> 8) * (1.0f / 16777216.0f);
}

// ---------------------------------------------------------------------------------------
// Geometry.

ShadingPoint flatShadingPoint(const vec3& normal, const vec3& wo, const vec2& uv,
                              const vec3& tangent) {
  ShadingPoint sp;
  const vec3 n = glm::normalize(normal);
  sp.p = vec3(0);
  sp.wo = glm::normalize(wo);
  sp.ng = n;
  sp.n = n;
  sp.frame = Frame::fromNormalTangent(n, tangent);
  sp.dpdu = sp.frame.s;
  sp.dpdv = sp.frame.t;
  sp.uv = uv;
  sp.hasUV = true;
  sp.frontFace = glm::dot(sp.wo, n) > 0;
  return sp;
}

vec3 directionFromAngles(float thetaDegrees, float phiDegrees, const Frame& frame) {
  const float theta = thetaDegrees * kPi / 180.0f, phi = phiDegrees * kPi / 180.0f;
  const vec3 local(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi),
                   std::cos(theta));
  return glm::normalize(frame.toWorld(local));
}

// ---------------------------------------------------------------------------------------
// Plugins and materials.

namespace {

void pointPluginPathAtBuildTree() {
  static std::once_flag once;
  std::call_once(once, [] {
    std::string path = RELIEF_TEST_PLUGIN_DIR;
    if (const char* old = std::getenv("RELIEF_PLUGIN_PATH"); old && *old)
      path += std::string(":") + old;
    setenv("RELIEF_PLUGIN_PATH", path.c_str(), 1);
  });
}

void collectTypes(const nlohmann::json& j, std::set<std::string>* types) {
  if (j.is_object()) {
    auto it = j.find("type");
    if (it != j.end() && it->is_string()) types->insert(it->get<std::string>());
    for (const auto& item : j.items()) collectTypes(item.value(), types);
  } else if (j.is_array()) {
    for (const auto& item : j) collectTypes(item, types);
  }
}

}  // namespace

const PluginInfo& loadBuiltPlugin(const std::string& name) {
  const std::string path = std::string(RELIEF_TEST_PLUGIN_DIR) + "/" + name + ".so";
  std::error_code ec;
  if (!std::filesystem::exists(path, ec))
    throw InputError("test plugin '" + name + "' not built: no " + path);
  return PluginRegistry::instance().loadFile(path);
}

TestScene::TestScene(std::string baseDir)
    : resources_(std::make_unique<SceneResources>(std::move(baseDir))) {
  pointPluginPathAtBuildTree();
}

TestScene::~TestScene() = default;

const Material& TestScene::material(const std::string& jsonText) {
  nlohmann::json spec;
  try {
    spec = nlohmann::json::parse(jsonText);
  } catch (const nlohmann::json::exception& e) {
    throw InputError("test material JSON does not parse: " + std::string(e.what()) + ": " +
                     jsonText);
  }
  return material(spec);
}

const Material& TestScene::material(const nlohmann::json& spec) {
  std::set<std::string> types;
  collectTypes(spec, &types);
  for (const auto& type : types) {
    std::error_code ec;
    if (std::filesystem::exists(std::string(RELIEF_TEST_PLUGIN_DIR) + "/" + type + ".so", ec))
      loadBuiltPlugin(type);
  }
  specs_.push_back(spec);
  const Material* m = resources_->material(specs_.back(), "test material " + spec.dump());
  return *m;
}

const Bsdf* TestScene::bsdf(const Material& material, const ShadingPoint& sp) {
  return material.bsdf(sp, arena_);
}

const Bsdf& TestScene::flatBsdf(const std::string& jsonText, const vec3& wo) {
  const Material& m = material(jsonText);
  const Bsdf* b = bsdf(m, flatShadingPoint(vec3(0, 0, 1), wo));
  if (!b) throw std::runtime_error("material does not scatter: " + jsonText);
  return *b;
}

std::unique_ptr<TestScene> makeTestScene(const std::string& baseDir) {
  return std::make_unique<TestScene>(baseDir);
}

// ---------------------------------------------------------------------------------------
// Quadrature.

namespace {

// Adaptive Simpson on [a, b], started from `pieces` equal panels so that a narrow peak
// is seen by at least a few nodes before the error estimate is trusted. V is double or
// glm::dvec3 (all channels refined together, error = largest channel's).
inline double errorNorm(double v) {
  return std::abs(v);
}
inline double errorNorm(const glm::dvec3& v) {
  return std::max(std::max(std::abs(v.x), std::abs(v.y)), std::abs(v.z));
}

template <class V, class F>
V simpsonPanel(const F& f, double a, double b, const V& fa, const V& fm, const V& fb,
               const V& whole, double eps, int depth) {
  const double m = 0.5 * (a + b), lm = 0.5 * (a + m), rm = 0.5 * (m + b);
  const V flm = f(lm), frm = f(rm);
  const V left = (m - a) / 6 * (fa + 4.0 * flm + fm);
  const V right = (b - m) / 6 * (fm + 4.0 * frm + fb);
  const V delta = left + right - whole;
  if (depth <= 0 || errorNorm(delta) <= 15 * eps) return left + right + delta / 15.0;
  return simpsonPanel<V>(f, a, m, fa, flm, fm, left, eps / 2, depth - 1) +
         simpsonPanel<V>(f, m, b, fm, frm, fb, right, eps / 2, depth - 1);
}

template <class V, class F>
V adaptiveSimpson(const F& f, double a, double b, double eps, int pieces = 4, int maxDepth = 12) {
  const double h = (b - a) / pieces;
  V sum(0);
  for (int k = 0; k < pieces; ++k) {
    const double x0 = a + k * h, x1 = x0 + h, xm = 0.5 * (x0 + x1);
    const V f0 = f(x0), fm = f(xm), f1 = f(x1);
    sum += simpsonPanel<V>(f, x0, x1, f0, fm, f1, h / 6 * (f0 + 4.0 * fm + f1), eps / pieces,
                           maxDepth);
  }
  return sum;
}

// The binning of the sphere shared by the chi-square test and the integrals: cos θ and φ
// measured in a frame around the BSDF's shading normal. dω = d(cos θ) dφ.
struct SphereBins {
  int nCos, nPhi;
  Frame frame;

  SphereBins(int nCos_, int nPhi_, const vec3& normal)
      : nCos(nCos_), nPhi(nPhi_), frame(Frame::fromNormal(glm::normalize(normal))) {}

  int count() const { return nCos * nPhi; }
  int binOf(const vec3& world) const {
    const vec3 l = frame.toLocal(world);
    const double c = std::clamp(double(l.z), -1.0, 1.0);
    const double phi = std::atan2(double(l.y), double(l.x));  // (-π, π]
    const int i = std::clamp(int((c + 1) / 2 * nCos), 0, nCos - 1);
    const int j = std::clamp(int((phi + M_PI) / (2 * M_PI) * nPhi), 0, nPhi - 1);
    return i * nPhi + j;
  }
  vec3 direction(double c, double phi) const {
    const double s = std::sqrt(std::max(0.0, 1 - c * c));
    return frame.toWorld(vec3(float(s * std::cos(phi)), float(s * std::sin(phi)), float(c)));
  }
  // ∫∫ f(ω) dω over bin (i, j), nested adaptive Simpson (outer cos θ, inner φ).
  template <class V, class F>
  V integrate(int bin, const F& f, double eps) const {
    const int i = bin / nPhi, j = bin % nPhi;
    const double c0 = -1 + 2.0 * i / nCos, c1 = -1 + 2.0 * (i + 1) / nCos;
    const double p0 = -M_PI + 2 * M_PI * j / nPhi, p1 = -M_PI + 2 * M_PI * (j + 1) / nPhi;
    const double innerEps = eps / (c1 - c0);
    auto inner = [&](double c) {
      return adaptiveSimpson<V>([&](double phi) { return V(f(direction(c, phi))); }, p0, p1,
                                innerEps);
    };
    return adaptiveSimpson<V>(inner, c0, c1, eps);
  }
};

constexpr int kIntegralCosBins = 20, kIntegralPhiBins = 20;

template <class V, class F>
V integrateSphere(const vec3& normal, const F& f, double eps) {
  const SphereBins bins(kIntegralCosBins, kIntegralPhiBins, normal);
  V sum(0);
  for (int b = 0; b < bins.count(); ++b) sum += bins.integrate<V>(b, f, eps);
  return sum;
}

bool finite(const vec3& v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

// One sample() call: false, counted in r->failedSamples or r->deltaSamples, when it fails or
// is a Dirac sample.
template <class Result>
bool drawNonDeltaSample(const Bsdf& bsdf, const vec3& wo, Pcg32& rng, BsdfSample* s, Result* r) {
  if (!bsdf.sample(wo, rng.next3(), s)) {
    ++r->failedSamples;
    return false;
  }
  if (s->lobe & kSpecular) {
    ++r->deltaSamples;
    return false;
  }
  return true;
}

}  // namespace

// ---------------------------------------------------------------------------------------
// Incomplete gamma: series for x < a + 1, Lentz's continued fraction otherwise.

double incompleteGammaQ(double a, double x) {
  if (x <= 0) return 1.0;
  if (a <= 0) return 0.0;
  const double logPrefix = -x + a * std::log(x) - std::lgamma(a);
  if (x < a + 1) {
    double term = 1.0 / a, sum = term;
    for (int n = 1; n < 1000; ++n) {
      term *= x / (a + n);
      sum += term;
      if (std::abs(term) < std::abs(sum) * 1e-15) break;
    }
    return std::max(0.0, 1.0 - sum * std::exp(logPrefix));
  }
  constexpr double kTiny = 1e-300;
  double b = x + 1 - a, c = 1 / kTiny, d = 1 / b, h = d;
  for (int i = 1; i < 1000; ++i) {
    const double an = -i * (i - a);
    b += 2;
    d = an * d + b;
    if (std::abs(d) < kTiny) d = kTiny;
    c = b + an / c;
    if (std::abs(c) < kTiny) c = kTiny;
    d = 1 / d;
    const double delta = d * c;
    h *= delta;
    if (std::abs(delta - 1) < 1e-15) break;
  }
  return std::exp(logPrefix) * h;
}

// ---------------------------------------------------------------------------------------
// Chi-square.

PearsonTest pearsonChiSquare(const std::vector<double>& observed,
                             const std::vector<double>& expected, double minExpected,
                             double significance, int testCount) {
  PearsonTest t;
  // Pool the bins that expect too few samples for Pearson's approximation.
  std::vector<size_t> order(expected.size());
  for (size_t b = 0; b < order.size(); ++b) order[b] = b;
  std::sort(order.begin(), order.end(),
            [&](size_t x, size_t y) { return expected[x] < expected[y]; });
  double pooledObs = 0, pooledExp = 0;
  std::vector<std::pair<double, double>> terms;  // (observed, expected)
  for (size_t b : order) {
    if (expected[b] <= 0) {
      if (observed[b] > 0) t.zeroExpectedHits += int(observed[b]);
      continue;
    }
    if (expected[b] < minExpected) {
      pooledObs += observed[b];
      pooledExp += expected[b];
    } else {
      terms.emplace_back(observed[b], expected[b]);
    }
  }
  if (pooledExp > 0) {
    if (pooledExp >= minExpected || terms.empty()) {
      terms.emplace_back(pooledObs, pooledExp);
    } else {  // too little even pooled: fold into the smallest regular bin
      terms.front().first += pooledObs;
      terms.front().second += pooledExp;
    }
  }
  for (const auto& [o, e] : terms) t.statistic += (o - e) * (o - e) / e;
  t.degreesOfFreedom = int(terms.size()) - 1;
  t.threshold = 1 - std::pow(1 - significance, 1.0 / std::max(testCount, 1));
  t.pValue = t.degreesOfFreedom > 0 ? incompleteGammaQ(0.5 * t.degreesOfFreedom, 0.5 * t.statistic)
                                    : (t.statistic < 1e-9 ? 1.0 : 0.0);
  t.passed = t.zeroExpectedHits == 0 && t.degreesOfFreedom >= 0 && t.pValue > t.threshold;
  return t;
}

ChiSquareResult chiSquareTest(const Bsdf& bsdf, const vec3& woWorld,
                              const ChiSquareOptions& options) {
  ChiSquareResult r;
  const vec3 wo = glm::normalize(woWorld);
  const SphereBins bins(options.cosThetaBins, options.phiBins, bsdf.shadingNormal());
  std::vector<double> observed(bins.count(), 0.0), expected(bins.count(), 0.0);

  Pcg32 rng(options.seed);
  for (int k = 0; k < options.samples; ++k) {
    BsdfSample s;
    if (!drawNonDeltaSample(bsdf, wo, rng, &s, &r)) continue;
    const float len = glm::length(s.wi);
    if (!finite(s.wi) || std::abs(len - 1) > 1e-3f || !finite(s.weight) || !(s.pdf > 0) ||
        !std::isfinite(s.pdf)) {
      ++r.badSamples;
      continue;
    }
    ++r.continuousSamples;
    observed[bins.binOf(s.wi)] += 1;
  }

  auto pdf = [&](const vec3& wi) { return double(bsdf.pdf(wo, wi)); };
  for (int b = 0; b < bins.count(); ++b) {
    expected[b] = bins.integrate<double>(b, pdf, options.integrationTolerance);
    r.pdfIntegral += expected[b];
    expected[b] *= options.samples;
  }

  const PearsonTest pearson = pearsonChiSquare(observed, expected, options.minExpected,
                                               options.significance, options.testCount);
  const int zeroPdfHits = pearson.zeroExpectedHits;
  r.statistic = pearson.statistic;
  r.degreesOfFreedom = pearson.degreesOfFreedom;
  r.threshold = pearson.threshold;
  r.pValue = pearson.pValue;
  r.passed = r.badSamples == 0 && pearson.passed;

  std::ostringstream msg;
  msg << "chi2 = " << r.statistic << ", dof = " << r.degreesOfFreedom << ", p = " << r.pValue
      << " (threshold " << r.threshold << "); samples: " << r.continuousSamples << " continuous, "
      << r.deltaSamples << " delta, " << r.failedSamples << " failed, " << r.badSamples << " bad; "
      << zeroPdfHits << " in zero-pdf bins; integral of pdf " << r.pdfIntegral
      << " vs continuous fraction " << double(r.continuousSamples) / options.samples;
  r.message = msg.str();
  // RELIEF_TEST_VERBOSE=1 prints every test's statistics, to see how close passes are.
  if (const char* v = std::getenv("RELIEF_TEST_VERBOSE"); v && *v && *v != '0')
    std::fprintf(stderr, "chiSquareTest: %s\n", r.message.c_str());
  return r;
}

// ---------------------------------------------------------------------------------------
// Integrals and estimates.

double pdfIntegral(const Bsdf& bsdf, const vec3& woWorld, double tolerance) {
  const vec3 wo = glm::normalize(woWorld);
  return integrateSphere<double>(
      bsdf.shadingNormal(), [&](const vec3& wi) { return double(bsdf.pdf(wo, wi)); }, tolerance);
}

Color evalIntegral(const Bsdf& bsdf, const vec3& woWorld, double tolerance) {
  const vec3 wo = glm::normalize(woWorld);
  return Color(integrateSphere<glm::dvec3>(
      bsdf.shadingNormal(), [&](const vec3& wi) { return glm::dvec3(bsdf.eval(wo, wi)); },
      tolerance));
}

AlbedoEstimate estimateAlbedo(const Bsdf& bsdf, const vec3& woWorld, int samples, uint64_t seed,
                              bool undoRadianceScaling) {
  const vec3 wo = glm::normalize(woWorld);
  Pcg32 rng(seed);
  glm::dvec3 sum(0), sum2(0);
  int ok = 0;
  for (int k = 0; k < samples; ++k) {
    BsdfSample s;
    if (!bsdf.sample(wo, rng.next3(), &s)) continue;
    ++ok;
    glm::dvec3 w(s.weight);
    if (undoRadianceScaling) w *= double(s.eta) * double(s.eta);
    sum += w;
    sum2 += w * w;
  }
  AlbedoEstimate a;
  const glm::dvec3 mean = sum / double(samples);
  const glm::dvec3 var = glm::max(sum2 / double(samples) - mean * mean, glm::dvec3(0));
  a.mean = Color(mean);
  a.stdError = Color(glm::sqrt(var / double(samples)));
  a.successRate = double(ok) / samples;
  return a;
}

SampleConsistency checkSampleConsistency(const Bsdf& bsdf, const vec3& woWorld, int samples,
                                         uint64_t seed) {
  const vec3 wo = glm::normalize(woWorld);
  SampleConsistency r;
  Pcg32 rng(seed);
  for (int k = 0; k < samples; ++k) {
    BsdfSample s;
    if (!drawNonDeltaSample(bsdf, wo, rng, &s, &r)) continue;
    ++r.checked;
    const Color f = bsdf.eval(wo, s.wi);
    const float p = bsdf.pdf(wo, s.wi);
    double pdfError = p > 0 ? std::abs(double(s.pdf) - p) / p : 1e30;
    double weightError = 0;
    if (p > 0) {
      for (int c = 0; c < 3; ++c) {
        const double expectedWeight = double(f[c]) / p;
        weightError = std::max(weightError, std::abs(double(s.weight[c]) - expectedWeight) /
                                                std::max(std::abs(expectedWeight), 1e-3));
      }
    } else {
      weightError = 1e30;
    }
    if (!std::isfinite(pdfError)) pdfError = 1e30;
    if (!std::isfinite(weightError)) weightError = 1e30;
    if (weightError > r.maxWeightError || pdfError > r.maxPdfError) r.worstWi = s.wi;
    r.maxWeightError = std::max(r.maxWeightError, weightError);
    r.maxPdfError = std::max(r.maxPdfError, pdfError);
  }
  return r;
}

double reciprocityError(const Bsdf& bsdf, const vec3& a, const vec3& b, double floor) {
  const vec3 n = bsdf.shadingNormal();
  const double cosA = std::abs(glm::dot(a, n)), cosB = std::abs(glm::dot(b, n));
  if (cosA <= 0 || cosB <= 0) return 0;
  const Color fab = bsdf.eval(a, b), fba = bsdf.eval(b, a);
  double worst = 0;
  for (int c = 0; c < 3; ++c) {
    const double x = fab[c] / cosB, y = fba[c] / cosA;
    const double scale = std::max(std::max(std::abs(x), std::abs(y)), floor);
    if (std::abs(x) < floor && std::abs(y) < floor) continue;
    worst = std::max(worst, std::abs(x - y) / scale);
  }
  return worst;
}

double worstReciprocityError(const Bsdf& bsdf, uint64_t seed, int pairs) {
  Pcg32 rng(seed);
  double worst = 0;
  for (int k = 0; k < pairs; ++k) {
    const vec3 a = directionFromAngles(89 * rng.nextFloat(), 360 * rng.nextFloat());
    const vec3 c = directionFromAngles(89 * rng.nextFloat(), 360 * rng.nextFloat());
    worst = std::max(worst, reciprocityError(bsdf, a, c));
  }
  return worst;
}

}  // namespace relief::test
