// A one-quad glTF with a chosen alphaMode, doubleSided and base-colour texture, written on the
// fly, for the tests of cut-outs, culling and embedded images.
#pragma once
#include <array>
#include <filesystem>
#include <glm/glm.hpp>
#include <string>
#include <vector>

namespace tinygltf {
struct Image;
}

namespace relief::test {

struct GltfQuad {
  // Counter-clockwise seen from the front; TEXCOORD_0 (0, 1), (1, 1), (1, 0), (0, 0) in turn,
  // so with the first corner at the bottom left u runs along the first edge, v down the image.
  std::array<glm::vec3, 4> corners{glm::vec3(-1, -1, 0), glm::vec3(1, -1, 0), glm::vec3(1, 1, 0),
                                   glm::vec3(-1, 1, 0)};
  std::string alphaMode = "OPAQUE";
  double alphaCutoff = 0.5;
  double alpha = 1;  // baseColorFactor's alpha
  bool doubleSided = true;
  // Emissive radiance: the quad shows this and scatters nothing.
  double emission = 0.001;
  std::vector<unsigned char> png;  // the baseColorTexture's file bytes; empty: none
  // How the image is stored: beside the file as "<stem>-base.png", in a buffer view (a .glb
  // then has it in its binary chunk) or as a data: URI.
  enum class Image { External, BufferView, DataUri } image = Image::BufferView;
  int imageCopies = 1;
  // One node per offset, each translating the quad: two or more make it an Embree instance.
  std::vector<glm::vec3> nodeOffsets{
      glm::vec3(0)};  // >1: the same bytes stored again as further images and materials
};

// Writes `quad` to `file` (.glb: binary); fails the calling test if tinygltf cannot.
void writeQuadGltf(const std::filesystem::path& file, const GltfQuad& quad);

// An 8-bit RGBA PNG, white, `rows` high, one column per entry of `alphaPerColumn` with that
// alpha. Returns the file's bytes.
std::vector<unsigned char> writeStripePng(const std::filesystem::path& file,
                                          const std::vector<unsigned char>& alphaPerColumn,
                                          int rows);

// Base64 of `bytes` (for data: URIs).
std::string base64(const std::vector<unsigned char>& bytes);
// A tinygltf image writer that keeps each image's uri as the test set it (a relative file
// name or a data: URI): TinyGLTF::SetImageWriter(keepImageUri, nullptr).
bool keepImageUri(const std::string*, const std::string*, const tinygltf::Image* image, bool,
                  std::string* outUri, void*);

}  // namespace relief::test
