// regress/run, called directly on the tiny two-case suite: forEachCase runs every case once, at
// most `jobs` at a time, in case order on one job, and rethrows the first failed case's
// exception without starting more; a stop request starts none. runSuite updates references,
// then passes (0), fails a changed case (1), and calls a missing reference bad input (2); a
// shard's verdicts are fresh only for its build and its cases' current references.
#include <gtest/gtest.h>

#include <atomic>
#include <mutex>
#include <stdexcept>
#include <thread>

#include "core/error.h"
#include "core/stop.h"
#include "regress/regress_helpers.h"
#include "regress/run.h"
#include "support/cli_helpers.h"

namespace relief::test {
namespace {

using namespace relief::regress;
using nlohmann::json;
namespace fs = std::filesystem;

TEST(RegressForEachCase, RunsEveryCaseOnceAtMostJobsAtATime) {
  for (int jobs : {1, 2, 3}) {
    const size_t count = 7;
    std::vector<std::atomic<int>> runs(count);
    std::atomic<int> running{0}, most{0};
    std::mutex orderMutex;
    std::vector<size_t> order;
    forEachCase(count, jobs, [&](size_t i) {
      const int now = ++running;
      for (int m = most; now > m && !most.compare_exchange_weak(m, now);) {
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
      ++runs[i];
      {
        std::lock_guard<std::mutex> lock(orderMutex);
        order.push_back(i);
      }
      --running;
    });
    for (size_t i = 0; i < count; ++i)
      EXPECT_EQ(runs[i].load(), 1) << "case " << i << ", jobs " << jobs;
    EXPECT_LE(most.load(), jobs) << "jobs " << jobs;
    if (jobs == 1) {
      std::vector<size_t> inOrder(count);
      for (size_t i = 0; i < count; ++i) inOrder[i] = i;
      EXPECT_EQ(order, inOrder) << "one job runs the cases in suite order";
    }
  }
}

TEST(RegressForEachCase, TheFirstFailedCaseIsRethrownAndNoMoreStart) {
  std::vector<size_t> ran;
  try {
    forEachCase(6, 1, [&](size_t i) {
      ran.push_back(i);
      if (i == 2) throw std::runtime_error("case 2");
      if (i == 4) throw std::runtime_error("case 4");
    });
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "case 2");
  }
  EXPECT_EQ(ran, (std::vector<size_t>{0, 1, 2})) << "nothing starts after a failure";
  // With two jobs the first in case order wins, though case 1 fails first.
  std::atomic<bool> zeroStarted{false};
  try {
    forEachCase(2, 2, [&](size_t i) {
      if (i == 1) {
        for (int wait = 0; !zeroStarted && wait < 2000; ++wait)
          std::this_thread::sleep_for(std::chrono::milliseconds(1));
        throw std::runtime_error("case 1");
      }
      zeroStarted = true;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      throw std::runtime_error("case 0");
    });
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "case 0");
  }
}

TEST(RegressForEachCase, AStopRequestStartsNoCase) {
  requestStop();
  size_t ran = 0;
  EXPECT_THROW(forEachCase(3, 2, [&](size_t) { ++ran; }), Interrupted);
  clearStopRequest();
  EXPECT_EQ(ran, 0u);
}

class RegressRun : public ::testing::Test {
 protected:
  void SetUp() override { writeSceneFile(dir_ / "suite.json", tinySuite()); }
  RunOptions options(const std::string& out = "out") const {
    RunOptions o;
    o.suitePath = (dir_ / "suite.json").string();
    o.outDir = (dir_ / out).string();
    o.refsDir = defaultReferencesDir(o.suitePath);
    o.quiet = true;
    o.updateCommand = "relief regress suite.json";
    o.command = "relief regress suite.json -o out";
    return o;
  }
  json results(const std::string& out = "out") const {
    return json::parse(readFileBytes(dir_ / out / "results.json"));
  }
  TempDir dir_{"relief-regress-run"};
};

TEST_F(RegressRun, ATinySuiteReportsPassAndFail) {
  EXPECT_EQ(defaultReferencesDir(options().suitePath), (dir_ / "references").string());
  // No references yet: bad input, after the report that lists both cases.
  EXPECT_EQ(runSuite(options()), 2);
  EXPECT_EQ(results()["results"].size(), 2u);
  EXPECT_TRUE(results()["results"][0]["bad_reference"].get<bool>());

  RunOptions update = options();
  update.update = true;
  EXPECT_EQ(runSuite(update), 0);
  EXPECT_TRUE(fs::exists(dir_ / "references" / "ball-path.mean.exr"));
  EXPECT_EQ(runSuite(options()), 0);
  EXPECT_EQ(results()["failed"], 0);
  EXPECT_TRUE(fs::exists(dir_ / "out" / "report.html"));

  // The whitted case's floor much darker: that case fails, the other passes.
  json suite = tinySuite();
  suite["cases"][1]["patch"] = {{"materials", {{"floor", {{"color", {0.2, 0.2, 0.2}}}}}}};
  writeSceneFile(dir_ / "suite.json", suite);
  EXPECT_EQ(runSuite(options()), 1);
  const json r = results();
  EXPECT_EQ(r["failed"], 1);
  for (const auto& c : r["results"])
    EXPECT_EQ(c["passed"].get<bool>(), c["name"] == "ball-path") << c["name"];
}

TEST_F(RegressRun, ACaseWithoutAReferenceSaysHowToMakeOne) {
  const Suite suite = loadSuite(options().suitePath);
  const std::vector<const RegressionCase*> cases = selectCases(suite, "ball-w*");
  ASSERT_EQ(cases.size(), 1u);
  EXPECT_THROW(selectCases(suite, "nothing-*"), InputError);
  RenderOptions ro;
  ro.quiet = true;
  fs::create_directories(options().outDir);
  const CaseResult r = runCase(*cases[0], options(), ro);
  EXPECT_FALSE(r.passed);
  EXPECT_TRUE(r.badReference);
  EXPECT_FALSE(r.compared);
  EXPECT_NE(r.error.find("run relief regress suite.json --update --filter ball-whitted"),
            std::string::npos)
      << r.error;
  EXPECT_GT(r.seconds, 0) << "the case still renders";
}

TEST_F(RegressRun, ShardVerdictsAreFreshOnlyForTheirBuildAndReferences) {
  RunOptions update = options();
  update.update = true;
  ASSERT_EQ(runSuite(update), 0);
  RunOptions o = options("sharded");
  bool marked = false;
  o.shard = {"0/2", "0-of-2", [](size_t i) { return i % 2 == 0; }, [&] { marked = true; },
             "build-1"};
  EXPECT_EQ(runSuite(o), 0);
  EXPECT_TRUE(marked);
  const json verdicts =
      json::parse(readFileBytes(dir_ / "sharded" / "shards" / "results-0-of-2.json"));
  ASSERT_EQ(verdicts["cases"].size(), 1u) << "only its own case";
  EXPECT_EQ(verdicts["cases"][0]["name"], "ball-path");
  EXPECT_FALSE(fs::exists(dir_ / "sharded" / "report.html")) << "the merge writes the report";

  const Suite suite = loadSuite(o.suitePath);
  const std::vector<const RegressionCase*> mine = {&suite.cases[0]};
  EXPECT_TRUE(shardVerdictsFresh(verdicts, "build-1", mine, o.refsDir));
  EXPECT_FALSE(shardVerdictsFresh(verdicts, "build-2", mine, o.refsDir)) << "another build";
  // A new reference for the case makes its verdict stale.
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  update.filter = "ball-path";
  ASSERT_EQ(runSuite(update), 0);
  EXPECT_FALSE(shardVerdictsFresh(verdicts, "build-1", mine, o.refsDir));
}

}  // namespace
}  // namespace relief::test
