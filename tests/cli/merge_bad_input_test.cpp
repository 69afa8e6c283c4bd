// Bad input to `relief merge` and to `relief render --crop/--samples` fails as any bad input
// does (see bad_input_test.cpp): exit status 2, a message naming the file or the flag, and
// an existing output left exactly as it was, with nothing new beside it.
#include <gtest/gtest.h>

#include <functional>
#include <map>

#include "image/image_io.h"
#include "shard/partial_image.h"
#include "support/bad_input.h"
#include "support/cli_helpers.h"

namespace relief::test {
namespace {

namespace fs = std::filesystem;

const char kUntouched[] = "these bytes must survive a failed merge\n";

// Parts of the default scene at 48×32, 4 spp, each rendered the first time a case asks for
// it (ctest runs every case in its own process, so only what a case needs).
class PartsOnDisk {
 public:
  static PartsOnDisk& get() {
    static PartsOnDisk parts;
    return parts;
  }
  // Copies `name` into `to` and returns the copy's path.
  std::string copy(const std::string& name, const TempDir& to) {
    make(name);
    fs::copy_file(dir_ / name, to / name);
    return (to / name).string();
  }

 private:
  void make(const std::string& name) {
    if (fs::exists(dir_ / name)) return;
    const std::map<std::string, std::vector<std::string>> renders = {
        {"top.exr", {"--crop", "0,0,48,16"}},
        {"bottom.exr", {"--crop", "0,16,48,32"}},
        {"middle.exr", {"--crop", "0,8,48,24"}},
        {"bottom-seed99.exr", {"--crop", "0,16,48,32", "--seed", "99"}},
        {"samples02.exr", {"--samples", "0:2"}},
        {"samples14.exr", {"--samples", "1:4"}},
        {"whole.png", {}}};
    if (renders.count(name)) {
      renderSmallDefault((dir_ / name).string(), renders.at(name));
    } else if (name == "plain.exr" || name == "interrupted.exr") {
      // An EXR with no relief metadata, and a part that was interrupted.
      make("top.exr");
      Image img = readImage((dir_ / "top.exr").string());
      std::map<std::string, std::string> relief;
      for (const auto& [k, v] : img.metadata)
        if (k.rfind("relief:", 0) == 0) relief[k] = v;
      img.metadata.clear();
      if (name == "interrupted.exr") {
        img.metadata = relief;
        img.metadata["relief:partial"] = "1";
      }
      writeImage(img, (dir_ / name).string());
    } else if (name == "notes.exr") {
      writeTextFile(dir_ / name, "not an image\n");
    }
  }
  TempDir dir_{"relief-merge-parts"};
};

class MergeBadInput : public ::testing::TestWithParam<BadInputCase> {};

TEST_P(MergeBadInput, ExitsTwoWithAMessageAndLeavesTheOutputAlone) {
  expectCleanFailure(GetParam(), "relief-merge-bad", kUntouched);
}

// `relief merge` of the named parts (copied into the case's folder) into {out}.
std::function<std::vector<std::string>(const TempDir&)> mergeOf(std::vector<std::string> names) {
  return [names](const TempDir& d) {
    std::vector<std::string> args = {"merge"};
    for (const auto& n : names) args.push_back(PartsOnDisk::get().copy(n, d));
    args.insert(args.end(), {"-o", "{out}", "--quiet"});
    return args;
  };
}

std::function<std::vector<std::string>(const TempDir&)> renderWith(std::vector<std::string> extra) {
  return [extra](const TempDir&) { return smallDefaultRenderArgs("{out}", extra); };
}

std::vector<BadInputCase> cases() {
  std::vector<BadInputCase> c;
  c.push_back({"OverlappingCrops",
               mergeOf({"top.exr", "middle.exr", "bottom.exr"}),
               {"{dir}/top.exr and {dir}/middle.exr overlap", "samples 0:4", "pixels 0,8,48,16"}});
  c.push_back({"OverlappingSampleRanges",
               mergeOf({"samples14.exr", "samples02.exr"}),
               {"{dir}/samples02.exr and {dir}/samples14.exr overlap", "samples 1:2"}});
  c.push_back({"MissingPart", mergeOf({"top.exr"}), {"missing: crop 0,16,48,32 samples 0:4"}});
  c.push_back(
      {"MissingSamples", mergeOf({"samples02.exr"}), {"missing: crop 0,0,48,32 samples 2:4"}});
  c.push_back({"DifferentSeeds",
               mergeOf({"top.exr", "bottom-seed99.exr"}),
               {"{dir}/bottom-seed99.exr and {dir}/top.exr are parts of different renders",
                "relief:seed 99 vs 0"}});
  c.push_back({"PngPart", mergeOf({"top.exr", "whole.png"}), {"{dir}/whole.png", "not an EXR"}});
  c.push_back({"NotAnImage", mergeOf({"top.exr", "notes.exr"}), {"{dir}/notes.exr"}});
  c.push_back({"ExrWithoutReliefMetadata",
               mergeOf({"plain.exr", "bottom.exr"}),
               {"{dir}/plain.exr", "not a relief render part"}});
  c.push_back({"InterruptedPart",
               mergeOf({"interrupted.exr", "bottom.exr"}),
               {"{dir}/interrupted.exr", "interrupted"}});
  c.push_back({"SamePartTwice",
               [](const TempDir& d) {
                 const std::string top = PartsOnDisk::get().copy("top.exr", d);
                 return std::vector<std::string>{"merge", top, top, "-o", "{out}"};
               },
               {"{dir}/top.exr", "twice"}});
  c.push_back({"NoSuchPart",
               [](const TempDir& d) {
                 return std::vector<std::string>{"merge", (d / "nope.exr").string(), "-o", "{out}"};
               },
               {"{dir}/nope.exr", "no such file"}});
  c.push_back(
      {"MergeToPng", mergeOf({"top.exr", "bottom.exr"}), {"{dir}/out.png", ".exr"}, "out.png"});
  c.push_back(
      {"CropOutsideTheImage", renderWith({"--crop", "0,0,49,32"}), {"--crop 0,0,49,32", "48x32"}});
  c.push_back({"EmptyCrop", renderWith({"--crop", "10,0,10,8"}), {"--crop 10,0,10,8", "48x32"}});
  c.push_back({"MalformedCrop", renderWith({"--crop", "1,2,3"}), {"--crop", "1,2,3"}});
  c.push_back({"SamplesEmpty", renderWith({"--samples", "3:3"}), {"--samples 3:3"}});
  c.push_back({"SamplesReversed", renderWith({"--samples", "3:1"}), {"--samples 3:1"}});
  c.push_back({"SamplesBeyondSpp", renderWith({"--samples", "2:5"}), {"--samples 2:5", "4"}});
  c.push_back({"MalformedSamples", renderWith({"--samples", "2-3"}), {"--samples", "2-3"}});
  c.push_back({"CropToPng",
               renderWith({"--crop", "0,0,16,16"}),
               {"{dir}/out.png", "--crop", ".exr"},
               "out.png"});
  c.push_back({"SamplesWithHalf", renderWith({"--samples", "0:2", "--half"}), {"--half"}});
  return c;
}

INSTANTIATE_TEST_SUITE_P(Cli, MergeBadInput, ::testing::ValuesIn(cases()),
                         [](const ::testing::TestParamInfo<BadInputCase>& info) {
                           return info.param.name;
                         });

// The parts themselves merge: the failures above come from what each case combined.
TEST(MergeBadInputBaseline, ThePartsMerge) {
  TempDir dir("relief-merge-bad");
  std::vector<std::string> args = mergeOf({"top.exr", "bottom.exr"})(dir);
  for (auto& a : args) a = substitute(a, "{out}", (dir / "merged.exr").string());
  const ProcessResult r = runRelief(args);
  EXPECT_TRUE(r.exited && r.exitCode == 0) << r.describe();
  EXPECT_TRUE(fs::exists(dir / "merged.exr"));
}

}  // namespace
}  // namespace relief::test
