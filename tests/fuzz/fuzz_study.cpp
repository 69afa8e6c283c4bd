// libFuzzer target: a study file (scenes/studies/*.json), planned in full and quick mode, and
// every run's scene JSON and overrides made, as `relief study` does before rendering.
#include "fuzz_support.h"
#include "study/study_plan.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = relief::fuzz::writeScratch("scenes/studies", ".json", data, size);
  for (bool quick : {false, true})
    relief::fuzz::expectSuccessOrInputError([&] {
      const relief::StudyPlan plan = relief::loadStudy(path, quick);
      (void)plan.fingerprint();
      for (const relief::StudyRun& run : plan.runs) {
        (void)relief::runScene(plan, run, false);
        (void)relief::runScene(plan, run, true);
        (void)relief::runOverrides(plan, run);
      }
    });
  return 0;
}
