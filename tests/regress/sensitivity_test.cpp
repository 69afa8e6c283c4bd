// The shipped quick suite at its shipped settings, against the shipped references: a 3 %
// change of a material's albedo fails, renders with other seeds pass (noise is not a
// regression), a NaN pixel fails; renders are bit-identical run to run and for 1 vs 2
// threads, and a reference replica is exactly a fresh render at its seed.
//
// DISABLED_SensitivityTable measures the figures quoted in tests/regression/README.md (albedo
// change → detection rate per case, and false positives over seeds); run it with
//   build/test_regress --gtest_also_run_disabled_tests --gtest_filter='*SensitivityTable*'
// (RELIEF_SENSITIVITY_SEEDS=N sets the number of seeds, default 10; RELIEF_SENSITIVITY_CASES a
// --filter-style list of cases; all of them take about half an hour on 2 cores at 5 seeds).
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
  EXPECT_TRUE(changed.find("pixels")->passed) << "no single pixel does";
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
// The measurement behind the README's sensitivity table (minutes; not part of the test run).

TEST_F(RegressSensitivity, DISABLED_SensitivityTable) {
  const char* env = std::getenv("RELIEF_SENSITIVITY_SEEDS");
  const int seeds = env ? std::max(1, std::atoi(env)) : 10;
  const std::vector<double> changes = {0.005, 0.01, 0.02, 0.03};
  std::printf(
      "\nalbedo change -> cases failing out of %d seeds (seeds 1000..); 'unchanged' is\n"
      "the false-positive count, 'sd(z)' the spread of the image-mean z (R G B) over the\n"
      "unchanged renders (1 for a calibrated test)\n",
      seeds);
  std::printf("%-24s %-6s %9s %6s", "case", "albedo", "unchanged", "sd(z)");
  for (double d : changes) std::printf(" %7.1f%%", 100 * d);
  std::printf("\n");
  int falsePositives = 0, runs = 0;
  const char* only = std::getenv("RELIEF_SENSITIVITY_CASES");
  for (const auto& c : suite_->cases) {
    if (only && !matchesFilter(c.name, only)) continue;
    const Reference ref = reference(c.name);
    int unchangedFails = 0;
    double sumZ2 = 0;
    for (int s = 0; s < seeds; ++s) {
      const Comparison cmp = check(c, 1000 + s, ref);
      unchangedFails += !cmp.passed;
      for (int ch = 0; ch < 3; ++ch) sumZ2 += cmp.meanZ[ch] * cmp.meanZ[ch];
    }
    const double sdZ = std::sqrt(sumZ2 / (3.0 * seeds));
    falsePositives += unchangedFails;
    runs += seeds;
    bool any = false;
    for (const char* material : {"ball", "floor"}) {
      const json& m = c.scene["materials"].value(material, json());
      if (!m.is_object() || !m.contains("color") || m.value("type", "") == "conductor") continue;
      any = true;
      std::printf("%-24s %-6s %6d/%-2d %6.2f", c.name.c_str(), material, unchangedFails, seeds,
                  sdZ);
      for (double d : changes) {
        int detected = 0;
        for (int s = 0; s < seeds; ++s)
          detected += !check(withAlbedo(c, material, 1 + d), 1000 + s, ref).passed;
        std::printf(" %5d/%-2d", detected, seeds);
      }
      std::printf("\n");
      std::fflush(stdout);
    }
    if (!any)
      std::printf("%-24s %-6s %6d/%-2d %6.2f   (no albedo to change)\n", c.name.c_str(), "-",
                  unchangedFails, seeds, sdZ);
  }
  std::printf("unchanged renders failing: %d of %d\n", falsePositives, runs);
}

}  // namespace
}  // namespace relief::test
