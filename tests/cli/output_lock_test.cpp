// Two renders onto one file refuse rather than race: the second exits 2 naming the first's
// pid and host, and leaves the existing file alone. The lock (".NAME.lock" beside the output)
// goes with the render.
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <thread>

#include "support/cli_helpers.h"

namespace relief::test {
namespace {

namespace fs = std::filesystem;

TEST(CliOutputLock, ASecondRenderOntoTheSameFileExitsTwoNamingTheFirst) {
  TempDir dir("relief-render-lock");
  const std::string out = (dir / "out.exr").string();
  const fs::path lock = dir / ".out.exr.lock";
  ReliefProcess first({"render", sourcePath("scenes/default.json"), "-o", out, "--res", "640x640",
                       "--spp", "256", "--threads", "1", "--quiet"});
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (!fs::exists(lock) && first.running() && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  ASSERT_TRUE(fs::exists(lock)) << "the render never took its lock";
  const ProcessResult second = runRelief({"render", sourcePath("scenes/default.json"), "-o", out,
                                          "--res", "64x64", "--spp", "1", "--quiet"});
  EXPECT_TRUE(second.exited && second.exitCode == 2) << second.describe();
  EXPECT_NE(second.err.find("pid " + std::to_string(first.pid()) + " on host " + hostName()),
            std::string::npos)
      << second.err;
  EXPECT_NE(second.err.find(out), std::string::npos) << second.err;
  EXPECT_FALSE(fs::exists(out)) << "the refused render wrote nothing";
  ASSERT_TRUE(first.sendSignal(SIGINT));
  const ProcessResult r = first.wait(60);
  EXPECT_TRUE(r.exited && r.exitCode == 130) << r.describe();
  EXPECT_FALSE(fs::exists(lock)) << "an interrupted render removes its lock";
}

TEST(CliOutputLock, ALockedOutputIsLeftUntouchedAndAFinishedRenderLeavesNoLock) {
  TempDir dir("relief-render-lock");
  const std::string out = (dir / "out.png").string();
  writeTextFile(out, "the previous image");
  const fs::path lock = dir / ".out.png.lock";
  const std::string holder = "pid " + std::to_string(getpid()) + "\nhost " + hostName() + "\n";
  writeTextFile(lock, holder);
  ProcessResult r = runRelief({"render", sourcePath("scenes/default.json"), "-o", out, "--res",
                               "32x24", "--spp", "1", "--quiet"});
  EXPECT_TRUE(r.exited && r.exitCode == 2) << r.describe();
  EXPECT_NE(r.err.find("pid " + std::to_string(getpid())), std::string::npos) << r.err;
  EXPECT_EQ(readFileBytes(out), "the previous image");
  EXPECT_EQ(readFileBytes(lock), holder);

  fs::remove(lock);
  r = runRelief({"render", sourcePath("scenes/default.json"), "-o", out, "--res", "32x24", "--spp",
                 "1", "--quiet"});
  EXPECT_TRUE(r.exited && r.exitCode == 0) << r.describe();
  EXPECT_NE(readFileBytes(out), "the previous image");
  EXPECT_EQ(dir.fileNames(), std::vector<std::string>{"out.png"}) << "no lock or temp file left";
}

TEST(CliOutputLock, AMergeOntoALockedOutputExitsTwoAndLeavesItUntouched) {
  TempDir dir("relief-merge-lock");
  const std::string part = (dir / "part.exr").string();
  ProcessResult r = runRelief({"render", sourcePath("scenes/default.json"), "-o", part, "--res",
                               "16x12", "--spp", "1", "--quiet"});
  ASSERT_TRUE(r.exited && r.exitCode == 0) << r.describe();
  const std::string out = (dir / "merged.exr").string();
  writeTextFile(out, "the previous merge");
  const fs::path lock = dir / ".merged.exr.lock";
  const std::string holder = "pid " + std::to_string(getpid()) + "\nhost " + hostName() + "\n";
  writeTextFile(lock, holder);
  r = runRelief({"merge", part, "-o", out, "--quiet"});
  EXPECT_TRUE(r.exited && r.exitCode == 2) << r.describe();
  EXPECT_NE(r.err.find("pid " + std::to_string(getpid()) + " on host " + hostName()),
            std::string::npos)
      << r.err;
  EXPECT_EQ(readFileBytes(out), "the previous merge");
  EXPECT_EQ(readFileBytes(lock), holder);

  fs::remove(lock);
  r = runRelief({"merge", part, "-o", out, "--quiet"});
  EXPECT_TRUE(r.exited && r.exitCode == 0) << r.describe();
  EXPECT_FALSE(fs::exists(lock)) << "the merge removes its lock";
}

}  // namespace
}  // namespace relief::test
