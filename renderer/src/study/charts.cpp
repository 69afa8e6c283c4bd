#include "study/charts.h"

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <vector>

#include "core/install_layout.h"

extern char** environ;

namespace fs = std::filesystem;

namespace relief {

// The chart script: $RELIEF_STUDY_CHARTS, else the one shipped beside the executable
// (core/install_layout.h: build/share/relief/scripts in the build tree, PREFIX/share/relief/
// scripts once installed).
std::string findChartScript(std::vector<std::string>* tried) {
  if (const char* env = std::getenv("RELIEF_STUDY_CHARTS")) return env;
  return findDataFile("scripts/study_charts.py", tried);
}

int runStudyCharts(const std::string& dir, bool quiet) {
  std::vector<std::string> tried;
  const std::string script = findChartScript(&tried);
  if (script.empty()) {
    std::string where;
    for (const auto& t : tried) where += (where.empty() ? "" : ", ") + t;
    std::fprintf(stderr,
                 "relief: error: the chart script scripts/study_charts.py was not found (tried "
                 "%s; set RELIEF_STUDY_CHARTS to its path)\n",
                 where.c_str());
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
