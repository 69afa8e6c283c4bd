// `relief regress -o DIR` locks DIR for the run: a lock naming a live relief on this host
// refuses the run (exit 2, naming its pid and host, nothing written), one naming a process
// that is gone is taken over with a warning, and the run removes its own lock at the end.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include "regress/regress_helpers.h"
#include "support/cli_helpers.h"

namespace relief::test {
namespace {

namespace fs = std::filesystem;

// The pid of a process that has exited and been reaped.
pid_t deadPid() {
  const pid_t pid = fork();
  if (pid == 0) _exit(0);
  int status = 0;
  waitpid(pid, &status, 0);
  return pid;
}

TEST(RegressLock, ALiveHolderRefusesTheRunAndAStaleOneIsTakenOver) {
  TempDir dir("relief-regress-lock");
  const std::string suite = writeSceneFile(dir / "suite.json", tinySuite());
  const ProcessResult u = runRelief({"regress", suite, "--update"}, 120);
  ASSERT_EQ(u.exitCode, 0) << u.describe();
  const fs::path out = dir / "out", lock = out / ".relief.lock";
  fs::create_directories(out);

  const std::string live = "pid " + std::to_string(getpid()) + "\nhost " + hostName() + "\n";
  writeTextFile(lock, live);
  ProcessResult r = runRelief({"regress", suite, "-o", out.string()}, 120);
  EXPECT_TRUE(r.exited && r.exitCode == 2) << r.describe();
  EXPECT_NE(r.err.find("pid " + std::to_string(getpid()) + " on host " + hostName()),
            std::string::npos)
      << r.err;
  EXPECT_FALSE(fs::exists(out / "report.html")) << "a refused run writes nothing";
  EXPECT_EQ(readFileBytes(lock), live);

  const pid_t gone = deadPid();
  writeTextFile(lock, "pid " + std::to_string(gone) + "\nhost " + hostName() + "\n");
  r = runRelief({"regress", suite, "-o", out.string()}, 120);
  EXPECT_TRUE(r.exited && r.exitCode == 0) << r.describe();
  EXPECT_NE(r.err.find("taking over the lock of pid " + std::to_string(gone)), std::string::npos)
      << r.err;
  EXPECT_TRUE(fs::exists(out / "report.html"));
  EXPECT_FALSE(fs::exists(lock)) << "the run removes its lock";
}

TEST(RegressLock, AnUpdateLocksTheReferencesFolder) {
  TempDir dir("relief-regress-update-lock");
  const std::string suite = writeSceneFile(dir / "suite.json", tinySuite());
  const fs::path refs = dir / "references", lock = refs / ".relief.lock";
  fs::create_directories(refs);
  const std::string live = "pid " + std::to_string(getpid()) + "\nhost " + hostName() + "\n";
  writeTextFile(lock, live);
  ProcessResult r = runRelief({"regress", suite, "--update"}, 120);
  EXPECT_TRUE(r.exited && r.exitCode == 2) << r.describe();
  EXPECT_NE(r.err.find("pid " + std::to_string(getpid()) + " on host " + hostName()),
            std::string::npos)
      << r.err;
  EXPECT_EQ(std::distance(fs::directory_iterator(refs), fs::directory_iterator()), 1)
      << "a refused update writes no reference";

  fs::remove(lock);
  r = runRelief({"regress", suite, "--update"}, 120);
  EXPECT_TRUE(r.exited && r.exitCode == 0) << r.describe();
  EXPECT_FALSE(fs::exists(lock)) << "the update removes its lock";
}

}  // namespace
}  // namespace relief::test
