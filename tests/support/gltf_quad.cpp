#include "support/gltf_quad.h"

#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>
#include <tiny_gltf.h>

#include <fstream>

#include "support/cli_helpers.h"

namespace relief::test {
namespace fs = std::filesystem;

namespace {

int floatAccessor(tinygltf::Model& model, const std::vector<float>& values, int type, int n) {
  tinygltf::Accessor accessor;
  accessor.bufferView = appendGltfView(model, values.data(), values.size() * sizeof(float));
  accessor.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT;
  accessor.type = type;
  accessor.count = values.size() / size_t(n);
  if (n == 3) {  // glTF wants POSITION's bounds
    accessor.minValues = {1e30, 1e30, 1e30};
    accessor.maxValues = {-1e30, -1e30, -1e30};
    for (size_t i = 0; i < values.size(); ++i) {
      accessor.minValues[i % 3] = std::min(accessor.minValues[i % 3], double(values[i]));
      accessor.maxValues[i % 3] = std::max(accessor.maxValues[i % 3], double(values[i]));
    }
  }
  model.accessors.push_back(accessor);
  return int(model.accessors.size() - 1);
}

// Image `index` of the model as `quad` asks it to be stored.
tinygltf::Image quadImage(tinygltf::Model& model, const GltfQuad& quad, const fs::path& file) {
  tinygltf::Image image;
  if (quad.image == GltfQuad::Image::BufferView) {
    image.bufferView = appendGltfView(model, quad.png.data(), quad.png.size());
    image.mimeType = "image/png";
  } else if (quad.image == GltfQuad::Image::DataUri) {
    image.uri = "data:image/png;base64," + base64(quad.png);
  } else {
    image.uri = file.stem().string() + "-base.png";
    std::ofstream(file.parent_path() / image.uri, std::ios::binary)
        .write(reinterpret_cast<const char*>(quad.png.data()), std::streamsize(quad.png.size()));
  }
  return image;
}

tinygltf::Material quadMaterial(const GltfQuad& quad, int texture) {
  tinygltf::Material material;
  material.alphaMode = quad.alphaMode;
  material.alphaCutoff = quad.alphaCutoff;
  material.doubleSided = quad.doubleSided;
  // Black, so that the quad (gltf_pbr: a rough metal by glTF's defaults) reflects almost
  // nothing of the sky and reads as its own faint emission.
  material.pbrMetallicRoughness.baseColorFactor = {0, 0, 0, quad.alpha};
  material.pbrMetallicRoughness.baseColorTexture.index = texture;
  material.emissiveFactor = {quad.emission, quad.emission, quad.emission};
  return material;
}

}  // namespace

std::string base64(const std::vector<unsigned char>& bytes) {
  static const char* alphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (size_t i = 0; i < bytes.size(); i += 3) {
    uint32_t chunk = uint32_t(bytes[i]) << 16;
    if (i + 1 < bytes.size()) chunk |= uint32_t(bytes[i + 1]) << 8;
    if (i + 2 < bytes.size()) chunk |= bytes[i + 2];
    out += alphabet[(chunk >> 18) & 63];
    out += alphabet[(chunk >> 12) & 63];
    out += i + 1 < bytes.size() ? alphabet[(chunk >> 6) & 63] : '=';
    out += i + 2 < bytes.size() ? alphabet[chunk & 63] : '=';
  }
  return out;
}

bool keepImageUri(const std::string*, const std::string*, const tinygltf::Image* image, bool,
                  std::string* outUri, void*) {
  *outUri = image->uri;
  return true;
}

void writeQuadGltf(const fs::path& file, const GltfQuad& quad) {
  tinygltf::Model model;
  model.asset.version = "2.0";
  model.buffers.emplace_back();
  std::vector<float> positions;
  for (const glm::vec3& c : quad.corners) positions.insert(positions.end(), {c.x, c.y, c.z});
  const glm::vec3 n = glm::normalize(
      glm::cross(quad.corners[1] - quad.corners[0], quad.corners[2] - quad.corners[0]));
  std::vector<float> normals;
  for (int i = 0; i < 4; ++i) normals.insert(normals.end(), {n.x, n.y, n.z});
  tinygltf::Primitive primitive;
  primitive.mode = TINYGLTF_MODE_TRIANGLES;
  primitive.attributes["POSITION"] = floatAccessor(model, positions, TINYGLTF_TYPE_VEC3, 3);
  primitive.attributes["NORMAL"] = floatAccessor(model, normals, TINYGLTF_TYPE_VEC3, 3);
  primitive.attributes["TEXCOORD_0"] =
      floatAccessor(model, {0, 1, 1, 1, 1, 0, 0, 0}, TINYGLTF_TYPE_VEC2, 2);
  const std::vector<uint16_t> indices = {0, 1, 2, 0, 2, 3};
  tinygltf::Accessor index;
  index.bufferView = appendGltfView(model, indices.data(), indices.size() * sizeof(uint16_t));
  index.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT;
  index.type = TINYGLTF_TYPE_SCALAR;
  index.count = indices.size();
  model.accessors.push_back(index);
  primitive.indices = int(model.accessors.size() - 1);

  tinygltf::Mesh mesh;
  tinygltf::Scene scene;
  const int copies = quad.png.empty() ? 1 : std::max(1, quad.imageCopies);
  for (int i = 0; i < copies; ++i) {
    int texture = -1;
    if (!quad.png.empty()) {
      model.images.push_back(quadImage(model, quad, file));
      tinygltf::Texture t;
      t.source = int(model.images.size() - 1);
      model.textures.push_back(t);
      texture = int(model.textures.size() - 1);
    }
    model.materials.push_back(quadMaterial(quad, texture));
    primitive.material = int(model.materials.size() - 1);
    mesh.primitives.push_back(primitive);
  }
  model.meshes.push_back(mesh);
  for (const glm::vec3& offset : quad.nodeOffsets) {
    tinygltf::Node node;
    node.mesh = 0;
    if (offset != glm::vec3(0)) node.translation = {offset.x, offset.y, offset.z};
    scene.nodes.push_back(int(model.nodes.size()));
    model.nodes.push_back(node);
  }
  model.scenes.push_back(scene);
  model.defaultScene = 0;

  tinygltf::TinyGLTF writer;
  writer.SetImageWriter(keepImageUri, nullptr);
  const bool binary = file.extension() == ".glb";
  if (!writer.WriteGltfSceneToFile(&model, file.string(), false, true, true, binary))
    ADD_FAILURE() << "tinygltf could not write " << file;
}

std::vector<unsigned char> writeStripePng(const fs::path& file,
                                          const std::vector<unsigned char>& alphaPerColumn,
                                          int rows) {
  const int width = int(alphaPerColumn.size());
  std::vector<unsigned char> pixels;
  for (int y = 0; y < rows; ++y)
    for (int x = 0; x < width; ++x) pixels.insert(pixels.end(), {255, 255, 255, alphaPerColumn[x]});
  auto out = OIIO::ImageOutput::create(file.string());
  EXPECT_TRUE(out);
  OIIO::ImageSpec spec(width, rows, 4, OIIO::TypeDesc::UINT8);
  spec.attribute("oiio:UnassociatedAlpha", 1);
  EXPECT_TRUE(out && out->open(file.string(), spec));
  EXPECT_TRUE(out && out->write_image(OIIO::TypeDesc::UINT8, pixels.data()));
  if (out) out->close();
  std::ifstream in(file, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

}  // namespace relief::test
