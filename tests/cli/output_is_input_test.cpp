// An output that is also an input of the same command is refused before anything is written:
// exit 2, a message naming the file, the input's bytes unchanged. Paths are compared after
// resolving ".", ".." and symlinks, so "./h.png", "sub/../h.png" and a link to h.png count.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "image/image_io.h"
#include "support/cli_helpers.h"

namespace relief::test {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

// A small grey-ramp image, as a texture, height or normal-map source.
void writeRamp(const fs::path& file) {
  Image img;
  img.width = img.height = 16;
  img.channels = {"R", "G", "B"};
  img.pixels.resize(16 * 16 * 3);
  for (size_t i = 0; i < img.pixels.size(); ++i) img.pixels[i] = float(i % 48) / 47;
  writeImage(img, file.string());
}

// Runs relief and checks the refusal: exit 2, `named` in the message, `input` unchanged.
void expectRefused(const std::vector<std::string>& args, const fs::path& input,
                   const std::string& named) {
  const std::string before = readFileBytes(input);
  ASSERT_FALSE(before.empty()) << input;
  const ProcessResult r = runRelief(args, 120);
  ASSERT_TRUE(r.exited) << r.describe();
  EXPECT_EQ(r.exitCode, 2) << r.describe();
  EXPECT_NE(r.err.find(named), std::string::npos)
      << "should name " << named << ": " << r.describe();
  EXPECT_NE(r.err.find("input"), std::string::npos) << r.describe();
  EXPECT_TRUE(readFileBytes(input) == before) << input << " was overwritten";
  for (const auto& e : fs::directory_iterator(input.parent_path()))
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << e.path();
}

TEST(OutputIsInput, NormalmapOntoItsHeight) {
  TempDir dir("relief-out-in");
  const fs::path h = dir / "h.png";
  writeRamp(h);
  fs::create_directory(dir / "sub");
  fs::create_symlink(h, dir / "link.png");
  for (const std::string& out :
       {h.string(), (dir / "." / "h.png").string(), (dir / "sub" / ".." / "h.png").string(),
        (dir / "link.png").string()})
    expectRefused({"normalmap", h.string(), "-o", out}, h, "h.png");
}

TEST(OutputIsInput, RenderOntoItsOwnTextureOrHeight) {
  TempDir dir("relief-out-in");
  writeRamp(dir / "tex.png");
  writeRamp(dir / "h.png");
  json scene = bumpyBallScene(16, 12, 1, "path", 0.0);
  scene["materials"]["ball"]["color"] = {{"texture", "tex.png"}};
  scene["materials"]["floor"]["relief"] = {{"height", {{"type", "image"}, {"file", "h.png"}}},
                                           {"scale", 0.01}};
  const std::string file = writeSceneFile(dir / "scene.json", scene);
  expectRefused({"render", file, "-o", (dir / "tex.png").string(), "--quiet"}, dir / "tex.png",
                "tex.png");
  expectRefused({"render", file, "-o", (dir / "." / "tex.png").string(), "--quiet"},
                dir / "tex.png", "tex.png");
  expectRefused({"render", file, "-o", (dir / "h.png").string(), "--relief", "bump", "--quiet"},
                dir / "h.png", "h.png");
  // The scene itself, as --stats.
  expectRefused({"render", file, "-o", (dir / "out.png").string(), "--stats", file, "--quiet"},
                dir / "scene.json", "scene.json");
  // Not an input: renders.
  const ProcessResult ok = runRelief({"render", file, "-o", (dir / "out.png").string(), "--quiet"});
  EXPECT_TRUE(ok.exited && ok.exitCode == 0) << ok.describe();
}

TEST(OutputIsInput, MergeOntoOneOfItsParts) {
  TempDir dir("relief-out-in");
  const std::string scene =
      writeSceneFile(dir / "scene.json", bumpyBallScene(16, 12, 2, "path", 0.0));
  for (const char* s : {"0:1", "1:2"}) {
    const ProcessResult r =
        runRelief({"render", scene, "-o", (dir / (std::string("p") + s[0] + ".exr")).string(),
                   "--samples", s, "--quiet"});
    ASSERT_TRUE(r.exited && r.exitCode == 0) << r.describe();
  }
  const std::string p0 = (dir / "p0.exr").string(), p1 = (dir / "p1.exr").string();
  expectRefused({"merge", p0, p1, "-o", p1}, dir / "p1.exr", "p1.exr");
  expectRefused({"merge", p0, p1, "-o", (dir / "." / "p0.exr").string()}, dir / "p0.exr", "p0.exr");
}

TEST(OutputIsInput, CompareOntoItsSceneTexture) {
  TempDir dir("relief-out-in");
  fs::create_directory(dir / "out");
  // The comparison writes out/bump.png; the scene reads it as the ball's colour.
  writeRamp(dir / "out" / "bump.png");
  json scene = bumpyBallScene(16, 12, 1, "path", 0.05);
  scene["materials"]["ball"]["color"] = {{"texture", "out/bump.png"}};
  const std::string file = writeSceneFile(dir / "scene.json", scene);
  expectRefused({"compare", file, "-o", (dir / "out").string(), "--methods", "bump", "--quiet"},
                dir / "out" / "bump.png", "bump.png");
}

TEST(OutputIsInput, BakeOntoATextureOfLowOrOntoAnotherOutput) {
  TempDir dir("relief-out-in");
  writeRamp(dir / "tex.png");
  const std::string low = writeSceneFile(
      dir / "low.json",
      {{"materials", {{"m", {{"type", "diffuse"}, {"color", {{"texture", "tex.png"}}}}}}},
       {"objects", {{{"type", "sphere"}, {"radius", 1}, {"material", "m"}}}}});
  const std::string high =
      writeSceneFile(dir / "high.json", {{"objects", {{{"type", "sphere"}, {"radius", 1.02}}}}});
  expectRefused({"bake", "--low", low, "--high", high, "-o", (dir / "tex.png").string(), "--size",
                 "16", "--quiet"},
                dir / "tex.png", "tex.png");
  // Two outputs on one file: the second would overwrite the first.
  writeRamp(dir / "n.png");
  const ProcessResult r =
      runRelief({"bake", "--low", low, "--high", high, "-o", (dir / "n.png").string(), "--ao-map",
                 (dir / "." / "n.png").string(), "--size", "16", "--quiet"});
  EXPECT_TRUE(r.exited && r.exitCode == 2) << r.describe();
  EXPECT_NE(r.err.find("n.png"), std::string::npos) << r.describe();
}

}  // namespace
}  // namespace relief::test
