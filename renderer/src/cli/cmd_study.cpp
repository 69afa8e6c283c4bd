// `relief study STUDY.json -o DIR`: renders every run of a study (study/study_plan.h), scores
// each against the reference render of its scene variant, and charts speed against accuracy.
//
// DIR/results.csv   one row per run, appended and flushed as each run ends, so an interrupted
//                   study resumes where it stopped and a killed one leaves a valid file (a
//                   resume rewrites it only to drop duplicate or malformed rows); DIR/results.json
//                   is written from it at the end. DIR/.relief.lock keeps a second run out.
// DIR/renders/      each run's EXR and PNG; DIR/references/ the references (reused on resume).
// DIR/study.json    what the results were computed with: a restart with other settings is
//                   refused instead of mixing incomparable rows.
// Charts and DIR/index.html come from scripts/study_charts.py (matplotlib), which users restyle.
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "cli/commands.h"
#include "shard/shards.h"
#include "compare/metrics.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "core/output_lock.h"
#include "core/stop.h"
#include "render/image_io.h"
#include "render/renderer.h"
#include "study/study_plan.h"

extern char** environ;

namespace fs = std::filesystem;
using nlohmann::json;

namespace relief::cli {

namespace {

struct StudyCommand {
  std::string study, outDir;
  bool quick = false, quiet = false, noCharts = false;
  int threads = 0;
  std::string shard;  // "I/N": only this shard's runs, into DIR/shards/
  std::string merge;  // DIR: combine its shards into results.csv, charts and index.html
  SlurmOptions slurm;
};

// The CSV columns, in order. Scripts read them by name; new ones go at the end.
// clang-format off
const std::vector<std::string> kColumns = {
    "key", "method", "spp", "dicing_rate", "step", "amplitude", "elevation_deg", "frequency",
    "resolution", "width", "height", "integrator", "seed", "render_s", "total_s", "rays_per_s",
    "triangles", "dicing_s", "bvh_s", "peak_memory_bytes", "process_peak_rss_bytes", "rmse",
    "relmse", "flip", "psnr", "silhouette_pixels", "silhouette_iou", "interior_rmse",
    "interior_pixels", "image", "scene", "fix", "black_pixels", "nan_pixels", "energy",
    "coverage_pixels", "coverage_iou"};
// clang-format on

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}
std::string opt(const std::optional<float>& v) {
  return v ? num(*v) : "";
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

std::string duration(double seconds) {
  const long s = long(std::lround(std::max(0.0, seconds)));
  char buf[32];
  if (s >= 3600)
    std::snprintf(buf, sizeof buf, "%ld:%02ld:%02ld", s / 3600, s / 60 % 60, s % 60);
  else
    std::snprintf(buf, sizeof buf, "%ld:%02ld", s / 60, s % 60);
  return buf;
}

// results.csv, opened for appending. A row is one write() of one line on an O_APPEND file,
// fsync'd before the next run starts: a kill leaves at most a torn last line, which the next
// start cuts off. Duplicate keys and malformed rows (a hand edit, or two runs before the
// folder lock) are dropped by one atomic rewrite.
class ResultsFile {
 public:
  explicit ResultsFile(const std::string& path) : path_(path) {
    std::error_code ec;
    if (fs::exists(path, ec)) readExisting();
    fd_ = ::open(path.c_str(), O_WRONLY | O_APPEND | O_CREAT, 0644);
    if (fd_ < 0) throw InputError(path + ": cannot open for appending");
    if (rows_.empty() && fs::file_size(path, ec) == 0) append(kColumns);
  }
  ~ResultsFile() {
    if (fd_ >= 0) ::close(fd_);
  }
  bool done(const std::string& key) const { return doneKeys_.count(key) > 0; }
  void append(const std::vector<std::string>& cells) {
    const std::string line = joinCsv(cells);
    if (::write(fd_, line.data(), line.size()) != ssize_t(line.size()) || ::fsync(fd_) != 0)
      throw InputError(path_ + ": cannot write (disk full?)");
    if (cells[0] != "key") {
      rows_.push_back(cells);
      doneKeys_.insert(cells[0]);
    }
  }
  const std::vector<std::vector<std::string>>& rows() const { return rows_; }
  size_t resumed() const { return resumed_; }

 private:
  void readExisting() {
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
    // A row is complete when it has every column and a key. Of several rows with one key
    // (two runs wrote the folder at once, or a hand edit) the last complete one wins, in the
    // place of the first.
    std::map<std::string, size_t> rowOf;
    std::vector<size_t> malformedLines;
    std::vector<std::string> duplicatedKeys;
    size_t duplicateRows = 0, lineNumber = 0;
    while (std::getline(ss, line)) {
      ++lineNumber;
      const auto cells = splitCsv(line);
      if (header) {
        if (cells != kColumns)
          throw InputError(path_ +
                           ": its columns are not those of this relief version; "
                           "use another output folder");
        header = false;
        continue;
      }
      if (cells.size() != kColumns.size() || cells[0].empty()) {
        malformedLines.push_back(lineNumber);
        continue;
      }
      const auto [it, fresh] = rowOf.emplace(cells[0], rows_.size());
      if (fresh) {
        rows_.push_back(cells);
        doneKeys_.insert(cells[0]);
        continue;
      }
      ++duplicateRows;
      rows_[it->second] = cells;
      if (std::find(duplicatedKeys.begin(), duplicatedKeys.end(), cells[0]) ==
          duplicatedKeys.end())
        duplicatedKeys.push_back(cells[0]);
    }
    resumed_ = doneKeys_.size();
    if (malformedLines.empty() && duplicateRows == 0) return;
    // Rewritten once, atomically: results.json and later resumes see each run once.
    std::string clean = joinCsv(kColumns);
    for (const auto& row : rows_) clean += joinCsv(row);
    writeFileAtomically(path_, clean);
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
    warnOnce(path_ + ": dropped " + what + "; rewrote the file");
  }

  // Up to ten items, comma-separated, then how many more.
  template <class T>
  static std::string listed(const std::vector<T>& items) {
    std::ostringstream out;
    for (size_t i = 0; i < items.size() && i < 10; ++i) out << (i ? ", " : "") << items[i];
    if (items.size() > 10) out << " and " << items.size() - 10 << " more";
    return out.str();
  }

  std::string path_;
  int fd_ = -1;
  std::vector<std::vector<std::string>> rows_;
  std::set<std::string> doneKeys_;
  size_t resumed_ = 0;
};

// results.json: the CSV's rows as objects, numbers as numbers and empty cells as null.
void writeResultsJson(const StudyPlan& plan, const ResultsFile& results, const fs::path& dir) {
  json rows = json::array();
  for (const auto& cells : results.rows()) {
    json row;
    for (size_t i = 0; i < kColumns.size(); ++i) {
      const std::string& c = cells[i];
      const std::string& name = kColumns[i];
      const bool text = name == "key" || name == "method" || name == "resolution" ||
                        name == "integrator" || name == "image" || name == "scene" || name == "fix";
      if (c.empty()) {
        row[name] = nullptr;
      } else if (text) {
        row[name] = c;
      } else {
        char* end = nullptr;
        const double v = std::strtod(c.c_str(), &end);
        row[name] = (end && *end == 0 && std::isfinite(v)) ? json(v) : json(c);
      }
    }
    rows.push_back(row);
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
         {"runs", rows}};
  const std::string path = (dir / "results.json").string();
  writeFileAtomically(path, j.dump(2) + "\n");
}

// study.json records the settings; a folder holding another study's rows is refused.
void checkOrWriteFingerprint(const StudyPlan& plan, const fs::path& dir) {
  const std::string path = (dir / "study.json").string();
  json mine{{"name", plan.name},        {"study", plan.studyPath},
            {"quick", plan.quick},      {"swept_axes", plan.sweptAxes},
            {"runs", plan.runs.size()}, {"fingerprint", plan.fingerprint()}};
  std::error_code ec;
  if (fs::exists(path, ec)) {
    json theirs;
    try {
      theirs = readSceneJson(path);
    } catch (const InputError&) {
      throw InputError(path + ": unreadable; is " + dir.string() + " a study folder?");
    }
    if (theirs.value("fingerprint", json()) != mine["fingerprint"])
      throw InputError(dir.string() +
                       " holds the results of another study or other settings (scene, render "
                       "defaults or reference differ" +
                       std::string(theirs.value("quick", false) != plan.quick
                                       ? "; one of them is --quick"
                                       : "") +
                       "); use another output folder");
    return;
  }
  writeFileAtomically(path, mine.dump(2) + "\n");
}

struct Rendered {
  Image image;
  RenderStats stats;
  double totalSeconds = 0;
  size_t memoryBytes = 0;  // MemoryAccount::total, as compare.json's peak_memory_bytes
  float dicingRate = 0;    // as rendered (the study's, else the scene's)
};

Rendered renderVariant(const StudyScene& from, const json& sceneJson, const SceneOverrides& ov,
                       const std::string& label, const StudyCommand& cmd) {
  const auto start = std::chrono::steady_clock::now();
  Scene scene = loadSceneJson(sceneJson, from.path + " (" + label + ")",
                              fs::path(from.path).parent_path().string(), ov);
  RenderOptions ro;
  ro.threads = cmd.threads;
  ro.quiet = true;  // the study prints its own progress over runs
  ro.cancel = &stopFlag();  // sampling stops with a partial image; set-up throws Interrupted
  Rendered r;
  r.dicingRate = scene.render.relief == ReliefMethod::Hybrid ? scene.render.hybridDicingRate
                                                             : scene.render.dicingRate;
  {
    Renderer renderer(scene, ro);
    r.image = renderer.render(&r.stats);
    r.memoryBytes = renderer.memory().total();
  }
  r.totalSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
}

// scripts/study_charts.py: next to the executable's source tree or installed beside it.
std::string findChartScript() {
  if (const char* env = std::getenv("RELIEF_STUDY_CHARTS")) return env;
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  const std::vector<fs::path> candidates = {
      exe.parent_path() / "../share/relief/scripts/study_charts.py",
      exe.parent_path() / "../scripts/study_charts.py",
      fs::path(RELIEF_SOURCE_DIR) / "scripts/study_charts.py"};
  for (const auto& c : candidates)
    if (fs::exists(c, ec)) return fs::weakly_canonical(c, ec).string();
  return "";
}

// Runs the chart script; returns its exit status (127 when it could not start).
int runCharts(const fs::path& dir, bool quiet) {
  const std::string script = findChartScript();
  if (script.empty()) {
    std::fprintf(stderr,
                 "relief: error: scripts/study_charts.py not found (set "
                 "RELIEF_STUDY_CHARTS to its path)\n");
    return 127;
  }
  // Debian's interpreter has python3-matplotlib; the first python3 on PATH may not.
  const std::string python = fs::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";
  std::vector<std::string> args = {python, script, dir.string()};
  if (quiet) args.push_back("--quiet");
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  if (posix_spawnp(&pid, python.c_str(), nullptr, nullptr, argv.data(), environ) != 0) {
    std::fprintf(stderr, "relief: error: cannot run %s\n", python.c_str());
    return 127;
  }
  int status = 0;
  waitpid(pid, &status, 0);
  const int code = WIFEXITED(status) ? WEXITSTATUS(status) : 1;
  if (code != 0)
    std::fprintf(stderr, "relief: error: %s %s failed (exit %d)%s\n", python.c_str(),
                 script.c_str(), code,
                 code == 1 ? " (see above; the charts need Debian's python3-matplotlib, which "
                             "scripts/install-deps.sh installs)"
                           : "");
  else if (!quiet)
    std::fprintf(stderr, "relief: wrote charts and %s\n", (dir / "index.html").c_str());
  return code;
}

int mergeStudy(const StudyCommand& cmd);
int submitStudy(const StudyCommand& cmd);

int runStudy(const StudyCommand& cmd) {
  if (cmd.threads < 0) throw InputError("--threads must be >= 0");
  if (!cmd.merge.empty()) return mergeStudy(cmd);
  if (cmd.study.empty()) throw InputError("a study file is required (or --merge DIR)");
  if (cmd.outDir.empty()) throw InputError("-o DIR is required");
  if (cmd.slurm.enabled) return submitStudy(cmd);
  const Shard shard = cmd.shard.empty() ? Shard{} : parseShard(cmd.shard);
  const StudyPlan plan = loadStudy(cmd.study, cmd.quick);
  const fs::path dir = cmd.outDir;
  std::error_code ec;
  fs::create_directories(dir / "renders", ec);
  fs::create_directories(dir / "references", ec);
  if (!fs::is_directory(dir / "renders") || !fs::is_directory(dir / "references"))
    throw InputError(dir.string() + ": cannot create the output folder");
  if (shard.active()) fs::create_directories(dir / "shards", ec);
  // One run per folder (per shard: a job array's shards share it): a second run would render
  // every run again and append it twice.
  const OutputLock lock(
      shard.active() ? (dir / "shards" / (".results-" + shard.tag() + ".lock")).string()
                     : (dir / ".relief.lock").string(),
      shard.active() ? dir.string() + " (shard " + cmd.shard + ")" : dir.string());
  checkOrWriteFingerprint(plan, dir);
  // A shard keeps its rows apart (DIR/shards/results-I-of-N.csv); `--merge` combines them.
  ResultsFile results(shard.active()
                          ? (dir / "shards" / ("results-" + shard.tag() + ".csv")).string()
                          : (dir / "results.csv").string());
  std::vector<bool> mine(plan.runs.size(), true);
  for (size_t i = 0; i < plan.runs.size(); ++i) mine[i] = shard.owns(i);

  size_t todo = 0, total = 0;
  for (size_t i = 0; i < plan.runs.size(); ++i) {
    if (!mine[i]) continue;
    ++total;
    todo += results.done(plan.runs[i].key(plan)) ? 0 : 1;
  }
  if (!cmd.quiet)
    std::fprintf(stderr, "relief: study %s%s: %zu runs (%zu done before, %zu to render) -> %s\n",
                 plan.name.c_str(), shard.active() ? (", shard " + cmd.shard).c_str() : "", total,
                 total - todo, todo, dir.c_str());

  const auto studyStart = std::chrono::steady_clock::now();
  size_t rendered = 0;
  std::string referenceKey;
  Image reference;
  std::set<std::string> warmed;  // StudyRun::warmUpKey values whose one-off costs are paid
  bool interrupted = false;
  try {
    for (size_t runIndex = 0; runIndex < plan.runs.size(); ++runIndex) {
      if (!mine[runIndex]) continue;
      const StudyRun& run = plan.runs[runIndex];
      const std::string key = run.key(plan), sceneKey = run.sceneKey(plan);
      const StudyScene& scene = plan.scenes[run.scene];
      if (results.done(key)) continue;
      if (stopRequested()) {
        interrupted = true;
        break;
      }

      // The reference of this scene variant: rendered once, kept on disk for resumes.
      if (referenceKey != sceneKey) {
        const fs::path refPath = dir / "references" / (sceneKey + ".exr");
        if (fs::exists(refPath, ec)) {
          reference = readImage(refPath.string());
        } else {
          if (!cmd.quiet)
            std::fprintf(stderr, "relief: reference %s (%s, %d spp)...\n", sceneKey.c_str(),
                         plan.reference.method.c_str(), plan.reference.spp);
          Rendered ref = renderVariant(scene, runScene(plan, run, true),
                                       referenceOverrides(plan, run), "reference " + sceneKey, cmd);
          if (ref.stats.partial) {
            interrupted = true;
            break;
          }
          writeImage(ref.image, refPath.string());
          writeImage(ref.image, (dir / "references" / (sceneKey + ".png")).string());
          if (!cmd.quiet)
            std::fprintf(stderr, "relief: reference %s: %.2f s, %zu triangles\n", sceneKey.c_str(),
                         ref.totalSeconds, ref.stats.triangles);
          reference = std::move(ref.image);
        }
        referenceKey = sceneKey;
      }

      const json variant = runScene(plan, run, false);
      const SceneOverrides ov = runOverrides(plan, run);
      // One-off costs are kept out of the rows: normal mapping's map is baked once per height
      // and cached on disk, and a texture's first use reads it and builds its MIP levels. A
      // tiny untimed render per method and scene variant pays them before the timed run.
      if (warmed.insert(run.warmUpKey(plan)).second) {
        SceneOverrides tiny = ov;
        tiny.width = 32;
        tiny.height = 32;
        tiny.spp = 1;
        if (renderVariant(scene, variant, tiny, key + " warm-up", cmd).stats.partial) {
          interrupted = true;
          break;
        }
      }
      Rendered r = renderVariant(scene, variant, ov, key, cmd);
      if (r.stats.partial) {
        interrupted = true;
        break;
      }
      const std::string image = "renders/" + key + ".png";
      writeImage(r.image, (dir / "renders" / (key + ".exr")).string());
      writeImage(r.image, (dir / image).string());
      const ImageErrors e = compareImages(reference, r.image);
      const double rays = double(r.stats.rays.total());
      std::map<std::string, std::string> row = {
          {"key", key},
          {"method", run.method},
          {"spp", std::to_string(run.spp)},
          // A displacement (or hybrid) row always says its dicing rate (swept or not): the dicing
          // chart and the time-error curves need it. Other methods leave it empty.
          {"dicing_rate",
           reliefDicesGeometry(parseReliefMethod(run.method)) ? num(r.dicingRate) : ""},
          {"step", opt(run.step)},
          {"amplitude", opt(run.amplitude)},
          {"elevation_deg", opt(run.elevationDeg)},
          {"frequency", opt(run.frequency)},
          {"resolution", run.resolution.value_or("")},
          {"width", std::to_string(r.image.width)},
          {"height", std::to_string(r.image.height)},
          {"integrator", ov.integrator.value_or("")},
          {"seed", ov.seed ? std::to_string(*ov.seed) : ""},
          {"render_s", num(r.stats.renderSeconds)},
          {"total_s", num(r.totalSeconds)},
          {"rays_per_s", num(r.stats.renderSeconds > 0 ? rays / r.stats.renderSeconds : 0)},
          {"triangles", std::to_string(r.stats.triangles)},
          {"dicing_s", num(r.stats.dicing.seconds)},
          {"bvh_s", num(r.stats.bvhSeconds)},
          {"peak_memory_bytes", std::to_string(r.memoryBytes)},
          {"process_peak_rss_bytes", std::to_string(peakMemoryBytes())},
          {"rmse", num(e.rmse)},
          {"relmse", num(e.relmse)},
          {"flip", num(e.flip)},
          {"psnr", num(e.psnr)},
          {"silhouette_pixels", std::to_string(e.silhouettePixels)},
          {"silhouette_iou", num(e.silhouetteIou)},
          {"interior_rmse", num(e.interiorRmse)},
          {"interior_pixels", std::to_string(e.interiorPixels)},
          {"image", image},
          {"scene", scene.name},
          {"fix", run.fix.value_or("")},
          {"black_pixels", std::to_string(e.blackPixels)},
          {"nan_pixels", std::to_string(e.nanPixels)},
          {"energy", num(e.energy)},
          {"coverage_pixels", std::to_string(e.coveragePixels)},
          {"coverage_iou", num(e.coverageIou)}};
      std::vector<std::string> cells;
      for (const auto& column : kColumns) cells.push_back(row.at(column));
      results.append(cells);
      ++rendered;
      if (!cmd.quiet) {
        const double elapsed =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - studyStart).count();
        const double eta = elapsed / double(rendered) * double(todo - rendered);
        std::fprintf(stderr,
                     "relief: [%zu/%zu] %-44s %6.2f s  RMSE %.4f  IoU %.4f  elapsed %s  ETA %s\n",
                     rendered, todo, key.c_str(), r.totalSeconds, e.rmse, e.silhouetteIou,
                     duration(elapsed).c_str(), duration(eta).c_str());
      }
    }
  } catch (const Interrupted&) {
    interrupted = true;  // in a run's set-up (dicing, baking, the BVH): its row is not written
  }

  if (shard.active()) {
    if (interrupted) {
      std::fprintf(stderr, "relief: shard %s interrupted; run it again to finish\n",
                   cmd.shard.c_str());
      return 130;
    }
    markShardDone(dir.string(), shard);
    if (!cmd.quiet)
      std::fprintf(stderr, "relief: shard %s: %zu runs in %s\n", cmd.shard.c_str(),
                   results.rows().size(), dir.c_str());
    return 0;
  }
  writeResultsJson(plan, results, dir);
  if (interrupted) {
    std::fprintf(stderr,
                 "relief: interrupted; %zu of %zu runs are in %s/results.csv; run the same "
                 "command again to finish\n",
                 results.rows().size(), plan.runs.size(), dir.c_str());
    return 130;
  }
  if (!cmd.quiet)
    std::fprintf(stderr, "relief: %zu runs in %s/results.csv and results.json\n",
                 results.rows().size(), dir.c_str());
  if (cmd.noCharts) return 0;
  return runCharts(dir, cmd.quiet) == 0 ? 0 : 1;
}

// `--merge DIR`: the shards' rows, in the plan's order, as the one results.csv a single
// machine writes; then results.json, charts and index.html as usual.
int mergeStudy(const StudyCommand& cmd) {
  const fs::path dir = cmd.merge;
  const std::string fingerprintPath = (dir / "study.json").string();
  std::error_code ec;
  if (!fs::exists(fingerprintPath, ec))
    throw InputError(dir.string() + ": not a study folder (no study.json)");
  const OutputLock lock((dir / ".relief.lock").string(), dir.string());
  const json info = readSceneJson(fingerprintPath);
  const StudyPlan plan = loadStudy(info.value("study", ""), info.value("quick", false));
  checkOrWriteFingerprint(plan, dir);
  const int count = shardCountIn(dir.string(), "relief study");
  requireShardsDone(dir.string(), count);
  std::map<std::string, std::vector<std::string>> byKey;
  for (int i = 0; i < count; ++i) {
    ResultsFile part((dir / "shards" / ("results-" + Shard{i, count}.tag() + ".csv")).string());
    for (const auto& row : part.rows()) byKey[row[0]] = row;
  }
  std::string text = joinCsv(kColumns);
  for (const auto& run : plan.runs) {
    auto it = byKey.find(run.key(plan));
    if (it == byKey.end())
      throw InputError(dir.string() + ": run " + run.key(plan) + " is in no shard's results");
    text += joinCsv(it->second);
  }
  const std::string csv = (dir / "results.csv").string();
  writeFileAtomically(csv, text);
  ResultsFile merged(csv);
  writeResultsJson(plan, merged, dir);
  if (!cmd.quiet)
    std::fprintf(stderr, "relief: merged %d shards: %zu runs in %s/results.csv\n", count,
                 merged.rows().size(), dir.c_str());
  if (cmd.noCharts) return 0;
  return runCharts(dir, cmd.quiet) == 0 ? 0 : 1;
}

// `--slurm`: a job array of the unfinished shards and a merge job after it.
int submitStudy(const StudyCommand& cmd) {
  if (cmd.slurm.shards < 1) throw InputError("--shards must be at least 1");
  // The shards load the study by its absolute path: so does the fingerprint written here.
  const std::string study = fs::absolute(cmd.study).lexically_normal().string();
  const StudyPlan plan = loadStudy(study, cmd.quick);  // bad input fails here, not on a node
  const std::string dir = fs::absolute(cmd.outDir).lexically_normal().string();
  checkWritableFolder(dir);
  std::error_code ec;
  fs::create_directories(fs::path(dir) / "renders", ec);
  fs::create_directories(fs::path(dir) / "references", ec);
  checkOrWriteFingerprint(plan, dir);
  const int n = cmd.slurm.shards;
  checkNoOtherSplit(dir, n);
  SlurmJob job;
  job.name = "relief-study";
  job.dir = dir;
  job.count = n;
  job.indices = missingShards(dir, n);
  job.shardCommand = {selfExecutable(),
                      "study",
                      study,
                      "-o",
                      dir,
                      "--shard",
                      "{I}/" + std::to_string(n),
                      "--quiet",
                      "--threads",
                      cmd.threads > 0 ? std::to_string(cmd.threads) : std::string("{CPUS}")};
  if (cmd.quick) job.shardCommand.push_back("--quick");
  job.mergeCommand = {selfExecutable(), "study", "--merge", dir};
  if (cmd.noCharts) job.mergeCommand.push_back("--no-charts");
  if (cmd.quiet) job.mergeCommand.push_back("--quiet");
  if (job.indices.empty()) {
    std::printf("relief: all %d shards are done; merging here\n", n);
    StudyCommand merge = cmd;
    merge.merge = dir;
    return mergeStudy(merge);
  }
  return submitToSlurm(job, cmd.slurm);
}

}  // namespace

Command addStudy(CLI::App& app) {
  auto cmd = std::make_shared<StudyCommand>();
  CLI::App* sub = app.add_subcommand(
      "study", "sweep methods and scene parameters; chart speed against accuracy");
  sub->add_option("study", cmd->study, "study file (see scenes/studies/README.md)");
  sub->add_option("-o,--output", cmd->outDir, "output folder (resumes the runs it holds)");
  sub->add_option("--shard", cmd->shard,
                  "I/N: render only shard I of N (results in DIR/shards/; see --merge)");
  sub->add_option("--merge", cmd->merge,
                  "DIR: combine its shards into results.csv, charts and index.html");
  sub->add_flag("--slurm", cmd->slurm.enabled,
                "submit the shards as a Slurm job array plus a merge job");
  sub->add_option("--shards", cmd->slurm.shards, "--slurm: number of shards (default 4)");
  sub->add_option("--slurm-opts", cmd->slurm.extra,
                  "--slurm: extra sbatch options, e.g. \"--partition=gpu --time=2:00:00\"");
  sub->add_flag("--wait", cmd->slurm.wait, "--slurm: block until merged; exit with its status");
  sub->add_flag("--quick", cmd->quick, "the study's small variant (tests, a first look)");
  sub->add_option("--threads", cmd->threads, "worker threads (0 = all cores)");
  sub->add_flag("--no-charts", cmd->noCharts, "results only; no charts or index.html");
  sub->add_flag("--quiet,-q", cmd->quiet, "no progress");
  return [cmd] {
    cmd->slurm.quiet = cmd->quiet;
    return runStudy(*cmd);
  };
}

}  // namespace relief::cli
