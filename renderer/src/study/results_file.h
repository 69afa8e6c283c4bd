// A study's results: one row per run, in DIR/results.csv (and a shard's in
// DIR/shards/results-I-of-N.csv), written as each run ends, and DIR/results.json made from it.
//
// The CSV's columns, in order (scripts read them by name; new ones go at the end):
//   key method spp dicing_rate step amplitude elevation_deg frequency resolution width height
//   integrator seed render_s total_s rays_per_s triangles dicing_s bvh_s peak_memory_bytes
//   process_peak_rss_bytes rmse relmse flip psnr silhouette_pixels silhouette_iou interior_rmse
//   interior_pixels image scene fix black_pixels nan_pixels energy coverage_pixels coverage_iou
// Numbers are written with 9 significant digits ("%.9g"); an unset optional is an empty cell.
#pragma once
#include <cstdint>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "study/study_plan.h"

namespace relief {

struct StudyRow {
  std::string key, method;
  int spp = 0;
  // Empty unless the run dices geometry (dicing_rate) or sets the axis.
  std::optional<double> dicingRate, step, amplitude, elevationDeg, frequency;
  std::string resolution;  // the resolution axis' "WxH", or empty
  int width = 0, height = 0;
  std::string integrator;  // the study's "render.integrator", or empty
  std::optional<uint32_t> seed;
  double renderSeconds = 0, totalSeconds = 0, raysPerSecond = 0;
  uint64_t triangles = 0;
  double dicingSeconds = 0, bvhSeconds = 0;
  uint64_t peakMemoryBytes = 0, processPeakRssBytes = 0;
  double rmse = 0, relmse = 0, flip = 0, psnr = 0;
  uint64_t silhouettePixels = 0;
  double silhouetteIou = 0, interiorRmse = 0;
  uint64_t interiorPixels = 0;
  std::string image, scene, fix;  // image: relative to DIR
  uint64_t blackPixels = 0, nanPixels = 0;
  double energy = 0;
  uint64_t coveragePixels = 0;
  double coverageIou = 0;
};

// The column names, in file order.
const std::vector<std::string>& studyColumns();

// A row as CSV cells, in column order, and back; nullopt when the cells are not a complete
// row (a cell too many or too few, no key, or a value that is not of its column's type).
std::vector<std::string> rowCells(const StudyRow& row);
std::optional<StudyRow> rowFromCells(const std::vector<std::string>& cells);

// The header line, then one line per row.
std::string resultsCsv(const std::vector<StudyRow>& rows);

// results.csv, opened for appending. A row is one write() of one line on an O_APPEND file,
// fsync'd before the next run starts: a kill leaves at most a torn last line, which the next
// open cuts off. Duplicate keys and malformed rows (a hand edit, or two runs before the
// folder lock) are dropped by one atomic rewrite, with a warning.
class ResultsFile {
 public:
  // Reads (and repairs) the file when it exists, else creates it with the header. Throws
  // InputError when its columns are not this version's or it cannot be opened.
  explicit ResultsFile(const std::string& path);
  ~ResultsFile();
  ResultsFile(const ResultsFile&) = delete;
  ResultsFile& operator=(const ResultsFile&) = delete;

  bool done(const std::string& key) const { return doneKeys_.count(key) > 0; }
  // Appends the row and flushes it to disk. Throws InputError when it cannot be written.
  void append(const StudyRow& row);
  const std::vector<StudyRow>& rows() const { return rows_; }
  size_t resumed() const { return resumed_; }  // rows found when the file was opened

 private:
  void readExisting();
  void appendLine(const std::string& line);

  std::string path_;
  int fd_ = -1;
  std::vector<StudyRow> rows_;
  std::set<std::string> doneKeys_;
  size_t resumed_ = 0;
};

// DIR/results.json: the study's settings and the rows as objects, numbers as numbers and
// empty cells as null.
void writeResultsJson(const StudyPlan& plan, const std::vector<StudyRow>& rows,
                      const std::string& dir);

}  // namespace relief
