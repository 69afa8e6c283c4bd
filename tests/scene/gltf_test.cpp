// glTF import: a small model written with tinygltf's own writer (as .gltf with an external
// and a data-URI image, and as .glb with images in the binary chunk) is read back and
// checked for geometry, instance transforms, material specs and the camera; broken files
// must fail with an InputError naming them.
#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>
#include <tiny_gltf.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <glm/gtc/matrix_transform.hpp>
#include <limits>
#include <optional>

#include "core/error.h"
#include "scene/gltf_loader.h"
#include "support/cli_helpers.h"
#include "support/gltf_quad.h"

namespace relief {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;
using test::base64;

std::vector<unsigned char> readBytes(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void writeBytes(const fs::path& file, const std::string& bytes) {
  std::ofstream out(file, std::ios::binary);
  out << bytes;
}

// A 2×2 8-bit RGB PNG with one colour everywhere.
std::vector<unsigned char> writePng(const fs::path& file, unsigned char r, unsigned char g,
                                    unsigned char b) {
  const unsigned char pixels[12] = {r, g, b, r, g, b, r, g, b, r, g, b};
  auto out = OIIO::ImageOutput::create(file.string());
  EXPECT_TRUE(out);
  OIIO::ImageSpec spec(2, 2, 3, OIIO::TypeDesc::UINT8);
  EXPECT_TRUE(out->open(file.string(), spec));
  EXPECT_TRUE(out->write_image(OIIO::TypeDesc::UINT8, pixels));
  out->close();
  return readBytes(file);
}

class ModelBuilder {
 public:
  ModelBuilder() { model.buffers.emplace_back(); }
  tinygltf::Model model;

  int addView(const void* bytes, size_t size, int target = 0) {
    return test::appendGltfView(model, bytes, size, target);
  }
  template <class T>
  int addAccessor(const std::vector<T>& values, int componentType, int type, size_t components) {
    tinygltf::Accessor accessor;
    accessor.bufferView = addView(values.data(), values.size() * sizeof(T));
    accessor.componentType = componentType;
    accessor.type = type;
    accessor.count = values.size() / components;
    model.accessors.push_back(accessor);
    return int(model.accessors.size() - 1);
  }
  int addFloats(const std::vector<float>& values, int type, size_t components) {
    return addAccessor(values, TINYGLTF_COMPONENT_TYPE_FLOAT, type, components);
  }
};

struct Fixture {
  fs::path dir;
  std::vector<unsigned char> albedoPng, normalPng, metalRoughPng;
};

// The test model: mesh 'quad' with two primitives (an indexed textured quad and a
// non-indexed triangle without material), instanced by nodes 'left' (TRS) and 'right'
// (matrix) under a translated root; a camera node; four materials.
tinygltf::Model buildModel(Fixture& f, bool embedImages) {
  ModelBuilder b;
  tinygltf::Model& m = b.model;
  m.asset.version = "2.0";

  tinygltf::Primitive quad;
  quad.mode = TINYGLTF_MODE_TRIANGLES;
  quad.attributes["POSITION"] =
      b.addFloats({-1, -1, 0, 1, -1, 0, 1, 1, 0, -1, 1, 0}, TINYGLTF_TYPE_VEC3, 3);
  quad.attributes["NORMAL"] =
      b.addFloats({0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1}, TINYGLTF_TYPE_VEC3, 3);
  quad.attributes["TEXCOORD_0"] = b.addFloats({0, 1, 1, 1, 1, 0, 0, 0}, TINYGLTF_TYPE_VEC2, 2);
  quad.indices = b.addAccessor(std::vector<uint16_t>{0, 1, 2, 0, 2, 3},
                               TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT, TINYGLTF_TYPE_SCALAR, 1);
  quad.material = 0;
  tinygltf::Primitive triangle;
  triangle.mode = TINYGLTF_MODE_TRIANGLES;
  triangle.attributes["POSITION"] = b.addFloats({0, 0, 1, 1, 0, 1, 0, 1, 1}, TINYGLTF_TYPE_VEC3, 3);
  triangle.attributes["NORMAL"] = b.addFloats({0, 0, 1, 0, 0, 1, 0, 0, 1}, TINYGLTF_TYPE_VEC3, 3);
  tinygltf::Mesh mesh;
  mesh.name = "quad";
  mesh.primitives = {quad, triangle};
  m.meshes.push_back(mesh);

  // Images: 0 albedo, 1 normal map, 2 metallic-roughness (B = 64 → metalness 0.25).
  const std::vector<unsigned char>* pngs[3] = {&f.albedoPng, &f.normalPng, &f.metalRoughPng};
  const char* names[3] = {"albedo.png", "normal.png", "mr.png"};
  for (int i = 0; i < 3; ++i) {
    tinygltf::Image image;
    if (embedImages) {
      image.bufferView = b.addView(pngs[i]->data(), pngs[i]->size());
      image.mimeType = "image/png";
    } else {
      image.uri = i == 1 ? "data:image/png;base64," + base64(*pngs[i]) : names[i];
    }
    m.images.push_back(image);
  }
  tinygltf::Sampler clamp;
  clamp.wrapS = clamp.wrapT = TINYGLTF_TEXTURE_WRAP_CLAMP_TO_EDGE;
  m.samplers.push_back(clamp);
  for (int i = 0; i < 3; ++i) {
    tinygltf::Texture texture;
    texture.source = i;
    texture.sampler = i == 0 ? 0 : -1;
    m.textures.push_back(texture);
  }

  tinygltf::Material painted;
  painted.name = "painted";
  painted.pbrMetallicRoughness.baseColorTexture.index = 0;
  painted.pbrMetallicRoughness.metallicFactor = 0;
  painted.pbrMetallicRoughness.roughnessFactor = 0.25;
  painted.normalTexture.index = 1;
  painted.normalTexture.scale = 0.5;
  tinygltf::Material gold;
  gold.name = "gold";
  gold.pbrMetallicRoughness.baseColorFactor = {1.0, 0.75, 0.25, 1.0};
  gold.pbrMetallicRoughness.metallicFactor = 1;
  gold.pbrMetallicRoughness.roughnessFactor = 0.5;
  tinygltf::Material lamp;
  lamp.name = "lamp";
  lamp.emissiveFactor = {1.0, 0.5, 0.25};
  tinygltf::Value::Object strength;
  strength["emissiveStrength"] = tinygltf::Value(4.0);
  lamp.extensions["KHR_materials_emissive_strength"] = tinygltf::Value(strength);
  tinygltf::Material mostlyDielectric;
  mostlyDielectric.name = "mr";
  mostlyDielectric.pbrMetallicRoughness.metallicRoughnessTexture.index = 2;
  m.materials = {painted, gold, lamp, mostlyDielectric};
  m.extensionsUsed = {"KHR_materials_emissive_strength"};

  tinygltf::Camera camera;
  camera.type = "perspective";
  camera.name = "view";
  camera.perspective.yfov = 0.8;
  camera.perspective.aspectRatio = 1.5;
  camera.perspective.znear = 0.1;
  camera.perspective.zfar = 100;
  m.cameras.push_back(camera);

  tinygltf::Node root, left, right, eye;
  root.name = "root";
  root.translation = {0, 1, 0};
  root.children = {1, 2};
  left.name = "left";
  left.mesh = 0;
  left.translation = {2, 0, 0};
  left.rotation = {0, std::sqrt(0.5), 0, std::sqrt(0.5)};  // 90° about +Y
  left.scale = {2, 2, 2};
  right.name = "right";
  right.mesh = 0;
  right.matrix = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, -3, 0, 0, 1};  // column-major
  eye.name = "eye";
  eye.camera = 0;
  eye.translation = {0, 0, 5};
  m.nodes = {root, left, right, eye};
  tinygltf::Scene scene;
  scene.nodes = {0, 3};
  m.scenes.push_back(scene);
  m.defaultScene = 0;
  return m;
}

class GltfTest : public testing::Test {
 protected:
  void SetUp() override {
    f.dir = fs::path(testing::TempDir()) /
            ("relief-gltf-test-" +
             std::string(testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(f.dir);
    fs::create_directories(f.dir);
    f.albedoPng = writePng(f.dir / "albedo.png", 200, 100, 50);
    f.normalPng = writePng(f.dir / "normal.png", 128, 128, 255);
    f.metalRoughPng = writePng(f.dir / "mr.png", 0, 128, 64);
    // Embedded images go to relief's cache folder, never below $TMPDIR: both inside the
    // test folder, to see which is used.
    fs::create_directories(f.dir / "tmp");
    tmpdir_.emplace("TMPDIR", (f.dir / "tmp").string());
    cache_.emplace("XDG_CACHE_HOME", (f.dir / "cache").string());
  }
  void TearDown() override {
    cache_.reset();
    tmpdir_.reset();
    fs::remove_all(f.dir);
  }

  fs::path write(const tinygltf::Model& model, const std::string& name) {
    const fs::path file = f.dir / name;
    const bool binary = file.extension() == ".glb";
    tinygltf::TinyGLTF writer;
    writer.SetImageWriter(test::keepImageUri, nullptr);
    EXPECT_TRUE(writer.WriteGltfSceneToFile(&model, file.string(), false, true, true, binary));
    return file;
  }

  std::string errorOf(const fs::path& file) {
    try {
      loadGltf(file.string());
    } catch (const InputError& e) {
      return e.what();
    }
    return "(no InputError)";
  }

  void checkContent(const GltfContent& content, const fs::path& file, bool embedded) {
    ASSERT_EQ(content.meshes.size(), 2u);
    const Mesh& quad = content.meshes[0];
    const Mesh& triangle = content.meshes[1];
    EXPECT_EQ(quad.name, file.string() + ": mesh 'quad' primitive 0");
    EXPECT_EQ(triangle.name, file.string() + ": mesh 'quad' primitive 1");
    ASSERT_EQ(quad.vertexCount(), 4u);
    EXPECT_EQ(quad.positions[2], glm::vec3(1, 1, 0));
    EXPECT_EQ(quad.normals[3], glm::vec3(0, 0, 1));
    EXPECT_EQ(quad.uvs[1], glm::vec2(1, 1));
    EXPECT_EQ(quad.indices, (std::vector<uint32_t>{0, 1, 2, 0, 2, 3}));
    EXPECT_TRUE(quad.tangents.empty());
    EXPECT_EQ(triangle.indices, (std::vector<uint32_t>{0, 1, 2}));
    EXPECT_TRUE(triangle.uvs.empty());
    EXPECT_EQ(quad.material, 0);
    EXPECT_EQ(triangle.material, 4);  // the appended default

    // Instances: per node, per primitive, in traversal order.
    ASSERT_EQ(content.instances.size(), 4u);
    EXPECT_EQ(content.instances[0].mesh, 0u);
    EXPECT_EQ(content.instances[1].mesh, 1u);
    EXPECT_EQ(content.instances[2].mesh, 0u);
    EXPECT_EQ(content.instances[3].mesh, 1u);
    const auto apply = [](const glm::mat4& m, glm::vec3 p) {
      return glm::vec3(m * glm::vec4(p, 1));
    };
    // left = T(0,1,0) T(2,0,0) R_y(90°) S(2): (1,0,0) → (0,0,-2) → (2,1,-2).
    const glm::vec3 leftX = apply(content.instances[0].toWorld, {1, 0, 0});
    EXPECT_NEAR(glm::length(leftX - glm::vec3(2, 1, -2)), 0.0f, 1e-5f);
    const glm::vec3 leftZ = apply(content.instances[1].toWorld, {0, 0, 1});
    EXPECT_NEAR(glm::length(leftZ - glm::vec3(4, 1, 0)), 0.0f, 1e-5f);
    const glm::vec3 rightX = apply(content.instances[2].toWorld, {1, 0, 0});
    EXPECT_NEAR(glm::length(rightX - glm::vec3(-2, 1, 0)), 0.0f, 1e-6f);
    EXPECT_EQ(content.instances[2].toWorld, content.instances[3].toWorld);

    ASSERT_TRUE(content.camera.has_value());
    EXPECT_EQ(content.camera->name, "view");
    EXPECT_FLOAT_EQ(content.camera->yfov, 0.8f);
    EXPECT_FLOAT_EQ(content.camera->aspect, 1.5f);
    EXPECT_FLOAT_EQ(content.camera->znear, 0.1f);
    EXPECT_EQ(content.camera->toWorld, glm::translate(glm::mat4(1), glm::vec3(0, 0, 5)));

    // Materials, with the image paths checked separately.
    ASSERT_EQ(content.materials.size(), 5u);
    const json& painted = content.materials[0];
    ASSERT_EQ(painted.value("type", ""), "normalmap") << painted.dump(2);
    const std::string albedo = painted["material"]["base_color"]["texture"];
    const std::string normal = painted["normals"]["texture"];
    const std::string mr = content.materials[3]["metallic_roughness"]["texture"];
    const json expectedPainted = {{"type", "normalmap"},
                                  {"normals", {{"texture", normal}, {"wrap", "periodic"}}},
                                  {"scale", 0.5},
                                  {"material",
                                   {{"type", "gltf_pbr"},
                                    {"base_color", {{"texture", albedo}, {"wrap", "clamp"}}},
                                    {"metallic", 0.0},
                                    {"roughness", 0.25}}}};
    EXPECT_EQ(painted, expectedPainted) << painted.dump(2);
    EXPECT_EQ(content.materials[1], (json{{"type", "gltf_pbr"},
                                          {"base_color", {1.0, 0.75, 0.25}},
                                          {"metallic", 1.0},
                                          {"roughness", 0.5}}))
        << content.materials[1].dump();
    // Emission is added to the surface (which keeps its BSDF), no longer replacing it.
    EXPECT_EQ(content.materials[2], (json{{"type", "gltf_pbr"},
                                          {"base_color", {1.0, 1.0, 1.0}},
                                          {"metallic", 1.0},
                                          {"roughness", 1.0},
                                          {"emission", {4.0, 2.0, 1.0}}}))
        << content.materials[2].dump();
    // The metallicRoughness texture is read per texel by the plugin (G roughness, B metallic).
    EXPECT_EQ(content.materials[3],
              (json{{"type", "gltf_pbr"},
                    {"base_color", {1.0, 1.0, 1.0}},
                    {"metallic", 1.0},
                    {"roughness", 1.0},
                    {"metallic_roughness", {{"texture", mr}, {"wrap", "periodic"}}}}))
        << content.materials[3].dump();
    EXPECT_EQ(content.materials[4], (json{{"type", "diffuse"}, {"color", {0.8, 0.8, 0.8}}}));

    for (const std::string& path : {albedo, normal, mr})
      EXPECT_TRUE(fs::path(path).is_absolute()) << path;
    EXPECT_EQ(readBytes(albedo), f.albedoPng);
    EXPECT_EQ(readBytes(normal), f.normalPng);
    EXPECT_EQ(readBytes(mr), f.metalRoughPng);
    // External images are used in place; embedded ones (data URI, .glb) come from the cache.
    EXPECT_EQ(fs::path(albedo) == fs::absolute(f.dir / "albedo.png").lexically_normal(), !embedded);
    EXPECT_EQ(fs::path(normal).parent_path(), f.dir / "cache" / "relief" / "gltf-images") << normal;
    EXPECT_TRUE(fs::is_empty(f.dir / "tmp"));
    EXPECT_EQ(fs::path(normal).extension(), ".png");
    // OpenImageIO reads the cached image back with its pixels.
    auto in = OIIO::ImageInput::open(normal);
    ASSERT_TRUE(in);
    unsigned char pixels[12];
    ASSERT_TRUE(in->read_image(0, 0, 0, 3, OIIO::TypeDesc::UINT8, pixels));
    EXPECT_EQ(pixels[2], 255);
    EXPECT_EQ(pixels[9], 128);
  }

  Fixture f;
  std::optional<test::ScopedEnv> tmpdir_, cache_;
};

TEST_F(GltfTest, LoadsTextGltfWithExternalAndDataUriImages) {
  const fs::path file = write(buildModel(f, false), "model.gltf");
  checkContent(loadGltf(file.string()), file, false);
}

TEST_F(GltfTest, LoadsBinaryGlbWithEmbeddedImages) {
  const fs::path file = write(buildModel(f, true), "model.glb");
  const GltfContent content = loadGltf(file.string());
  checkContent(content, file, true);
  // Loading again reuses the cached images (same paths, same bytes).
  const GltfContent again = loadGltf(file.string());
  EXPECT_EQ(again.materials, content.materials);
}

TEST_F(GltfTest, MissingAndMalformedFilesNameTheFile) {
  EXPECT_NE(errorOf(f.dir / "absent.glb").find("absent.glb: no such file"), std::string::npos);

  writeBytes(f.dir / "garbage.glb", std::string("\x01\x02 this is not glTF \xff\xfe", 22));
  std::string error = errorOf(f.dir / "garbage.glb");
  EXPECT_NE(error.find((f.dir / "garbage.glb").string()), std::string::npos) << error;

  writeBytes(f.dir / "badmagic.glb",
             std::string("glTF\x02\x00\x00\x00\xff\xff\xff\x7f garbage", 20));
  error = errorOf(f.dir / "badmagic.glb");
  EXPECT_NE(error.find("badmagic.glb: not a valid glTF binary"), std::string::npos) << error;

  const fs::path good = write(buildModel(f, false), "good.gltf");
  std::vector<unsigned char> text = readBytes(good);
  writeBytes(f.dir / "truncated.gltf", std::string(text.begin(), text.begin() + text.size() / 2));
  error = errorOf(f.dir / "truncated.gltf");
  EXPECT_NE(error.find("truncated.gltf: not a valid glTF file"), std::string::npos) << error;
}

TEST_F(GltfTest, AccessorOutOfRangeIsAnInputError) {
  tinygltf::Model model = buildModel(f, true);
  model.accessors[0].count = 1000;  // POSITION of the quad, far past its buffer view
  const fs::path file = write(model, "overrun.glb");
  const std::string error = errorOf(file);
  EXPECT_NE(error.find("overrun.glb"), std::string::npos) << error;
  EXPECT_NE(error.find("reads past the end of bufferView"), std::string::npos) << error;

  model = buildModel(f, true);
  const int indexView = model.accessors[3].bufferView;
  uint16_t* indices = reinterpret_cast<uint16_t*>(
      &model.buffers[0].data[model.bufferViews[size_t(indexView)].byteOffset]);
  indices[4] = 9;  // vertex 9 of 4
  const std::string indexError = errorOf(write(model, "index.glb"));
  EXPECT_NE(indexError.find("index.glb: mesh 'quad' primitive 0"), std::string::npos) << indexError;
  EXPECT_NE(indexError.find("refers to vertex 9"), std::string::npos) << indexError;
}

TEST_F(GltfTest, NonFiniteDataIsAnInputError) {
  tinygltf::Model model = buildModel(f, true);
  const size_t offset = model.bufferViews[size_t(model.accessors[0].bufferView)].byteOffset;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::memcpy(&model.buffers[0].data[offset + 4], &nan, 4);  // vertex 0, y
  const std::string error = errorOf(write(model, "nan.glb"));
  EXPECT_NE(error.find("nan.glb: mesh 'quad' primitive 0"), std::string::npos) << error;
  EXPECT_NE(error.find("not finite"), std::string::npos) << error;
}

}  // namespace
}  // namespace relief

namespace relief {
namespace {

// Interleaved attributes (byteStride), quantized normalized integers (KHR_mesh_quantization),
// a sparse accessor and a non-indexed triangle strip in one primitive.
TEST_F(GltfTest, InterleavedQuantizedSparseStrip) {
  ModelBuilder b;
  tinygltf::Model& m = b.model;
  struct Vertex {
    float position[3];
    uint16_t uv[2];
  };
  static_assert(sizeof(Vertex) == 16);
  const Vertex vertices[4] = {{{0, 0, 0}, {0, 65535}},
                              {{1, 0, 0}, {65535, 65535}},
                              {{0, 1, 0}, {0, 0}},
                              {{5, 5, 5}, {65535, 0}}};  // position replaced by the sparse part
  const int interleaved = b.addView(vertices, sizeof vertices);
  m.bufferViews[size_t(interleaved)].byteStride = sizeof(Vertex);
  tinygltf::Accessor position;
  position.bufferView = interleaved;
  position.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT;
  position.type = TINYGLTF_TYPE_VEC3;
  position.count = 4;
  const uint8_t sparseIndex[1] = {3};
  const float sparseValue[3] = {1, 1, 0};
  position.sparse.isSparse = true;
  position.sparse.count = 1;
  position.sparse.indices.bufferView = b.addView(sparseIndex, 1);
  position.sparse.indices.byteOffset = 0;
  position.sparse.indices.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE;
  position.sparse.values.bufferView = b.addView(sparseValue, sizeof sparseValue);
  position.sparse.values.byteOffset = 0;
  tinygltf::Accessor uv = position;
  uv.sparse.isSparse = false;
  uv.byteOffset = 12;
  uv.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT;
  uv.normalized = true;
  uv.type = TINYGLTF_TYPE_VEC2;
  const int8_t normals[16] = {0, 0, 127, 0, 0, 0, 127, 0, 0, 0, 127, 0, 0, 0, 127, 0};
  tinygltf::Accessor normal;
  normal.bufferView = b.addView(normals, sizeof normals);
  m.bufferViews[size_t(normal.bufferView)].byteStride = 4;
  normal.componentType = TINYGLTF_COMPONENT_TYPE_BYTE;
  normal.normalized = true;
  normal.type = TINYGLTF_TYPE_VEC3;
  normal.count = 4;
  m.accessors = {position, uv, normal};
  tinygltf::Primitive strip;
  strip.mode = TINYGLTF_MODE_TRIANGLE_STRIP;
  strip.attributes = {{"POSITION", 0}, {"TEXCOORD_0", 1}, {"NORMAL", 2}};
  tinygltf::Mesh mesh;
  mesh.primitives = {strip};
  m.meshes = {mesh};
  tinygltf::Node node;
  node.mesh = 0;
  m.nodes = {node};  // no scene: the root node is found by itself
  m.extensionsUsed = m.extensionsRequired = {"KHR_mesh_quantization"};

  const fs::path file = write(m, "packed.glb");
  const GltfContent content = loadGltf(file.string());
  ASSERT_EQ(content.meshes.size(), 1u);
  const Mesh& loaded = content.meshes[0];
  EXPECT_EQ(loaded.name, file.string() + ": mesh '#0' primitive 0");
  EXPECT_EQ(loaded.positions, (std::vector<glm::vec3>{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}}));
  EXPECT_EQ(loaded.uvs, (std::vector<glm::vec2>{{0, 1}, {1, 1}, {0, 0}, {1, 0}}));
  EXPECT_EQ(loaded.normals, std::vector<glm::vec3>(4, glm::vec3(0, 0, 1)));
  // Strip (0 1 2 3) → (0 1 2), (2 1 3): both counter-clockwise seen from +Z.
  EXPECT_EQ(loaded.indices, (std::vector<uint32_t>{0, 1, 2, 2, 1, 3}));
  EXPECT_EQ(content.instances.size(), 1u);
  EXPECT_EQ(content.materials.size(), 1u);  // just the default
  EXPECT_FALSE(content.camera.has_value());

  m.extensionsRequired = {"KHR_draco_mesh_compression"};
  const std::string error = errorOf(write(m, "draco.glb"));
  EXPECT_NE(
      error.find("draco.glb: requires the unsupported glTF extension KHR_draco_mesh_compression"),
      std::string::npos)
      << error;

  m.extensionsRequired.clear();
  m.nodes.resize(2);
  m.nodes[0].children = {1};
  m.nodes[1].children = {0};
  tinygltf::Scene scene;
  scene.nodes = {0};
  m.scenes = {scene};
  const std::string cycle = errorOf(write(m, "cycle.glb"));
  EXPECT_NE(cycle.find("cycle.glb: the node hierarchy contains a cycle"), std::string::npos)
      << cycle;
}

}  // namespace
}  // namespace relief
