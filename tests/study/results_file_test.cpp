// study/results_file: a row round-trips through results.csv field by field; a row that is not
// complete (a cell too few, no key, a number that is not one) is refused; on opening, a torn
// last line is cut off, duplicate keys keep the last complete row in the place of the first,
// malformed rows are dropped, and the file is rewritten once; another version's columns are
// refused.
#include "study/results_file.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/error.h"
#include "support/cli_helpers.h"

namespace relief::test {
namespace {

namespace fs = std::filesystem;

StudyRow sampleRow(const std::string& key) {
  StudyRow r;
  r.key = key;
  r.method = "displacement";
  r.spp = 16;
  r.dicingRate = 0.5;
  r.amplitude = 1.5;
  r.resolution = "64x48";
  r.width = 64;
  r.height = 48;
  r.integrator = "path";
  r.seed = 7;
  r.renderSeconds = 0.123456789012;  // more digits than the file keeps
  r.totalSeconds = 1.25;
  r.raysPerSecond = 3.5e6;
  r.triangles = 123456789012ull;
  r.peakMemoryBytes = 1ull << 40;
  r.rmse = 0.01;
  r.psnr = 40.5;
  r.silhouettePixels = 12;
  r.silhouetteIou = 0.98;
  r.image = "renders/" + key + ".png";
  r.scene = "ball";
  r.nanPixels = 3;
  r.energy = -0.25;
  r.coverageIou = 1;
  return r;
}

TEST(StudyResultsFile, ARowRoundTripsThroughTheFile) {
  TempDir dir("relief-results-file");
  const std::string path = (dir / "results.csv").string();
  const StudyRow row = sampleRow("displacement_spp16_rate0.5_amp1.5");
  {
    ResultsFile file(path);
    EXPECT_EQ(file.rows().size(), 0u);
    file.append(row);
    EXPECT_TRUE(file.done(row.key));
  }
  const std::string text = readFileBytes(path);
  EXPECT_EQ(text.substr(0, text.find('\n')),
            "key,method,spp,dicing_rate,step,amplitude,"
            "elevation_deg,frequency,resolution,width,height,"
            "integrator,seed,render_s,total_s,rays_per_s,"
            "triangles,dicing_s,bvh_s,peak_memory_bytes,"
            "process_peak_rss_bytes,rmse,relmse,flip,psnr,"
            "silhouette_pixels,silhouette_iou,interior_rmse,"
            "interior_pixels,image,scene,fix,black_pixels,"
            "nan_pixels,energy,coverage_pixels,coverage_iou");
  ResultsFile again(path);
  ASSERT_EQ(again.rows().size(), 1u);
  EXPECT_EQ(again.resumed(), 1u);
  const StudyRow& back = again.rows()[0];
  EXPECT_EQ(rowCells(back), rowCells(row));
  EXPECT_EQ(back.key, row.key);
  EXPECT_EQ(back.spp, 16);
  EXPECT_EQ(back.dicingRate, 0.5);
  EXPECT_FALSE(back.step) << "an empty cell reads back as unset";
  EXPECT_EQ(back.seed, 7u);
  EXPECT_EQ(back.triangles, 123456789012ull);
  EXPECT_EQ(back.peakMemoryBytes, 1ull << 40);
  EXPECT_EQ(back.energy, -0.25);
  EXPECT_NEAR(back.renderSeconds, row.renderSeconds, 1e-9);
  EXPECT_EQ(back.fix, "");
  EXPECT_EQ(readFileBytes(path), text) << "opening a clean file does not rewrite it";
}

TEST(StudyResultsFile, IncompleteRowsAreRefused) {
  const std::vector<std::string> cells = rowCells(sampleRow("a"));
  ASSERT_EQ(cells.size(), studyColumns().size());
  EXPECT_TRUE(rowFromCells(cells));
  std::vector<std::string> shorter(cells.begin(), cells.end() - 1);
  EXPECT_FALSE(rowFromCells(shorter)) << "a cell too few";
  std::vector<std::string> noKey = cells;
  noKey[0] = "";
  EXPECT_FALSE(rowFromCells(noKey));
  std::vector<std::string> notANumber = cells;
  notANumber[2] = "sixteen";  // spp
  EXPECT_FALSE(rowFromCells(notANumber));
  std::vector<std::string> negativeCount = cells;
  negativeCount[16] = "-1";  // triangles
  EXPECT_FALSE(rowFromCells(negativeCount));
  std::vector<std::string> infinite = cells;
  infinite[24] = "inf";  // psnr: what a double prints, reads back
  ASSERT_TRUE(rowFromCells(infinite));
  EXPECT_TRUE(std::isinf(rowFromCells(infinite)->psnr));
}

TEST(StudyResultsFile, OpeningRepairsTornDuplicateAndMalformedRowsOnce) {
  TempDir dir("relief-results-file");
  const std::string path = (dir / "results.csv").string();
  StudyRow first = sampleRow("a"), second = sampleRow("b"), later = sampleRow("a");
  later.renderSeconds = 123.5;
  std::string text = resultsCsv({first, second, later});
  text.insert(text.find("\nb,") + 1, "c,none,2,,\n");  // malformed, line 3
  text += "d,none,2";                                  // torn: no newline
  writeTextFile(path, text);
  {
    ResultsFile file(path);
    ASSERT_EQ(file.rows().size(), 2u);
    EXPECT_EQ(file.rows()[0].key, "a") << "the first place of the key";
    EXPECT_EQ(file.rows()[0].renderSeconds, 123.5) << "the last complete row of the key";
    EXPECT_EQ(file.rows()[1].key, "b");
    EXPECT_FALSE(file.done("c"));
    EXPECT_FALSE(file.done("d"));
  }
  EXPECT_EQ(readFileBytes(path), resultsCsv({later, second}));
}

TEST(StudyResultsFile, AnotherVersionsColumnsAreRefused) {
  TempDir dir("relief-results-file");
  const std::string path = (dir / "results.csv").string();
  writeTextFile(path, "key,method,spp\na,none,2\n");
  EXPECT_THROW(ResultsFile file(path), InputError);
  EXPECT_EQ(readFileBytes(path), "key,method,spp\na,none,2\n") << "left as it was";
}

}  // namespace
}  // namespace relief::test
