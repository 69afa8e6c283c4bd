// A study folder is written by one run at a time, and its results.csv holds each run once:
// a second `relief study` on a folder in use exits 2 naming the holder's pid and host; the
// lock goes with the run however it ends (a stale one left by a SIGKILL is taken over, one
// from another host is refused with the file to remove); on resume, duplicated rows keep the
// last complete one and malformed rows are dropped, with a warning, in one atomic rewrite.
// Ctrl-C in a run's dicing stops the study at once, without that run's row.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <fstream>
#include <set>
#include <sstream>
#include <thread>

#include "support/cli_helpers.h"

namespace relief::test {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

class StudyIntegrity : public ::testing::Test {
 protected:
  void SetUp() override {
    writeSceneFile(dir_ / "ball.json", bumpyBallScene(64, 48, 2, "path", 0.06));
  }
  std::string writeStudy(const std::string& name, const json& axes) {
    return writeSceneFile(dir_ / name, {{"name", "tiny"},
                                        {"scene", "ball.json"},
                                        {"reference", {{"spp", 4}, {"dicing_rate", 1}}},
                                        {"axes", axes}});
  }
  // A study that takes a while (18 runs at 16 spp), to be caught running.
  std::string longStudy() {
    return writeStudy("long.json", {{"method", {"bump", "none", "normal"}},
                                    {"amplitude", {0.5, 1, 1.5, 2, 2.5, 3}},
                                    {"spp", {16}}});
  }
  // Waits until `file` exists (the running study took its lock).
  static bool waitFor(const fs::path& file, ReliefProcess& p) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    while (std::chrono::steady_clock::now() < deadline && p.running()) {
      if (fs::exists(file)) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return false;
  }
  TempDir dir_{"relief-study-integrity"};
  ScopedEnv cacheHome_{"XDG_CACHE_HOME", (dir_ / "cache").string()};
};

TEST_F(StudyIntegrity, ASecondStudyOnAFolderInUseExitsTwoNamingTheHolder) {
  const std::string study = longStudy();
  const fs::path out = dir_ / "out", lock = out / ".relief.lock";
  {
    ReliefProcess first({"study", study, "-o", out.string(), "--quiet", "--no-charts"});
    ASSERT_TRUE(waitFor(lock, first)) << "the first study never took its lock";
    const ProcessResult second =
        runRelief({"study", study, "-o", out.string(), "--quiet", "--no-charts"}, 60);
    EXPECT_TRUE(second.exited && second.exitCode == 2) << second.describe();
    EXPECT_NE(second.err.find("pid " + std::to_string(first.pid())), std::string::npos)
        << second.err;
    EXPECT_NE(second.err.find(hostName()), std::string::npos) << second.err;
    EXPECT_NE(second.err.find(out.string()), std::string::npos) << second.err;
    EXPECT_TRUE(fs::exists(lock)) << "the refused run must not remove the holder's lock";
    // Ctrl-C ends the first run (exit 130) and releases the folder.
    first.sendSignal(SIGINT);
    const ProcessResult r = first.wait(60);
    ASSERT_FALSE(r.timedOut) << r.describe();
    EXPECT_TRUE(r.exited && (r.exitCode == 130 || r.exitCode == 0)) << r.describe();
  }
  EXPECT_FALSE(fs::exists(lock)) << "the lock outlived its run";
  const ProcessResult again =
      runRelief({"study", study, "-o", out.string(), "--quiet", "--no-charts"}, 300);
  ASSERT_TRUE(again.exited && again.exitCode == 0) << again.describe();
  EXPECT_EQ(again.err.find("taking over"), std::string::npos) << "no stale lock: " << again.err;
  const CsvTable csv = readCsv(out / "results.csv");
  EXPECT_TRUE(csv.wellFormed);
  std::set<std::string> keys;
  for (const auto& row : csv.rows) keys.insert(row.at("key"));
  EXPECT_EQ(csv.rows.size(), 18u);
  EXPECT_EQ(keys.size(), 18u) << "no run twice";
  EXPECT_FALSE(fs::exists(lock));
}

TEST_F(StudyIntegrity, AStaleLockLeftByAKilledStudyIsTakenOver) {
  const fs::path out = dir_ / "out", lock = out / ".relief.lock";
  pid_t killed = 0;
  {
    ReliefProcess first({"study", longStudy(), "-o", out.string(), "--quiet", "--no-charts"});
    ASSERT_TRUE(waitFor(lock, first));
    killed = first.pid();
    ASSERT_TRUE(first.sendSignal(SIGKILL));
    const ProcessResult r = first.wait(30);
    ASSERT_FALSE(r.exited) << r.describe();
  }
  ASSERT_TRUE(fs::exists(lock)) << "a SIGKILL leaves the lock file behind";
  EXPECT_NE(readFileBytes(lock).find("pid " + std::to_string(killed)), std::string::npos);
  // The same settings as the killed run (its study.json fingerprint).
  const ProcessResult r =
      runRelief({"study", longStudy(), "-o", out.string(), "--quiet", "--no-charts"}, 300);
  ASSERT_TRUE(r.exited && r.exitCode == 0) << r.describe();
  EXPECT_NE(r.err.find("taking over the lock of pid " + std::to_string(killed)), std::string::npos)
      << r.err;
  EXPECT_FALSE(fs::exists(lock));
}

TEST_F(StudyIntegrity, ALockFromAnotherHostIsRefusedNamingTheFileToRemove) {
  const std::string study = writeStudy("tiny.json", {{"method", {"bump", "none"}}});
  const fs::path out = dir_ / "out", lock = out / ".relief.lock";
  fs::create_directories(out);
  const std::string theirs =
      "pid 4242\nhost elsewhere.example\nstarted 2026-12-22T00:00:00Z\ncommand relief study\n";
  writeTextFile(lock, theirs);
  const ProcessResult r = runRelief({"study", study, "-o", out.string(), "--quiet"}, 60);
  EXPECT_TRUE(r.exited && r.exitCode == 2) << r.describe();
  EXPECT_NE(r.err.find("pid 4242 on host elsewhere.example"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("remove " + lock.string()), std::string::npos) << r.err;
  EXPECT_EQ(readFileBytes(lock), theirs) << "another host's lock is never touched";
  EXPECT_FALSE(fs::exists(out / "results.csv"));
}

TEST_F(StudyIntegrity, ALiveHolderOnThisHostIsRefused) {
  // A lock naming a running process (this test) on this host, as a relief without flock on
  // a network file system would leave it.
  const std::string study = writeStudy("tiny.json", {{"method", {"bump", "none"}}});
  const fs::path out = dir_ / "out", lock = out / ".relief.lock";
  fs::create_directories(out);
  const std::string mine = "pid " + std::to_string(getpid()) + "\nhost " + hostName() + "\n";
  writeTextFile(lock, mine);
  const ProcessResult r = runRelief({"study", study, "-o", out.string(), "--quiet"}, 60);
  EXPECT_TRUE(r.exited && r.exitCode == 2) << r.describe();
  EXPECT_NE(r.err.find("pid " + std::to_string(getpid()) + " on host " + hostName()),
            std::string::npos)
      << r.err;
  EXPECT_EQ(readFileBytes(lock), mine);
}

TEST_F(StudyIntegrity, CtrlCDuringARunsDicingStopsTheStudyAtOnce) {
  // One displacement run far finer than its triangle budget: seconds of dicing, coarsening and
  // dicing again (12 s on 2 busy cores; the reference, at 1 px per edge, about one).
  json scene = bumpyBallScene(640, 480, 1, "path", 0.05);
  scene["render"]["dicing_max_triangles"] = 3000000;
  writeSceneFile(dir_ / "slow.json", scene);
  const std::string study =
      writeSceneFile(dir_ / "slow-study.json",
                     {{"name", "slow"},
                      {"scene", "slow.json"},
                      {"reference", {{"spp", 1}, {"dicing_rate", 1}}},
                      {"axes", {{"method", {"displacement"}}, {"dicing_rate", {0.02}}}}});
  const fs::path out = dir_ / "out";
  ReliefProcess p({"study", study, "-o", out.string(), "--no-charts", "--threads", "2"});
  ASSERT_TRUE(waitFor(out / "references" / "base.exr", p)) << "no reference rendered";
  // Into dicing: the untimed 32×32 warm-up's (seconds too at this rate) or the run's.
  std::this_thread::sleep_for(std::chrono::milliseconds(800));
  ASSERT_TRUE(p.running());
  const auto sent = std::chrono::steady_clock::now();
  ASSERT_TRUE(p.sendSignal(SIGINT));
  const ProcessResult r = p.wait(120);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - sent).count();
  ASSERT_TRUE(r.exited) << r.describe();
  EXPECT_EQ(r.exitCode, 130) << r.describe();
  EXPECT_LT(seconds, 2.0) << "the signal waited for dicing to end";
  EXPECT_NE(r.err.find("interrupted; 0 of 1 runs"), std::string::npos) << r.err;
  EXPECT_EQ(readCsv(out / "results.csv").rows.size(), 0u);
  EXPECT_EQ(json::parse(readFileBytes(out / "results.json")).at("runs").size(), 0u);
  EXPECT_FALSE(fs::exists(out / ".relief.lock"));
}

TEST_F(StudyIntegrity, ResumeDropsDuplicateAndMalformedRowsOnceWithAWarning) {
  const std::string study =
      writeStudy("tiny.json", {{"method", {"bump", "none"}}, {"amplitude", {1, 3}}});
  const fs::path out = dir_ / "out";
  ProcessResult r = runRelief({"study", study, "-o", out.string(), "--quiet", "--no-charts"}, 180);
  ASSERT_TRUE(r.exited && r.exitCode == 0) << r.describe();

  // Split the file into its header and rows, then damage it as two concurrent runs or a
  // hand edit would: a torn row mid-file and a second, later row for the first run's key.
  std::vector<std::string> lines;
  {
    std::istringstream in(readFileBytes(out / "results.csv"));
    for (std::string line; std::getline(in, line);) lines.push_back(line);
  }
  ASSERT_EQ(lines.size(), 5u);
  const std::string key = lines[1].substr(0, lines[1].find(','));
  const CsvTable clean = readCsv(out / "results.csv");
  size_t renderColumn = 0;
  while (clean.header[renderColumn] != "render_s") ++renderColumn;
  // The later copy of the first row, with render_s = 123.5: the one to keep.
  std::vector<std::string> cells;
  {
    std::stringstream ss(lines[1]);
    for (std::string cell; std::getline(ss, cell, ',');) cells.push_back(cell);
    if (lines[1].back() == ',') cells.push_back("");
  }
  cells[renderColumn] = "123.5";
  std::string later;
  for (size_t i = 0; i < cells.size(); ++i) later += (i ? "," : "") + cells[i];
  std::string damaged = lines[0] + "\n" + lines[1] + "\n" + lines[2] + "\n" +
                        "none_spp2_amp9,none,2,,\n" + lines[3] + "\n" + lines[4] + "\n" + later +
                        "\n";
  writeTextFile(out / "results.csv", damaged);

  r = runRelief({"study", study, "-o", out.string(), "--no-charts"}, 180);
  ASSERT_TRUE(r.exited && r.exitCode == 0) << r.describe();
  EXPECT_NE(r.err.find("0 to render"), std::string::npos) << "nothing to render again: " << r.err;
  EXPECT_NE(r.err.find("dropped 1 malformed row (line 4)"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("1 duplicate row of run " + key), std::string::npos) << r.err;

  const CsvTable fixed = readCsv(out / "results.csv");
  EXPECT_TRUE(fixed.wellFormed);
  ASSERT_EQ(fixed.rows.size(), 4u);
  std::set<std::string> keys;
  for (const auto& row : fixed.rows) {
    keys.insert(row.at("key"));
    if (row.at("key") == key) EXPECT_EQ(row.at("render_s"), "123.5") << "the last row wins";
  }
  EXPECT_EQ(keys.size(), 4u);
  const json results = json::parse(readFileBytes(out / "results.json"));
  ASSERT_EQ(results.at("runs").size(), 4u) << "each run once in results.json";
  for (const auto& run : results["runs"])
    if (run["key"] == key) EXPECT_EQ(run["render_s"].get<double>(), 123.5);
  for (const auto& e : fs::directory_iterator(out))
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << e.path();

  // Rewritten once: the next start finds nothing to drop.
  const std::string rewritten = readFileBytes(out / "results.csv");
  r = runRelief({"study", study, "-o", out.string(), "--no-charts"}, 180);
  ASSERT_TRUE(r.exited && r.exitCode == 0) << r.describe();
  EXPECT_EQ(r.err.find("dropped"), std::string::npos) << r.err;
  EXPECT_EQ(readFileBytes(out / "results.csv"), rewritten);
}

}  // namespace
}  // namespace relief::test
