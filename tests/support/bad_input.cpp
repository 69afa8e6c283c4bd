#include "support/bad_input.h"

#include <gtest/gtest.h>

namespace relief::test {

namespace fs = std::filesystem;

void PrintTo(const BadInputCase& c, std::ostream* os) {
  *os << c.name;
}

std::string substitute(std::string s, const std::string& key, const std::string& value) {
  for (size_t pos; (pos = s.find(key)) != std::string::npos;) s.replace(pos, key.size(), value);
  return s;
}

void expectCleanFailure(const BadInputCase& c, const std::string& tempPrefix,
                        const std::string& untouched) {
  TempDir dir(tempPrefix);
  const fs::path out = dir / c.outputName;
  writeTextFile(out, untouched);
  std::vector<std::string> args = c.prepare(dir);
  for (auto& a : args) a = substitute(a, "{out}", out.string());
  const std::vector<std::string> filesBefore = dir.fileNames();

  const ProcessResult r = runRelief(args, 60);
  ASSERT_FALSE(r.timedOut) << r.describe();
  ASSERT_TRUE(r.exited) << "crashed: " << r.describe();
  EXPECT_EQ(r.exitCode, 2) << r.describe();
  EXPECT_FALSE(r.err.empty()) << "no message on stderr";
  for (const auto& expected : c.expectedInStderr) {
    const std::string want = substitute(expected, "{dir}", dir.path().string());
    EXPECT_NE(r.err.find(want), std::string::npos)
        << "stderr should mention \"" << want << "\"; " << r.describe();
  }
  const std::string after = readFileBytes(out);
  EXPECT_TRUE(after == untouched) << "the existing output was modified (now " << after.size()
                                  << " bytes)";
  EXPECT_EQ(dir.fileNames(), filesBefore) << "files appeared or disappeared next to the output";
}

}  // namespace relief::test
