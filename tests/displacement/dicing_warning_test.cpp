// A dice that the triangle budget stops short of the requested rate says so once per run,
// naming the setting that limited it (render.dicing_max_triangles) and the rate it reached.
#include <gtest/gtest.h>

#include "support/cli_helpers.h"

namespace relief::test {
namespace {

using nlohmann::json;

TEST(DicingWarning, ABindingTriangleBudgetNamesTheSettingToChange) {
  TempDir dir("relief-dicing-warning");
  const json scene = noiseReliefPlaneScene({{"width", 48},
                                            {"height", 48},
                                            {"spp", 1},
                                            {"relief", "displacement"},
                                            {"dicing_max_triangles", 2000}});
  const std::string file = writeSceneFile(dir / "scene.json", scene);
  const ProcessResult r =
      runRelief({"render", file, "-o", (dir / "out.exr").string(), "--quiet"}, 120);
  ASSERT_EQ(r.exitCode, 0) << r.describe();
  EXPECT_NE(r.err.find(file + ": displacement at dicing rate"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("exceeds the triangle budget of 2000 (render.dicing_max_triangles)"),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("longer than the requested render.dicing_rate of 1 px"), std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("(raise render.dicing_max_triangles)"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace relief::test
