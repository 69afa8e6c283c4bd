// The clean-failure check shared by the bad-input tests of relief render and relief merge
// (tests/cli/bad_input_test.cpp, merge_bad_input_test.cpp): exit status 2, a message on stderr
// that names what is wrong, no crash, and an output file that already exists left exactly as
// it was, with nothing new beside it.
#pragma once
#include <functional>
#include <ostream>
#include <string>
#include <vector>

#include "support/cli_helpers.h"

namespace relief::test {

struct BadInputCase {
  std::string name;
  // Writes or copies the inputs into dir; returns the arguments after "relief" ({out} = the
  // output).
  std::function<std::vector<std::string>(const TempDir& dir)> prepare;
  std::vector<std::string> expectedInStderr;  // each must appear; {dir} = the temp folder
  std::string outputName = "out.exr";
};

// Test names instead of byte dumps in gtest's messages.
void PrintTo(const BadInputCase& c, std::ostream* os);

// `s` with every `key` replaced by `value`.
std::string substitute(std::string s, const std::string& key, const std::string& value);

// Runs the case in a fresh TempDir(tempPrefix) whose output file already holds `untouched`, and
// expects the clean failure described above.
void expectCleanFailure(const BadInputCase& c, const std::string& tempPrefix,
                        const std::string& untouched);

}  // namespace relief::test
