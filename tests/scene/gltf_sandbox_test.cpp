// What a glTF may read: buffer and image URIs resolve only inside the glTF's folder and the
// --search-path folders, after ".." and symlinks are resolved. Absolute paths, escapes (plain,
// percent-encoded or through a symlink) and schemes other than data: exit 2 naming the URI,
// and nothing outside is read; a URI into a subfolder or a search-path folder still works.
#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>

#include "support/cli_helpers.h"

namespace relief::test {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

// One triangle's positions (3 × vec3 float), the bytes of every buffer below.
std::string triangleBytes() {
  const float p[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  return std::string(reinterpret_cast<const char*>(p), sizeof p);
}

std::string base64(const std::string& bytes) {
  static const char* alphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (size_t i = 0; i < bytes.size(); i += 3) {
    uint32_t chunk = uint32_t(uint8_t(bytes[i])) << 16;
    if (i + 1 < bytes.size()) chunk |= uint32_t(uint8_t(bytes[i + 1])) << 8;
    if (i + 2 < bytes.size()) chunk |= uint8_t(bytes[i + 2]);
    out += alphabet[(chunk >> 18) & 63];
    out += alphabet[(chunk >> 12) & 63];
    out += i + 1 < bytes.size() ? alphabet[(chunk >> 6) & 63] : '=';
    out += i + 2 < bytes.size() ? alphabet[chunk & 63] : '=';
  }
  return out;
}

std::string embeddedBuffer() {
  return "data:application/octet-stream;base64," + base64(triangleBytes());
}

// A triangle whose buffer is `bufferUri`; with `imageUri`, its material's base colour is that
// image (texture coordinates on the triangle, so the texture is really used).
json gltfWith(const std::string& bufferUri, const std::string& imageUri = "") {
  json g = {{"asset", {{"version", "2.0"}}},
            {"scenes", {{{"nodes", {0}}}}},
            {"nodes", {{{"mesh", 0}}}},
            {"meshes", {{{"primitives", {{{"attributes", {{"POSITION", 0}}}}}}}}},
            {"accessors",
             {{{"bufferView", 0},
               {"componentType", 5126},
               {"count", 3},
               {"type", "VEC3"},
               {"min", {0, 0, 0}},
               {"max", {1, 1, 0}}}}},
            {"bufferViews", {{{"buffer", 0}, {"byteLength", 36}}}},
            {"buffers", {{{"uri", bufferUri}, {"byteLength", 36}}}}};
  if (!imageUri.empty()) {
    g["images"] = {{{"uri", imageUri}}};
    g["textures"] = {{{"source", 0}}};
    g["materials"] = {{{"pbrMetallicRoughness", {{"baseColorTexture", {{"index", 0}}}}}}};
    g["meshes"][0]["primitives"][0]["material"] = 0;
  }
  return g;
}

void writePng(const fs::path& file) {
  const unsigned char pixels[12] = {200, 100, 50, 200, 100, 50, 200, 100, 50, 200, 100, 50};
  auto out = OIIO::ImageOutput::create(file.string());
  ASSERT_TRUE(out);
  OIIO::ImageSpec spec(2, 2, 3, OIIO::TypeDesc::UINT8);
  ASSERT_TRUE(out->open(file.string(), spec));
  ASSERT_TRUE(out->write_image(OIIO::TypeDesc::UINT8, pixels));
  out->close();
}

// <tmp>/asset/ holds the glTF (and sub/ a legitimate buffer and image); <tmp>/outside/ holds
// files the glTF must not reach; asset/link.* are symlinks to them.
class GltfSandbox : public ::testing::Test {
 protected:
  void SetUp() override {
    fs::create_directories(asset() / "sub");
    fs::create_directories(outside());
    writeTextFile(asset() / "sub" / "tri.bin", triangleBytes());
    writeTextFile(outside() / "secret.bin", triangleBytes());
    writePng(asset() / "sub" / "colour.png");
    writePng(outside() / "secret.png");
    fs::create_symlink(outside() / "secret.bin", asset() / "link.bin");
    fs::create_symlink(outside() / "secret.png", asset() / "link.png");
  }
  fs::path asset() const { return dir_ / "asset"; }
  fs::path outside() const { return dir_ / "outside"; }

  ProcessResult render(const json& gltf, std::vector<std::string> extra = {}) {
    const fs::path file = asset() / "model.gltf";
    writeTextFile(file, gltf.dump(1));
    std::vector<std::string> args = {"render",  file.string(), "-o",  (dir_ / "out.exr").string(),
                                     "--quiet", "--res",       "8x8", "--spp",
                                     "1"};
    args.insert(args.end(), extra.begin(), extra.end());
    return runRelief(args);
  }

  // Exit 2, no crash, the glTF and the URI named, and no output written.
  void expectRefused(const json& gltf, const std::string& uri, const std::string& problem) {
    SCOPED_TRACE(uri);
    const ProcessResult r = render(gltf);
    ASSERT_TRUE(r.exited) << r.describe();
    EXPECT_EQ(r.exitCode, 2) << r.describe();
    EXPECT_NE(r.err.find("model.gltf"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("URI '" + uri + "'"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(problem), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(dir_ / "out.exr"));
  }

  TempDir dir_{"relief-gltf-sandbox"};
};

TEST_F(GltfSandbox, SubfolderUrisStillWork) {
  const ProcessResult r = render(gltfWith("sub/tri.bin", "sub/colour.png"));
  EXPECT_EQ(r.exitCode, 0) << r.describe();
  // "./" and a ".." that stays inside the folder are inside too.
  EXPECT_EQ(render(gltfWith("./sub/../sub/tri.bin", "sub/./colour.png")).exitCode, 0);
  // Percent-encoded names inside the folder decode as before.
  EXPECT_EQ(render(gltfWith("sub/tri%2Ebin", "sub%2Fcolour.png")).exitCode, 0);
}

TEST_F(GltfSandbox, BufferUrisThatLeaveTheFolderAreRefused) {
  expectRefused(gltfWith("../outside/secret.bin"), "../outside/secret.bin", "outside");
  expectRefused(gltfWith("../../../../../../../../etc/passwd"),
                "../../../../../../../../etc/passwd", "outside");
  expectRefused(gltfWith("/etc/passwd"), "/etc/passwd", "absolute path");
  expectRefused(gltfWith((outside() / "secret.bin").string()), (outside() / "secret.bin").string(),
                "absolute path");
  expectRefused(gltfWith("link.bin"), "link.bin", "outside");
  expectRefused(gltfWith("%2e%2e/outside/secret.bin"), "%2e%2e/outside/secret.bin", "outside");
  expectRefused(gltfWith("%2Fetc%2Fpasswd"), "%2Fetc%2Fpasswd", "absolute path");
  expectRefused(gltfWith("sub/%2e%2e/%2e%2e/outside/secret.bin"),
                "sub/%2e%2e/%2e%2e/outside/secret.bin", "outside");
  expectRefused(gltfWith("http://example.com/tri.bin"), "http://example.com/tri.bin",
                "only relative file names and data: URIs");
  expectRefused(gltfWith("file:///etc/passwd"), "file:///etc/passwd",
                "only relative file names and data: URIs");
  expectRefused(gltfWith("file:sub/tri.bin"), "file:sub/tri.bin",
                "only relative file names and data: URIs");
}

TEST_F(GltfSandbox, ImageUrisThatLeaveTheFolderAreRefused) {
  const std::string buffer = embeddedBuffer();
  expectRefused(gltfWith(buffer, "../outside/secret.png"), "../outside/secret.png", "outside");
  expectRefused(gltfWith(buffer, "../../../../../../../../etc/passwd"),
                "../../../../../../../../etc/passwd", "outside");
  expectRefused(gltfWith(buffer, "/etc/passwd"), "/etc/passwd", "absolute path");
  expectRefused(gltfWith(buffer, "link.png"), "link.png", "outside");
  expectRefused(gltfWith(buffer, "%2e%2e/outside/secret.png"), "%2e%2e/outside/secret.png",
                "outside");
  expectRefused(gltfWith(buffer, "https://example.com/colour.png"),
                "https://example.com/colour.png", "only relative file names and data: URIs");
  expectRefused(gltfWith(buffer, "file:///etc/passwd"), "file:///etc/passwd",
                "only relative file names and data: URIs");
}

TEST_F(GltfSandbox, ABinaryGltfIsCheckedAlike) {
  // A .glb whose JSON chunk names an external buffer outside its folder.
  std::string text = gltfWith("../outside/secret.bin").dump();
  while (text.size() % 4) text += ' ';
  std::string glb = "glTF";
  auto u32 = [&](uint32_t v) { glb.append(reinterpret_cast<const char*>(&v), 4); };
  u32(2);
  u32(uint32_t(12 + 8 + text.size()));
  u32(uint32_t(text.size()));
  glb += "JSON";
  glb += text;
  const fs::path file = asset() / "model.glb";
  writeTextFile(file, glb);
  const ProcessResult r =
      runRelief({"render", file.string(), "-o", (dir_ / "out.exr").string(), "--quiet"});
  EXPECT_EQ(r.exitCode, 2) << r.describe();
  EXPECT_NE(r.err.find("model.glb: buffer 0 URI '../outside/secret.bin'"), std::string::npos)
      << r.err;
}

TEST_F(GltfSandbox, SearchPathFoldersMayBeRead) {
  // Not beside the glTF: found in a --search-path folder, and only then.
  writeTextFile(outside() / "shared.bin", triangleBytes());
  const json gltf = gltfWith("shared.bin");
  const ProcessResult without = render(gltf);
  EXPECT_EQ(without.exitCode, 2) << without.describe();
  const ProcessResult with = render(gltf, {"--search-path", outside().string()});
  EXPECT_EQ(with.exitCode, 0) << with.describe();
  // A symlink into a search-path folder is inside it.
  EXPECT_EQ(render(gltfWith("link.bin"), {"--search-path", outside().string()}).exitCode, 0);
}

TEST_F(GltfSandbox, AGltfInsideASceneIsCheckedAlike) {
  writeTextFile(asset() / "model.gltf", gltfWith("../outside/secret.bin").dump());
  const json scene = {{"camera", {{"position", {0, 0, 3}}, {"look_at", {0, 0, 0}}}},
                      {"objects", {{{"type", "gltf"}, {"file", "asset/model.gltf"}}}}};
  const std::string file = writeSceneFile(dir_ / "scene.json", scene);
  const ProcessResult r =
      runRelief({"render", file, "-o", (dir_ / "out.exr").string(), "--quiet", "--res", "8x8"});
  EXPECT_EQ(r.exitCode, 2) << r.describe();
  EXPECT_NE(r.err.find("model.gltf: buffer 0 URI '../outside/secret.bin'"), std::string::npos)
      << r.err;
}

}  // namespace
}  // namespace relief::test
