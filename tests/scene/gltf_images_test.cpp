// Images embedded in a glTF (a .glb's buffer views, data: URIs) are kept in relief's cache
// folder, named by their bytes, never in the system temp folder: the same image twice is one
// file, old entries are pruned, and a quad textured with an embedded image renders exactly as
// with the same image as an external file.
#include <gtest/gtest.h>

#include <chrono>
#include <fstream>

#include "render/renderer.h"
#include "scene/gltf_loader.h"
#include "scene/scene.h"
#include "support/cli_helpers.h"
#include "support/gltf_quad.h"

namespace relief::test {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;

class GltfImages : public testing::Test {
 protected:
  TempDir dir_{"relief-gltf-images"};
  ScopedEnv cache_{"XDG_CACHE_HOME", (dir_ / "cache").string()};
  ScopedEnv tmp_{"TMPDIR", (dir_ / "tmp").string()};
  fs::path imageCache() const { return dir_ / "cache" / "relief" / "gltf-images"; }

  void SetUp() override { fs::create_directories(dir_ / "tmp"); }

  GltfQuad maskQuad(GltfQuad::Image storage) {
    GltfQuad q;
    q.alphaMode = "MASK";
    q.png = writeStripePng(dir_ / "stripes.png", {0, 255, 255, 0, 255, 0, 0, 0}, 4);
    q.image = storage;
    return q;
  }

  Image render(const fs::path& gltf) {
    const json scene = {{"render", {{"width", 32}, {"height", 32}, {"spp", 2}, {"filter", "box"}}},
                        {"camera", {{"position", {0, 0, 3}}, {"look_at", {0, 0, 0}}, {"fov", 30}}},
                        {"lights", {{{"type", "environment"}, {"radiance", 1}}}},
                        {"objects", {{{"type", "gltf"}, {"file", gltf.string()}}}}};
    const std::string path = (dir_ / "scene.json").string();
    std::ofstream(path) << scene.dump(2);
    Scene loaded = loadScene(path);
    RenderOptions options;
    options.quiet = true;
    RenderStats stats;
    return Renderer(loaded, options).render(&stats);
  }

  size_t entries(const fs::path& folder) const {
    std::error_code ec;
    size_t n = 0;
    for (auto it = fs::recursive_directory_iterator(folder, ec);
         it != fs::recursive_directory_iterator(); ++it)
      ++n;
    return n;
  }
};

TEST_F(GltfImages, EmbeddedImagesRenderAsTheSameExternalImage) {
  writeQuadGltf(dir_ / "external.gltf", maskQuad(GltfQuad::Image::External));
  writeQuadGltf(dir_ / "embedded.glb", maskQuad(GltfQuad::Image::BufferView));
  writeQuadGltf(dir_ / "datauri.gltf", maskQuad(GltfQuad::Image::DataUri));
  const Image external = render(dir_ / "external.gltf");
  // The cut-out shows: some sky, some quad.
  float lo = 1, hi = 0;
  for (float v : external.pixels) lo = std::min(lo, v), hi = std::max(hi, v);
  EXPECT_LT(lo, 0.01f);
  EXPECT_GT(hi, 0.99f);
  EXPECT_TRUE(bitIdentical(render(dir_ / "embedded.glb"), external));
  EXPECT_TRUE(bitIdentical(render(dir_ / "datauri.gltf"), external));
  EXPECT_EQ(entries(dir_ / "tmp"), 0u) << "nothing in $TMPDIR";
  // One file for the image the .glb and the data: URI both embed.
  size_t images = 0;
  for (const auto& entry : fs::directory_iterator(imageCache()))
    images += entry.path().extension() == ".png";
  EXPECT_EQ(images, 1u);
}

TEST_F(GltfImages, TheSameImageEmbeddedTwiceIsOneFile) {
  GltfQuad q = maskQuad(GltfQuad::Image::BufferView);
  q.imageCopies = 2;
  writeQuadGltf(dir_ / "twice.glb", q);
  const GltfContent content = loadGltf((dir_ / "twice.glb").string());
  ASSERT_EQ(content.meshes.size(), 2u);
  const std::string first = content.meshes[0].alpha.textureSpec.value("texture", "");
  EXPECT_EQ(content.meshes[1].alpha.textureSpec.value("texture", ""), first);
  EXPECT_EQ(fs::path(first).parent_path(), imageCache());
  std::ifstream in(first, std::ios::binary);
  EXPECT_EQ(std::vector<unsigned char>(std::istreambuf_iterator<char>(in), {}), q.png);
}

TEST_F(GltfImages, OldCacheEntriesArePruned) {
  fs::create_directories(imageCache());
  const auto now = fs::file_time_type::clock::now();
  std::ofstream(imageCache() / "old.png") << "stale";
  fs::last_write_time(imageCache() / "old.png", now - std::chrono::hours(24 * 40));
  std::ofstream(imageCache() / "recent.png") << "recent";
  writeQuadGltf(dir_ / "model.glb", maskQuad(GltfQuad::Image::BufferView));
  loadGltf((dir_ / "model.glb").string());
  EXPECT_FALSE(fs::exists(imageCache() / "old.png"));
  EXPECT_TRUE(fs::exists(imageCache() / "recent.png"));
}

TEST_F(GltfImages, AlphaModeAndDoubleSidedReachTheMesh) {
  GltfQuad q = maskQuad(GltfQuad::Image::BufferView);
  q.alphaCutoff = 0.25;
  q.alpha = 0.5;
  q.doubleSided = false;
  writeQuadGltf(dir_ / "mask.glb", q);
  const Mesh mask = loadGltf((dir_ / "mask.glb").string()).meshes.at(0);
  EXPECT_EQ(mask.alpha.mode, MeshAlpha::Mode::Mask);
  EXPECT_FLOAT_EQ(mask.alpha.cutoff, 0.25f);
  EXPECT_FLOAT_EQ(mask.alpha.factor, 0.5f);
  EXPECT_FALSE(mask.doubleSided);
  EXPECT_TRUE(mask.alpha.textureSpec.contains("texture"));
  q.alphaMode = "OPAQUE";
  q.doubleSided = true;
  writeQuadGltf(dir_ / "opaque.glb", q);
  const Mesh opaque = loadGltf((dir_ / "opaque.glb").string()).meshes.at(0);
  EXPECT_FALSE(opaque.alpha.cutsOut());
  EXPECT_TRUE(opaque.alpha.textureSpec.is_null());
  EXPECT_TRUE(opaque.doubleSided);
}

}  // namespace
}  // namespace relief::test
