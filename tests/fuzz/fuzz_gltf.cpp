// libFuzzer target: a glTF file, .glb when it starts with the binary magic, else .gltf, loaded
// as a scene (meshes, instances, materials, camera).
#include <cstring>

#include "fuzz_support.h"
#include "scene/scene.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const bool binary = size >= 4 && std::memcmp(data, "glTF", 4) == 0;
  const std::string path =
      relief::fuzz::writeScratch("scenes", binary ? ".glb" : ".gltf", data, size);
  relief::fuzz::expectSuccessOrInputError([&] { relief::loadScene(path); });
  return 0;
}
