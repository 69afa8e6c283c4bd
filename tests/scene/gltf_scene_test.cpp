// A glTF asset inside a JSON scene: its camera lent to the render, its materials replaced one
// by one by name, a Z-up asset turned Y-up, relief put on the asset's own materials, and a
// normal-mapped asset compared against its own base. The assets are written here with
// tinygltf: quads side by side in the XY plane, one material each, and a camera on +Z.
#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>
#include <tiny_gltf.h>

#include <cmath>
#include <filesystem>
#include <glm/gtc/matrix_transform.hpp>
#include <string>
#include <vector>

#include "core/error.h"
#include "support/cli_helpers.h"

namespace relief::test {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

struct TestAsset {
  // One unit quad per material, left to right, centred on x = 0; base colours differ.
  std::vector<std::string> materials = {"Left", "Right"};
  bool camera = true;     // a perspective camera node at (0, 0, 3) looking down −Z
  std::string normalMap;  // an image file for material 0's normalTexture; empty: none
  glm::vec3 offset{0};    // added to every position (in the asset's own axes)
};

template <class T>
int addAccessor(tinygltf::Model& m, const std::vector<T>& values, int component, int type,
                size_t count) {
  tinygltf::Accessor a;
  a.bufferView = appendGltfView(m, values.data(), values.size() * sizeof(T));
  a.componentType = component;
  a.type = type;
  a.count = count;
  m.accessors.push_back(a);
  return int(m.accessors.size() - 1);
}

tinygltf::Primitive quadPrimitive(tinygltf::Model& m, float x0, glm::vec3 offset, int material) {
  std::vector<float> p;
  const float corners[4][2] = {{x0, -0.5f}, {x0 + 1, -0.5f}, {x0 + 1, 0.5f}, {x0, 0.5f}};
  for (const auto& c : corners) p.insert(p.end(), {c[0] + offset.x, c[1] + offset.y, offset.z});
  tinygltf::Primitive q;
  q.mode = TINYGLTF_MODE_TRIANGLES;
  q.attributes["POSITION"] =
      addAccessor(m, p, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, 4);
  m.accessors.back().minValues = {x0 + offset.x, -0.5 + offset.y, offset.z};
  m.accessors.back().maxValues = {x0 + 1 + offset.x, 0.5 + offset.y, offset.z};
  q.attributes["NORMAL"] = addAccessor(m, std::vector<float>{0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1},
                                       TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, 4);
  q.attributes["TEXCOORD_0"] = addAccessor(m, std::vector<float>{0, 1, 1, 1, 1, 0, 0, 0},
                                           TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC2, 4);
  q.indices = addAccessor(m, std::vector<uint16_t>{0, 1, 2, 0, 2, 3},
                          TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT, TINYGLTF_TYPE_SCALAR, 6);
  q.material = material;
  return q;
}

bool keepImageUri(const std::string*, const std::string*, const tinygltf::Image* image, bool,
                  std::string* outUri, void*) {
  *outUri = image->uri;
  return true;
}

void writeAsset(const fs::path& file, const TestAsset& a) {
  tinygltf::Model m;
  m.asset.version = "2.0";
  m.buffers.emplace_back();
  tinygltf::Mesh mesh;
  mesh.name = "quads";
  const float width = 1.1f * float(a.materials.size()) - 0.1f;
  for (size_t i = 0; i < a.materials.size(); ++i) {
    mesh.primitives.push_back(quadPrimitive(m, -0.5f * width + 1.1f * float(i), a.offset, int(i)));
    tinygltf::Material mat;
    mat.name = a.materials[i];
    const double shade = 0.3 + 0.4 * double(i) / double(a.materials.size());
    mat.pbrMetallicRoughness.baseColorFactor = {shade, 0.5, 1 - shade, 1};
    mat.pbrMetallicRoughness.metallicFactor = 0;
    mat.pbrMetallicRoughness.roughnessFactor = 0.6;
    m.materials.push_back(mat);
  }
  if (!a.normalMap.empty()) {
    tinygltf::Image image;
    image.uri = a.normalMap;
    m.images.push_back(image);
    tinygltf::Texture texture;
    texture.source = 0;
    m.textures.push_back(texture);
    m.materials[0].normalTexture.index = 0;
  }
  m.meshes.push_back(mesh);
  tinygltf::Node quads;
  quads.mesh = 0;
  m.nodes.push_back(quads);
  tinygltf::Scene scene;
  scene.nodes = {0};
  if (a.camera) {
    tinygltf::Camera camera;
    camera.type = "perspective";
    camera.perspective.yfov = 0.9;
    camera.perspective.aspectRatio = 1.0;  // ignored: the render's resolution decides
    camera.perspective.znear = 0.1;
    m.cameras.push_back(camera);
    tinygltf::Node eye;
    eye.camera = 0;
    eye.translation = {0.2, 0.1, 3};
    m.nodes.push_back(eye);
    scene.nodes.push_back(1);
  }
  m.scenes.push_back(scene);
  m.defaultScene = 0;
  tinygltf::TinyGLTF writer;
  writer.SetImageWriter(keepImageUri, nullptr);
  const bool binary = file.extension() == ".glb";
  if (!writer.WriteGltfSceneToFile(&m, file.string(), false, true, true, binary))
    ADD_FAILURE() << "tinygltf could not write " << file;
}

// A 4×4 tangent-space normal map of one tilted normal, (0.6, 0, 0.8).
void writeTiltedNormalMap(const fs::path& file) {
  std::vector<unsigned char> pixels;
  for (int i = 0; i < 16; ++i) pixels.insert(pixels.end(), {204, 128, 230});
  auto out = OIIO::ImageOutput::create(file.string());
  ASSERT_TRUE(out);
  ASSERT_TRUE(out->open(file.string(), OIIO::ImageSpec(4, 4, 3, OIIO::TypeDesc::UINT8)));
  ASSERT_TRUE(out->write_image(OIIO::TypeDesc::UINT8, pixels.data()));
  out->close();
}

// The lights relief gives a plain glTF render (scene_loader.cpp's fromGltf), spelt in JSON.
json plainGltfLights() {
  return json::array(
      {{{"type", "directional"}, {"direction", {-0.4, -1.0, -0.6}}, {"irradiance", 2.5}},
       {{"type", "environment"}, {"radiance", {0.4, 0.45, 0.5}}}});
}

json sceneWith(const json& object, bool withCamera = true) {
  json scene = {{"render", {{"width", 48}, {"height", 32}, {"spp", 2}, {"integrator", "whitted"}}},
                {"lights", plainGltfLights()},
                {"objects", json::array({object})}};
  if (withCamera)
    scene["camera"] = {{"position", {0.3, 0.9, 2.6}}, {"look_at", {0, 0, 0}}, {"fov", 50}};
  return scene;
}

// A plain glTF render (its camera, sun and sky) at 48×32, 2 spp.
RenderResult renderFile(const fs::path& file, SceneOverrides overrides = {}) {
  overrides.width = 48;
  overrides.height = 32;
  overrides.spp = 2;
  Scene scene = loadScene(file.string(), overrides);
  RenderOptions options;
  options.quiet = true;
  Renderer renderer(scene, options);
  RenderResult result;
  result.image = renderer.render(&result.stats);
  return result;
}

SceneOverrides methodOverride(ReliefMethod m) {
  SceneOverrides o;
  o.relief = m;
  return o;
}

double rgbRmse(const Image& a, const Image& b) {
  double sum = 0;
  size_t n = 0;
  for (int y = 0; y < a.height; ++y)
    for (int x = 0; x < a.width; ++x)
      for (const char* c : {"R", "G", "B"}) {
        const double d = channel(a, x, y, c) - channel(b, x, y, c);
        sum += d * d;
        ++n;
      }
  return std::sqrt(sum / double(n));
}

const json kBumps = {{"height", {{"type", "bumps"}, {"frequency", 3}, {"radius", 0.4}}},
                     {"scale", 0.25}};

class GltfScene : public testing::Test {
 protected:
  TempDir dir_{"relief-gltf-scene"};
  ScopedEnv cache_{"XDG_CACHE_HOME", (dir_ / "cache").string()};
  ScopedEnv tmp_{"TMPDIR", dir_.path().string()};
};

// "camera": true renders through the asset's camera: the same image as `relief render
// model.glb`, which uses it; moved with the object, the camera moves along.
TEST_F(GltfScene, LentCameraGivesThePlainGlbRender) {
  writeAsset(dir_ / "model.glb", {});
  SceneOverrides whitted;
  whitted.integrator = "whitted";
  const RenderResult plain = renderFile(dir_ / "model.glb", whitted);

  const json lent = sceneWith({{"type", "gltf"}, {"file", "model.glb"}, {"camera", true}}, false);
  const RenderResult fromJson = renderSceneJson(lent, dir_);
  EXPECT_TRUE(bitIdentical(plain.image, fromJson.image));

  // Both the model and its camera moved: the same picture (a sun and a uniform sky do not
  // care where things are), up to rounding.
  const json moved = sceneWith(
      {{"type", "gltf"}, {"file", "model.glb"}, {"camera", true}, {"position", {3, -2, 1}}}, false);
  const RenderResult shifted = renderSceneJson(moved, dir_);
  EXPECT_LT(rgbRmse(plain.image, shifted.image), 1e-3);
  float lit = 0;
  for (int x = 0; x < 48; ++x) lit += channel(shifted.image, x, 16, "A");
  EXPECT_GT(lit, 16.0f);  // the quads fill most of the middle row: the camera looks at them

  // Bad requests name the problem.
  writeAsset(dir_ / "blind.glb", TestAsset{{"Left"}, false, "", glm::vec3(0)});
  std::string error = inputErrorOf([&] {
    loadScene(writeSceneFile(
        dir_ / "blind.json",
        sceneWith({{"type", "gltf"}, {"file", "blind.glb"}, {"camera", true}}, false)));
  });
  EXPECT_NE(error.find("blind.glb has no perspective camera"), std::string::npos) << error;
  error = inputErrorOf([&] {
    loadScene(
        writeSceneFile(dir_ / "twice.json",
                       sceneWith({{"type", "gltf"}, {"file", "model.glb"}, {"camera", true}})));
  });
  EXPECT_NE(error.find("objects[0].camera: the scene has a \"camera\" too"), std::string::npos)
      << error;
}

// "materials": {"Right": ...} replaces that material only: every pixel of the left quad keeps
// its bytes, the right quad's change; an unknown name lists the asset's names.
TEST_F(GltfScene, PerMaterialOverrideChangesOnlyThatMaterial) {
  writeAsset(dir_ / "model.glb", {});
  const json asset = {{"type", "gltf"}, {"file", "model.glb"}};
  json red = asset;
  red["materials"] = {{"Right", {{"type", "diffuse"}, {"color", {0.9, 0.05, 0.05}}}}};
  json named = sceneWith(asset);
  named["materials"] = {{"chrome", {{"type", "conductor"}, {"color", 0.9}, {"roughness", 0.1}}}};
  named["objects"][0]["materials"] = {{"Left", "chrome"}};
  const RenderResult before = renderSceneJson(sceneWith(asset), dir_);
  const RenderResult after = renderSceneJson(sceneWith(red), dir_);
  const RenderResult chrome = renderSceneJson(named, dir_);
  size_t left = 0, right = 0, rightChanged = 0, leftChangedByChrome = 0;
  for (int y = 0; y < 32; ++y)
    for (int x = 0; x < 48; ++x) {
      const float id = channel(before.image, x, y, "id");
      ASSERT_EQ(id, channel(after.image, x, y, "id"));
      bool same = true, sameChrome = true;
      for (const char* c : {"R", "G", "B"}) {
        same = same && channel(before.image, x, y, c) == channel(after.image, x, y, c);
        sameChrome = sameChrome && channel(before.image, x, y, c) == channel(chrome.image, x, y, c);
      }
      if (id == 1) {
        ++left;
        EXPECT_TRUE(same) << "left quad pixel " << x << "," << y;
        leftChangedByChrome += sameChrome ? 0 : 1;
      } else if (id == 2) {
        ++right;
        rightChanged += same ? 0 : 1;
        EXPECT_TRUE(sameChrome) << "right quad pixel " << x << "," << y;
      }
    }
  EXPECT_GT(left, 100u);
  EXPECT_GT(right, 100u);
  EXPECT_EQ(rightChanged, right);
  EXPECT_GT(leftChangedByChrome, left * 9 / 10);  // all but pixels the sky shows through

  json typo = sceneWith(asset);
  typo["objects"][0]["materials"] = {{"Rihgt", {{"type", "diffuse"}}}};
  const std::string error =
      inputErrorOf([&] { loadScene(writeSceneFile(dir_ / "typo.json", typo)); });
  EXPECT_NE(error.find("typo.json: objects[0].materials: 'Rihgt' is not a material of "),
            std::string::npos)
      << error;
  EXPECT_NE(error.find("model.glb (its materials: 'Left', 'Right')"), std::string::npos) << error;
}

// "up": "z": the asset's +Z becomes +Y, before the object's own transform.
TEST_F(GltfScene, UpZTurnsAZUpAssetYUp) {
  // A Z-up asset: its quads stand 2 units above the ground, which is z = 2 in its own axes.
  writeAsset(dir_ / "zup.glb", TestAsset{{"Left"}, false, "", glm::vec3(0, 0, 2)});
  const auto worldCentre = [&](const json& object) {
    const Scene scene = loadScene(writeSceneFile(dir_ / "zup.json", sceneWith(object)));
    glm::vec3 sum(0);
    size_t n = 0;
    for (const auto& inst : scene.instances)
      for (const auto& p : scene.meshes[inst.mesh].positions) {
        sum += glm::vec3(inst.toWorld * glm::vec4(p, 1));
        ++n;
      }
    return sum / float(n);
  };
  const json zup = {{"type", "gltf"}, {"file", "zup.glb"}, {"up", "z"}};
  const glm::vec3 c = worldCentre(zup);
  EXPECT_NEAR(c.y, 2.0f, 1e-6f);
  EXPECT_NEAR(c.z, 0.0f, 1e-6f);
  // The conversion comes first: then the object's translation.
  json moved = zup;
  moved["position"] = {0, 0, 5};
  const glm::vec3 m = worldCentre(moved);
  EXPECT_NEAR(m.y, 2.0f, 1e-6f);
  EXPECT_NEAR(m.z, 5.0f, 1e-6f);
  // "y" (the default) leaves it alone; anything else is refused.
  json y = zup;
  y["up"] = "y";
  EXPECT_NEAR(worldCentre(y).z, 2.0f, 1e-6f);
  json x = zup;
  x["up"] = "x";
  const std::string error = inputErrorOf([&] { worldCentre(x); });
  EXPECT_NE(error.find("objects[0].up: expected \"y\" or \"z\", got 'x'"), std::string::npos)
      << error;
}

// "relief" on the object puts a height on every material of the asset, kept as authored:
// displacement dices (more triangles) and moves the outline, `none` is the asset without it.
// In a "materials" entry it applies to that material alone.
TEST_F(GltfScene, ReliefOnTheAssetsOwnMaterials) {
  writeAsset(dir_ / "model.glb", {});
  const json asset = {{"type", "gltf"}, {"file", "model.glb"}};
  json withRelief = asset;
  withRelief["relief"] = kBumps;
  // From the side, low over the quads: bumps toward +Z move their outline against the sky.
  const auto sceneWith = [](const json& object) {
    json scene = relief::test::sceneWith(object);
    scene["camera"] = {{"position", {2.4, 0.3, 1.2}}, {"look_at", {0, 0, 0}}, {"fov", 50}};
    return scene;
  };
  const RenderResult plain = renderSceneJson(sceneWith(asset), dir_);
  const RenderResult none =
      renderSceneJson(sceneWith(withRelief), dir_, methodOverride(ReliefMethod::None));
  EXPECT_TRUE(bitIdentical(plain.image, none.image));
  const RenderResult displaced =
      renderSceneJson(sceneWith(withRelief), dir_, methodOverride(ReliefMethod::Displacement));
  EXPECT_GT(displaced.stats.triangles, 50 * plain.stats.triangles);
  size_t outlineMoved = 0;
  for (int y = 0; y < 32; ++y)
    for (int x = 0; x < 48; ++x)
      outlineMoved +=
          (channel(plain.image, x, y, "A") > 0.5f) != (channel(displaced.image, x, y, "A") > 0.5f);
  EXPECT_GT(outlineMoved, 5u);
  const RenderResult bump =
      renderSceneJson(sceneWith(withRelief), dir_, methodOverride(ReliefMethod::Bump));
  EXPECT_GT(rgbRmse(plain.image, bump.image), 1e-3);
  EXPECT_EQ(bump.stats.triangles, plain.stats.triangles);

  // One material: the right quad gets the height, the left keeps none; the bases stay the
  // asset's (so `none` is still the plain render).
  json one = asset;
  one["materials"] = {{"Right", {{"relief", kBumps}}}};
  const Scene loaded = loadScene(writeSceneFile(dir_ / "one.json", sceneWith(one)),
                                 methodOverride(ReliefMethod::Bump));
  ASSERT_EQ(loaded.meshes.size(), 2u);
  EXPECT_EQ(loaded.materials[loaded.meshes[0].material].height, nullptr);
  EXPECT_NE(loaded.materials[loaded.meshes[1].material].height, nullptr);
  const RenderResult oneNone =
      renderSceneJson(sceneWith(one), dir_, methodOverride(ReliefMethod::None));
  EXPECT_TRUE(bitIdentical(plain.image, oneNone.image));
  const RenderResult oneDisplaced =
      renderSceneJson(sceneWith(one), dir_, methodOverride(ReliefMethod::Displacement));
  EXPECT_GT(oneDisplaced.stats.triangles, 25 * plain.stats.triangles);
  EXPECT_LT(oneDisplaced.stats.triangles, displaced.stats.triangles);
}

// A normal map and no height: `none` asked for is the base without the map, `normal` (and any
// other method) the map, a render that asks for no method the asset as authored.
TEST_F(GltfScene, NormalMappedAssetAgainstItsOwnBase) {
  writeTiltedNormalMap(dir_ / "normal.png");
  TestAsset mapped;
  mapped.normalMap = "normal.png";
  writeAsset(dir_ / "mapped.gltf", mapped);
  writeAsset(dir_ / "base.gltf", {});
  const RenderResult base = renderFile(dir_ / "base.gltf");
  const RenderResult none = renderFile(dir_ / "mapped.gltf", methodOverride(ReliefMethod::None));
  const RenderResult normal =
      renderFile(dir_ / "mapped.gltf", methodOverride(ReliefMethod::Normal));
  const RenderResult authored = renderFile(dir_ / "mapped.gltf");
  const RenderResult bump = renderFile(dir_ / "mapped.gltf", methodOverride(ReliefMethod::Bump));
  EXPECT_TRUE(bitIdentical(base.image, none.image));
  EXPECT_GT(rgbRmse(none.image, normal.image), 0.003);
  EXPECT_TRUE(bitIdentical(authored.image, normal.image));
  EXPECT_TRUE(bitIdentical(bump.image, normal.image));
  const Scene scene = loadScene((dir_ / "mapped.gltf").string());
  EXPECT_FALSE(scene.hasRelief());
  EXPECT_TRUE(scene.hasAuthoredNormalMaps());
}

// End to end: relief compare on the normal-mapped glTF itself renders none ≠ normal, normal
// scoring a perfect match against the reference (which shows the map too).
TEST_F(GltfScene, CompareRunsOnANormalMappedGltf) {
  writeTiltedNormalMap(dir_ / "normal.png");
  TestAsset mapped;
  mapped.normalMap = "normal.png";
  writeAsset(dir_ / "mapped.gltf", mapped);
  const fs::path out = dir_ / "out";
  const ProcessResult r =
      runRelief({"compare", (dir_ / "mapped.gltf").string(), "-o", out.string(), "--methods",
                 "none,normal,bump", "--res", "40x30", "--spp", "2", "--quiet"},
                120);
  ASSERT_TRUE(r.exited && r.exitCode == 0) << r.describe();
  EXPECT_NE(r.err.find("a normal map without a height: bump renders the authored normal map"),
            std::string::npos)
      << r.err;
  const json report = json::parse(readFileBytes(out / "compare.json"));
  const json& methods = report.at("methods");
  EXPECT_GT(methods.at("none").at("rmse").get<double>(), 0.01);
  EXPECT_EQ(methods.at("normal").at("rmse").get<double>(), 0.0);
  EXPECT_EQ(methods.at("bump").at("rmse").get<double>(), 0.0);
}

// The README's example, scenes/gltf/crate.json: the model's camera, turned Y-up with the
// model (the crate stands on the floor), relief on both of its materials.
TEST_F(GltfScene, ShippedCrateExample) {
  const Scene scene =
      loadScene(sourcePath("scenes/gltf/crate.json"), methodOverride(ReliefMethod::Bump));
  ASSERT_TRUE(scene.camera.toWorld.has_value());
  const glm::vec3 eye((*scene.camera.toWorld)[3]);
  EXPECT_NEAR(eye.y, 1.7f, 1e-5f);  // the file's +Z
  EXPECT_NEAR(eye.z, 2.6f, 1e-5f);  // the file's −Y
  size_t withHeight = 0, crateMeshes = 0;
  float lowest = 1e9f;
  for (const auto& inst : scene.instances) {
    const Mesh& mesh = scene.meshes[inst.mesh];
    if (mesh.name.find("crate.gltf") == std::string::npos) continue;
    ++crateMeshes;
    withHeight += scene.materials[size_t(mesh.material)].height ? 1 : 0;
    for (const auto& p : mesh.positions)
      lowest = std::min(lowest, glm::vec3(inst.toWorld * glm::vec4(p, 1)).y);
  }
  EXPECT_EQ(crateMeshes, 2u);
  EXPECT_EQ(withHeight, 2u);
  EXPECT_NEAR(lowest, 0.0f, 1e-6f);
}

}  // namespace
}  // namespace relief::test
