// `relief regress` end to end through the built binary, on a tiny two-case suite: --update then
// a run passes (exit 0) with report.html, junit.xml, results.json and the images; a changed
// scene fails (exit 1) and is listed first; a stale reference fails its case, a missing or
// corrupt one is bad input (exit 2, after the report); bad input exits 2 naming the file;
// --update --filter touches only that case's files and prints how the reference changed; a
// slow case is flagged, not failed; --jobs 2 gives the same figures.
#include <gtest/gtest.h>

#include <fstream>
#include <thread>

#include "regress/regress_helpers.h"
#include "support/cli_helpers.h"

namespace relief::test {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

class RegressCli : public ::testing::Test {
 protected:
  TempDir dir_{"relief-regress"};
  std::string suitePath() const { return (dir_ / "suite.json").string(); }
  fs::path refs() const { return dir_ / "references"; }
  fs::path out() const { return dir_ / "out"; }
  void writeSuite(const json& suite) { writeSceneFile(dir_ / "suite.json", suite); }
  ProcessResult update(const std::vector<std::string>& extra = {}) {
    std::vector<std::string> args = {"regress", suitePath(), "--update"};
    args.insert(args.end(), extra.begin(), extra.end());
    return runRelief(args, 120);
  }
  ProcessResult run(const std::vector<std::string>& extra = {}) {
    std::vector<std::string> args = {"regress", suitePath(), "-o", out().string()};
    args.insert(args.end(), extra.begin(), extra.end());
    return runRelief(args, 120);
  }
};

TEST_F(RegressCli, UpdateThenRunPassesAndWritesTheReport) {
  writeSuite(tinySuite());
  const ProcessResult u = update();
  ASSERT_EQ(u.exitCode, 0) << u.describe();
  EXPECT_EQ(countOf(u.out, "new reference"), 2u) << u.out;
  for (const char* name : {"ball-path", "ball-whitted"})
    for (const char* ext : {".mean.exr", ".var.exr", ".json"})
      EXPECT_TRUE(fs::exists(refs() / (std::string(name) + ext))) << name << ext;
  const json info = json::parse(readFileBytes(refs() / "ball-path.json"));
  EXPECT_EQ(info["replicas"], 8);
  EXPECT_EQ(info["reference_spp"], 64);
  EXPECT_EQ(info["settings"]["spp"], 8);
  EXPECT_GT(info["timed_s"].get<double>(), 0.0);
  EXPECT_EQ(info["relief_version"], RELIEF_VERSION);
  EXPECT_EQ(info["scene_hash"].get<std::string>().size(), 16u);

  const ProcessResult r = run();
  ASSERT_EQ(r.exitCode, 0) << r.describe();
  EXPECT_NE(r.out.find("2 passed, 0 failed"), std::string::npos) << r.out;
  const std::string html = readFileBytes(out() / "report.html");
  EXPECT_NE(html.find("PASSED"), std::string::npos);
  EXPECT_NE(html.find("ball-path"), std::string::npos);
  EXPECT_NE(html.find("ball-whitted"), std::string::npos);
  EXPECT_EQ(countOf(html, "<img "), 8u) << "reference, render, z map and tile map per case";
  EXPECT_EQ(html.find("http://"), std::string::npos) << "no external resources";
  EXPECT_EQ(html.find("https://"), std::string::npos) << "no external resources";
  for (const char* name : {"ball-path", "ball-whitted"})
    for (const char* kind : {".reference.png", ".render.png", ".zmap.png", ".tiles.png"})
      EXPECT_TRUE(fs::exists(out() / "images" / (std::string(name) + kind))) << name << kind;
  EXPECT_TRUE(fs::exists(out() / "renders" / "ball-path.exr"));

  const std::string junit = readFileBytes(out() / "junit.xml");
  EXPECT_NE(junit.find("<testsuite name=\"relief-regress.tiny\" tests=\"2\" failures=\"0\""),
            std::string::npos)
      << junit;
  EXPECT_NE(junit.find("<testcase name=\"ball-path\" classname=\"regress.tiny\" time=\""),
            std::string::npos);
  EXPECT_EQ(junit.find("<failure"), std::string::npos);

  const json results = json::parse(readFileBytes(out() / "results.json"));
  EXPECT_EQ(results["cases"], 2);
  EXPECT_EQ(results["failed"], 0);
  // finite, coverage, surface (the reference was made with the centre-ray channels), pixels,
  // mean, tiles, noise, mean_tol.
  EXPECT_EQ(results["results"][0]["checks"].size(), 8u);
  EXPECT_EQ(results["results"][0]["figures"]["surface_mismatch_pixels"], 0);
  EXPECT_GT(results["results"][0]["figures"]["surface_certain_pixels"], 0);

  // Two cases side by side: the same verdicts and figures (renders are deterministic).
  const ProcessResult parallel = runRelief(
      {"regress", suitePath(), "-o", (dir_ / "out2").string(), "--jobs", "2", "--quiet"}, 120);
  ASSERT_EQ(parallel.exitCode, 0) << parallel.describe();
  const json again = json::parse(readFileBytes(dir_ / "out2" / "results.json"));
  for (int i = 0; i < 2; ++i)
    EXPECT_EQ(again["results"][i]["figures"], results["results"][i]["figures"]) << i;
}

TEST_F(RegressCli, ChangedSceneFailsAndIsListedFirst) {
  json suite = tinySuite();
  writeSuite(suite);
  ASSERT_EQ(update().exitCode, 0);
  // The whitted case's floor much darker: a real change, plain even at 8 spp.
  suite["cases"][1]["patch"] = {{"materials", {{"floor", {{"color", {0.2, 0.2, 0.2}}}}}}};
  writeSuite(suite);
  const ProcessResult r = run();
  EXPECT_EQ(r.exitCode, 1) << r.describe();
  EXPECT_NE(r.err.find("FAIL ball-whitted"), std::string::npos) << r.err;
  EXPECT_NE(r.out.find("1 passed, 1 failed"), std::string::npos) << r.out;
  const std::string html = readFileBytes(out() / "report.html");
  const size_t failing = html.find("<section class=\"case fail\" id=\"case-ball-whitted\"");
  const size_t passing = html.find("<section class=\"case pass\" id=\"case-ball-path\"");
  ASSERT_NE(failing, std::string::npos);
  ASSERT_NE(passing, std::string::npos);
  EXPECT_LT(failing, passing) << "failing cases come first";
  EXPECT_LT(html.find(">FAILED<"), failing) << "the summary is at the top";
  EXPECT_NE(html.find("--update --filter ball-whitted"), std::string::npos)
      << "the report says how to accept an intended change";
  const std::string junit = readFileBytes(out() / "junit.xml");
  EXPECT_NE(junit.find("failures=\"1\""), std::string::npos);
  EXPECT_EQ(countOf(junit, "<failure message=\""), 1u);
}

// A missing, incomplete or unreadable reference is bad input: exit 2, after the report that
// lists the case; a stale one (other settings) fails its case, exit 1.
TEST_F(RegressCli, MissingReferenceIsBadInputAndStaleReferenceFailsTheCase) {
  json suite = tinySuite();
  writeSuite(suite);
  ProcessResult r = run();
  EXPECT_EQ(r.exitCode, 2) << r.describe();
  EXPECT_NE(r.err.find("no reference"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("--update --filter ball-path"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("2 cases without a usable reference: exit 2"), std::string::npos) << r.err;
  EXPECT_TRUE(fs::exists(out() / "report.html"));
  EXPECT_TRUE(json::parse(readFileBytes(out() / "results.json"))["results"][0]["bad_reference"]);

  ASSERT_EQ(update().exitCode, 0);
  suite["cases"][0]["spp"] = 16;
  writeSuite(suite);
  r = run();
  EXPECT_EQ(r.exitCode, 1) << r.describe();
  EXPECT_NE(r.err.find("other settings (spp 8 -> 16)"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("FAIL ball-whitted"), std::string::npos) << "only the changed case fails";
}

TEST_F(RegressCli, CorruptOrIncompleteReferenceIsBadInput) {
  writeSuite(tinySuite());
  ASSERT_EQ(update().exitCode, 0);
  const std::string info = readFileBytes(refs() / "ball-path.json");
  // Not JSON.
  writeTextFile(refs() / "ball-path.json", "{\"replicas\": 8,,");
  ProcessResult r = run({"--quiet"});
  EXPECT_EQ(r.exitCode, 2) << r.describe();
  EXPECT_NE(r.err.find((refs() / "ball-path.json").string() + ":1:"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("FAIL ball-path"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("FAIL ball-whitted"), std::string::npos) << r.err;
  // A truncated image.
  writeTextFile(refs() / "ball-path.json", info);
  const std::string mean = readFileBytes(refs() / "ball-path.mean.exr");
  writeTextFile(refs() / "ball-path.mean.exr", mean.substr(0, mean.size() / 2));
  r = run({"--quiet"});
  EXPECT_EQ(r.exitCode, 2) << r.describe();
  EXPECT_NE(r.err.find("ball-path.mean.exr"), std::string::npos) << r.err;
  // A missing third file.
  writeTextFile(refs() / "ball-path.mean.exr", mean);
  fs::remove(refs() / "ball-path.var.exr");
  r = run({"--quiet"});
  EXPECT_EQ(r.exitCode, 2) << r.describe();
  EXPECT_NE(r.err.find("ball-path.var.exr: missing"), std::string::npos) << r.err;
  // The same through shards and --merge: each shard exits 0, the merge 2.
  const fs::path sharded = dir_ / "sharded";
  for (const char* shard : {"0/2", "1/2"})
    EXPECT_EQ(
        runRelief({"regress", suitePath(), "-o", sharded.string(), "--shard", shard, "--quiet"},
                  120)
            .exitCode,
        0);
  r = runRelief({"regress", "--merge", sharded.string()});
  EXPECT_EQ(r.exitCode, 2) << r.describe();
}

TEST_F(RegressCli, BadInputExitsTwoNamingTheFile) {
  // Not JSON.
  writeTextFile(dir_ / "suite.json", "{\"cases\": [\n  {\"name\": \"a\",, }\n]}\n");
  ProcessResult r = run();
  EXPECT_EQ(r.exitCode, 2) << r.describe();
  EXPECT_NE(r.err.find("suite.json:2:"), std::string::npos) << r.err;

  // A misspelt tolerance key.
  json suite = tinySuite();
  suite["cases"][0]["tolerance"] = {{"pass_fractoin", 0.9}};
  writeSuite(suite);
  r = run();
  EXPECT_EQ(r.exitCode, 2) << r.describe();
  EXPECT_NE(r.err.find("suite.json: case 'ball-path': tolerance: unknown key \"pass_fractoin\""),
            std::string::npos)
      << r.err;

  // A scene file that does not exist.
  suite = tinySuite();
  suite["cases"][0]["scene"] = "missing.json";
  writeSuite(suite);
  r = run();
  EXPECT_EQ(r.exitCode, 2) << r.describe();
  EXPECT_NE(r.err.find("missing.json: no such file"), std::string::npos) << r.err;

  // A scene the loader rejects (an unknown plugin), found before anything renders.
  suite = tinySuite();
  suite["cases"][1]["patch"] = {{"materials", {{"ball", {{"type", "velvet"}}}}}};
  writeSuite(suite);
  r = run();
  EXPECT_EQ(r.exitCode, 2) << r.describe();
  EXPECT_NE(r.err.find("velvet"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out() / "report.html"));

  // A filter that matches nothing, a missing suite, options out of range.
  writeSuite(tinySuite());
  r = run({"--filter", "nothing-*"});
  EXPECT_EQ(r.exitCode, 2) << r.describe();
  EXPECT_NE(r.err.find("matches no case"), std::string::npos) << r.err;
  r = runRelief({"regress", (dir_ / "nope.json").string(), "-o", out().string()});
  EXPECT_EQ(r.exitCode, 2) << r.describe();
  EXPECT_NE(r.err.find("nope.json: no such suite file"), std::string::npos) << r.err;
  EXPECT_EQ(run({"--jobs", "0"}).exitCode, 2);
  EXPECT_EQ(runRelief({"regress", suitePath()}).exitCode, 2) << "-o is required";

  // Duplicate names and a seed in the references' range.
  suite = tinySuite();
  suite["cases"][1]["name"] = "ball-path";
  writeSuite(suite);
  r = run();
  EXPECT_EQ(r.exitCode, 2);
  EXPECT_NE(r.err.find("used twice"), std::string::npos) << r.err;
  suite = tinySuite();
  suite["cases"][0]["seed"] = 2147483648LL;
  writeSuite(suite);
  EXPECT_EQ(run().exitCode, 2);
}

TEST_F(RegressCli, UpdateWithFilterTouchesOnlyThatCasesFiles) {
  json suite = tinySuite();
  writeSuite(suite);
  ASSERT_EQ(update().exitCode, 0);
  const auto before = snapshot(refs());
  ASSERT_EQ(before.size(), 6u);
  std::this_thread::sleep_for(std::chrono::milliseconds(20));

  ProcessResult u = update({"--filter", "ball-whitted"});
  ASSERT_EQ(u.exitCode, 0) << u.describe();
  EXPECT_NE(u.out.find("updated ball-whitted"), std::string::npos) << u.out;
  EXPECT_EQ(u.out.find("ball-path"), std::string::npos) << u.out;
  EXPECT_NE(u.out.find("consistent with the old reference"), std::string::npos) << u.out;
  const auto after = snapshot(refs());
  ASSERT_EQ(after.size(), before.size()) << "no temporary files left behind";
  for (const auto& [name, state] : before) {
    ASSERT_TRUE(after.count(name)) << name;
    if (name.rfind("ball-whitted.", 0) == 0) {
      EXPECT_NE(after.at(name).mtimeNs, state.mtimeNs) << name << " was rewritten";
    } else {
      EXPECT_TRUE(after.at(name) == state) << name << " must not be touched";
    }
  }
  // Deterministic renders: the same images again, bit for bit.
  EXPECT_EQ(after.at("ball-whitted.mean.exr").bytes, before.at("ball-whitted.mean.exr").bytes);

  // A changed scene: the update says so.
  suite["cases"][1]["patch"] = {{"materials", {{"floor", {{"color", {0.2, 0.2, 0.2}}}}}}};
  writeSuite(suite);
  u = update({"--filter", "ball-whit*"});
  ASSERT_EQ(u.exitCode, 0) << u.describe();
  EXPECT_NE(u.out.find("CHANGED beyond the references' noise"), std::string::npos) << u.out;
  EXPECT_NE(u.out.find("the scene changed"), std::string::npos) << u.out;
  EXPECT_EQ(snapshot(refs()).at("ball-path.json"), before.at("ball-path.json"));
}

TEST_F(RegressCli, SlowCaseIsFlaggedNotFailed) {
  json suite = tinySuite();
  suite["perf_slack"] = 0;  // no allowance for timer jitter: any slowdown beyond the factor
  // The other case may be as slow as it likes: on a loaded machine a millisecond render can
  // take twice its reference's time, and this test is about the first case only.
  suite["cases"][1]["perf_factor"] = 1e6;
  writeSuite(suite);
  ASSERT_EQ(update().exitCode, 0);
  // Pretend the reference of one case rendered in a nanosecond.
  json info = json::parse(readFileBytes(refs() / "ball-path.json"));
  info["timed_s"] = 1e-9;
  writeTextFile(refs() / "ball-path.json", info.dump(2));
  const ProcessResult r = run();
  ASSERT_EQ(r.exitCode, 0) << "a performance regression is reported, not failed: " << r.describe();
  EXPECT_NE(r.out.find("1 performance flag,"), std::string::npos) << r.out;
  const json results = json::parse(readFileBytes(out() / "results.json"));
  EXPECT_TRUE(results["results"][0]["perf_flag"].get<bool>());
  EXPECT_FALSE(results["results"][1]["perf_flag"].get<bool>());
  const std::string html = readFileBytes(out() / "report.html");
  EXPECT_NE(html.find("Performance regression (reported, not failed)"), std::string::npos);
  EXPECT_NE(html.find(">SLOW<"), std::string::npos);
  EXPECT_NE(readFileBytes(out() / "junit.xml").find("performance regression"), std::string::npos);
}

// --shard I/N then --merge: the same verdicts, report and exit status as one run; a failing
// case fails the merge (exit 1) while its shard exits 0, so a dependent merge job still runs.
TEST_F(RegressCli, ShardsMergeIntoTheVerdictsOfOneRun) {
  json suite = tinySuite();
  writeSuite(suite);
  ASSERT_EQ(update().exitCode, 0);
  // Make ball-whitted fail: its scene changes after the references were made.
  suite["cases"][1]["patch"] = {{"materials", {{"ball", {{"color", {0.2, 0.3, 0.7}}}}}}};
  writeSuite(suite);
  const ProcessResult whole = run();
  ASSERT_EQ(whole.exitCode, 1) << whole.describe();
  const fs::path sharded = dir_ / "sharded";
  for (const char* shard : {"0/2", "1/2"}) {
    const ProcessResult r = runRelief(
        {"regress", suitePath(), "-o", sharded.string(), "--shard", shard, "--quiet"}, 120);
    EXPECT_EQ(r.exitCode, 0) << shard << ": " << r.describe();
  }
  const ProcessResult merged = runRelief({"regress", "--merge", sharded.string()});
  EXPECT_EQ(merged.exitCode, 1) << merged.describe();
  EXPECT_NE(merged.out.find("2 cases, 1 passed, 1 failed"), std::string::npos) << merged.out;
  const json a = json::parse(readFileBytes(out() / "results.json"));
  const json b = json::parse(readFileBytes(sharded / "results.json"));
  ASSERT_EQ(a["results"].size(), b["results"].size());
  for (size_t i = 0; i < a["results"].size(); ++i) {
    EXPECT_EQ(b["results"][i]["name"], a["results"][i]["name"]);
    EXPECT_EQ(b["results"][i]["passed"], a["results"][i]["passed"]);
    EXPECT_EQ(b["results"][i]["checks"], a["results"][i]["checks"]);
    EXPECT_EQ(b["results"][i]["figures"], a["results"][i]["figures"]);
  }
  const std::string junit = readFileBytes(sharded / "junit.xml");
  EXPECT_EQ(countOf(junit, "<testcase"), 2u);
  EXPECT_EQ(countOf(junit, "<failure"), 1u);
  EXPECT_TRUE(fs::exists(sharded / "report.html"));

  // A merge with a shard missing names it.
  fs::remove(sharded / "shards" / "done-1-of-2");
  const ProcessResult missing = runRelief({"regress", "--merge", sharded.string()});
  EXPECT_EQ(missing.exitCode, 2) << missing.describe();
  EXPECT_NE(missing.err.find("shards not finished: 1 of 2"), std::string::npos) << missing.err;
}

}  // namespace
}  // namespace relief::test
