#include "regress/run.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <exception>
#include <filesystem>
#include <map>
#include <mutex>
#include <optional>
#include <thread>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/output_lock.h"
#include "core/stop.h"
#include "regress/reference.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace relief::regress {

namespace {

using Clock = std::chrono::steady_clock;

double secondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// Quiet renders (the run prints one line per case), with --threads, or the cores shared out
// among the cases rendered at once.
RenderOptions caseRenderOptions(const RunOptions& options) {
  RenderOptions ro;
  ro.quiet = true;
  ro.threads = options.threads;
  if (ro.threads == 0 && options.jobs > 1)
    ro.threads = std::max(1, int(std::thread::hardware_concurrency()) / options.jobs);
  return ro;
}

// The selected cases this process runs: a shard's share, or all of them.
std::vector<const RegressionCase*> casesOfShard(const std::vector<const RegressionCase*>& selected,
                                                const RunShard& shard) {
  if (!shard.active()) return selected;
  std::vector<const RegressionCase*> mine;
  for (size_t i = 0; i < selected.size(); ++i)
    if (shard.owns(i)) mine.push_back(selected[i]);
  return mine;
}

// --update: each case's references rendered again and written in place of the old ones, with
// a line saying how they changed.
void updateReferences(const std::vector<const RegressionCase*>& cases, const RunOptions& options,
                      const RenderOptions& ro) {
  const std::string& refsDir = options.refsDir;
  std::error_code ec;
  fs::create_directories(refsDir, ec);
  if (!fs::is_directory(refsDir, ec))
    throw InputError(refsDir + ": cannot create the references folder");
  // Two updates at once would each write half of a case's replicas.
  const OutputLock refsLock((fs::path(refsDir) / ".relief.lock").string(), refsDir);
  std::mutex printMutex;
  size_t done = 0;
  forEachCase(cases.size(), options.jobs, [&](size_t i) {
    const RegressionCase& c = *cases[i];
    std::optional<ReferenceSet> old;
    std::string oldNote;
    try {
      old = loadReference(refsDir, c.name);
    } catch (const InputError& e) {
      oldNote = std::string("; the old reference was unreadable: ") + e.what();
    }
    const auto caseStart = Clock::now();
    const ReferenceSet fresh = renderReference(c, ro);
    writeReference(refsDir, c.name, fresh);
    const double seconds = secondsSince(caseStart);
    const ReferencePaths paths = referencePaths(refsDir, c.name);
    std::lock_guard<std::mutex> lock(printMutex);
    ++done;
    std::printf("relief regress: [%zu/%zu] updated %s (%d replicas x %d spp, %.1f s): %s%s\n", done,
                cases.size(), c.name.c_str(), c.replicas, c.spp, seconds,
                old ? describeReferenceChange(*old, fresh).c_str() : "new reference",
                oldNote.c_str());
    std::printf("  wrote %s, %s, %s\n", paths.mean.c_str(), paths.variance.c_str(),
                paths.info.c_str());
    std::fflush(stdout);
  });
}

// A case's progress line on stderr (and why it failed), as it ends.
void printCaseLine(const CaseResult& r, size_t done, size_t count) {
  char reference[64] = "";
  if (r.referenceSeconds > 0)
    std::snprintf(reference, sizeof reference, " (reference %.2f s)", r.referenceSeconds);
  std::fprintf(stderr, "relief regress: [%zu/%zu] %-4s %-28s %6.2f s%s\n", done, count,
               r.passed ? (r.perfFlag ? "SLOW" : "pass") : "FAIL", r.spec->name.c_str(), r.seconds,
               reference);
  if (!r.passed) {
    const std::string why = r.error.empty() ? r.comparison.failureText() : r.error + "\n";
    std::fprintf(stderr, "    %s", why.c_str());
  }
}

// Every case, `jobs` at a time; the results in case order.
std::vector<CaseResult> runCases(const std::vector<const RegressionCase*>& cases,
                                 const RunOptions& options, const RenderOptions& ro) {
  std::vector<CaseResult> results(cases.size());
  std::mutex printMutex;
  size_t done = 0;
  forEachCase(cases.size(), options.jobs, [&](size_t i) {
    results[i] = runCase(*cases[i], options, ro);
    std::lock_guard<std::mutex> lock(printMutex);
    ++done;
    if (!options.quiet || !results[i].passed) printCaseLine(results[i], done, cases.size());
  });
  return results;
}

// The verdicts of a shard, in DIR/shards/results-I-of-N.json, and its completion marker;
// `--merge` writes the reports.
void writeShardVerdicts(const std::vector<const RegressionCase*>& cases,
                        const std::vector<CaseResult>& results, const RunOptions& options,
                        const RenderOptions& ro, const std::string& started, double wallSeconds) {
  json identity = json::object();
  for (const RegressionCase* c : cases) identity[c->name] = caseIdentity(*c, options.refsDir);
  json j{{"suite", fs::absolute(options.suitePath).string()},
         {"build", options.shard.build},
         {"identity", identity},
         {"refs", fs::absolute(options.refsDir).string()},
         {"refs_given", options.refsGiven},
         {"filter", options.filter},
         {"started", started},
         {"jobs", options.jobs},
         {"threads", ro.threads},
         {"wall_s", wallSeconds},
         {"cases", json::array()}};
  for (const auto& r : results) j["cases"].push_back(caseResultToJson(r));
  const fs::path file =
      fs::path(options.outDir) / "shards" / ("results-" + options.shard.tag + ".json");
  std::error_code ec;
  fs::create_directories(file.parent_path(), ec);
  writeFileAtomically(file.string(), j.dump(1) + "\n");
  if (options.shard.markDone) options.shard.markDone();
  int failed = 0;
  for (const auto& r : results) failed += !r.passed;
  std::printf(
      "relief regress: shard %s: %zu cases, %d failed; merge with relief regress --merge %s\n",
      options.shard.name.c_str(), results.size(), failed, options.outDir.c_str());
}

struct Tally {
  int failed = 0, slow = 0, badReferences = 0;
};

Tally tally(const std::vector<CaseResult>& results) {
  Tally t;
  for (const auto& r : results) {
    t.failed += !r.passed;
    t.slow += r.perfFlag;
    t.badReferences += r.badReference;
  }
  return t;
}

// A missing or unreadable reference is bad input (2), after the report that lists it.
int exitStatus(const Tally& t) {
  if (t.badReferences)
    std::fprintf(stderr, "relief regress: %d case%s without a usable reference: exit 2\n",
                 t.badReferences, t.badReferences == 1 ? "" : "s");
  return t.badReferences ? 2 : t.failed ? 1 : 0;
}

// The reports of a local run and its summary line; returns the exit status.
int reportRun(const Suite& suite, const std::vector<CaseResult>& results, const RunOptions& options,
              const RenderOptions& ro, const std::string& started, double wallSeconds) {
  RunInfo run;
  run.suiteName = suite.name;
  run.suitePath = options.suitePath;
  run.referencesDir = options.refsDir;
  run.outputDir = options.outDir;
  run.started = started;
  run.threads = ro.threads;
  run.jobs = options.jobs;
  run.command = options.command;
  run.wallSeconds = wallSeconds;
  writeReports(run, results);
  const Tally t = tally(results);
  std::printf(
      "relief regress: %s: %zu cases, %zu passed, %d failed, %d performance flag%s, %.1f s; "
      "report %s\n",
      suite.name.c_str(), results.size(), results.size() - size_t(t.failed), t.failed, t.slow,
      t.slow == 1 ? "" : "s", run.wallSeconds,
      (fs::path(options.outDir) / "report.html").string().c_str());
  return exitStatus(t);
}

// Creates the output folder and locks it (per shard: a job array's shards share it).
OutputLock lockOutputFolder(const RunOptions& options) {
  std::error_code ec;
  fs::create_directories(options.outDir, ec);
  if (!fs::is_directory(options.outDir, ec))
    throw InputError(options.outDir + ": cannot create the output folder");
  const fs::path dir = options.outDir;
  if (!options.shard.active()) return OutputLock((dir / ".relief.lock").string(), options.outDir);
  fs::create_directories(dir / "shards", ec);
  return OutputLock((dir / "shards" / (".results-" + options.shard.tag + ".lock")).string(),
                    options.outDir + " (shard " + options.shard.name + ")");
}

}  // namespace

std::string defaultReferencesDir(const std::string& suitePath) {
  const std::string dir = (fs::path(suitePath).parent_path() / "references").string();
  return dir.empty() ? "references" : dir;
}

std::vector<const RegressionCase*> selectCases(const Suite& suite, const std::string& filter) {
  std::vector<const RegressionCase*> selected;
  for (const auto& c : suite.cases)
    if (matchesFilter(c.name, filter)) selected.push_back(&c);
  if (selected.empty()) {
    std::string names;
    for (const auto& c : suite.cases) names += (names.empty() ? "" : ", ") + c.name;
    throw InputError("--filter '" + filter + "' matches no case of " + suite.path +
                     " (cases: " + names + ")");
  }
  return selected;
}

void forEachCase(size_t count, int jobs, const std::function<void(size_t)>& work) {
  std::vector<std::exception_ptr> errors(count);
  std::atomic<bool> stop{false};
  tbb::task_arena arena(std::max(1, jobs));
  arena.execute([&] {
    // One case per task, so no case waits behind another that a busy thread holds.
    tbb::parallel_for(
        tbb::blocked_range<size_t>(0, count, 1),
        [&](const tbb::blocked_range<size_t>& range) {
          for (size_t i = range.begin(); i != range.end(); ++i) {
            if (stop) return;
            try {
              throwIfStopRequested("between regression cases");
              // A thread waiting inside this case's parallel loops (dicing, the BVH, a texture's
              // MIP levels) must not start another case: both may take the set-up lock.
              tbb::this_task_arena::isolate([&] { work(i); });
            } catch (...) {
              errors[i] = std::current_exception();
              stop = true;
            }
          }
        },
        tbb::simple_partitioner());
  });
  for (auto& e : errors)
    if (e) std::rethrow_exception(e);
}

CaseResult runCase(const RegressionCase& c, const RunOptions& options, const RenderOptions& ro) {
  CaseResult r;
  r.spec = &c;
  const std::string updateHint = "run " + options.updateCommand + " --update --filter " + c.name;
  std::optional<ReferenceSet> ref;
  try {
    ref = loadReference(options.refsDir, c.name);
  } catch (const InputError& e) {
    r.error = std::string(e.what()) + " (" + updateHint + ")";
  }
  if (!ref && r.error.empty())
    r.error = "no reference in " + options.refsDir + " (" + updateHint + ")";
  r.badReference = !ref;
  if (ref) {
    r.referenceInfo = ref->info;
    r.referenceSeconds = ref->info.value("timed_s", 0.0);
    r.sceneChanged = ref->info.value("scene_hash", "") != c.hash;
    const std::string mismatch = referenceMismatch(c, *ref);
    if (!mismatch.empty())
      r.error = "the reference was made with other settings (" + mismatch + "); " + updateHint;
  }

  CaseRender render = renderCase(c, c.seed, ro);
  r.renderSeconds = render.renderSeconds;
  r.buildSeconds = render.buildSeconds;
  r.seconds = render.timedSeconds();
  r.perfFlag =
      r.referenceSeconds > 0 && r.seconds > c.perfFactor * r.referenceSeconds + c.perfSlack;
  if (r.error.empty()) {
    r.comparison = compareToReference(render.image, c.spp, ref->data, c.tolerance);
    r.compared = true;
    r.passed = r.comparison.passed;
  }
  writeCaseImages(options.outDir, r, render.image, ref ? &ref->data : nullptr);
  return r;
}

int runSuite(const RunOptions& options) {
  const auto start = Clock::now();
  const std::string started = utcNow();
  const Suite suite = loadSuite(options.suitePath);
  const std::vector<const RegressionCase*> cases =
      casesOfShard(selectCases(suite, options.filter), options.shard);
  // Every scene loads before anything renders: a broken scene is bad input (exit 2) found in
  // seconds, not after the cases before it have rendered.
  for (const RegressionCase* c : cases) c->load(c->seed);
  const RenderOptions ro = caseRenderOptions(options);
  if (options.update) {
    updateReferences(cases, options, ro);
    return 0;
  }
  if (options.outDir.empty()) throw InputError("-o DIR is required (unless --update)");
  const OutputLock lock = lockOutputFolder(options);
  const std::vector<CaseResult> results = runCases(cases, options, ro);
  if (options.shard.active()) {
    writeShardVerdicts(cases, results, options, ro, started, secondsSince(start));
    return 0;
  }
  return reportRun(suite, results, options, ro, started, secondsSince(start));
}

std::string caseIdentity(const RegressionCase& c, const std::string& refsDir) {
  const ReferencePaths paths = referencePaths(refsDir, c.name);
  std::string ref;
  for (const std::string& f : {paths.info, paths.mean, paths.variance}) {
    std::error_code ec;
    const auto size = fs::file_size(f, ec);
    const auto time = fs::last_write_time(f, ec).time_since_epoch().count();
    ref += std::to_string(ec ? 0 : size) + ":" + std::to_string(time) + ";";
  }
  return c.hash + "/" + hashHex(ref);
}

bool shardVerdictsFresh(const json& verdicts, const std::string& build,
                        const std::vector<const RegressionCase*>& shardCases,
                        const std::string& refsDir) {
  if (verdicts.value("build", "") != build || !verdicts.contains("identity")) return false;
  for (const RegressionCase* c : shardCases)
    if (verdicts["identity"].value(c->name, "") != caseIdentity(*c, refsDir)) return false;
  return true;
}

int reportMergedShards(const std::vector<json>& shards, const Suite& suite,
                       const std::vector<const RegressionCase*>& selected, const std::string& dir,
                       const std::string& command, Clock::time_point start) {
  const json& first = shards.front();
  std::map<std::string, const json*> byName;
  double wall = 0;
  for (const auto& p : shards) {
    if (p.at("suite") != first.at("suite") || p.at("filter") != first.at("filter"))
      throw InputError(dir + "/shards: the shards ran different suites or filters");
    wall = std::max(wall, p.value("wall_s", 0.0));
    for (const auto& c : p.at("cases")) byName[c.at("name").get<std::string>()] = &c;
  }
  std::vector<CaseResult> results;
  for (const RegressionCase* c : selected) {
    auto it = byName.find(c->name);
    if (it == byName.end())
      throw InputError(dir + ": case " + c->name + " is in no shard's results");
    results.push_back(caseResultFromJson(*it->second, c));
  }
  RunInfo run;
  run.suiteName = suite.name;
  run.suitePath = first.at("suite");
  run.referencesDir = first.at("refs");
  run.outputDir = dir;
  run.started = first.at("started");
  run.threads = first.value("threads", 0);
  run.jobs = first.value("jobs", 1);
  run.command = command;
  run.wallSeconds = wall + secondsSince(start);
  writeReports(run, results);
  const Tally t = tally(results);
  for (const auto& r : results)
    if (!r.passed)
      std::fprintf(stderr, "relief regress: FAIL %s\n    %s", r.spec->name.c_str(),
                   (r.error.empty() ? r.comparison.failureText() : r.error + "\n").c_str());
  std::printf(
      "relief regress: %s: %zu cases, %zu passed, %d failed, %d performance flag%s, merged from %d "
      "shards; report %s\n",
      run.suiteName.c_str(), results.size(), results.size() - size_t(t.failed), t.failed, t.slow,
      t.slow == 1 ? "" : "s", int(shards.size()),
      (fs::path(run.outputDir) / "report.html").string().c_str());
  return exitStatus(t);
}

}  // namespace relief::regress
