// libFuzzer target: a relief JSON scene file, read and loaded (meshes built, textures opened,
// materials made) as `relief render` does before it renders.
#include "fuzz_support.h"
#include "scene/scene.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = relief::fuzz::writeScratch("scenes", ".json", data, size);
  relief::fuzz::expectSuccessOrInputError([&] { relief::loadScene(path); });
  return 0;
}
