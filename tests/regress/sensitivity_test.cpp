// The shipped quick suite at its shipped settings, against the shipped references: a 3 %
// change of a material's albedo fails, renders with other seeds pass (noise is not a
// regression), a NaN pixel fails; renders are bit-identical run to run and for 1 vs 2
// threads, and a reference replica is exactly a fresh render at its seed.
//
// DISABLED_SensitivityTable measures the power table of tests/regression/README.md: per case,
// unchanged renders (false positives, at the shipped alpha and at 0.01 and 0.1 where a rate is
// measurable), a 16×16 patch 5 % brighter, a shadow edge moved by 2 pixels, and every albedo
// 1 % and 3 % brighter; run it with
//   nice build/test_regress --gtest_also_run_disabled_tests --gtest_filter='*SensitivityTable*'
// (RELIEF_SENSITIVITY_SEEDS=N unchanged renders per case, seeds 1000.., default 18; the patch
// and the edge are applied to those renders; RELIEF_SENSITIVITY_ALBEDO_SEEDS=M of them also
// rendered with the albedos changed, default 3; RELIEF_SENSITIVITY_CASES a --filter-style list
// of cases. The defaults: ~430 renders, ~16 CPU minutes.)
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <cstring>

#include "regress/reference.h"
#include "regress/suite.h"
#include "support/cli_helpers.h"

namespace relief::test {
namespace {

using namespace relief::regress;
using nlohmann::json;

class RegressSensitivity : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    suite_ = new Suite(loadSuite(sourcePath("tests/regression/suite.json")));
  }
  static void TearDownTestSuite() {
    delete suite_;
    suite_ = nullptr;
  }
  static const RegressionCase& find(const std::string& name) {
    for (const auto& c : suite_->cases)
      if (c.name == name) return c;
    ADD_FAILURE() << "no case " << name << " in the quick suite";
    return suite_->cases.front();
  }
  static Reference reference(const std::string& name) {
    const auto ref = loadReference(sourcePath("tests/regression/references"), name);
    if (!ref) {
      ADD_FAILURE() << "no shipped reference for " << name;
      return {};
    }
    return ref->data;
  }
  static Comparison check(const RegressionCase& c, uint32_t seed, const Reference& ref,
                          Image* keep = nullptr) {
    RenderOptions options;
    options.quiet = true;
    CaseRender r = renderCase(c, seed, options);
    if (keep) *keep = r.image;
    return compareToReference(r.image, c.spp, ref, c.tolerance);
  }
  static Suite* suite_;
};
Suite* RegressSensitivity::suite_ = nullptr;

// The case with one material's albedo ("color") scaled by `factor` in the scene.
RegressionCase withAlbedo(RegressionCase c, const std::string& material, double factor) {
  json& color = c.scene["materials"][material]["color"];
  if (color.is_number()) color = color.get<double>() * factor;
  for (auto& v : color)
    if (v.is_number()) v = v.get<double>() * factor;
  return c;
}

TEST_F(RegressSensitivity, AlbedoChangedByThreePercentFails) {
  // The plastic ball of the studio scene, its diffuse albedo 3 % brighter: an error a fixed
  // idiff threshold tuned not to flag this case's noise would not see.
  const RegressionCase& c = find("plastic-path");
  const Reference ref = reference(c.name);
  const Comparison changed = check(withAlbedo(c, "ball", 1.03), c.seed, ref);
  EXPECT_FALSE(changed.passed);
  EXPECT_FALSE(changed.find("mean")->passed && changed.find("tiles")->passed)
      << "the aggregate tests see it: " << changed.find("mean")->summary << "\n"
      << changed.find("tiles")->summary;
  // (Since next-event estimation samples both of the studio's lights, its pixels are quiet
  // enough that the per-pixel test sees a 3 % change too; before, only the aggregates did.)
  // The floor (diffuse) of the flagship scene, 3 % darker.
  const RegressionCase& f = find("flagship-bump");
  EXPECT_FALSE(check(withAlbedo(f, "floor", 0.97), f.seed, reference(f.name)).passed);
}

TEST_F(RegressSensitivity, OtherSeedsPass) {
  // Noise is not a regression. Every shipped case at two seeds it was not rendered with (the
  // README's table has the false-positive rate over many more).
  for (const auto& c : suite_->cases) {
    const Reference ref = reference(c.name);
    for (uint32_t seed : {101u, 202u}) {
      const Comparison cmp = check(c, seed, ref);
      EXPECT_TRUE(cmp.passed) << c.name << " seed " << seed << ":\n" << cmp.failureText();
    }
  }
}

TEST_F(RegressSensitivity, NaNPixelFails) {
  const RegressionCase& c = find("diffuse-path");
  const Reference ref = reference(c.name);
  Image render;
  ASSERT_TRUE(check(c, c.seed, ref, &render).passed);
  render.at(40, 30, render.channelIndex("G")) = std::numeric_limits<float>::quiet_NaN();
  const Comparison cmp = compareToReference(render, c.spp, ref, c.tolerance);
  EXPECT_FALSE(cmp.passed);
  EXPECT_FALSE(cmp.find("finite")->passed);
  EXPECT_EQ(cmp.nonFinitePixels, 1);
}

TEST_F(RegressSensitivity, RendersAreBitIdenticalRunToRunAndForOneAndTwoThreads) {
  for (const char* name : {"flagship-displacement", "dielectric-path"}) {
    const RegressionCase& c = find(name);
    RenderOptions one, two;
    one.quiet = two.quiet = true;
    one.threads = 1;
    two.threads = 2;
    const Image a = renderCase(c, c.seed, two).image;
    const Image b = renderCase(c, c.seed, two).image;
    const Image d = renderCase(c, c.seed, one).image;
    EXPECT_TRUE(bitIdentical(a, b)) << name << ": two runs differ";
    EXPECT_TRUE(bitIdentical(a, d)) << name << ": 1 and 2 threads differ";
  }
}

TEST_F(RegressSensitivity, ReplicaIsAFreshRenderAtItsSeed) {
  // renderReference re-renders one set-up with the seed changed; the result must be what a
  // fresh load at that seed gives, bit for bit (the mean of four replicas, as stored).
  RegressionCase c = find("flagship-normal");
  c.replicas = 4;
  c.spp = 8;
  c.overrides.spp = 8;
  RenderOptions options;
  options.quiet = true;
  const ReferenceSet ref = renderReference(c, options);
  std::vector<Image> fresh;
  for (int k = 0; k < 4; ++k) fresh.push_back(renderCase(c, kReferenceSeedBase + k, options).image);
  Image mean = ref.data.mean;
  const char* names[4] = {"R", "G", "B", "A"};
  for (int y = 0; y < mean.height; ++y)
    for (int x = 0; x < mean.width; ++x)
      for (int ch = 0; ch < 4; ++ch) {
        double m = 0;
        for (int k = 0; k < 4; ++k) {
          const double v = fresh[k].at(x, y, fresh[k].channelIndex(names[ch]));
          m += (v - m) / (k + 1);  // the same Welford update
        }
        mean.at(x, y, ch) = float(m);
      }
  roundToHalf(mean, {"R", "G", "B", "A"});
  EXPECT_TRUE(bitIdentical(mean, ref.data.mean));
}

// ---------------------------------------------------------------------------------------
// The measurement behind the README's power table (minutes; not part of the test run).

// Every material's albedo ("color") scaled by `factor`: a global change.
RegressionCase withGlobalAlbedo(RegressionCase c, double factor) {
  std::vector<std::string> coloured;
  for (const auto& [name, material] : c.scene["materials"].items())
    if (material.is_object() && material.contains("color")) coloured.push_back(name);
  for (const auto& name : coloured) c = withAlbedo(std::move(c), name, factor);
  return c;
}

// R G B (and their variances, as for a 5 % brighter material) of a w × h patch times `factor`.
Image withBrighterPatch(Image image, int x0, int y0, int w, int h, double factor) {
  const int channels[] = {image.channelIndex("R"), image.channelIndex("G"),
                          image.channelIndex("B")};
  const int variances[] = {image.channelIndex("variance.R"), image.channelIndex("variance.G"),
                           image.channelIndex("variance.B")};
  for (int y = y0; y < y0 + h; ++y)
    for (int x = x0; x < x0 + w; ++x)
      for (int c = 0; c < 3; ++c) {
        image.at(x, y, channels[c]) *= float(factor);
        image.at(x, y, variances[c]) *= float(factor * factor);
      }
  return image;
}

// A window around a shadow edge on the floor, and the move of its content: pixel (x, y) of
// the window takes the render's (x − dx, y − dy), every channel with it.
struct EdgeMove {
  int x0, y0, x1, y1, dx, dy;
};

// Per scene, picked on the reference images: floor only (no silhouette, caustic or horizon
// in the window or the 2 pixels it draws from), the move across the edge.
EdgeMove shadowEdgeMove(const RegressionCase& c) {
  if (c.name.rfind("flagship-", 0) == 0)
    return {4, 42, 36, 58, 0, 2};  // the sun's shadow band, left of the ball: down
  if (c.name == "emissive-path") return {8, 70, 40, 86, 0, 2};  // the lamp's, its lower edge
  if (c.name == "point-whitted-absolute") return {16, 66, 48, 82, 0, 2};  // the point light's
  return {8, 60, 28, 80, 2, 0};  // the studio's soft shadow, its left end: to the right
}

Image withEdgeMoved(Image image, const EdgeMove& m) {
  const Image source = image;
  const int nc = int(image.channels.size());
  for (int y = m.y0; y < m.y1; ++y)
    for (int x = m.x0; x < m.x1; ++x)
      for (int c = 0; c < nc; ++c) image.at(x, y, c) = source.at(x - m.dx, y - m.dy, c);
  return image;
}

TEST_F(RegressSensitivity, DISABLED_SensitivityTable) {
  auto envInt = [](const char* name, int fallback) {
    const char* v = std::getenv(name);
    return v ? std::max(0, std::atoi(v)) : fallback;
  };
  const int seeds = std::max(1, envInt("RELIEF_SENSITIVITY_SEEDS", 18));
  const int albedoSeeds = std::min(seeds, envInt("RELIEF_SENSITIVITY_ALBEDO_SEEDS", 3));
  const char* only = std::getenv("RELIEF_SENSITIVITY_CASES");
  // Besides the shipped alpha, the unchanged renders are judged at larger alphas, where a
  // false-positive rate is measurable in a few hundred runs.
  const double calibrationAlphas[] = {0.01, 0.1};
  constexpr int kCalibration = 2;
  const char* kChecks[] = {"pixels", "mean", "tiles"};
  std::printf(
      "\nseeds 1000..%d against the shipped references; patch, edge: %d renders, albedo: %d\n"
      "| case | unchanged | failing px (expected) | 16x16 patch +5%% | shadow edge 2 px | "
      "albedo +1%% | albedo +3%% | alpha 0.01: pixels mean tiles | alpha 0.1: pixels mean "
      "tiles |\n|---|---|---|---|---|---|---|---|---|\n",
      1000 + seeds - 1, seeds, albedoSeeds);
  int runs = 0, nullFails = 0;
  int calibrationRuns = 0, calibrationFails[kCalibration][3] = {};
  int calibrationAny[kCalibration] = {};
  for (const auto& c : suite_->cases) {
    if (only && !matchesFilter(c.name, only)) continue;
    const Reference ref = reference(c.name);
    const bool statistical = c.tolerance.mode == Tolerance::Mode::Statistical;
    int unchanged = 0, patch = 0, patchPixels = 0, patchTiles = 0, edge = 0, edgePixels = 0,
        edgeTiles = 0;
    int albedo1 = 0, albedo3 = 0;
    double failingPixels = 0, expectedPixels = 0;
    int caseCalibration[kCalibration][3] = {};
    const EdgeMove move = shadowEdgeMove(c);
    RenderOptions options;
    options.quiet = true;
    for (int s = 0; s < seeds; ++s) {
      const uint32_t seed = 1000 + s;
      const Image render = renderCase(c, seed, options).image;
      const Comparison same = compareToReference(render, c.spp, ref, c.tolerance);
      unchanged += !same.passed;
      failingPixels += double(same.pixelsFailed);
      expectedPixels = same.pixelsExpected;
      if (statistical) {
        ++calibrationRuns;
        for (int a = 0; a < kCalibration; ++a) {
          Tolerance tol = c.tolerance;
          tol.alpha = calibrationAlphas[a];
          const Comparison cmp = compareToReference(render, c.spp, ref, tol);
          bool any = false;
          for (int k = 0; k < 3; ++k) {
            const bool failed = !cmp.find(kChecks[k])->passed;
            caseCalibration[a][k] += failed;
            calibrationFails[a][k] += failed;
            any = any || failed;
          }
          calibrationAny[a] += any;
        }
      }
      const Comparison p = compareToReference(
          withBrighterPatch(render, (c.width - 16) / 2, (c.height - 16) / 2, 16, 16, 1.05), c.spp,
          ref, c.tolerance);
      patch += !p.passed;
      patchPixels += !p.find("pixels")->passed;
      patchTiles += !p.find("tiles")->passed;
      const Comparison e = compareToReference(withEdgeMoved(render, move), c.spp, ref, c.tolerance);
      edge += !e.passed;
      edgePixels += !e.find("pixels")->passed;
      edgeTiles += !e.find("tiles")->passed;
      if (s < albedoSeeds) {
        albedo1 += !check(withGlobalAlbedo(c, 1.01), seed, ref).passed;
        albedo3 += !check(withGlobalAlbedo(c, 1.03), seed, ref).passed;
      }
    }
    runs += seeds;
    nullFails += unchanged;
    std::printf(
        "| %s%s | %d/%d | %.2f (%.2f) | %d/%d (pixels %d, tiles %d) | %d/%d (pixels %d, tiles %d) "
        "| %d/%d | %d/%d |",
        c.name.c_str(), statistical ? "" : " (idiff rule)", unchanged, seeds, failingPixels / seeds,
        expectedPixels, patch, seeds, patchPixels, patchTiles, edge, seeds, edgePixels, edgeTiles,
        albedo1, albedoSeeds, albedo3, albedoSeeds);
    for (int a = 0; a < kCalibration; ++a)
      if (statistical)
        std::printf(" %d %d %d |", caseCalibration[a][0], caseCalibration[a][1],
                    caseCalibration[a][2]);
      else
        std::printf(" - |");
    std::printf("\n");
    std::fflush(stdout);
  }
  std::printf("unchanged renders failing at the shipped alpha: %d of %d\n", nullFails, runs);
  for (int a = 0; a < kCalibration; ++a)
    std::printf(
        "alpha %g, %d statistical runs: pixels %d (%.3f), mean %d (%.3f), tiles %d (%.3f); any of "
        "them %d\n",
        calibrationAlphas[a], calibrationRuns, calibrationFails[a][0],
        calibrationFails[a][0] / std::max(1.0, double(calibrationRuns)), calibrationFails[a][1],
        calibrationFails[a][1] / std::max(1.0, double(calibrationRuns)), calibrationFails[a][2],
        calibrationFails[a][2] / std::max(1.0, double(calibrationRuns)), calibrationAny[a]);
}

}  // namespace
}  // namespace relief::test
