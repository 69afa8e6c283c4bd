// The checks of statistics.h: one pass over the pixels gathers, per pixel and channel, the
// difference and the variance terms; the per-pixel, image-mean and tile checks are then sums
// over those terms.
#include "regress/statistics.h"

#include <Imath/half.h>

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <stdexcept>

#include "compare/metrics.h"
#include "core/format.h"

namespace relief::regress {

namespace {

constexpr int kChannels = 4;  // R G B A
const char* const kChannelNames[kChannels] = {"R", "G", "B", "A"};

std::vector<int> channelIndices(const Image& image, const std::vector<std::string>& names,
                                const char* what) {
  std::vector<int> out;
  for (const auto& n : names) {
    const int i = image.channelIndex(n);
    if (i < 0) throw std::invalid_argument(std::string(what) + " has no channel " + n);
    out.push_back(i);
  }
  return out;
}

// Sums over a region of the per-pixel terms of one channel (see statistics.h).
struct Aggregate {
  double sumDifference = 0;
  double sumRenderVar = 0, sumReferenceVar = 0;          // Σ v_p, Σ (V_R,p + quantisation)
  double sumRenderVar2PerDof = 0, sumRefVar2PerDof = 0;  // Welch–Satterthwaite denominators
  int64_t count = 0;

  double z() const {
    const double var = sumRenderVar + sumReferenceVar;
    if (sumDifference == 0) return 0;
    if (!(var > 0)) return sumDifference > 0 ? INFINITY : -INFINITY;
    return sumDifference / std::sqrt(var);
  }
  double dof() const {
    const double var = sumRenderVar + sumReferenceVar;
    const double denom = sumRenderVar2PerDof + sumRefVar2PerDof;
    if (!(denom > 0)) return INFINITY;
    return var * var / denom;
  }
};

// Per pixel and channel: the terms every check uses.
struct Terms {
  double difference = 0;    // T − R
  double renderVar = 0;     // v_p: the variance of one render's pixel mean
  double renderVarDof = 1;  // its degrees of freedom
  double referenceVar = 0;  // V_R
  double quantisation = 0;  // variance of the half-float rounding of T and R (known exactly)
  double pixelZ = 0;
};

// Half floats: the spacing of representable values around |v| (2^-24 below the normal range),
// and the rounding error of a stored variance (half the smallest subnormal). A variance below
// that reads back as 0, so it is never taken as exactly 0.
double halfSpacing(double v) {
  v = std::fabs(v);
  if (!std::isfinite(v)) return v;  // ilogb would give INT_MIN for a NaN
  if (v < 0x1p-14) return 0x1p-24;
  return std::ldexp(1.0, std::ilogb(v) - 10);
}
constexpr double kHalfVarianceResolution = 0x1p-25;

// A render pixel this many of the replicas' standard deviations from their mean, with a larger
// variance of its own than theirs, drew a rare event (a firefly) that none of them did.
constexpr double kRareEventZ = 4.0;

// Per-pixel check: a difference within this many of the render's own standard errors is
// explained by what its own samples saw (a firefly of up to three rare samples gives
// |T − R| / √V_T ≈ √3 < 2), so it does not fail the pixel (statistics.h).
constexpr double kOwnVarianceExplains = 2.0;

}  // namespace

double filmToReplicaVarianceRatio(const std::vector<float>& filmVariance,
                                  const Image& referenceVariance, int replicas) {
  const int w = referenceVariance.width, h = referenceVariance.height;
  if (filmVariance.size() != size_t(w) * h * 3)
    throw std::invalid_argument("filmToReplicaVarianceRatio: size mismatch");
  const auto rv = channelIndices(referenceVariance, {"variance.R", "variance.G", "variance.B"},
                                 "the reference variance");
  std::vector<double> ratios;
  ratios.reserve(filmVariance.size());
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < 3; ++c) {
        const double film = filmVariance[(size_t(y) * w + x) * 3 + c];
        const double replica = double(replicas) * referenceVariance.at(x, y, rv[c]);
        // Only where both are well above what half floats resolve.
        if (film > 0 && replica > 64 * replicas * kHalfVarianceResolution && std::isfinite(film))
          ratios.push_back(film / replica);
      }
  if (ratios.empty()) return 0;
  auto mid = ratios.begin() + ptrdiff_t(ratios.size() / 2);
  std::nth_element(ratios.begin(), mid, ratios.end());
  return *mid;
}

void roundToHalf(Image& image, const std::vector<std::string>& channels) {
  const size_t nc = image.channels.size();
  for (const auto& name : channels) {
    const int c = image.channelIndex(name);
    if (c < 0) continue;
    for (size_t i = size_t(c); i < image.pixels.size(); i += nc)
      image.pixels[i] = float(Imath::half(image.pixels[i]));
  }
}

const Check* Comparison::find(const std::string& name) const {
  for (const auto& c : checks)
    if (c.name == name) return &c;
  return nullptr;
}

std::string Comparison::failureText() const {
  std::string text;
  for (const auto& c : checks)
    if (c.decisive && !c.passed) text += c.name + ": " + c.summary + "\n";
  return text;
}

namespace {

// What the checks of one comparison share: the render (rounded to half floats, as the reference
// is stored), the reference, their channel indices and the tolerance; then, per pixel, what the
// earlier checks found for the later ones.
struct ComparisonInput {
  Image render;
  const Reference& reference;
  const Image& refMean;
  const Image& refVar;
  const Tolerance& tol;
  std::vector<int> tc, tv, rc, rv;  // render R G B A, its variance.R/G/B; the reference's
  int w = 0, h = 0;
  int64_t pixelCount = 0;
  double K = 0, n = 0;  // replicas, the render's spp
  bool absoluteMode = false;
  std::vector<uint8_t> finite;  // per pixel: the render has no NaN/Inf there (checkFinite)
  std::vector<Terms> terms;     // per pixel and channel (checkPixels)

  ComparisonInput(const Image& renderIn, int renderSpp, const Reference& ref, const Tolerance& t)
      : render(renderIn), reference(ref), refMean(ref.mean), refVar(ref.variance), tol(t) {
    roundToHalf(render, {"R", "G", "B", "A", "variance.R", "variance.G", "variance.B"});
    tc = channelIndices(render, {"R", "G", "B", "A"}, "the render");
    tv = channelIndices(render, {"variance.R", "variance.G", "variance.B"}, "the render");
    rc = channelIndices(refMean, {"R", "G", "B", "A"}, "the reference mean");
    rv = channelIndices(refVar, {"variance.R", "variance.G", "variance.B", "variance.A"},
                        "the reference variance");
    w = render.width;
    h = render.height;
    pixelCount = int64_t(w) * h;
    K = reference.replicas;
    n = std::max(1, renderSpp);
    absoluteMode = tol.mode == Tolerance::Mode::Absolute;
  }

  // The render's own estimate of the variance of its mean, per pixel and channel: the film's
  // per-sample variance / n, and for coverage (a mean of 0/1 samples) A(1 − A) / (n − 1).
  double renderOwnVariance(int x, int y, int c) const {
    if (c < 3) return std::max(0.0f, render.at(x, y, tv[c]));
    const double a = render.at(x, y, tc[3]);
    return n > 1 ? std::max(0.0, a * (1 - a) / (n - 1)) : 0.0;
  }
};

void requireComparable(const Image& render, const Reference& reference) {
  const Image& mean = reference.mean;
  const Image& variance = reference.variance;
  if (render.width != mean.width || render.height != mean.height || variance.width != mean.width ||
      variance.height != mean.height)
    throw std::invalid_argument("render and reference sizes differ");
  if (reference.replicas < 2) throw std::invalid_argument("a reference needs at least 2 replicas");
}

// Whether channel `c` of `image` is `value` over the 3×3 neighbourhood of (x, y) (pixels beyond
// the border do not count): there every sample of nine pixels agreed.
bool uniformAround(const Image& image, int x, int y, int c, float value) {
  for (int dy = -1; dy <= 1; ++dy)
    for (int dx = -1; dx <= 1; ++dx) {
      const int nx = x + dx, ny = y + dy;
      if (nx < 0 || ny < 0 || nx >= image.width || ny >= image.height) continue;
      if (!(image.at(nx, ny, c) == value)) return false;
    }
  return true;
}

// finite: the pixels whose R G B A and variances are all finite (the later checks skip the
// others).
std::vector<uint8_t> checkFinite(const ComparisonInput& in, Comparison& out) {
  std::vector<uint8_t> finite(size_t(in.pixelCount), 1);
  for (int y = 0; y < in.h; ++y)
    for (int x = 0; x < in.w; ++x) {
      bool ok = true;
      for (int c = 0; c < kChannels; ++c) ok = ok && std::isfinite(in.render.at(x, y, in.tc[c]));
      for (int c = 0; c < 3; ++c) ok = ok && std::isfinite(in.render.at(x, y, in.tv[c]));
      if (ok) continue;
      finite[size_t(y) * in.w + x] = 0;
      if (out.nonFinitePixels++ == 0) {
        out.firstNonFiniteX = x;
        out.firstNonFiniteY = y;
      }
    }
  Check c{"finite", out.nonFinitePixels == 0, true, ""};
  c.summary = c.passed ? "no NaN or Inf"
                       : formatString("%lld pixel(s) with NaN or Inf, the first at (%d, %d)",
                                      (long long)out.nonFinitePixels, out.firstNonFiniteX,
                                      out.firstNonFiniteY);
  out.checks.push_back(c);
  return finite;
}

// A hard check: at most `allowed` of the `certain` pixels may be `mismatched`.
Check mismatchCheck(const char* name, const char* what, int64_t mismatched, int64_t certain,
                    int64_t allowed) {
  Check c{name, mismatched <= allowed, true, ""};
  c.summary = formatString("%lld of %lld pixels %s (allowed %lld)", (long long)mismatched,
                           (long long)certain, what, (long long)allowed);
  return c;
}

void checkCoverage(const ComparisonInput& in, Comparison& out) {
  for (int y = 0; y < in.h; ++y)
    for (int x = 0; x < in.w; ++x) {
      const float a = in.refMean.at(x, y, in.rc[3]);
      if (a != 0.0f && a != 1.0f) continue;
      if (!uniformAround(in.refMean, x, y, in.rc[3], a)) continue;
      ++out.coverageCertainPixels;
      if (in.render.at(x, y, in.tc[3]) != a) ++out.coverageMismatchPixels;
    }
  out.checks.push_back(mismatchCheck("coverage", "of certain coverage differ",
                                     out.coverageMismatchPixels, out.coverageCertainPixels,
                                     in.tol.coverageMismatches));
}

// What each pixel's centre ray sees does not depend on the seed, so a render must see what the
// reference saw — another object there, or the same object shifted by more than a pixel
// footprint, is a geometric change even where both are covered (a moved object, a changed
// displacement). Only where the reference sees one object over the pixel's 3×3 neighbourhood:
// a tie at an outline may fall either way under a different compiler's rounding.
void checkSurface(const ComparisonInput& in, Comparison& out) {
  if (in.refMean.channelIndex("id") < 0 || in.render.channelIndex("id") < 0) return;
  out.surfaceChecked = true;
  const int ri = in.refMean.channelIndex("id");
  const std::vector<uint8_t> mismatch = geometricMismatch(in.refMean, in.render);
  for (int y = 0; y < in.h; ++y)
    for (int x = 0; x < in.w; ++x) {
      if (!uniformAround(in.refMean, x, y, ri, in.refMean.at(x, y, ri))) continue;
      ++out.surfaceCertainPixels;
      out.surfaceMismatchPixels += mismatch[size_t(y) * in.w + x];
    }
  out.checks.push_back(mismatchCheck("surface", "see another surface than the reference's",
                                     out.surfaceMismatchPixels, out.surfaceCertainPixels,
                                     in.tol.surfaceMismatches));
}

// The median film / replica variance ratio of this render (filmToReplicaVarianceRatio).
double measureFilmVariance(const ComparisonInput& in) {
  std::vector<float> filmVariance(size_t(in.pixelCount) * 3);
  for (int y = 0; y < in.h; ++y)
    for (int x = 0; x < in.w; ++x)
      for (int c = 0; c < 3; ++c)
        filmVariance[(size_t(y) * in.w + x) * 3 + c] = float(in.renderOwnVariance(x, y, c));
  return filmToReplicaVarianceRatio(filmVariance, in.refVar, int(in.K));
}

// The pixels check fails when more than `pixelsAllowed` pixels fail: the per-pixel level is set
// for that rule (not for "any pixel fails"), then split over the 4 channels by the union bound,
// and the critical value is Student-t on the replicas' K − 1 degrees of freedom.
void setPixelLevel(const ComparisonInput& in, Comparison& out) {
  const double pixels = double(in.pixelCount);
  out.pixelsAllowed = int64_t(std::floor((1.0 - in.tol.passFraction) * pixels + 1e-9));
  out.pixelLevel =
      perTestLevelAllowing(in.tol.alpha, pixels, double(out.pixelsAllowed), in.tol.correction);
  out.pixelDof = in.K - 1;
  out.pixelCritical = studentTwoSidedCritical(out.pixelLevel / kChannels, out.pixelDof);
  out.pixelsExpected = out.pixelLevel * pixels;
}

// The terms of pixel (x, y), channel c, and its score: t, scaled down where the render's own
// variance explains the difference. Counts rare events and explained channels into `out`.
Terms channelTerms(const ComparisonInput& in, int x, int y, int c, bool finite, Comparison& out) {
  const double K = in.K;
  Terms t;
  const double T = in.render.at(x, y, in.tc[c]), R = in.refMean.at(x, y, in.rc[c]);
  const double VR = std::max(0.0f, in.refVar.at(x, y, in.rv[c]));
  const double VT = finite ? in.renderOwnVariance(x, y, c) : 0.0;
  t.difference = T - R;
  t.referenceVar = VR + kHalfVarianceResolution;
  const double spacingT = halfSpacing(T), spacingR = halfSpacing(R);
  t.quantisation = (spacingT * spacingT + spacingR * spacingR) / 12;
  // The test's variance condition alone would not do: the film's estimate exceeds the
  // replicas' everywhere (QMC), by far more in smooth regions than the image's median.
  const bool rareEvent =
      VR > 0 && VT > K * VR && std::fabs(t.difference) > kRareEventZ * std::sqrt((K + 1) * VR);
  if (VR > 0 && !rareEvent) {
    t.renderVar = K * VR;
    t.renderVarDof = K - 1;
  } else {
    // The replicas saw no variation here (or less than half floats resolve), or this
    // render drew what none of them did: the render's own estimate.
    t.renderVar = std::max(VT, K * kHalfVarianceResolution);
    t.renderVarDof = std::max(1.0, in.n - 1);
    if (rareEvent && finite) ++out.outlierTerms;
  }
  if (!finite) return t;
  // t: Var[T − R] = σ²(1 + 1/K) estimated by K·V_R·(1 + 1/K), plus the floor and the
  // rounding; ownZ: the same difference in the render's own standard errors.
  const double floor = in.tol.sigmaFloor * std::max(std::fabs(T), std::fabs(R));
  const double extra = floor * floor + t.quantisation;
  const double tVar = (K + 1) * t.referenceVar + extra;
  const double ownVar = VT + t.referenceVar + extra;
  if (t.difference != 0) {
    const double tz = t.difference / std::sqrt(tVar);
    const double ownZ = t.difference / std::sqrt(ownVar);
    // The score fails (|z| > critical) exactly when both do; where the render's own
    // variance explains the difference it is scaled down to show by how much it passes.
    t.pixelZ = std::fabs(tz) <= out.pixelCritical * std::fabs(ownZ) / kOwnVarianceExplains
                   ? tz
                   : out.pixelCritical * ownZ / kOwnVarianceExplains;
    if (std::fabs(tz) > out.pixelCritical && std::fabs(ownZ) <= kOwnVarianceExplains)
      ++out.pixelsExplained;
  }
  return t;
}

Check pixelsCheck(const ComparisonInput& in, const Comparison& out) {
  const Tolerance& tol = in.tol;
  Check c{"pixels", out.pixelsFailed <= out.pixelsAllowed, !in.absoluteMode, ""};
  c.summary = formatString(
      "%lld of %lld pixels beyond |t| > %.2f (allowed %lld, pass fraction %g; Student-t, "
      "%.0f dof, %s, alpha %g: at most %.2g expected with nothing changed); max |z| %.2f",
      (long long)out.pixelsFailed, (long long)in.pixelCount, out.pixelCritical,
      (long long)out.pixelsAllowed, tol.passFraction, out.pixelDof,
      tol.correction == Correction::Sidak ? "Sidak" : "Bonferroni", tol.alpha, out.pixelsExpected,
      out.maxAbsPixelZ);
  if (out.pixelsExplained)
    c.summary +=
        formatString("; %lld pixel channel(s) beyond it explained by the render's own variance",
                     (long long)out.pixelsExplained);
  return c;
}

// pixels: every pixel's worst channel against the per-pixel level; returns the terms of every
// pixel and channel, which the aggregates sum.
std::vector<Terms> checkPixels(const ComparisonInput& in, Comparison& out) {
  setPixelLevel(in, out);
  std::vector<Terms> terms(size_t(in.pixelCount) * kChannels);
  for (int y = 0; y < in.h; ++y)
    for (int x = 0; x < in.w; ++x) {
      const size_t p = size_t(y) * in.w + x;
      const bool finite = in.finite[p];
      float worstZ = 0;
      float worstAbs = 0;
      for (int c = 0; c < kChannels; ++c) {
        const Terms& t = terms[p * kChannels + c] = channelTerms(in, x, y, c, finite, out);
        if (!finite) continue;
        if (std::fabs(t.pixelZ) > std::fabs(worstZ)) worstZ = float(t.pixelZ);
        worstAbs = std::max(worstAbs, float(std::fabs(t.difference)));
      }
      if (!finite) {
        out.pixelZ[p] = NAN;
        out.absoluteError[p] = NAN;
        continue;
      }
      out.pixelZ[p] = worstZ;
      out.absoluteError[p] = worstAbs;
      out.maxAbsPixelZ = std::max(out.maxAbsPixelZ, double(std::fabs(worstZ)));
      if (std::fabs(worstZ) > out.pixelCritical) ++out.pixelsFailed;
    }
  out.checks.push_back(pixelsCheck(in, out));
  return terms;
}

// The sums of channel c's terms over the finite pixels of [x0, x1) × [y0, y1).
Aggregate aggregate(const ComparisonInput& in, int x0, int y0, int x1, int y1, int c) {
  Aggregate a;
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x) {
      const size_t p = size_t(y) * in.w + x;
      if (!in.finite[p]) continue;
      const Terms& t = in.terms[p * kChannels + c];
      a.sumDifference += t.difference;
      a.sumRenderVar += t.renderVar;
      a.sumReferenceVar += t.referenceVar + t.quantisation;
      a.sumRenderVar2PerDof += t.renderVar * t.renderVar / t.renderVarDof;
      a.sumRefVar2PerDof += t.referenceVar * t.referenceVar / (in.K - 1);
      ++a.count;
    }
  return a;
}

void checkMean(const ComparisonInput& in, Comparison& out) {
  const double level = perTestLevel(in.tol.alpha, kChannels, in.tol.correction);
  bool passed = true;
  std::string detail;
  out.meanDof = INFINITY;
  out.meanCritical = 0;
  for (int c = 0; c < kChannels; ++c) {
    const Aggregate a = aggregate(in, 0, 0, in.w, in.h, c);
    double sumRef = 0;
    for (int y = 0; y < in.h; ++y)
      for (int x = 0; x < in.w; ++x)
        if (in.finite[size_t(y) * in.w + x]) sumRef += in.refMean.at(x, y, in.rc[c]);
    const double count = std::max<int64_t>(1, a.count);
    out.meanReference[c] = sumRef / count;
    out.meanRender[c] = (sumRef + a.sumDifference) / count;
    out.meanZ[c] = a.z();
    const double dof = a.dof();
    const double critical = studentTwoSidedCritical(level, dof);
    out.meanDof = std::min(out.meanDof, dof);
    out.meanCritical = std::max(out.meanCritical, critical);
    if (std::fabs(out.meanZ[c]) > critical) passed = false;
    detail += formatString("%s%s z %+.2f", c ? ", " : "", kChannelNames[c], out.meanZ[c]);
  }
  Check c{"mean", passed, !in.absoluteMode, ""};
  c.summary = detail + formatString(" (critical %.2f, alpha %g over 4 channels, dof >= %.0f)",
                                    out.meanCritical, in.tol.alpha, out.meanDof);
  out.checks.push_back(c);
}

void checkTiles(const ComparisonInput& in, Comparison& out) {
  const int w = in.w, h = in.h;
  out.tilesX = std::max(1, std::min(in.tol.tiles, w));
  out.tilesY = std::max(1, std::min(in.tol.tiles, h));
  out.tileZ.assign(size_t(out.tilesX) * out.tilesY, 0.0f);
  const double tests = double(out.tilesX) * out.tilesY * kChannels;
  const double level = perTestLevel(in.tol.alpha, tests, in.tol.correction);
  std::string worst;
  for (int ty = 0; ty < out.tilesY; ++ty)
    for (int tx = 0; tx < out.tilesX; ++tx) {
      const int x0 = tx * w / out.tilesX, x1 = (tx + 1) * w / out.tilesX;
      const int y0 = ty * h / out.tilesY, y1 = (ty + 1) * h / out.tilesY;
      float signedExcess = 0;
      bool failed = false;
      for (int c = 0; c < kChannels; ++c) {
        const Aggregate a = aggregate(in, x0, y0, x1, y1, c);
        const double z = a.z();
        const double critical = studentTwoSidedCritical(level, a.dof());
        out.tileCritical = std::max(out.tileCritical, critical);
        const double excess = z == 0 ? 0 : z / critical;
        if (std::fabs(excess) > std::fabs(signedExcess)) signedExcess = float(excess);
        if (std::fabs(z) > critical) failed = true;
        if (std::fabs(excess) > out.maxTileExcess) {
          out.maxTileExcess = std::fabs(excess);
          worst = formatString("; worst tile (%d, %d) %s z %+.2f, critical %.2f", tx, ty,
                               kChannelNames[c], z, critical);
        }
      }
      out.tileZ[size_t(ty) * out.tilesX + tx] = signedExcess;
      if (failed) ++out.tilesFailed;
    }
  Check c{"tiles", out.tilesFailed == 0, !in.absoluteMode, ""};
  c.summary = formatString("%d of %d tiles (%dx%d grid) biased at alpha %g over %.0f tests",
                           out.tilesFailed, out.tilesX * out.tilesY, out.tilesX, out.tilesY,
                           in.tol.alpha, tests) +
              worst;
  out.checks.push_back(c);
}

void checkNoise(const ComparisonInput& in, Comparison& out) {
  const double ref = in.reference.filmToReplicaVariance;
  Check c{"noise", true, !in.absoluteMode && ref > 0, ""};
  if (ref > 0 && out.filmToReplicaVariance > 0) {
    out.noiseRatio = out.filmToReplicaVariance / ref;
    c.passed = out.noiseRatio <= in.tol.noiseFactor;
    c.summary =
        formatString("film / replica variance %.3g, the replicas' own %.3g: x%.3f (allowed x%g)",
                     out.filmToReplicaVariance, ref, out.noiseRatio, in.tol.noiseFactor);
  } else {
    c.summary = ref > 0 ? "no pixel with a measurable variance"
                        : "no noise figure: the reference's variance is below what half floats "
                          "resolve";
  }
  if (out.outlierTerms)
    c.summary += formatString("; %lld pixel channel(s) with a rare event none of the replicas drew",
                              (long long)out.outlierTerms);
  out.checks.push_back(c);
}

void checkMeanTolerance(const ComparisonInput& in, Comparison& out) {
  bool passed = true;
  std::string detail;
  for (int c = 0; c < 3; ++c) {
    const double ref = out.meanReference[c], diff = out.meanRender[c] - ref;
    const double rel = diff == 0 ? 0 : (ref != 0 ? diff / std::fabs(ref) : INFINITY);
    out.meanRelativeDifference[c] = rel;
    if (std::fabs(rel) > in.tol.meanTolerance) passed = false;
    detail += formatString("%s%s %+.3f%%", c ? ", " : "", kChannelNames[c], 100 * rel);
  }
  Check c{"mean_tol", passed, true, ""};
  c.summary =
      "image mean " + detail + formatString(" (tolerance %g%%)", 100 * in.tol.meanTolerance);
  out.checks.push_back(c);
}

// absolute (idiff): its figures always, its check only in absolute mode.
void checkAbsolute(const ComparisonInput& in, Comparison& out) {
  const Tolerance& tol = in.tol;
  for (int64_t p = 0; p < in.pixelCount; ++p) {
    if (!in.finite[size_t(p)]) continue;
    const double e = out.absoluteError[size_t(p)];
    out.absoluteMaxError = std::max(out.absoluteMaxError, e);
    if (e > tol.fail) ++out.absoluteFailPixels;
  }
  if (!in.absoluteMode) return;
  const bool passed = !(double(out.absoluteFailPixels) > tol.failPercent / 100.0 * in.pixelCount) &&
                      !(out.absoluteMaxError > tol.hardFail);
  Check c{"absolute", passed, true, ""};
  c.summary =
      formatString("%lld of %lld pixels differ by more than %g (allowed %g%%); max error %.4g",
                   (long long)out.absoluteFailPixels, (long long)in.pixelCount, tol.fail,
                   tol.failPercent, out.absoluteMaxError);
  if (std::isfinite(tol.hardFail)) c.summary += formatString(" (hardfail %g)", tol.hardFail);
  out.checks.push_back(c);
}

}  // namespace

Comparison compareToReference(const Image& render, int renderSpp, const Reference& reference,
                              const Tolerance& tol) {
  requireComparable(render, reference);
  ComparisonInput in(render, renderSpp, reference, tol);
  Comparison out;
  out.width = in.w;
  out.height = in.h;
  out.pixelZ.assign(size_t(in.pixelCount), 0.0f);
  out.absoluteError.assign(size_t(in.pixelCount), 0.0f);
  // In the order statistics.h reports them; each later check reads what the earlier found.
  in.finite = checkFinite(in, out);
  checkCoverage(in, out);
  checkSurface(in, out);
  out.filmToReplicaVariance = measureFilmVariance(in);
  in.terms = checkPixels(in, out);
  checkMean(in, out);
  checkTiles(in, out);
  checkNoise(in, out);
  checkMeanTolerance(in, out);
  checkAbsolute(in, out);
  out.passed = true;
  for (const auto& c : out.checks)
    if (c.decisive && !c.passed) out.passed = false;
  return out;
}

}  // namespace relief::regress
