// The relief plugins wrap the material their "material" parameter names (shared/
// wrapping_material.h): a scene that names none is bad input naming the plugin, and the
// wrapped material's light is the wrapper's.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "image/image_io.h"
#include "support/cli_helpers.h"

namespace relief::test {
namespace {

using nlohmann::json;

json planeWith(const json& material) {
  return {{"render", {{"width", 8}, {"height", 8}, {"spp", 1}}},
          {"camera", {{"position", {0, 2, 2}}, {"look_at", {0, 0, 0}}}},
          {"materials", {{"clay", {{"type", "diffuse"}, {"color", 0.5}}}, {"relief", material}}},
          {"lights", {{{"type", "directional"}, {"direction", {0, -1, 0}}, {"irradiance", 1}}}},
          {"objects", {{{"type", "plane"}, {"size", 2}, {"material", "relief"}}}}};
}

TEST(WrappingMaterial, AReliefPluginWithoutItsMaterialIsBadInputNamingThePlugin) {
  TempDir dir("relief-wrapping");
  const json height = {{"type", "sines"}, {"frequency", 2}, {"scale", 0.01}};
  const struct {
    const char* plugin;
    json material;
    const char* message;
  } cases[] = {
      {"bump", {{"type", "bump"}, {"height", height}}, "'bump' needs the \"material\" it perturbs"},
      {"normalmap", {{"type", "normalmap"}}, "'normalmap' needs the \"material\" it perturbs"},
      {"parallax",
       {{"type", "parallax"}, {"height", height}},
       "'parallax' needs the \"material\" it shades"},
      {"pom", {{"type", "pom"}, {"height", height}}, "'pom' needs the \"material\" it shades"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.plugin);
    const std::string scene = writeSceneFile(dir / "scene.json", planeWith(c.material));
    const ProcessResult r =
        runRelief({"render", scene, "-o", (dir / "out.exr").string(), "--quiet"}, 60);
    EXPECT_TRUE(r.exited && r.exitCode == 2) << r.describe();
    EXPECT_NE(r.err.find(c.message), std::string::npos) << r.err;
  }
}

TEST(WrappingMaterial, TheWrapperEmitsAsItsMaterialDoes) {
  TempDir dir("relief-wrapping");
  auto render = [&](const std::string& objectMaterial) {
    json scene = planeWith({{"type", "bump"},
                            {"material", "glow"},
                            {"height", {{"type", "sines"}, {"frequency", 2}, {"scale", 0.01}}}});
    scene["materials"]["glow"] = {{"type", "emissive"}, {"radiance", 2.0}};
    scene["lights"] = json::array();
    scene["objects"][0]["material"] = objectMaterial;
    const std::string file = writeSceneFile(dir / "scene.json", scene);
    const ProcessResult r =
        runRelief({"render", file, "-o", (dir / "out.exr").string(), "--quiet"}, 60);
    EXPECT_TRUE(r.exited && r.exitCode == 0) << r.describe();
    return readImage((dir / "out.exr").string());
  };
  const Image wrapped = render("relief"), bare = render("glow");
  // Where the camera sees the plane it sees 2 (no light reaches it but its own), bumped or not.
  int lit = 0;
  for (int y = 0; y < bare.height; ++y)
    for (int x = 0; x < bare.width; ++x) {
      EXPECT_EQ(channel(wrapped, x, y, "R"), channel(bare, x, y, "R")) << x << ", " << y;
      lit += channel(bare, x, y, "R") == 2.0f;
    }
  EXPECT_GT(lit, bare.width * bare.height / 4);
}

}  // namespace
}  // namespace relief::test
