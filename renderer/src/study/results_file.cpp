#include "study/results_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <type_traits>
#include <variant>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/format.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace relief {

namespace {

// One column: its name and the field it holds; the field's type says how it is written.
using Field =
    std::variant<std::string StudyRow::*, int StudyRow::*, uint64_t StudyRow::*, double StudyRow::*,
                 std::optional<double> StudyRow::*, std::optional<uint32_t> StudyRow::*>;
struct Column {
  std::string name;
  Field field;
};

// In file order. Scripts read the columns by name; new ones go at the end.
const std::vector<Column> kColumns = {
    {"key", &StudyRow::key},
    {"method", &StudyRow::method},
    {"spp", &StudyRow::spp},
    {"dicing_rate", &StudyRow::dicingRate},
    {"step", &StudyRow::step},
    {"amplitude", &StudyRow::amplitude},
    {"elevation_deg", &StudyRow::elevationDeg},
    {"frequency", &StudyRow::frequency},
    {"resolution", &StudyRow::resolution},
    {"width", &StudyRow::width},
    {"height", &StudyRow::height},
    {"integrator", &StudyRow::integrator},
    {"seed", &StudyRow::seed},
    {"render_s", &StudyRow::renderSeconds},
    {"total_s", &StudyRow::totalSeconds},
    {"rays_per_s", &StudyRow::raysPerSecond},
    {"triangles", &StudyRow::triangles},
    {"dicing_s", &StudyRow::dicingSeconds},
    {"bvh_s", &StudyRow::bvhSeconds},
    {"peak_memory_bytes", &StudyRow::peakMemoryBytes},
    {"process_peak_rss_bytes", &StudyRow::processPeakRssBytes},
    {"rmse", &StudyRow::rmse},
    {"relmse", &StudyRow::relmse},
    {"flip", &StudyRow::flip},
    {"psnr", &StudyRow::psnr},
    {"silhouette_pixels", &StudyRow::silhouettePixels},
    {"silhouette_iou", &StudyRow::silhouetteIou},
    {"interior_rmse", &StudyRow::interiorRmse},
    {"interior_pixels", &StudyRow::interiorPixels},
    {"image", &StudyRow::image},
    {"scene", &StudyRow::scene},
    {"fix", &StudyRow::fix},
    {"black_pixels", &StudyRow::blackPixels},
    {"nan_pixels", &StudyRow::nanPixels},
    {"energy", &StudyRow::energy},
    {"coverage_pixels", &StudyRow::coveragePixels},
    {"coverage_iou", &StudyRow::coverageIou},
};

std::string num(double v) {
  return exactNumber(v);
}

// Parsers of one cell: false when the text is not a whole value of the type.
bool parseCell(const std::string& c, std::string* out) {
  *out = c;
  return true;
}
bool parseCell(const std::string& c, double* out) {
  char* end = nullptr;
  *out = std::strtod(c.c_str(), &end);
  return !c.empty() && *end == 0;
}
template <class Int>
bool parseInteger(const std::string& c, Int* out) {
  if (c.empty() || c[0] == '-' || c[0] == '+' || c[0] == ' ') return false;
  char* end = nullptr;
  errno = 0;
  const unsigned long long v = std::strtoull(c.c_str(), &end, 10);
  if (*end != 0 || errno == ERANGE || v > uint64_t(std::numeric_limits<Int>::max())) return false;
  *out = Int(v);
  return true;
}
bool parseCell(const std::string& c, int* out) {
  return parseInteger(c, out);
}
bool parseCell(const std::string& c, uint64_t* out) {
  return parseInteger(c, out);
}
template <class T>
bool parseCell(const std::string& c, std::optional<T>* out) {
  if (c.empty()) {
    out->reset();
    return true;
  }
  T v{};
  if (!parseCell(c, &v)) return false;
  *out = v;
  return true;
}
bool parseCell(const std::string& c, std::optional<uint32_t>* out) {
  if (c.empty()) {
    out->reset();
    return true;
  }
  uint64_t v = 0;
  if (!parseInteger(c, &v) || v > 0xffffffffu) return false;
  *out = uint32_t(v);
  return true;
}

std::string formatCell(const std::string& v) {
  return v;
}
std::string formatCell(double v) {
  return num(v);
}
std::string formatCell(int v) {
  return std::to_string(v);
}
std::string formatCell(uint64_t v) {
  return std::to_string(v);
}
template <class T>
std::string formatCell(const std::optional<T>& v) {
  return v ? formatCell(*v) : "";
}
std::string formatCell(const std::optional<uint32_t>& v) {
  return v ? std::to_string(*v) : "";
}

bool isTextColumn(const Column& c) {
  return std::holds_alternative<std::string StudyRow::*>(c.field);
}

std::string joinCsv(const std::vector<std::string>& cells) {
  std::string line;
  for (size_t i = 0; i < cells.size(); ++i) line += (i ? "," : "") + cells[i];
  return line + "\n";
}

std::vector<std::string> splitCsv(const std::string& line) {
  std::vector<std::string> cells;
  std::stringstream ss(line);
  std::string cell;
  while (std::getline(ss, cell, ',')) cells.push_back(cell);
  if (!line.empty() && line.back() == ',') cells.push_back("");
  return cells;
}

// Up to ten items, comma-separated, then how many more.
template <class T>
std::string listed(const std::vector<T>& items) {
  std::ostringstream out;
  for (size_t i = 0; i < items.size() && i < 10; ++i) out << (i ? ", " : "") << items[i];
  if (items.size() > 10) out << " and " << items.size() - 10 << " more";
  return out.str();
}

// "2 malformed rows (lines 4, 7) and 1 duplicate row of run K (...)": what a repair dropped.
std::string droppedRows(const std::vector<size_t>& malformedLines, size_t duplicateRows,
                        const std::vector<std::string>& duplicatedKeys) {
  std::string what;
  if (!malformedLines.empty()) {
    what = std::to_string(malformedLines.size()) + " malformed row" +
           (malformedLines.size() == 1 ? "" : "s") + " (line" +
           (malformedLines.size() == 1 ? " " : "s ") + listed(malformedLines) + ")";
  }
  if (duplicateRows > 0) {
    what += std::string(what.empty() ? "" : " and ") + std::to_string(duplicateRows) +
            " duplicate row" + (duplicateRows == 1 ? "" : "s") + " of run" +
            (duplicatedKeys.size() == 1 ? " " : "s ") + listed(duplicatedKeys) +
            " (the last complete row of each is kept)";
  }
  return what;
}

}  // namespace

const std::vector<std::string>& studyColumns() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n;
    for (const Column& c : kColumns) n.push_back(c.name);
    return n;
  }();
  return names;
}

std::vector<std::string> rowCells(const StudyRow& row) {
  std::vector<std::string> cells;
  for (const Column& c : kColumns)
    cells.push_back(std::visit([&](auto member) { return formatCell(row.*member); }, c.field));
  return cells;
}

std::optional<StudyRow> rowFromCells(const std::vector<std::string>& cells) {
  if (cells.size() != kColumns.size() || cells[0].empty()) return std::nullopt;
  StudyRow row;
  for (size_t i = 0; i < kColumns.size(); ++i) {
    const bool ok = std::visit([&](auto member) { return parseCell(cells[i], &(row.*member)); },
                               kColumns[i].field);
    if (!ok) return std::nullopt;
  }
  return row;
}

std::string resultsCsv(const std::vector<StudyRow>& rows) {
  std::string text = joinCsv(studyColumns());
  for (const StudyRow& row : rows) text += joinCsv(rowCells(row));
  return text;
}

ResultsFile::ResultsFile(const std::string& path) : path_(path) {
  std::error_code ec;
  if (fs::exists(path, ec)) readExisting();
  fd_ = ::open(path.c_str(), O_WRONLY | O_APPEND | O_CREAT, 0644);
  if (fd_ < 0) throw InputError(path + ": cannot open for appending");
  if (rows_.empty() && fs::file_size(path, ec) == 0) appendLine(joinCsv(studyColumns()));
}

ResultsFile::~ResultsFile() {
  if (fd_ >= 0) ::close(fd_);
}

void ResultsFile::append(const StudyRow& row) {
  appendLine(joinCsv(rowCells(row)));
  rows_.push_back(row);
  doneKeys_.insert(row.key);
}

void ResultsFile::appendLine(const std::string& line) {
  if (::write(fd_, line.data(), line.size()) != ssize_t(line.size()) || ::fsync(fd_) != 0)
    throw InputError(path_ + ": cannot write (disk full?)");
}

void ResultsFile::readExisting() {
  std::ifstream in(path_, std::ios::binary);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (text.empty()) return;
  const size_t lastNewline = text.rfind('\n');
  if (lastNewline == std::string::npos || lastNewline + 1 != text.size()) {
    // A torn last row from a killed run: drop it (it is rendered again).
    const size_t keep = lastNewline == std::string::npos ? 0 : lastNewline + 1;
    fs::resize_file(path_, keep);
    text.resize(keep);
    warnOnce(path_ + ": dropped an incomplete last row (interrupted run)");
  }
  std::stringstream ss(text);
  std::string line;
  bool header = true;
  // A row is complete when every column holds a value of its type and the key is set. Of
  // several rows with one key (two runs wrote the folder at once, or a hand edit) the last
  // complete one wins, in the place of the first.
  std::map<std::string, size_t> rowOf;
  std::vector<size_t> malformedLines;
  std::vector<std::string> duplicatedKeys;
  size_t duplicateRows = 0, lineNumber = 0;
  while (std::getline(ss, line)) {
    ++lineNumber;
    const auto cells = splitCsv(line);
    if (header) {
      if (cells != studyColumns())
        throw InputError(path_ +
                         ": its columns are not those of this relief version; "
                         "use another output folder");
      header = false;
      continue;
    }
    const std::optional<StudyRow> row = rowFromCells(cells);
    if (!row) {
      malformedLines.push_back(lineNumber);
      continue;
    }
    const auto [it, fresh] = rowOf.emplace(row->key, rows_.size());
    if (fresh) {
      rows_.push_back(*row);
      doneKeys_.insert(row->key);
      continue;
    }
    ++duplicateRows;
    rows_[it->second] = *row;
    if (std::find(duplicatedKeys.begin(), duplicatedKeys.end(), row->key) == duplicatedKeys.end())
      duplicatedKeys.push_back(row->key);
  }
  resumed_ = doneKeys_.size();
  if (malformedLines.empty() && duplicateRows == 0) return;
  // Rewritten once, atomically: results.json and later resumes see each run once.
  writeFileAtomically(path_, resultsCsv(rows_));
  warnOnce(path_ + ": dropped " + droppedRows(malformedLines, duplicateRows, duplicatedKeys) +
           "; rewrote the file");
}

void writeResultsJson(const StudyPlan& plan, const std::vector<StudyRow>& rows,
                      const std::string& dir) {
  json runs = json::array();
  for (const StudyRow& r : rows) {
    // From the cells as written, so results.json holds what results.csv holds.
    const std::vector<std::string> cells = rowCells(r);
    json row;
    for (size_t i = 0; i < kColumns.size(); ++i) {
      const std::string& c = cells[i];
      const std::string& name = kColumns[i].name;
      if (c.empty()) {
        row[name] = nullptr;
      } else if (isTextColumn(kColumns[i])) {
        row[name] = c;
      } else {
        char* end = nullptr;
        const double v = std::strtod(c.c_str(), &end);
        row[name] = (end && *end == 0 && std::isfinite(v)) ? json(v) : json(c);
      }
    }
    runs.push_back(row);
  }
  json scenes = json::array();
  for (const auto& s : plan.scenes) scenes.push_back(s.path);
  json j{{"name", plan.name},
         {"study", plan.studyPath},
         {"scenes", scenes},
         {"quick", plan.quick},
         {"swept_axes", plan.sweptAxes},
         {"reference",
          {{"method", plan.reference.method},
           {"spp", plan.reference.spp},
           {"dicing_rate", plan.reference.dicingRate}}},
         {"runs", runs}};
  writeFileAtomically((fs::path(dir) / "results.json").string(), j.dump(2) + "\n");
}

}  // namespace relief
