#include "study/runner.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <set>

#include "compare/metrics.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "core/output_lock.h"
#include "core/process_memory.h"
#include "core/stop.h"
#include "image/image_io.h"
#include "render/renderer.h"
#include "study/charts.h"
#include "study/results_file.h"
#include "study/viewers.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace relief {

namespace {

using Clock = std::chrono::steady_clock;

double secondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// "m:ss", or "h:mm:ss" from an hour on.
std::string duration(double seconds) {
  const long s = long(std::lround(std::max(0.0, seconds)));
  char buf[32];
  if (s >= 3600)
    std::snprintf(buf, sizeof buf, "%ld:%02ld:%02ld", s / 3600, s / 60 % 60, s % 60);
  else
    std::snprintf(buf, sizeof buf, "%ld:%02ld", s / 60, s % 60);
  return buf;
}

struct Rendered {
  Image image;
  RenderStats stats;
  double totalSeconds = 0;
  size_t memoryBytes = 0;  // MemoryAccount::peak, as compare.json's peak_memory_bytes
  float dicingRate = 0;    // as rendered (the study's, else the scene's)
};

Rendered renderVariant(const StudyScene& from, const json& sceneJson, const SceneOverrides& ov,
                       const std::string& label, int threads) {
  const auto start = Clock::now();
  Scene scene = loadSceneJson(sceneJson, from.path + " (" + label + ")",
                              fs::path(from.path).parent_path().string(), ov);
  RenderOptions ro;
  ro.threads = threads;
  ro.quiet = true;          // the study prints its own progress over runs
  ro.cancel = &stopFlag();  // sampling stops with a partial image; set-up throws Interrupted
  Rendered r;
  r.dicingRate = scene.render.relief == ReliefMethod::Hybrid ? scene.render.hybridDicingRate
                                                             : scene.render.dicingRate;
  {
    Renderer renderer(scene, ro);
    r.image = renderer.render(&r.stats);
    r.memoryBytes = renderer.memory().peak();
  }
  r.totalSeconds = secondsSince(start);
  return r;
}

// One run's row: its settings, its render's figures and its errors against the reference.
StudyRow resultRow(const StudyRun& run, const std::string& key, const StudyScene& scene,
                   const SceneOverrides& ov, const Rendered& r, const ImageErrors& e) {
  StudyRow row;
  row.key = key;
  row.method = run.method;
  row.spp = run.spp;
  // A displacement (or hybrid) row always says its dicing rate (swept or not): the dicing
  // chart and the time-error curves need it. Other methods leave it empty.
  if (reliefDicesGeometry(parseReliefMethod(run.method))) row.dicingRate = r.dicingRate;
  row.step = run.step;
  row.amplitude = run.amplitude;
  row.elevationDeg = run.elevationDeg;
  row.frequency = run.frequency;
  row.resolution = run.resolution.value_or("");
  row.width = r.image.width;
  row.height = r.image.height;
  row.integrator = ov.integrator.value_or("");
  row.seed = ov.seed;
  const double rays = double(r.stats.rays.total());
  row.renderSeconds = r.stats.renderSeconds;
  row.totalSeconds = r.totalSeconds;
  row.raysPerSecond = r.stats.renderSeconds > 0 ? rays / r.stats.renderSeconds : 0;
  row.triangles = r.stats.triangles;
  row.dicingSeconds = r.stats.dicing.seconds;
  row.bvhSeconds = r.stats.bvhSeconds;
  row.peakMemoryBytes = r.memoryBytes;
  row.processPeakRssBytes = peakMemoryBytes();
  row.rmse = e.rmse;
  row.relmse = e.relmse;
  row.flip = e.flip;
  row.psnr = e.psnr;
  row.silhouettePixels = uint64_t(e.silhouettePixels);
  row.silhouetteIou = e.silhouetteIou;
  row.interiorRmse = e.interiorRmse;
  row.interiorPixels = uint64_t(e.interiorPixels);
  row.image = "renders/" + key + ".png";
  row.scene = scene.name;
  row.fix = run.fix.value_or("");
  row.blackPixels = uint64_t(e.blackPixels);
  row.nanPixels = uint64_t(e.nanPixels);
  row.energy = e.energy;
  row.coveragePixels = uint64_t(e.coveragePixels);
  row.coverageIou = e.coverageIou;
  return row;
}

// renders/ and references/ (and shards/ for a shard); throws when they cannot be made.
void makeOutputFolders(const fs::path& dir, bool sharded) {
  std::error_code ec;
  fs::create_directories(dir / "renders", ec);
  fs::create_directories(dir / "references", ec);
  if (!fs::is_directory(dir / "renders") || !fs::is_directory(dir / "references"))
    throw InputError(dir.string() + ": cannot create the output folder");
  if (sharded) fs::create_directories(dir / "shards", ec);
}

// The runs of one results file, rendered one at a time in plan order. Each step returns false
// when a stop request ended it (a partial render is neither kept nor scored).
class StudyLoop {
 public:
  StudyLoop(const StudyPlan& plan, const StudyOptions& options, ResultsFile& results)
      : plan_(plan), options_(options), dir_(options.outDir), results_(results) {}

  // Every run of this shard not yet in the results file.
  bool renderAll() {
    countRuns();
    start_ = Clock::now();
    for (size_t i = 0; i < plan_.runs.size(); ++i) {
      if (!owned(i) || results_.done(plan_.runs[i].key(plan_))) continue;
      if (stopRequested() || !renderRun(plan_.runs[i])) return false;
    }
    return true;
  }

 private:
  bool owned(size_t i) const { return !options_.shard.owns || options_.shard.owns(i); }

  void countRuns() {
    for (size_t i = 0; i < plan_.runs.size(); ++i) {
      if (!owned(i)) continue;
      ++total_;
      todo_ += results_.done(plan_.runs[i].key(plan_)) ? 0 : 1;
    }
    if (!options_.quiet)
      std::fprintf(stderr, "relief: study %s%s: %zu runs (%zu done before, %zu to render) -> %s\n",
                   plan_.name.c_str(),
                   options_.shard.active() ? (", shard " + options_.shard.name).c_str() : "",
                   total_, total_ - todo_, todo_, dir_.c_str());
  }

  bool renderRun(const StudyRun& run) {
    const std::string key = run.key(plan_);
    const StudyScene& scene = plan_.scenes[run.scene];
    if (!useReferenceOf(run)) return false;
    const json variant = runScene(plan_, run, false);
    const SceneOverrides ov = runOverrides(plan_, run);
    if (!warmUp(run, scene, variant, ov)) return false;
    Rendered r = renderVariant(scene, variant, ov, key, options_.threads);
    if (r.stats.partial) return false;
    writeImage(r.image, (dir_ / "renders" / (key + ".exr")).string());
    writeImage(r.image, (dir_ / "renders" / (key + ".png")).string());
    const ImageErrors e = compareImages(reference_, r.image);
    results_.append(resultRow(run, key, scene, ov, r, e));
    ++rendered_;
    printProgress(key, r, e);
    return true;
  }

  // The reference of the run's scene variant: rendered once, kept on disk for resumes.
  bool useReferenceOf(const StudyRun& run) {
    const std::string sceneKey = run.sceneKey(plan_);
    if (referenceKey_ == sceneKey) return true;
    const fs::path path = dir_ / "references" / (sceneKey + ".exr");
    std::error_code ec;
    if (fs::exists(path, ec)) {
      reference_ = readImage(path.string());
    } else {
      if (!options_.quiet)
        std::fprintf(stderr, "relief: reference %s (%s, %d spp)...\n", sceneKey.c_str(),
                     plan_.reference.method.c_str(), plan_.reference.spp);
      Rendered ref =
          renderVariant(plan_.scenes[run.scene], runScene(plan_, run, true),
                        referenceOverrides(plan_, run), "reference " + sceneKey, options_.threads);
      if (ref.stats.partial) return false;
      writeImage(ref.image, path.string());
      writeImage(ref.image, (dir_ / "references" / (sceneKey + ".png")).string());
      if (!options_.quiet)
        std::fprintf(stderr, "relief: reference %s: %.2f s, %zu triangles\n", sceneKey.c_str(),
                     ref.totalSeconds, ref.stats.triangles);
      reference_ = std::move(ref.image);
    }
    referenceKey_ = sceneKey;
    return true;
  }

  // One-off costs are kept out of the rows: normal mapping's map is baked once per height
  // and cached on disk, and a texture's first use reads it and builds its MIP levels. A
  // tiny untimed render per method and scene variant pays them before the timed run.
  bool warmUp(const StudyRun& run, const StudyScene& scene, const json& variant,
              const SceneOverrides& ov) {
    if (!warmed_.insert(run.warmUpKey(plan_)).second) return true;
    SceneOverrides tiny = ov;
    tiny.width = 32;
    tiny.height = 32;
    tiny.spp = 1;
    return !renderVariant(scene, variant, tiny, run.key(plan_) + " warm-up", options_.threads)
                .stats.partial;
  }

  void printProgress(const std::string& key, const Rendered& r, const ImageErrors& e) const {
    if (options_.quiet) return;
    const double elapsed = secondsSince(start_);
    const double eta = elapsed / double(rendered_) * double(todo_ - rendered_);
    std::fprintf(stderr,
                 "relief: [%zu/%zu] %-44s %6.2f s  RMSE %.4f  IoU %.4f  elapsed %s  ETA %s\n",
                 rendered_, todo_, key.c_str(), r.totalSeconds, e.rmse, e.silhouetteIou,
                 duration(elapsed).c_str(), duration(eta).c_str());
  }

  const StudyPlan& plan_;
  const StudyOptions& options_;
  const fs::path dir_;
  ResultsFile& results_;
  size_t total_ = 0, todo_ = 0, rendered_ = 0;
  Clock::time_point start_;
  std::string referenceKey_;
  Image reference_;
  std::set<std::string> warmed_;  // StudyRun::warmUpKey values whose one-off costs are paid
};

// The closing lines of a shard, and its completion marker.
StudyOutcome finishShard(const StudyOptions& options, const ResultsFile& results,
                         bool interrupted) {
  const StudyShard& shard = options.shard;
  if (interrupted) {
    std::fprintf(stderr, "relief: shard %s interrupted; run it again to finish\n",
                 shard.name.c_str());
    return {true, results.rows().size(), 0};
  }
  if (shard.markDone) shard.markDone();
  if (!options.quiet)
    std::fprintf(stderr, "relief: shard %s: %zu runs in %s\n", shard.name.c_str(),
                 results.rows().size(), options.outDir.c_str());
  return {false, results.rows().size(), 0};
}

// results.json, the closing lines, and the charts of a whole study.
StudyOutcome finishStudy(const StudyPlan& plan, const StudyOptions& options,
                         const ResultsFile& results, bool interrupted) {
  const size_t rows = results.rows().size();
  writeResultsJson(plan, results.rows(), options.outDir);
  if (interrupted) {
    std::fprintf(stderr,
                 "relief: interrupted; %zu of %zu runs are in %s/results.csv; run the same "
                 "command again to finish\n",
                 rows, plan.runs.size(), options.outDir.c_str());
    return {true, rows, 0};
  }
  writeStudyViewers(plan, results.rows(), options.outDir, options.quiet);
  if (!options.quiet)
    std::fprintf(stderr, "relief: %zu runs in %s/results.csv and results.json\n", rows,
                 options.outDir.c_str());
  if (!options.charts) return {false, rows, 0};
  return {false, rows, runStudyCharts(options.outDir, options.quiet)};
}

}  // namespace

StudyOutcome runStudy(const StudyPlan& plan, const StudyOptions& options) {
  const fs::path dir = options.outDir;
  const StudyShard& shard = options.shard;
  makeOutputFolders(dir, shard.active());
  // One run per folder (per shard: a job array's shards share it): a second run would render
  // every run again and append it twice.
  const OutputLock lock(
      shard.active() ? (dir / "shards" / (".results-" + shard.tag + ".lock")).string()
                     : (dir / ".relief.lock").string(),
      shard.active() ? dir.string() + " (shard " + shard.name + ")" : dir.string());
  checkOrWriteFingerprint(plan, dir.string());
  // A shard keeps its rows apart (DIR/shards/results-I-of-N.csv); a merge combines them.
  ResultsFile results(shard.active() ? (dir / "shards" / ("results-" + shard.tag + ".csv")).string()
                                     : (dir / "results.csv").string());
  bool interrupted = false;
  try {
    interrupted = !StudyLoop(plan, options, results).renderAll();
  } catch (const Interrupted&) {
    interrupted = true;  // in a run's set-up (dicing, baking, the BVH): its row is not written
  }
  return shard.active() ? finishShard(options, results, interrupted)
                        : finishStudy(plan, options, results, interrupted);
}

void checkOrWriteFingerprint(const StudyPlan& plan, const std::string& dir) {
  const std::string path = (fs::path(dir) / "study.json").string();
  json mine{{"name", plan.name},        {"study", plan.studyPath},
            {"quick", plan.quick},      {"swept_axes", plan.sweptAxes},
            {"runs", plan.runs.size()}, {"fingerprint", plan.fingerprint()}};
  std::error_code ec;
  if (fs::exists(path, ec)) {
    json theirs;
    try {
      theirs = readSceneJson(path);
    } catch (const InputError&) {
      throw InputError(path + ": unreadable; is " + dir + " a study folder?");
    }
    if (theirs.value("fingerprint", json()) != mine["fingerprint"])
      throw InputError(dir +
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

size_t mergeStudyShards(const StudyPlan& plan, const std::string& dir,
                        const std::vector<std::string>& shardResultFiles) {
  std::map<std::string, StudyRow> byKey;
  for (const std::string& file : shardResultFiles) {
    ResultsFile part(file);
    for (const StudyRow& row : part.rows()) byKey[row.key] = row;
  }
  std::vector<StudyRow> rows;
  for (const auto& run : plan.runs) {
    auto it = byKey.find(run.key(plan));
    if (it == byKey.end())
      throw InputError(dir + ": run " + run.key(plan) + " is in no shard's results");
    rows.push_back(it->second);
  }
  const std::string csv = (fs::path(dir) / "results.csv").string();
  writeFileAtomically(csv, resultsCsv(rows));
  // Read back as a resume would: results.json holds exactly what results.csv holds.
  ResultsFile merged(csv);
  writeResultsJson(plan, merged.rows(), dir);
  return merged.rows().size();
}

}  // namespace relief
