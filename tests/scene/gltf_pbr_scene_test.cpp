// glTF materials as rendered: small files written here (one quad facing the camera under a
// constant white environment, so that a pixel is the surface's directional albedo toward the
// camera plus what it emits) check that a metallicRoughness texture makes one half of the quad
// metal and the other dielectric, that an emissive texture glows only where it is bright, that
// KHR_texture_transform moves the lookup (offset, and the sign of its rotation), that COLOR_0
// multiplies the base colour and that a texture with texCoord 1 reads TEXCOORD_1.
#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>
#include <tiny_gltf.h>

#include <cmath>
#include <functional>

#include "scene/gltf_loader.h"
#include "support/cli_helpers.h"

namespace relief::test {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;

constexpr int kSize = 48;

// A 64 × 64 8-bit RGB image: the left half (u < 0.5) `left`, the right half `right`.
void writeHalves(const fs::path& file, const glm::ivec3& left, const glm::ivec3& right) {
  constexpr int n = 64;
  std::vector<unsigned char> pixels(n * n * 3);
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x)
      for (int c = 0; c < 3; ++c)
        pixels[(y * n + x) * 3 + c] = (unsigned char)(x < n / 2 ? left[c] : right[c]);
  auto out = OIIO::ImageOutput::create(file.string());
  ASSERT_TRUE(out);
  ASSERT_TRUE(out->open(file.string(), OIIO::ImageSpec(n, n, 3, OIIO::TypeDesc::UINT8)));
  ASSERT_TRUE(out->write_image(OIIO::TypeDesc::UINT8, pixels.data()));
  out->close();
}

bool keepImageUri(const std::string*, const std::string*, const tinygltf::Image* image, bool,
                  std::string* outUri, void*) {
  *outUri = image->uri;
  return true;
}

int floatAccessor(tinygltf::Model& m, const std::vector<float>& values, int type, int components) {
  tinygltf::Accessor a;
  a.bufferView =
      appendGltfView(m, values.data(), values.size() * sizeof(float), TINYGLTF_TARGET_ARRAY_BUFFER);
  a.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT;
  a.type = type;
  a.count = values.size() / size_t(components);
  if (type == TINYGLTF_TYPE_VEC3 && components == 3) {
    a.minValues = {-1, -1, 0};
    a.maxValues = {1, 1, 0};
  }
  m.accessors.push_back(a);
  return int(m.accessors.size() - 1);
}

// The quad x, y in [-1, 1] at z = 0 facing +Z; TEXCOORD_0 as glTF lays an image on it (u to
// the right, v down), so the left half of the picture is u < 0.5. One material, material 0,
// which `setUp` fills (and may add attributes to the primitive).
using QuadSetup = std::function<void(tinygltf::Model&, tinygltf::Primitive&)>;

tinygltf::Model quadModel(const QuadSetup& setUp) {
  tinygltf::Model m;
  m.asset.version = "2.0";
  m.buffers.emplace_back();
  tinygltf::Primitive quad;
  quad.mode = TINYGLTF_MODE_TRIANGLES;
  quad.attributes["POSITION"] =
      floatAccessor(m, {-1, -1, 0, 1, -1, 0, 1, 1, 0, -1, 1, 0}, TINYGLTF_TYPE_VEC3, 3);
  quad.attributes["NORMAL"] =
      floatAccessor(m, {0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1}, TINYGLTF_TYPE_VEC3, 3);
  quad.attributes["TEXCOORD_0"] = floatAccessor(m, {0, 1, 1, 1, 1, 0, 0, 0}, TINYGLTF_TYPE_VEC2, 2);
  const std::vector<uint16_t> indices = {0, 1, 2, 0, 2, 3};
  tinygltf::Accessor idx;
  idx.bufferView =
      appendGltfView(m, indices.data(), indices.size() * 2, TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);
  idx.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT;
  idx.type = TINYGLTF_TYPE_SCALAR;
  idx.count = indices.size();
  m.accessors.push_back(idx);
  quad.indices = int(m.accessors.size() - 1);
  quad.material = 0;
  m.materials.emplace_back();
  setUp(m, quad);
  tinygltf::Mesh mesh;
  mesh.primitives = {quad};
  m.meshes.push_back(mesh);
  tinygltf::Node node;
  node.mesh = 0;
  m.nodes.push_back(node);
  tinygltf::Scene scene;
  scene.nodes = {0};
  m.scenes.push_back(scene);
  m.defaultScene = 0;
  return m;
}

// Adds image `file` (a name in the test folder) as a texture; returns the texture's index.
int addTexture(tinygltf::Model& m, const std::string& file) {
  tinygltf::Image image;
  image.uri = file;
  m.images.push_back(image);
  tinygltf::Texture texture;
  texture.source = int(m.images.size() - 1);
  m.textures.push_back(texture);
  return int(m.textures.size() - 1);
}

tinygltf::Value numbers(std::initializer_list<double> values) {
  tinygltf::Value::Array array;
  for (double v : values) array.emplace_back(v);
  return tinygltf::Value(array);
}

struct Halves {
  Color left{0}, right{0};  // mean pixel colours, away from the middle and the borders
};

class GltfPbrScene : public testing::Test {
 protected:
  // Writes the model as <name>.gltf and renders it head-on under a white environment.
  Halves render(const tinygltf::Model& model, const std::string& name, int spp = 16) {
    const fs::path file = dir_ / (name + ".gltf");
    tinygltf::TinyGLTF writer;
    writer.SetImageWriter(keepImageUri, nullptr);
    EXPECT_TRUE(writer.WriteGltfSceneToFile(&model, file.string(), false, true, true, false));
    const json scene = {
        {"render", {{"width", kSize}, {"height", kSize}, {"spp", spp}, {"integrator", "path"}}},
        {"camera",
         {{"position", {0, 0, 3}}, {"look_at", {0, 0, 0}}, {"up", {0, 1, 0}}, {"fov", 30}}},
        {"lights", {{{"type", "environment"}, {"radiance", 1}}}},
        {"objects", {{{"type", "gltf"}, {"file", file.filename().string()}}}}};
    image_ = renderSceneJson(scene, dir_).image;
    return {mean(2, kSize / 2 - 6, 2, kSize - 2), mean(kSize / 2 + 6, kSize - 2, 2, kSize - 2)};
  }
  // The last render's mean over columns [x0, x1) and rows [y0, y1).
  Color mean(int x0, int x1, int y0, int y1) const {
    Color sum(0);
    for (int y = y0; y < y1; ++y)
      for (int x = x0; x < x1; ++x)
        sum += Color(channel(image_, x, y, "R"), channel(image_, x, y, "G"),
                     channel(image_, x, y, "B"));
    return sum / float((x1 - x0) * (y1 - y0));
  }
  std::string halves(const std::string& name, const glm::ivec3& left, const glm::ivec3& right) {
    writeHalves(dir_ / name, left, right);
    return name;
  }

  TempDir dir_{"relief-gltf-pbr"};
  Image image_;
};

void expectNear(const Color& got, const Color& expected, float tolerance, const char* what) {
  for (int c = 0; c < 3; ++c)
    EXPECT_NEAR(got[c], expected[c], tolerance) << what << " channel " << c;
}

// Smooth (roughness 0 everywhere): the metal half is a mirror of F0 = base colour, the
// dielectric half Schlick's 0.04 over a diffuse base that gets the other 0.96.
TEST_F(GltfPbrScene, HalfMetalCheckerRendersHalfConductorHalfDielectric) {
  const std::string mr = halves("mr.png", {0, 0, 0}, {0, 0, 255});  // B = metalness
  const Color base(0.0f, 0.2f, 1.0f);
  const Halves h = render(quadModel([&](tinygltf::Model& m, tinygltf::Primitive&) {
                            auto& pbr = m.materials[0].pbrMetallicRoughness;
                            pbr.baseColorFactor = {base.x, base.y, base.z, 1};
                            pbr.metallicFactor = 1;
                            pbr.roughnessFactor = 1;  // × G = 0: smooth
                            pbr.metallicRoughnessTexture.index = addTexture(m, mr);
                          }),
                          "checker");
  expectNear(h.left, Color(0.04f) + 0.96f * base, 0.006f, "dielectric half");
  expectNear(h.right, base, 0.006f, "metal half");
}

TEST_F(GltfPbrScene, EmissiveTextureGlowsOnlyWhereBright) {
  const std::string glow = halves("glow.png", {0, 0, 0}, {255, 255, 255});
  auto model = [&](bool emissive) {
    return quadModel([&](tinygltf::Model& m, tinygltf::Primitive&) {
      tinygltf::Material& mat = m.materials[0];
      mat.pbrMetallicRoughness.baseColorFactor = {0.5, 0.5, 0.5, 1};
      mat.pbrMetallicRoughness.metallicFactor = 0;
      mat.pbrMetallicRoughness.roughnessFactor = 0.6;
      if (!emissive) return;
      mat.emissiveFactor = {1, 0.5, 0.25};
      mat.emissiveTexture.index = addTexture(m, glow);
      tinygltf::Value::Object strength;
      strength["emissiveStrength"] = tinygltf::Value(2.0);
      mat.extensions["KHR_materials_emissive_strength"] = tinygltf::Value(strength);
      m.extensionsUsed = {"KHR_materials_emissive_strength"};
    });
  };
  const Halves plain = render(model(false), "plain", 32);
  const Halves lit = render(model(true), "lit", 32);
  expectNear(plain.left, plain.right, 0.02f, "the plain surface");
  expectNear(lit.left, plain.left, 0.03f, "the dark half: the surface alone");
  expectNear(lit.right, plain.right + Color(2, 1, 0.5f), 0.04f, "the bright half: + emission");
}

// Base colour from a black | white texture on a white-ish rough dielectric.
tinygltf::Model transformedTexture(const std::string& file, const tinygltf::Value& transform) {
  return quadModel([&](tinygltf::Model& m, tinygltf::Primitive&) {
    auto& pbr = m.materials[0].pbrMetallicRoughness;
    pbr.metallicFactor = 0;
    pbr.roughnessFactor = 1;
    pbr.baseColorTexture.index = addTexture(m, file);
    if (transform.IsObject()) {
      pbr.baseColorTexture.extensions["KHR_texture_transform"] = transform;
      m.extensionsUsed = {"KHR_texture_transform"};
    }
  });
}

TEST_F(GltfPbrScene, TextureTransformOffsetSwapsTheHalves) {
  const std::string file = halves("halves.png", {0, 0, 0}, {255, 255, 255});
  const Halves plain = render(transformedTexture(file, tinygltf::Value()), "plain");
  EXPECT_LT(plain.left.y, 0.2f);
  EXPECT_GT(plain.right.y, 0.8f);
  tinygltf::Value::Object offset;
  offset["offset"] = numbers({0.5, 0});
  const Halves moved = render(transformedTexture(file, tinygltf::Value(offset)), "moved");
  expectNear(moved.left, plain.right, 0.03f, "left half, offset by 0.5");
  expectNear(moved.right, plain.left, 0.03f, "right half, offset by 0.5");
}

// Rotation π/2 maps (u, v) to (v, −u): the texture's u runs down the quad, so its top half
// (v < 0.5) reads the black half; the opposite sign (the extension's GLSL listing) would read
// u' = 1 − v there, the white half.
TEST_F(GltfPbrScene, TextureTransformRotationTurnsUvsAsTheImplementationsDo) {
  const std::string file = halves("halves.png", {0, 0, 0}, {255, 255, 255});
  tinygltf::Value::Object rotation;
  rotation["rotation"] = tinygltf::Value(M_PI / 2);
  render(transformedTexture(file, tinygltf::Value(rotation)), "turned");
  const Color top = mean(2, kSize - 2, 2, kSize / 2 - 6);
  const Color bottom = mean(2, kSize - 2, kSize / 2 + 6, kSize - 2);
  EXPECT_LT(top.y, 0.2f);
  EXPECT_GT(bottom.y, 0.8f);
}

TEST_F(GltfPbrScene, VertexColourMultipliesTheBaseColour) {
  auto model = [&](bool vertexColours) {
    return quadModel([&](tinygltf::Model& m, tinygltf::Primitive& quad) {
      auto& pbr = m.materials[0].pbrMetallicRoughness;
      pbr.metallicFactor = 0;
      pbr.roughnessFactor = 0.5;
      if (!vertexColours) {
        pbr.baseColorFactor = {0.8, 0.4, 0.0, 1};
        return;
      }
      pbr.baseColorFactor = {0.8, 0.8, 0.8, 1};
      // Normalized unsigned bytes, RGBA: (1, 0.5, 0) on every vertex.
      const std::vector<uint8_t> rgba = {255, 128, 0, 255, 255, 128, 0, 255,
                                         255, 128, 0, 255, 255, 128, 0, 255};
      tinygltf::Accessor a;
      a.bufferView = appendGltfView(m, rgba.data(), rgba.size(), TINYGLTF_TARGET_ARRAY_BUFFER);
      a.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE;
      a.normalized = true;
      a.type = TINYGLTF_TYPE_VEC4;
      a.count = 4;
      m.accessors.push_back(a);
      quad.attributes["COLOR_0"] = int(m.accessors.size() - 1);
    });
  };
  const Halves tinted = render(model(true), "tinted");
  const Halves reference = render(model(false), "reference");
  // 128/255 · 0.8 = 0.4016 against 0.4: equal within the noise.
  expectNear(tinted.left, reference.left, 0.02f, "left half");
  expectNear(tinted.right, reference.right, 0.02f, "right half");
  EXPECT_LT(tinted.left.z, 0.2f);  // the coat alone: no blue in the base
}

TEST_F(GltfPbrScene, TexCoordOnePicksTheSecondUvSet) {
  const std::string file = halves("halves.png", {0, 0, 0}, {255, 255, 255});
  const Halves h = render(quadModel([&](tinygltf::Model& m, tinygltf::Primitive& quad) {
                            auto& pbr = m.materials[0].pbrMetallicRoughness;
                            pbr.metallicFactor = 0;
                            pbr.roughnessFactor = 1;
                            pbr.baseColorTexture.index = addTexture(m, file);
                            pbr.baseColorTexture.texCoord = 1;
                            // TEXCOORD_1 mirrors u: the white half lands on the left.
                            quad.attributes["TEXCOORD_1"] =
                                floatAccessor(m, {1, 1, 0, 1, 0, 0, 1, 0}, TINYGLTF_TYPE_VEC2, 2);
                          }),
                          "second-set");
  EXPECT_GT(h.left.y, 0.8f);
  EXPECT_LT(h.right.y, 0.2f);
}

}  // namespace
}  // namespace relief::test
