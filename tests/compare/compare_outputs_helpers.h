// Shared by the tests/compare CLI tests: a scratch folder with its own cache for `relief
// compare` runs at 64×48 and 2 spp; for the compare.html and compare.exr tests one comparison
// of a bumpy ball (none/bump/normal against displacement) and the pieces of compare.html they
// read back.
#pragma once
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "support/cli_helpers.h"

namespace relief::test {

inline const char* const kPageMethods[] = {"displacement", "none", "bump", "normal"};

// A scratch folder for `relief compare` runs. The child inherits our environment: its baked
// normal maps land in the scratch folder.
class CompareScratch : public ::testing::Test {
 protected:
  // `relief compare SCENE -o OUT` at 64×48, 2 spp, quiet, with `extra` arguments.
  ProcessResult compare(const std::string& scene, const std::string& out,
                        std::vector<std::string> extra = {}) {
    std::vector<std::string> args = {"compare", scene,   "-o", out,      "--res",
                                     "64x48",   "--spp", "2",  "--quiet"};
    args.insert(args.end(), extra.begin(), extra.end());
    return runRelief(args, 120);
  }
  TempDir dir_{"relief-compare"};
  // The child inherits our environment: its baked normal maps land in the scratch folder.
  ScopedEnv cacheHome_{"XDG_CACHE_HOME", (dir_ / "cache").string()};
};

// The bumpy ball compared with none, bump and normal into dir_/out.
class CompareOutputs : public CompareScratch {
 protected:
  std::filesystem::path runCompare() {
    const std::string scene =
        writeSceneFile(dir_ / "ball.json", bumpyBallScene(320, 240, 16, "whitted", 0.08));
    const std::filesystem::path out = dir_ / "out";
    const ProcessResult r = compare(scene, out.string(), {"--methods", "none,bump,normal"});
    EXPECT_TRUE(r.exited && r.exitCode == 0) << r.describe();
    return out;
  }
};

// The text between `open` and the next `close` after it, or "" when `open` is missing.
inline std::string textBetween(const std::string& text, const std::string& open,
                               const std::string& close) {
  const size_t start = text.find(open);
  if (start == std::string::npos) return "";
  const size_t end = text.find(close, start + open.size());
  return text.substr(start + open.size(), end - start - open.size());
}

// compare.html's embedded JSON block.
inline nlohmann::json pageData(const std::string& html) {
  return nlohmann::json::parse(
      textBetween(html, "<script type=\"application/json\" id=\"report-data\">", "</script>"));
}

}  // namespace relief::test
