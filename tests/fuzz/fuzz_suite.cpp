// libFuzzer target: a regression suite file (tests/regression/*.json), its cases resolved
// (includes, scenes, patches, tolerances, hashes) as `relief regress` does before rendering.
#include "fuzz_support.h"
#include "regress/suite.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = relief::fuzz::writeScratch("tests/regression", ".json", data, size);
  relief::fuzz::expectSuccessOrInputError([&] {
    const relief::regress::Suite suite = relief::regress::loadSuite(path);
    for (const auto& c : suite.cases) (void)c.settings();
  });
  return 0;
}
