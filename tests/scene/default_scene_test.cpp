// The default scene is compiled into relief (cmake/EmbedFiles.cmake), so `relief render` with
// no scene needs no source tree: the embedded text is scenes/default.json's, and loading it
// gives the scene that loading the file gives.
#include <gtest/gtest.h>

#include <string>

#include "image/image_io.h"
#include "scene/resources.h"
#include "scene/scene.h"
#include "support/cli_helpers.h"

using namespace relief;
using namespace relief::test;

TEST(DefaultScene, TheEmbeddedTextIsTheShippedFile) {
  EXPECT_EQ(std::string(defaultSceneJson()), readFileBytes(sourcePath("scenes/default.json")));
}

TEST(DefaultScene, LoadsAsTheFileLoadsWithoutReadingIt) {
  const Scene embedded = loadScene(defaultScenePath());
  const Scene file = loadScene(sourcePath("scenes/default.json"));
  EXPECT_EQ(embedded.path, kDefaultSceneName);
  EXPECT_EQ(embedded.render.width, file.render.width);
  EXPECT_EQ(embedded.render.height, file.render.height);
  EXPECT_EQ(embedded.render.spp, file.render.spp);
  EXPECT_EQ(embedded.render.maxDepth, file.render.maxDepth);
  EXPECT_EQ(embedded.camera.position, file.camera.position);
  EXPECT_EQ(embedded.camera.fovY, file.camera.fovY);
  ASSERT_EQ(embedded.lights.size(), file.lights.size());
  ASSERT_EQ(embedded.meshes.size(), file.meshes.size());
  for (size_t i = 0; i < file.meshes.size(); ++i)
    EXPECT_EQ(embedded.meshes[i].positions, file.meshes[i].positions) << "mesh " << i;
  EXPECT_EQ(embedded.triangleCount(), file.triangleCount());
  EXPECT_TRUE(embedded.resources->inputFiles().empty());
}

TEST(DefaultScene, RenderWithNoSceneIsTheRenderOfTheFile) {
  TempDir dir;
  const std::string a = (dir.path() / "a.exr").string(), b = (dir.path() / "b.exr").string();
  const std::vector<std::string> common = {"--res", "24x16", "--spp", "2", "--threads", "1"};
  std::vector<std::string> noScene = {"render", "-o", a},
                           withFile = {"render", sourcePath("scenes/default.json"), "-o", b};
  noScene.insert(noScene.end(), common.begin(), common.end());
  withFile.insert(withFile.end(), common.begin(), common.end());
  const ProcessResult first = runRelief(noScene), second = runRelief(withFile);
  ASSERT_EQ(first.exitCode, 0) << first.describe();
  ASSERT_EQ(second.exitCode, 0) << second.describe();
  EXPECT_TRUE(bitIdentical(readImage(a), readImage(b)));
}
