// The statistics behind `relief regress` on inputs whose distribution is known: normal and
// Student-t quantiles against published values, Šidák / Bonferroni levels, synthetic images
// with Gaussian noise of known σ (an unchanged mean passes for >= 99 % of seeds, a bias of
// k·σ/√N in the image mean fails, the z statistic has unit spread), a local bias caught by the
// tile test only, the firefly guard, the noise check, NaN handling, coverage (alpha)
// mismatches, and the absolute (idiff) mode against a verdict computed by hand — and against
// idiff itself when it is installed.
#include "regress/statistics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <random>

#include "image/image_io.h"
#include "regress/distributions.h"
#include "support/cli_helpers.h"

namespace relief::test {
namespace {

using namespace relief::regress;

TEST(RegressDistributions, NormalQuantileMatchesPublishedValues) {
  EXPECT_NEAR(normalQuantile(0.975), 1.959963984540054, 1e-12);
  EXPECT_NEAR(normalQuantile(0.5), 0.0, 1e-15);
  EXPECT_NEAR(normalQuantile(0.001), -3.090232306167813, 1e-12);
  EXPECT_NEAR(normalQuantile(1e-10), -6.361340902404056, 1e-10);
  EXPECT_NEAR(normalQuantile(1 - 1e-10), 6.361340889697422, 1e-5);  // 1 − 1e-10 is inexact
  EXPECT_NEAR(normalTwoSidedP(1.959963984540054), 0.05, 1e-14);
}

TEST(RegressDistributions, StudentCriticalValuesMatchTables) {
  EXPECT_NEAR(studentTwoSidedCritical(0.05, 10), 2.228138851986, 1e-9);
  EXPECT_NEAR(studentTwoSidedCritical(0.01, 5), 4.032142983557, 1e-9);
  EXPECT_NEAR(studentTwoSidedCritical(0.001, 15), 4.072765195, 1e-7);
  EXPECT_NEAR(studentTwoSidedCritical(0.05, 1), 12.70620473617, 1e-8);
  EXPECT_NEAR(studentTwoSidedP(2.228138851986, 10), 0.05, 1e-11);
  // Very many degrees of freedom: the normal value.
  EXPECT_NEAR(studentTwoSidedCritical(0.05, 1e9), 1.959963984540054, 1e-12);
  EXPECT_NEAR(studentTwoSidedCritical(0.05, 1e6), 1.959963984540054, 1e-5);
}

TEST(RegressDistributions, SidakAndBonferroniLevels) {
  EXPECT_NEAR(perTestLevel(0.05, 1, Correction::Sidak), 0.05, 1e-15);
  EXPECT_NEAR(perTestLevel(0.05, 10, Correction::Sidak), 0.005116196891823701, 1e-15);
  EXPECT_NEAR(perTestLevel(0.05, 10, Correction::Bonferroni), 0.005, 1e-15);
  // 1 − (1 − α)^(1/m) computed without cancellation for tiny levels and many tests (the
  // reference value is −expm1(log1p(−α)/m); the naive formula loses 8 digits here).
  EXPECT_NEAR(perTestLevel(1e-4, 36864, Correction::Sidak) / 2.7128092501549235e-09, 1.0, 1e-12);
  EXPECT_NEAR(familyCriticalZ(0.05, 10, Correction::Sidak), 2.799625219301096, 1e-9);
  EXPECT_NEAR(familyCriticalZ(0.05, 10, Correction::Bonferroni), 2.8070337683438042, 1e-9);
  EXPECT_NEAR(familyCriticalZ(1e-4, 4, Correction::Sidak), 4.214791206125352, 1e-9);
  EXPECT_NEAR(familyCriticalZ(1e-4, 36864, Correction::Sidak), 5.948095130456205, 1e-9);
  EXPECT_NEAR(familyCriticalZ(1e-3, 256, Correction::Sidak), 4.6162056507702385, 1e-9);
}

TEST(RegressDistributions, StudentCriticalValuesMatchClosedFormsInTheFarTail) {
  // ν = 1 (Cauchy): P(|T| > t) = 1 − 2·atan(t)/π, so t = cot(πp/2); ν = 2: P(|T| > t) =
  // 1 − t/√(t² + 2), so t = √(2(1 − p)² / (p(2 − p))). At the per-pixel levels of the suite.
  const double pi = std::acos(-1.0);
  for (double p : {6e-5, 1e-8, 2.7e-9}) {
    EXPECT_NEAR(studentTwoSidedCritical(p, 1) * std::tan(pi * p / 2), 1.0, 1e-9) << p;
    EXPECT_NEAR(studentTwoSidedCritical(p, 2) / std::sqrt(2 * (1 - p) * (1 - p) / (p * (2 - p))),
                1.0, 1e-9)
        << p;
  }
  // 15 degrees of freedom (16 replicas), published (scipy.stats.t.isf) values.
  EXPECT_NEAR(studentTwoSidedCritical(1e-4, 15), 5.239088211754574, 1e-8);
  EXPECT_NEAR(studentTwoSidedCritical(1e-6, 15), 7.903233632699105, 1e-8);
  EXPECT_NEAR(studentTwoSidedCritical(1e-5, 30), 5.299451342153793, 1e-8);
}

TEST(RegressDistributions, BinomialTailAndTheLevelOfACountingTest) {
  EXPECT_NEAR(binomialUpperTail(1, 50, 0.03), 1 - std::pow(0.97, 50), 1e-13);
  EXPECT_NEAR(binomialUpperTail(3, 50, 0.03), 0.18920192463027866, 1e-13);
  EXPECT_NEAR(binomialUpperTail(10, 9216, 1e-3), 0.44104088789333373, 1e-10);
  EXPECT_NEAR(binomialUpperTail(4, 4, 0.5), 1.0 / 16, 1e-15);
  EXPECT_EQ(binomialUpperTail(0, 10, 0.1), 1.0);
  EXPECT_EQ(binomialUpperTail(11, 10, 0.1), 0.0);
  // 96×96 pixels, more than 9 failing fails the check, alpha 1e-4: P(Bin(9216, p) >= 10) =
  // 1e-4 at p = 2.3854088573875605e-4 (scipy.optimize.brentq on scipy.stats.binom.sf), and
  // the Student-t critical value on 15 dof for a quarter of it (four channels).
  const double p = perTestLevelAllowing(1e-4, 9216, 9, Correction::Sidak);
  EXPECT_NEAR(p / 2.3854088573875605e-4, 1.0, 1e-9);
  EXPECT_NEAR(binomialUpperTail(10, 9216, p), 1e-4, 1e-12);
  EXPECT_NEAR(studentTwoSidedCritical(p / 4, 15), 5.512550005498809, 1e-8);
  // Nothing allowed: Šidák / Bonferroni over the tests, as before.
  EXPECT_EQ(perTestLevelAllowing(1e-4, 9216, 0, Correction::Sidak),
            perTestLevel(1e-4, 9216, Correction::Sidak));
  EXPECT_EQ(perTestLevelAllowing(1e-4, 9216, 0, Correction::Bonferroni), 1e-4 / 9216);
  // Any dependence (Markov): alpha·(allowed + 1) / m.
  EXPECT_NEAR(perTestLevelAllowing(1e-4, 9216, 9, Correction::Bonferroni), 1e-3 / 9216, 1e-20);
  // For contrast, Šidák over all 96·96·4 tests as if one failing pixel failed the check: the
  // Student-t value there is 12.4, a pixel twice as far off.
  EXPECT_NEAR(studentTwoSidedCritical(perTestLevel(1e-4, 36864, Correction::Sidak), 15),
              12.414874583998403, 1e-7);
}

// ---------------------------------------------------------------------------------------
// Synthetic renders: every pixel and channel is the true value μ(x, y) plus Gaussian noise of
// known σ; the reference is the mean of K such renders and the variance of that mean is
// estimated from K − 1 degrees of freedom, as an --update computes it. The render's film
// variance over-states σ² by `filmFactor` (a QMC film does), with its own estimation noise.

struct Synthetic {
  int width = 64, height = 64, replicas = 32, spp = 64;
  double sigma = 0.02;
  double filmFactor = 3.0;
  double coverage = 1.0;  // A everywhere
  // A noisy as well: the mean of spp coin flips around 0.5 (an edge pixel), stored and
  // estimated like R G B.
  bool noisyCoverage = false;
};

double trueValue(int x, int y, int c) {
  return 0.2 + 0.3 * double(x) / 64 + 0.1 * double(y) / 64 + 0.05 * c;
}

Reference syntheticReference(const Synthetic& s, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> gauss(0, 1);
  std::chi_squared_distribution<double> chi(s.replicas - 1);
  Reference ref;
  ref.replicas = s.replicas;
  ref.spp = s.spp;
  ref.filmToReplicaVariance = s.filmFactor;
  for (Image* img : {&ref.mean, &ref.variance}) {
    img->width = s.width;
    img->height = s.height;
    img->pixels.assign(size_t(s.width) * s.height * 4, 0.0f);
  }
  ref.mean.channels = {"R", "G", "B", "A"};
  ref.variance.channels = {"variance.R", "variance.G", "variance.B", "variance.A"};
  const double K = s.replicas;
  for (int y = 0; y < s.height; ++y)
    for (int x = 0; x < s.width; ++x) {
      for (int c = 0; c < 3; ++c) {
        ref.mean.at(x, y, c) = float(trueValue(x, y, c) + s.sigma / std::sqrt(K) * gauss(rng));
        ref.variance.at(x, y, c) = float(s.sigma * s.sigma / K * chi(rng) / (K - 1));
      }
      ref.mean.at(x, y, 3) = float(s.coverage);
      if (s.noisyCoverage) {
        const double sigmaA = std::sqrt(0.25 / s.spp);
        ref.mean.at(x, y, 3) = float(0.5 + sigmaA / std::sqrt(K) * gauss(rng));
        ref.variance.at(x, y, 3) = float(sigmaA * sigmaA / K * chi(rng) / (K - 1));
      }
    }
  roundToHalf(ref.mean, ref.mean.channels);
  roundToHalf(ref.variance, ref.variance.channels);
  return ref;
}

Image syntheticRender(const Synthetic& s, uint64_t seed, const double bias[3] = nullptr,
                      double noiseScale = 1.0) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> gauss(0, 1);
  std::chi_squared_distribution<double> chi(s.spp - 1);
  Image img;
  img.width = s.width;
  img.height = s.height;
  img.channels = {"R", "G", "B", "A", "variance.R", "variance.G", "variance.B"};
  img.pixels.assign(size_t(s.width) * s.height * img.channels.size(), 0.0f);
  const double sigma = s.sigma * noiseScale;
  for (int y = 0; y < s.height; ++y)
    for (int x = 0; x < s.width; ++x) {
      for (int c = 0; c < 3; ++c) {
        img.at(x, y, c) = float(trueValue(x, y, c) + (bias ? bias[c] : 0.0) + sigma * gauss(rng));
        img.at(x, y, 4 + c) = float(s.filmFactor * sigma * sigma * chi(rng) / (s.spp - 1));
      }
      img.at(x, y, 3) = float(s.coverage);
      if (s.noisyCoverage) img.at(x, y, 3) = float(0.5 + std::sqrt(0.25 / s.spp) * gauss(rng));
    }
  return img;
}

Tolerance defaultTolerance() {
  return Tolerance{};
}

TEST(RegressStatistics, UnchangedMeanPassesForAtLeast99PercentOfSeeds) {
  const Synthetic s;
  int passed = 0;
  const int seeds = 200;
  for (int seed = 0; seed < seeds; ++seed) {
    const Reference ref = syntheticReference(s, 1000 + seed);
    const Comparison c =
        compareToReference(syntheticRender(s, 5000 + seed), s.spp, ref, defaultTolerance());
    passed += c.passed;
    if (!c.passed) ADD_FAILURE() << "seed " << seed << ":\n" << c.failureText();
  }
  EXPECT_GE(passed, seeds * 99 / 100);
}

TEST(RegressStatistics, MeanZHasUnitSpreadUnderNoChange) {
  // The test is calibrated, not merely permissive: over many seeds the image-mean z of each
  // channel has mean ~0 and standard deviation ~1.
  const Synthetic s;
  double sum = 0, sum2 = 0;
  int count = 0;
  for (int seed = 0; seed < 200; ++seed) {
    const Reference ref = syntheticReference(s, 7000 + seed);
    const Comparison c =
        compareToReference(syntheticRender(s, 9000 + seed), s.spp, ref, defaultTolerance());
    for (int ch = 0; ch < 3; ++ch) {
      sum += c.meanZ[ch];
      sum2 += c.meanZ[ch] * c.meanZ[ch];
      ++count;
    }
  }
  const double mean = sum / count, sd = std::sqrt(sum2 / count - mean * mean);
  EXPECT_NEAR(mean, 0.0, 0.15);
  EXPECT_NEAR(sd, 1.0, 0.1);
}

// The probability that one pixel channel shifted by `shift` true σ fails: |δ + Z| > c·S, with
// δ = shift/√(1 + 1/K), Z standard normal and S² = χ²_{K−1}/(K−1) the replica estimate of σ²
// over σ² (a non-central t): Simpson's rule over the χ² density.
double pixelDetectionProbability(double shift, double critical, int replicas) {
  const double nu = replicas - 1, delta = shift / std::sqrt(1 + 1.0 / replicas);
  const double logNorm = -std::lgamma(nu / 2) - nu / 2 * std::log(2.0);
  auto integrand = [&](double u) {
    if (u <= 0) return 0.0;
    const double density = std::exp(logNorm + (nu / 2 - 1) * std::log(u) - u / 2);
    const double c = critical * std::sqrt(u / nu);
    return density * 0.5 *
           (std::erfc((c - delta) / std::sqrt(2.0)) + std::erfc((c + delta) / std::sqrt(2.0)));
  };
  const int steps = 4000;
  const double top = nu + 40 * std::sqrt(2 * nu), h = top / steps;
  double sum = integrand(0) + integrand(top);
  for (int i = 1; i < steps; ++i) sum += (i % 2 ? 4 : 2) * integrand(i * h);
  return sum * h / 3;
}

TEST(RegressStatistics, PixelCheckIsStudentTOnTheReplicaVariance) {
  // The critical value: Student-t on K − 1 degrees of freedom at the level that keeps "more
  // than pixelsAllowed pixels fail" at alpha, split over the four channels.
  const Synthetic s;
  const Comparison c = compareToReference(syntheticRender(s, 2), s.spp, syntheticReference(s, 1),
                                          defaultTolerance());
  const double pixels = double(s.width) * s.height;
  EXPECT_EQ(c.pixelsAllowed, 4);  // 0.1 % of 4096
  EXPECT_EQ(c.pixelDof, s.replicas - 1);
  EXPECT_NEAR(c.pixelLevel, perTestLevelAllowing(1e-4, pixels, 4, Correction::Sidak), 1e-18);
  EXPECT_NEAR(c.pixelCritical, studentTwoSidedCritical(c.pixelLevel / 4, s.replicas - 1), 1e-9);
  EXPECT_NEAR(c.pixelsExpected, c.pixelLevel * pixels, 1e-9);
}

TEST(RegressStatistics, PixelShiftIsDetectedAtTheRateTheTestStates) {
  // 16 replicas (the suite's), a film that over-states σ² threefold (as QMC films do), an 8×8
  // patch of one channel 7 true σ off. Each shifted pixel must fail with the non-central-t
  // probability, and the pixels check must fail. (A test that divided by the film variance,
  // or used the normal critical value for every test of the image, sees ~none of them.)
  Synthetic s;
  s.replicas = 16;
  const double shift = 7;
  int failing = 0, trials = 0, checkFailed = 0;
  double critical = 0;
  const int draws = 40;
  for (int seed = 0; seed < draws; ++seed) {
    const Reference ref = syntheticReference(s, 21000 + seed);
    Image render = syntheticRender(s, 23000 + seed);
    for (int y = 20; y < 28; ++y)
      for (int x = 30; x < 38; ++x) render.at(x, y, 1) += float(shift * s.sigma);
    const Comparison c = compareToReference(render, s.spp, ref, defaultTolerance());
    critical = c.pixelCritical;
    checkFailed += !c.find("pixels")->passed;
    for (int y = 20; y < 28; ++y)
      for (int x = 30; x < 38; ++x) {
        failing += std::fabs(c.pixelZ[size_t(y) * s.width + x]) > c.pixelCritical;
        ++trials;
      }
  }
  const double expected = pixelDetectionProbability(shift, critical, s.replicas);
  const double se = std::sqrt(expected * (1 - expected) / trials);
  ASSERT_GT(expected, 0.5) << "critical " << critical;
  EXPECT_NEAR(double(failing) / trials, expected, 4 * se + 0.01)
      << failing << " of " << trials << " shifted pixels failed, critical " << critical;
  EXPECT_EQ(checkFailed, draws);
}

TEST(RegressStatistics, PixelCheckFalseAlarmRateIsItsAlpha) {
  // Under "no change", over many draws, the pixels check fails at the rate its level says:
  // with p the per-channel level, a pixel of four noisy channels fails with probability
  // 1 − (1 − p)⁴ and the check when more than pixelsAllowed do (binomial). At alpha = 0.2 so
  // the rate is measurable in a few hundred draws; a test far more conservative than it
  // states (the film variance, or Šidák over every test) fails here as surely as a liberal one.
  // The film states σ² right here (filmFactor 1), so the render's own variance explains
  // (exempts) almost no pixel and the rate is the Student-t test's own.
  Synthetic s;
  s.width = s.height = 32;
  s.replicas = 16;
  s.filmFactor = 1;
  s.noisyCoverage = true;
  Tolerance tol;
  tol.alpha = 0.2;
  tol.passFraction = 0.99;  // 10 of 1024 pixels allowed
  const int draws = 600;
  int failed = 0;
  double sumFailingPixels = 0, pixelLevel = 0;
  int64_t allowed = 0;
  for (int seed = 0; seed < draws; ++seed) {
    const Comparison c = compareToReference(syntheticRender(s, 31000 + seed), s.spp,
                                            syntheticReference(s, 33000 + seed), tol);
    failed += !c.find("pixels")->passed;
    sumFailingPixels += double(c.pixelsFailed);
    pixelLevel = c.pixelLevel;
    allowed = c.pixelsAllowed;
  }
  const double pixels = double(s.width) * s.height;
  const double perPixel = 1 - std::pow(1 - pixelLevel / 4, 4);
  const double expectedRate = binomialUpperTail(double(allowed + 1), pixels, perPixel);
  const double rate = double(failed) / draws;
  const double se = std::sqrt(expectedRate * (1 - expectedRate) / draws);
  EXPECT_EQ(allowed, 10);
  EXPECT_LE(expectedRate, tol.alpha);
  EXPECT_GT(expectedRate, 0.5 * tol.alpha);
  // At most what the level says, and not far below it (a little, for the exemption below).
  EXPECT_LE(rate, expectedRate + 4 * se) << failed << " of " << draws << " draws failed";
  EXPECT_GE(rate, 0.6 * expectedRate) << failed << " of " << draws << " draws failed";
  EXPECT_LE(rate, tol.alpha + 2 * se);
  // The mean count of failing pixels: pixels · perPixel (a Poisson-like count, sd ≈ √mean),
  // a little less where a replica variance that came out low is all that makes |t| large and
  // the render's own variance explains the difference (~7 % of them at this alpha).
  const double meanCount = pixels * perPixel, countSe = std::sqrt(meanCount / draws);
  EXPECT_LE(sumFailingPixels / draws, meanCount + 4 * countSe);
  EXPECT_GE(sumFailingPixels / draws, 0.85 * meanCount - 4 * countSe);
}

TEST(RegressStatistics, PixelsTheReplicasSawConstant) {
  // A region where every replica agreed (variance 0: a sky): the render's own samples decide
  // whether a difference is a rare event they saw (passes) or a changed value (fails).
  const Synthetic s;
  Reference ref = syntheticReference(s, 71);
  Image render = syntheticRender(s, 72);
  for (int y = 0; y < 16; ++y)
    for (int x = 0; x < s.width; ++x)
      for (int c = 0; c < 3; ++c) {
        ref.mean.at(x, y, c) = 0.25f;
        ref.variance.at(x, y, c) = 0;
        render.at(x, y, c) = 0.25f;
        render.at(x, y, 4 + c) = 0;
      }
  // One sample of 2.0 among 64 in five pixels: the mean moves by 1.75/64, and the render's
  // own variance of its mean is ~(1.75/64)².
  for (int x = 3; x < 60; x += 12) {
    render.at(x, 5, 0) = float(0.25 + 1.75 / 64);
    render.at(x, 5, 4) = float(1.75 * 1.75 / 64 / 64);
  }
  const Comparison rare = compareToReference(render, s.spp, ref, defaultTolerance());
  EXPECT_TRUE(rare.find("pixels")->passed) << rare.find("pixels")->summary;
  EXPECT_EQ(rare.pixelsExplained, 5);
  // The sky 3 % brighter in a band of 64 pixels, every sample agreeing: a change.
  for (int x = 0; x < s.width; ++x) render.at(x, 10, 2) = 0.2575f;
  const Comparison changed = compareToReference(render, s.spp, ref, defaultTolerance());
  EXPECT_FALSE(changed.find("pixels")->passed) << changed.find("pixels")->summary;
  EXPECT_GE(changed.pixelsFailed, 64);
}

TEST(RegressStatistics, BiasOfKSigmaOverRootNInTheImageMeanFails) {
  const Synthetic s;
  const double N = double(s.width) * s.height;
  // k = 8: the image mean moves by 8 standard errors of one render's mean (the critical value
  // for alpha 1e-4 over four channels is 4.2), far below the per-pixel noise σ.
  const double shift = 8 * s.sigma / std::sqrt(N);
  ASSERT_LT(shift, s.sigma / 5);
  const double bias[3] = {shift, 0, 0};
  for (int seed = 0; seed < 50; ++seed) {
    const Reference ref = syntheticReference(s, 11000 + seed);
    const Comparison c =
        compareToReference(syntheticRender(s, 13000 + seed, bias), s.spp, ref, defaultTolerance());
    EXPECT_FALSE(c.passed) << "seed " << seed;
    ASSERT_NE(c.find("mean"), nullptr);
    EXPECT_FALSE(c.find("mean")->passed) << "seed " << seed << ": " << c.find("mean")->summary;
    EXPECT_TRUE(c.find("pixels")->passed) << "a per-pixel test cannot see this bias";
    EXPECT_NEAR(c.meanZ[0], 8 / std::sqrt(1 + 1.0 / s.replicas), 4.0);
  }
}

TEST(RegressStatistics, LocalBiasFailsTheTileTest) {
  const Synthetic s;
  Image render = syntheticRender(s, 17);
  const Reference ref = syntheticReference(s, 18);
  // +8σ/√n_tile in one 8×8-pixel tile of the 8×8 grid: the tile's critical value is ~5.1,
  // while the image mean moves by only one standard error.
  const double shift = 8 * s.sigma / 8;
  for (int y = 16; y < 24; ++y)
    for (int x = 40; x < 48; ++x) render.at(x, y, 1) += float(shift);
  const Comparison c = compareToReference(render, s.spp, ref, defaultTolerance());
  EXPECT_FALSE(c.find("tiles")->passed) << c.find("tiles")->summary;
  EXPECT_TRUE(c.find("mean")->passed) << c.find("mean")->summary;
  EXPECT_EQ(c.tilesFailed, 1);
  EXPECT_GT(c.tileZ[size_t(2) * c.tilesX + 5], 1.0f);  // tile (5, 2) is the one marked
}

TEST(RegressStatistics, FireflyTheReplicasMissedIsNoise) {
  // A single sample of value f in one pixel raises the pixel mean by f/n and its own variance
  // estimate to ~(f/n)²: that is noise the replicas happened not to draw, not a bias.
  const Synthetic s;
  const Reference ref = syntheticReference(s, 21);
  Image render = syntheticRender(s, 22);
  const double f = 100.0;
  render.at(10, 10, 0) += float(f / s.spp);
  render.at(10, 10, 4) = float(f * f / (double(s.spp) * s.spp));
  const Comparison c = compareToReference(render, s.spp, ref, defaultTolerance());
  EXPECT_TRUE(c.passed) << c.failureText();
  EXPECT_GE(c.outlierTerms, 1);
  // The same jump without the variance that comes with it is a real change.
  render.at(10, 10, 4) = float(s.filmFactor * s.sigma * s.sigma);
  EXPECT_FALSE(compareToReference(render, s.spp, ref, defaultTolerance()).passed);
}

TEST(RegressStatistics, NoisierRenderFailsTheNoiseCheck) {
  const Synthetic s;
  const Reference ref = syntheticReference(s, 31);
  const Comparison same =
      compareToReference(syntheticRender(s, 32), s.spp, ref, defaultTolerance());
  EXPECT_NEAR(same.noiseRatio, 1.0, 0.1);
  EXPECT_TRUE(same.find("noise")->passed);
  const Comparison noisier =
      compareToReference(syntheticRender(s, 33, nullptr, 1.5), s.spp, ref, defaultTolerance());
  EXPECT_NEAR(noisier.noiseRatio, 2.25, 0.25);
  EXPECT_FALSE(noisier.find("noise")->passed) << noisier.find("noise")->summary;
  EXPECT_FALSE(noisier.passed);
}

TEST(RegressStatistics, NaNPixelFailsAndLeavesTheOtherFiguresFinite) {
  const Synthetic s;
  const Reference ref = syntheticReference(s, 41);
  Image render = syntheticRender(s, 42);
  render.at(5, 7, 1) = NAN;
  render.at(6, 7, 4) = INFINITY;  // a variance channel counts too
  const Comparison c = compareToReference(render, s.spp, ref, defaultTolerance());
  EXPECT_FALSE(c.passed);
  EXPECT_FALSE(c.find("finite")->passed);
  EXPECT_EQ(c.nonFinitePixels, 2);
  EXPECT_EQ(c.firstNonFiniteX, 5);
  EXPECT_EQ(c.firstNonFiniteY, 7);
  EXPECT_NE(c.find("finite")->summary.find("(5, 7)"), std::string::npos);
  // The NaN is kept out of the other checks.
  EXPECT_TRUE(c.find("mean")->passed);
  EXPECT_TRUE(c.find("tiles")->passed);
  for (double z : c.meanZ) EXPECT_TRUE(std::isfinite(z));
  EXPECT_TRUE(std::isnan(c.pixelZ[size_t(7) * s.width + 5]));
}

TEST(RegressStatistics, CoverageMustMatchWhereItIsCertain) {
  Synthetic s;
  Reference ref = syntheticReference(s, 51);
  Image render = syntheticRender(s, 52);
  // Coverage: 1 on the left half, 0 on the right, a partial column at the edge.
  for (int y = 0; y < s.height; ++y)
    for (int x = 0; x < s.width; ++x) {
      const float a = x < 31 ? 1.0f : (x == 31 ? 0.5f : 0.0f);
      ref.mean.at(x, y, 3) = a;
      render.at(x, y, 3) = a;
      ref.variance.at(x, y, 3) = x == 31 ? float(0.25 / s.spp / s.replicas) : 0.0f;
    }
  EXPECT_TRUE(compareToReference(render, s.spp, ref, defaultTolerance()).find("coverage")->passed);

  // At the edge coverage is uncertain: a different fraction there is not a mismatch.
  Image edge = render;
  edge.at(31, 20, 3) = 0.45f;
  edge.at(30, 21, 3) = 0.98f;  // next to the partial column: not certain either
  const Comparison e = compareToReference(edge, s.spp, ref, defaultTolerance());
  EXPECT_TRUE(e.find("coverage")->passed) << e.find("coverage")->summary;

  // Inside the object a hole is a mismatch, and so is a speck in the empty background.
  Image hole = render;
  hole.at(10, 10, 3) = 0.0f;
  hole.at(50, 40, 3) = 1.0f / 64;
  const Comparison h = compareToReference(hole, s.spp, ref, defaultTolerance());
  EXPECT_FALSE(h.find("coverage")->passed);
  EXPECT_EQ(h.coverageMismatchPixels, 2);
  EXPECT_FALSE(h.passed);
  Tolerance allowTwo;
  allowTwo.coverageMismatches = 2;
  EXPECT_TRUE(compareToReference(hole, s.spp, ref, allowTwo).find("coverage")->passed);
}

TEST(RegressStatistics, ConstantRegionsCompareExactlyAfterHalfRounding) {
  // A sky every sample agrees on: the float render and the half reference differ by the
  // rounding, which must not read as an infinitely significant change.
  Synthetic s;
  Reference ref = syntheticReference(s, 61);
  Image render = syntheticRender(s, 62);
  for (int y = 0; y < 16; ++y)
    for (int x = 0; x < s.width; ++x)
      for (int c = 0; c < 3; ++c) {
        const float sky = 0.2f + 0.0123456f * float(c);
        render.at(x, y, c) = sky;
        render.at(x, y, 4 + c) = 0;
        ref.mean.at(x, y, c) = sky;
        ref.variance.at(x, y, c) = 0;
      }
  roundToHalf(ref.mean, ref.mean.channels);
  const Comparison c = compareToReference(render, s.spp, ref, defaultTolerance());
  EXPECT_TRUE(c.passed) << c.failureText();
  for (int x = 0; x < s.width; ++x) EXPECT_EQ(c.pixelZ[size_t(3) * s.width + x], 0.0f);
}

// ---------------------------------------------------------------------------------------
// Absolute mode: idiff's rule, computed by hand on a 10×10 image.

struct AbsoluteCase {
  Image render;
  Reference ref;
};

AbsoluteCase absoluteCase() {
  AbsoluteCase a;
  const int w = 10, h = 10;
  a.ref.replicas = 8;
  a.ref.spp = 4;
  for (Image* img : {&a.ref.mean, &a.ref.variance}) {
    img->width = w;
    img->height = h;
    img->pixels.assign(size_t(w) * h * 4, 0.0f);
  }
  a.ref.mean.channels = {"R", "G", "B", "A"};
  a.ref.variance.channels = {"variance.R", "variance.G", "variance.B", "variance.A"};
  a.render.width = w;
  a.render.height = h;
  a.render.channels = {"R", "G", "B", "A", "variance.R", "variance.G", "variance.B"};
  a.render.pixels.assign(size_t(w) * h * 7, 0.0f);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < 4; ++c) {
        const float v = c == 3 ? 1.0f : 0.5f;  // exact in half
        a.ref.mean.at(x, y, c) = v;
        a.render.at(x, y, c) = v;
      }
  // Three pixels off by 0.03125 (exact in half) in one channel, one by 0.0078125.
  a.render.at(1, 1, 0) += 0.03125f;
  a.render.at(2, 5, 1) -= 0.03125f;
  a.render.at(7, 3, 2) += 0.03125f;
  a.render.at(9, 9, 0) += 0.0078125f;
  return a;
}

Tolerance absolute(double fail, double failPercent, double hardFail = INFINITY) {
  Tolerance t;
  t.mode = Tolerance::Mode::Absolute;
  t.fail = fail;
  t.failPercent = failPercent;
  t.hardFail = hardFail;
  t.meanTolerance = 1;  // isolate the idiff rule
  return t;
}

TEST(RegressStatistics, AbsoluteModeFollowsIdiffsRule) {
  const AbsoluteCase a = absoluteCase();
  // By hand: with -fail 0.016, 3 of 100 pixels fail (3 %): FAIL for -failpercent 1 or 2,
  // PASS for -failpercent 3 (idiff fails only when nfail > failpercent % of the pixels) or 5.
  struct Expect {
    double fail, percent, hard;
    bool pass;
    int64_t failing;
  } expectations[] = {
      {0.016, 1, INFINITY, false, 3},  {0.016, 2, INFINITY, false, 3},
      {0.016, 3, INFINITY, true, 3},   {0.016, 5, INFINITY, true, 3},
      {0.005, 3, INFINITY, false, 4},  {0.005, 4, INFINITY, true, 4},
      {0.016, 5, 0.03, false, 3},      {0.016, 5, 0.04, true, 3},
      {0.03125, 0, INFINITY, true, 0},  // a difference equal to -fail does not fail
  };
  for (const auto& e : expectations) {
    const Comparison c =
        compareToReference(a.render, 4, a.ref, absolute(e.fail, e.percent, e.hard));
    ASSERT_NE(c.find("absolute"), nullptr);
    EXPECT_EQ(c.absoluteFailPixels, e.failing) << "fail " << e.fail;
    EXPECT_EQ(c.passed, e.pass) << "fail " << e.fail << " failpercent " << e.percent << " hardfail "
                                << e.hard << ": " << c.find("absolute")->summary;
    EXPECT_NEAR(c.absoluteMaxError, 0.03125, 1e-9);
    // The statistical checks are reported, not decisive, in this mode.
    EXPECT_FALSE(c.find("mean")->decisive);
  }
}

TEST(RegressStatistics, AbsoluteModeAgreesWithIdiffWhenInstalled) {
  if (std::system("command -v idiff > /dev/null 2>&1") != 0)
    GTEST_SKIP() << "idiff (openimageio-tools) is not installed; the hand-computed verdicts "
                    "above still apply";
  const AbsoluteCase a = absoluteCase();
  TempDir dir("relief-idiff");
  Image renderRgba;
  renderRgba.width = a.render.width;
  renderRgba.height = a.render.height;
  renderRgba.channels = {"R", "G", "B", "A"};
  for (int y = 0; y < a.render.height; ++y)
    for (int x = 0; x < a.render.width; ++x)
      for (int c = 0; c < 4; ++c) renderRgba.pixels.push_back(a.render.at(x, y, c));
  writeImage(renderRgba, (dir / "render.exr").string());
  writeImage(a.ref.mean, (dir / "reference.exr").string());
  for (const auto& [fail, percent] : std::vector<std::pair<double, double>>{
           {0.016, 1}, {0.016, 3}, {0.005, 3}, {0.005, 4}, {0.05, 0}}) {
    const std::string cmd = "idiff -q -fail " + std::to_string(fail) + " -failpercent " +
                            std::to_string(percent) + " -warn 1 " +
                            (dir / "reference.exr").string() + " " + (dir / "render.exr").string() +
                            " > /dev/null 2>&1";
    const int status = std::system(cmd.c_str());
    ASSERT_TRUE(WIFEXITED(status));
    const bool idiffPasses = WEXITSTATUS(status) < 2;  // 0 ok, 1 warning, 2 failure
    const Comparison c = compareToReference(a.render, 4, a.ref, absolute(fail, percent));
    EXPECT_EQ(c.passed, idiffPasses) << cmd;
  }
}

}  // namespace
}  // namespace relief::test
