// core/atomic_file.h: the routine every output goes through, and the path comparison that
// keeps an output off its inputs. (Full-disk failures: tests/cli/full_disk_test.cpp.)
#include "core/atomic_file.h"

#include <gtest/gtest.h>

#include "core/error.h"
#include "support/cli_helpers.h"

namespace relief {
namespace {

namespace fs = std::filesystem;

TEST(AtomicFile, ReplacesTheFileWholeAndLeavesNoTemporary) {
  test::TempDir dir("relief-atomic");
  const std::string path = (dir / "out.json").string();
  test::writeTextFile(path, "old");
  const std::string bytes(100000, 'x');
  writeFileAtomically(path, bytes);
  EXPECT_EQ(test::readFileBytes(path), bytes);
  EXPECT_EQ(dir.fileNames(), std::vector<std::string>{"out.json"});
  writeFileAtomically(path, "");
  EXPECT_EQ(test::readFileBytes(path), "");
  EXPECT_TRUE(fs::exists(path));
}

TEST(AtomicFile, AMissingFolderIsBadInputAndCreatesNothing) {
  test::TempDir dir("relief-atomic");
  const std::string path = (dir / "no-such-folder" / "out.json").string();
  try {
    writeFileAtomically(path, "bytes");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no-such-folder"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(dir.fileNames().empty());
}

TEST(AtomicFile, TemporaryNamesAreHiddenBesideTheTargetWithItsExtension) {
  const std::string a = temporaryNameBeside("/x/y/image.png");
  EXPECT_EQ(fs::path(a).parent_path(), fs::path("/x/y"));
  EXPECT_EQ(fs::path(a).extension(), ".png");
  EXPECT_EQ(fs::path(a).filename().string().rfind(".image.tmp-", 0), 0u) << a;
  EXPECT_NE(a, temporaryNameBeside("/x/y/image.png"));
}

TEST(AtomicFile, SamePathSeesThroughDotsSymlinksAndHardLinks) {
  test::TempDir dir("relief-atomic");
  const fs::path h = dir / "h.png";
  test::writeTextFile(h, "h");
  fs::create_directory(dir / "sub");
  fs::create_symlink(h, dir / "link.png");
  fs::create_hard_link(h, dir / "hard.png");
  EXPECT_TRUE(samePath(h.string(), (dir / "." / "h.png").string()));
  EXPECT_TRUE(samePath(h.string(), (dir / "sub" / ".." / "h.png").string()));
  EXPECT_TRUE(samePath(h.string(), (dir / "link.png").string()));
  EXPECT_TRUE(samePath(h.string(), (dir / "hard.png").string()));
  EXPECT_FALSE(samePath(h.string(), (dir / "other.png").string()));
  // Neither exists yet: still the same path.
  EXPECT_TRUE(samePath((dir / "new.png").string(), (dir / "sub" / ".." / "new.png").string()));
  try {
    refuseOutputOverInput((dir / "link.png").string(), {(dir / "x.png").string(), h.string()},
                          "-o");
    FAIL() << "not refused";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("link.png"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("h.png"), std::string::npos) << e.what();
  }
  EXPECT_NO_THROW(refuseOutputOverInput((dir / "out.png").string(), {h.string()}, "-o"));
}

}  // namespace
}  // namespace relief
