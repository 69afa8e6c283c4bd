// The normal-map cache is checked, not trusted: an entry is used only when it decodes whole,
// was made from the same settings (relief:cache_key) and its pixels match their checksum
// (relief:checksum). A truncated, altered, foreign or old-format entry is rebuilt, with a
// warning on stderr naming it, into exactly the entry a fresh cache gets.
#include <OpenImageIO/imagebuf.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "image/image_io.h"
#include "support/cli_helpers.h"
#include "textures/normalmap_from_height.h"
#include "textures/textures.h"

namespace relief {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

class NormalMapCache : public ::testing::Test {
 protected:
  void SetUp() override {
    if (const char* old = std::getenv("XDG_CACHE_HOME")) oldCache_ = old;
    setenv("XDG_CACHE_HOME", cache_.path().c_str(), 1);
  }
  void TearDown() override {
    if (oldCache_.empty())
      unsetenv("XDG_CACHE_HOME");
    else
      setenv("XDG_CACHE_HOME", oldCache_.c_str(), 1);
  }
  // The entry for `field` at 32² and strength a, its bytes when freshly built.
  std::string build(const HeightField& field, float a, std::string* fresh) {
    const std::string path = cachedNormalMapFor(field, 32, a);
    *fresh = test::readFileBytes(path);
    EXPECT_FALSE(fresh->empty());
    return path;
  }
  // cachedNormalMapFor again, with what it printed on stderr.
  std::string lookUp(const HeightField& field, float a, std::string* err) {
    testing::internal::CaptureStderr();
    const std::string path = cachedNormalMapFor(field, 32, a);
    *err = testing::internal::GetCapturedStderr();
    return path;
  }
  test::TempDir cache_{"relief-nm-cache"};
  std::string oldCache_;
};

std::unique_ptr<HeightField> bumps(int frequency) {
  return makeHeightField(json{{"type", "bumps"}, {"frequency", frequency}}, 0.05f, "", "test");
}

TEST_F(NormalMapCache, ATruncatedEntryIsRebuiltWithAWarning) {
  const auto field = bumps(3);
  std::string fresh, err;
  const std::string path = build(*field, 10.0f, &fresh);
  fs::resize_file(path, fresh.size() / 2);
  EXPECT_EQ(lookUp(*field, 10.0f, &err), path);
  EXPECT_NE(err.find("warning"), std::string::npos) << err;
  EXPECT_NE(err.find(fs::path(path).filename().string()), std::string::npos) << err;
  EXPECT_NE(err.find("rebuilding"), std::string::npos) << err;
  EXPECT_TRUE(test::readFileBytes(path) == fresh) << "the rebuilt entry should be a fresh one";
  // Now valid: used as it is, silently.
  EXPECT_EQ(lookUp(*field, 10.0f, &err), path);
  EXPECT_EQ(err, "");
}

TEST_F(NormalMapCache, AValidPngWithAlteredPixelsFailsItsChecksum) {
  const auto field = bumps(4);
  std::string fresh, err;
  const std::string path = build(*field, 10.0f, &fresh);
  // Decodes fine and keeps its metadata, but one texel changed.
  OIIO::ImageBuf entry(path);
  ASSERT_TRUE(entry.read(0, 0, true, OIIO::TypeUInt16));
  float texel[3];
  entry.getpixel(5, 7, texel, 3);
  texel[0] = 1.0f - texel[0];
  entry.setpixel(5, 7, texel, 3);
  const std::string altered = (fs::path(path).parent_path() / "altered.png").string();
  ASSERT_TRUE(entry.write(altered));
  fs::rename(altered, path);
  ASSERT_TRUE(test::readFileBytes(path) != fresh);
  ASSERT_EQ(readImageHeader(path).metadata.count(kMetaChecksum), 1u) << "the metadata survives";
  EXPECT_EQ(lookUp(*field, 10.0f, &err), path);
  EXPECT_NE(err.find("checksum"), std::string::npos) << err;
  EXPECT_TRUE(test::readFileBytes(path) == fresh);
}

TEST_F(NormalMapCache, AnEntryMadeFromOtherSettingsOrWithoutMetadataIsRebuilt) {
  const auto field = bumps(5);
  std::string fresh, other, err;
  const std::string path = build(*field, 10.0f, &fresh);
  const std::string otherPath = build(*field, 3.0f, &other);
  ASSERT_NE(path, otherPath);
  // Another strength's (valid) entry under this name.
  fs::copy_file(otherPath, path, fs::copy_options::overwrite_existing);
  EXPECT_EQ(lookUp(*field, 10.0f, &err), path);
  EXPECT_NE(err.find("other settings"), std::string::npos) << err;
  EXPECT_TRUE(test::readFileBytes(path) == fresh);
  // A plain normal map (as relief wrote them before entries carried a checksum).
  writeNormalMap(normalMapFromHeight(sampleHeightField(*field, 32, 32), 10.0f, true), path, 16);
  EXPECT_EQ(lookUp(*field, 10.0f, &err), path);
  EXPECT_NE(err.find("relief:checksum"), std::string::npos) << err;
  EXPECT_TRUE(test::readFileBytes(path) == fresh);
}

// End to end: a render whose mesh normal map entry was truncated warns, renders the image a
// fresh cache gives, and leaves a rebuilt entry.
TEST_F(NormalMapCache, RenderRebuildsATruncatedMeshNormalMap) {
  test::TempDir dir("relief-nm-cache-cli");
  const std::string scene =
      test::writeSceneFile(dir / "ball.json", test::bumpyBallScene(48, 32, 1, "path", 0.06));
  const std::string out1 = (dir / "first.exr").string(), out2 = (dir / "second.exr").string();
  test::ProcessResult r =
      test::runRelief({"render", scene, "-o", out1, "--relief", "normal", "--quiet"});
  ASSERT_TRUE(r.exited && r.exitCode == 0) << r.describe();
  std::vector<fs::path> entries;
  for (const auto& e : fs::recursive_directory_iterator(cache_.path()))
    if (e.path().filename().string().rfind("nm-mesh-", 0) == 0) entries.push_back(e.path());
  ASSERT_EQ(entries.size(), 1u) << "one mesh normal map for the ball";
  const fs::path entry = entries.front();
  const std::string fresh = test::readFileBytes(entry);
  fs::resize_file(entry, fresh.size() / 3);
  r = test::runRelief({"render", scene, "-o", out2, "--relief", "normal", "--quiet"});
  ASSERT_TRUE(r.exited && r.exitCode == 0) << r.describe();
  EXPECT_NE(r.err.find(entry.filename().string()), std::string::npos) << r.describe();
  EXPECT_NE(r.err.find("warning"), std::string::npos) << r.describe();
  EXPECT_TRUE(test::readFileBytes(entry) == fresh) << "the entry should be rebuilt";
  EXPECT_TRUE(test::bitIdentical(readImage(out1), readImage(out2)))
      << "the render should not see the damaged entry";
}

}  // namespace
}  // namespace relief
