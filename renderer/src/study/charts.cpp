#include "study/charts.h"

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <vector>

extern char** environ;

namespace fs = std::filesystem;

namespace relief {

namespace {

// The one source-tree path compiled into relief (RELIEF_SOURCE_DIR, set by CMake): where a
// relief run from its build folder, not installed, finds the chart script. An installed relief
// finds it under share/relief instead, so this fallback goes once the script is installed.
fs::path chartScriptInSourceTree() {
  return fs::path(RELIEF_SOURCE_DIR) / "scripts/study_charts.py";
}

}  // namespace

std::string findChartScript() {
  if (const char* env = std::getenv("RELIEF_STUDY_CHARTS")) return env;
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  const std::vector<fs::path> candidates = {
      exe.parent_path() / "../share/relief/scripts/study_charts.py",
      exe.parent_path() / "../scripts/study_charts.py", chartScriptInSourceTree()};
  for (const auto& c : candidates)
    if (fs::exists(c, ec)) return fs::weakly_canonical(c, ec).string();
  return "";
}

int runStudyCharts(const std::string& dir, bool quiet) {
  const std::string script = findChartScript();
  if (script.empty()) {
    std::fprintf(stderr,
                 "relief: error: scripts/study_charts.py not found (set "
                 "RELIEF_STUDY_CHARTS to its path)\n");
    return 127;
  }
  // Debian's interpreter has python3-matplotlib; the first python3 on PATH may not.
  const std::string python = fs::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";
  std::vector<std::string> args = {python, script, dir};
  if (quiet) args.push_back("--quiet");
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  if (posix_spawnp(&pid, python.c_str(), nullptr, nullptr, argv.data(), environ) != 0) {
    std::fprintf(stderr, "relief: error: cannot run %s\n", python.c_str());
    return 127;
  }
  int status = 0;
  waitpid(pid, &status, 0);
  const int code = WIFEXITED(status) ? WEXITSTATUS(status) : 1;
  if (code != 0)
    std::fprintf(stderr, "relief: error: %s %s failed (exit %d)%s\n", python.c_str(),
                 script.c_str(), code,
                 code == 1 ? " (see above; the charts need Debian's python3-matplotlib, which "
                             "scripts/install-deps.sh installs)"
                           : "");
  else if (!quiet)
    std::fprintf(stderr, "relief: wrote charts and %s\n", (fs::path(dir) / "index.html").c_str());
  return code;
}

}  // namespace relief
