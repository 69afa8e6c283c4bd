// A dice that runs out of memory says what ran out and which setting to change (exit 2),
// instead of "std::bad_alloc". The child runs under an address-space limit (RLIMIT_AS) that
// start-up fits in but a dice at 0.02 px per edge does not.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include "support/cli_helpers.h"

namespace relief::test {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

// Runs relief with `args` under an address-space limit of `limitBytes`; stderr to `errFile`.
int runLimited(const std::vector<std::string>& args, rlim_t limitBytes, const fs::path& errFile,
               bool* signalled) {
  const pid_t pid = fork();
  if (pid == 0) {
    const rlimit limit{limitBytes, limitBytes};
    setrlimit(RLIMIT_AS, &limit);
    const int fd = open(errFile.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(fd, 2);
    const int null = open("/dev/null", O_WRONLY);
    dup2(null, 1);
    std::vector<char*> argv = {const_cast<char*>(RELIEF_BINARY)};
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execv(RELIEF_BINARY, argv.data());
    _exit(127);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  *signalled = WIFSIGNALED(status);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

#if defined(__SANITIZE_ADDRESS__)
#define RELIEF_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define RELIEF_ASAN 1
#endif
#endif

TEST(OutOfMemory, DicingSaysWhichSettingToChange) {
#ifdef RELIEF_ASAN
  GTEST_SKIP() << "AddressSanitizer reserves terabytes of address space: no RLIMIT_AS run";
#endif
  TempDir dir("relief-oom");
  const json scene = noiseReliefPlaneScene({{"width", 64},
                                            {"height", 64},
                                            {"spp", 1},
                                            {"relief", "displacement"},
                                            {"dicing_rate", 0.02},
                                            {"dicing_max_depth", 30},
                                            {"dicing_max_triangles", 1 << 30}});
  const std::string file = writeSceneFile(dir / "scene.json", scene);
  bool signalled = false;
  const int code =
      runLimited({"render", file, "-o", (dir / "out.exr").string(), "--quiet", "--threads", "1"},
                 rlim_t(700) << 20, dir / "stderr.txt", &signalled);
  const std::string err = readFileBytes(dir / "stderr.txt");
  ASSERT_FALSE(signalled) << err;
  EXPECT_EQ(code, 2) << err;
  EXPECT_NE(err.find(file + ": out of memory"), std::string::npos) << err;
  EXPECT_NE(err.find("raise render.dicing_rate"), std::string::npos) << err;
  EXPECT_NE(err.find("render.dicing_max_triangles"), std::string::npos) << err;
  EXPECT_EQ(err.find("bad_alloc"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(dir / "out.exr"));
}

}  // namespace
}  // namespace relief::test
