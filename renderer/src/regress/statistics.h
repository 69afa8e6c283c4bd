// Is a new render statistically consistent with its stored reference? The verdict of
// `relief regress` for one case (the full argument is in tests/regression/README.md).
//
// A Monte Carlo render is a random estimate, so "different pixels" proves nothing: a fixed
// per-pixel threshold (idiff -fail 0.016 -failpercent 1) flags noise when the threshold is tight
// and misses a 1-3 % bias when it is loose. Here every difference is measured against its own
// standard error.
//
// The reference is K independent renders ("replicas") at the case's spp with seeds the suite
// never uses; it stores their mean R and the variance of that mean V_R = s²_between / K per
// pixel and channel. Owen-scrambled Sobol is an unbiased randomised QMC estimator, so under "no
// change" the new render T and the K replicas are K + 1 independent draws of the same estimator:
//     E[T − R] = 0,   Var[T − R] = σ²(1 + 1/K),   with σ² estimated by K·V_R.
// That replica spread is the true variance of an n-spp QMC render. The film's own variance
// estimate (variance.R/G/B: the per-sample variance / n) assumes independent samples and so
// over-estimates the variance of a QMC mean; where it is used (below) the test is conservative.
//
// Checks, in the order reported (each named in Comparison::checks):
//   finite     no NaN/Inf in the render's R G B A (hard).
//   coverage   where the reference's coverage is certain (A exactly 0 or 1 over the pixel's 3×3
//              neighbourhood: all K·n samples of nine pixels agreed) the render's A is identical
//              (hard; `coverage_mismatches` pixels may differ).
//   surface    where the reference sees one object over a pixel's 3×3 neighbourhood, the
//              render's centre ray sees the same surface (compare/metrics.h's geometric
//              mismatch: the same object, within a pixel footprint in UV): an object moved or
//              a displacement changed shows here even where coverage cannot see it (hard;
//              `surface_mismatches` pixels may differ). Only when the reference was made with
//              these channels (relief 0.2 on).
//   pixels     per pixel and channel (R G B A) the Student-t statistic on the replicas:
//                  t = (T − R) / √((K + 1)·V_R + f² + q),
//              (K + 1)·V_R = K·V_R·(1 + 1/K), the replica estimate of Var[T − R] on K − 1
//              degrees of freedom; f = sigma_floor·max(|T|, |R|), q the half-float rounding
//              (both only widen it). Under "no change" and Gaussian pixel means t is exactly
//              Student-t with K − 1 dof (T, R and V_R are independent), so the critical value is
//              the t quantile, not the normal one (at 16 replicas and the level below the
//              normal value would flag 19 times too many pixels). The film's variance is not
//              part of the estimate: for a QMC render it over-states σ² 2-8× (per pixel 0.5× to
//              20×+), so dividing by the larger of the two (the former max(V_T, K·V_R)) put a
//              pixel's threshold at 5.95·√(ρ + 1/K) true σ: 10 σ where the film says ρ = 3.
//              Fireflies: a render sample the K replicas never drew raises T far beyond the
//              replicas' spread, and its own V_T with it (one outlier f in n samples moves T by
//              ≈ f/n with V_T ≈ (f/n)²). So a pixel channel fails only if also
//              |T − R| / √(V_T + V_R + f² + q) > 2: the render's own samples do not explain the
//              difference (m rare samples give ≈ √m; of the 408 pixel channels beyond the t
//              critical value in the quick suite's renders at seed 1, 407 are below 2 and 402
//              below 1.5, their film/replica variance 8× to 16 000× where the images' medians
//              are 1.4-8×; the other is plain noise, ratio 6×). That exemption can only
//              remove failures, so the level below holds; its price is power where the film
//              over-states the variance by ρ > 8 (smooth regions): there a change must exceed
//              2√ρ true σ. Where the replicas saw no variance at all (V_R below what half floats
//              hold: a sky, a black shadow) t is large for any difference, so the render's own
//              variance decides: a rare event it saw passes, a changed constant fails.
//              The check fails when more than A = floor((1 − pass_fraction)·w·h) pixels fail,
//              and the per-pixel level p is set for that rule: with pixels independent (each
//              has its own scramble and samples), the count of failing pixels is at most
//              Binomial(w·h, p), and p solves P(count > A) = α (Šidák; Bonferroni: Markov's
//              bound p = α(A + 1)/(w·h), any dependence). A = 0 is the Šidák/Bonferroni level
//              over all pixels. A pixel fails when any channel does: p/4 per channel (union
//              bound). 96×96, α = 1e-4, A = 9: p = 2.39e-4 (2.2 pixels expected), critical t
//              5.51 on 15 dof: a channel 5.6 true σ off fails half the time, 7.5 σ 90 % of the
//              time; Šidák over all 36 864 tests would need t 12.4. This catches local changes (a
//              moved edge, a changed highlight); a small bias spread over many pixels is for the
//              aggregates.
//   mean       the image mean per channel, z = Δ / SE with SE² = Σ_p (v_p + V_R,p) / N², where
//              v_p = K·V_R,p, the replica estimate — except where the reference saw no variation,
//              or where the render is more than 4 replica standard deviations off with a larger
//              variance of its own (a firefly the K replicas did not draw): there the render's
//              own V_T. Without that guard one firefly in one pixel fails a tile. The critical
//              value is Student-t with Welch–Satterthwaite degrees of freedom, Šidák over 4
//              channels. Averaging N pixels shrinks the standard error by √N, so this sees a bias
//              far below the per-pixel noise.
//   tiles      the same per tile of a tiles × tiles grid, Šidák over tiles²·4 tests: a bias
//              confined to one object.
//   noise      the render's own variance estimate against the replica variance (the median of
//              V_T / (K·V_R) over pixels) within noise_factor of what the replicas themselves
//              showed: a render that became noisier (a broken importance sampler) with its mean
//              unchanged.
//   mean_tol   |mean_T − mean_R| ≤ mean_tolerance·|mean_R| per R G B (hard): a backstop for a
//              render so noisy that the statistics would accept anything.
//   absolute   mode "absolute" only, idiff's rule: a pixel fails when any channel differs by
//              more than `fail`; the case fails when more than `failpercent` % of the pixels fail
//              or any difference exceeds `hardfail`. The statistical checks are then reported
//              for information but do not decide.
// The render's R G B A and variances are rounded to half floats first, as the reference is
// stored, so a pixel that every sample agrees on (a constant sky) compares exactly.
#pragma once
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "image/image.h"
#include "regress/distributions.h"

namespace relief::regress {

struct Tolerance {
  enum class Mode { Statistical, Absolute };
  Mode mode = Mode::Statistical;
  double alpha = 1e-4;  // family-wise false-positive rate of each statistical check
  Correction correction = Correction::Sidak;
  double passFraction = 0.999;  // pixels check: fraction of pixels that must pass
  double sigmaFloor = 1e-3;     // pixels check: σ floor relative to the value
  int tiles = 8;                // tiles check: grid of tiles × tiles
  double meanTolerance = 0.02;  // mean_tol check: relative
  double noiseFactor = 1.5;     // noise check: allowed growth of the film / replica variance
  int64_t coverageMismatches = 0;
  int64_t surfaceMismatches = 0;
  // Absolute mode (idiff's -fail, -failpercent, -hardfail).
  double fail = 1e-6, failPercent = 0, hardFail = std::numeric_limits<double>::infinity();
};

// A stored reference: the mean (channels R G B A) and the variance of that mean
// (variance.R/G/B/A) of `replicas` renders at `spp` samples per pixel.
struct Reference {
  Image mean, variance;
  int replicas = 0, spp = 0;
  // filmToReplicaVarianceRatio() of the replicas themselves (their median), 0 when unknown.
  double filmToReplicaVariance = 0;
};

struct Check {
  std::string name;  // finite, coverage, pixels, mean, tiles, mean_tol, absolute
  bool passed = true;
  bool decisive = true;  // false: reported for information only
  std::string summary;   // one line, for the report and junit
};

struct Comparison {
  bool passed = true;
  std::vector<Check> checks;
  int width = 0, height = 0;

  int64_t nonFinitePixels = 0;
  int firstNonFiniteX = -1, firstNonFiniteY = -1;
  int64_t coverageCertainPixels = 0, coverageMismatchPixels = 0;
  // The "surface" check, when both carry the centre-ray channels (compare/metrics.h).
  bool surfaceChecked = false;
  int64_t surfaceCertainPixels = 0, surfaceMismatchPixels = 0;

  // Median over pixels of the film's variance estimate / the replicas' (the QMC gain the film
  // misses, ~3-8 here), and how many pixel terms were rare events (see "mean" above).
  double filmToReplicaVariance = 0;
  int64_t outlierTerms = 0;
  double noiseRatio = 0;  // filmToReplicaVariance / the reference's, 0 when unknown

  double pixelCritical = 0;   // |z| beyond this fails a pixel
  double pixelLevel = 0;      // per-pixel false-positive rate behind it
  double pixelDof = 0;        // Student-t degrees of freedom: replicas − 1
  double pixelsExpected = 0;  // at most this many failing pixels expected with nothing changed
  int64_t pixelsFailed = 0, pixelsAllowed = 0;
  int64_t pixelsExplained = 0;  // pixel channels beyond |t| that the render's own variance explains
  double maxAbsPixelZ = 0;
  // Per pixel (row-major), of the worst channel: t, scaled down where the render's own variance
  // explains the difference, so that |z| > pixelCritical exactly when the pixel fails.
  std::vector<float> pixelZ;

  double meanCritical = 0, meanDof = 0;
  double meanReference[4] = {0, 0, 0, 0}, meanRender[4] = {0, 0, 0, 0}, meanZ[4] = {0, 0, 0, 0};
  double meanRelativeDifference[3] = {0, 0, 0};

  int tilesX = 0, tilesY = 0;
  double tileCritical = 0;  // the largest per-tile critical value (they differ by dof)
  int tilesFailed = 0;
  double maxTileExcess = 0;  // max over tiles of |z| / its critical value
  std::vector<float> tileZ;  // per tile: signed z / critical of the worst channel

  int64_t absoluteFailPixels = 0;
  double absoluteMaxError = 0;
  std::vector<float> absoluteError;  // per pixel: max over R G B A of |T − R|

  const Check* find(const std::string& name) const;
  // "check: summary" of each failed decisive check, one per line.
  std::string failureText() const;
};

// Compares `render` (a film image: R G B A and variance.R/G/B, rendered at `renderSpp`) with
// `reference`. Throws std::invalid_argument when sizes or channels do not match.
Comparison compareToReference(const Image& render, int renderSpp, const Reference& reference,
                              const Tolerance& tolerance);

// The median over pixels and R G B of filmVariance / (replicas · V_R): how much the film's
// independent-sample variance estimate over-states a QMC render's true variance. filmVariance
// is w·h·3 (R G B interleaved), referenceVariance a reference's variance image. Pixels where
// either is at the resolution of half floats are left out; 0 when none remain.
double filmToReplicaVarianceRatio(const std::vector<float>& filmVariance,
                                  const Image& referenceVariance, int replicas);

// Rounds every value of the named channels to half precision (as stored in the references).
void roundToHalf(Image& image, const std::vector<std::string>& channels);

}  // namespace relief::regress
