// `relief regress SUITE.json -o DIR [--refs DIR] [--update] [--filter PATTERN] [--jobs N]`:
// nightly regression renders, judged statistically against stored references.
//
// Without --update: renders every selected case, checks it against its reference
// (regress/statistics.h), and writes DIR/report.html, DIR/junit.xml and DIR/results.json
// (regress/report.h). Exit status 0 when every case passes, 1 when any fails (a stale
// reference fails its case), 2 on bad input (the suite, a scene, the options, or a missing,
// incomplete or unreadable reference: reported like a failed case, then exit 2).
// With --update: re-renders the references of the selected cases only (regress/reference.h),
// replacing each case's files through temporary files and renames, and prints how each new
// reference differs from the old one. References are never updated implicitly.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <ctime>
#include <exception>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <thread>

#include "cli/commands.h"
#include "shard/shards.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "core/json_checks.h"
#include "core/output_lock.h"
#include "core/stop.h"
#include "regress/reference.h"
#include "regress/report.h"
#include "regress/suite.h"
#include "render/image_io.h"

namespace fs = std::filesystem;

namespace relief::cli {

namespace {

using namespace relief::regress;

struct RegressCommand {
  std::string suite, outDir, refsDir, filter;
  bool refsGiven = false;  // --refs on the command line (else references/ next to the suite)
  bool update = false, quiet = false;
  int jobs = 1, threads = 0;
  std::string shard;  // "I/N": only this shard's cases; verdicts into DIR/shards/
  std::string merge;  // DIR: the shards' verdicts as one report
  SlurmOptions slurm;
};

int mergeRegress(const RegressCommand& cmd);

// The suite's cases that `filter` selects, in suite order; throws, listing the cases, when
// it selects none.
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

// What a case's verdict depends on besides the code: its scene, files and settings (the
// case hash) and its stored reference. A shard whose verdicts were made with other ones is
// stale and is run again rather than merged.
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

// The relief executable itself (size and modification time): verdicts of another build are
// stale too.
std::string buildIdentity() {
  std::error_code ec;
  const fs::path exe = selfExecutable();
  return std::string(RELIEF_VERSION) + "/" + std::to_string(fs::file_size(exe, ec)) + "/" +
         std::to_string(fs::last_write_time(exe, ec).time_since_epoch().count());
}

// Shards of DIR whose verdicts are missing or stale for the `selected` cases.
std::vector<int> shardsToRun(const std::string& dir, int count,
                             const std::vector<const RegressionCase*>& selected,
                             const std::string& refsDir) {
  std::vector<int> todo = missingShards(dir, count);
  const std::string build = buildIdentity();
  for (int i = 0; i < count; ++i) {
    if (std::find(todo.begin(), todo.end(), i) != todo.end()) continue;
    const fs::path file = fs::path(dir) / "shards" / ("results-" + Shard{i, count}.tag() + ".json");
    nlohmann::json j;
    try {
      j = parseJsonFileChecked(file.string());
    } catch (const std::exception&) {
      todo.push_back(i);
      continue;
    }
    bool fresh = j.value("build", "") == build && j.contains("identity");
    for (size_t k = 0; fresh && k < selected.size(); ++k)
      if (Shard{i, count, true}.owns(k))
        fresh = j["identity"].value(selected[k]->name, "") == caseIdentity(*selected[k], refsDir);
    if (!fresh) todo.push_back(i);
  }
  std::sort(todo.begin(), todo.end());
  return todo;
}
int submitRegress(const RegressCommand& cmd);

// Runs work(i) for i in [0, count) on `jobs` threads; rethrows the first exception (in case
// order) once all have stopped.
void forEachCase(size_t count, int jobs, const std::function<void(size_t)>& work) {
  std::vector<std::exception_ptr> errors(count);
  std::atomic<size_t> next{0};
  std::atomic<bool> stop{false};
  auto worker = [&] {
    for (size_t i; !stop && (i = next++) < count;) {
      try {
        throwIfStopRequested("between regression cases");
        work(i);
      } catch (...) {
        errors[i] = std::current_exception();
        stop = true;
      }
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < std::min<int>(jobs, int(count)); ++t) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();
  for (auto& e : errors)
    if (e) std::rethrow_exception(e);
}

CaseResult runCase(const RegressionCase& c, const RegressCommand& cmd, const RenderOptions& ro) {
  CaseResult r;
  r.spec = &c;
  const std::string updateHint = "run relief regress " + shellQuote(cmd.suite) +
                                 (cmd.refsGiven ? " --refs " + shellQuote(cmd.refsDir) : "") +
                                 " --update --filter " + c.name;
  std::optional<ReferenceSet> ref;
  try {
    ref = loadReference(cmd.refsDir, c.name);
  } catch (const InputError& e) {
    r.error = std::string(e.what()) + " (" + updateHint + ")";
  }
  if (!ref && r.error.empty()) r.error = "no reference in " + cmd.refsDir + " (" + updateHint + ")";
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
  writeCaseImages(cmd.outDir, r, render.image, ref ? &ref->data : nullptr);
  return r;
}

int runRegress(RegressCommand cmd) {
  const auto start = std::chrono::steady_clock::now();
  const std::string started = utcNow();
  if (cmd.jobs < 1) throw InputError("--jobs must be at least 1");
  if (cmd.threads < 0) throw InputError("--threads must be >= 0");
  if (!cmd.merge.empty()) return mergeRegress(cmd);
  if (cmd.suite.empty()) throw InputError("a suite file is required (or --merge DIR)");
  if (cmd.slurm.enabled) return submitRegress(cmd);
  const Shard shard = cmd.shard.empty() ? Shard{} : parseShard(cmd.shard);
  if (shard.active() && cmd.update) throw InputError("--shard does not apply to --update");
  const Suite suite = loadSuite(cmd.suite);
  cmd.refsGiven = !cmd.refsDir.empty();
  if (cmd.refsDir.empty())
    cmd.refsDir = (fs::path(cmd.suite).parent_path() / "references").string();
  if (cmd.refsDir.empty()) cmd.refsDir = "references";

  std::vector<const RegressionCase*> selected = selectCases(suite, cmd.filter);
  if (shard.active()) {
    std::vector<const RegressionCase*> mine;
    for (size_t i = 0; i < selected.size(); ++i)
      if (shard.owns(i)) mine.push_back(selected[i]);
    selected = std::move(mine);
  }
  // Every scene loads before anything renders: a broken scene is bad input (exit 2) found in
  // seconds, not after the cases before it have rendered.
  for (const RegressionCase* c : selected) c->load(c->seed);

  RenderOptions ro;
  ro.quiet = true;
  ro.threads = cmd.threads;
  if (ro.threads == 0 && cmd.jobs > 1)
    ro.threads = std::max(1, int(std::thread::hardware_concurrency()) / cmd.jobs);
  std::mutex printMutex;
  size_t done = 0;

  if (cmd.update) {
    std::error_code ec;
    fs::create_directories(cmd.refsDir, ec);
    if (!fs::is_directory(cmd.refsDir, ec))
      throw InputError(cmd.refsDir + ": cannot create the references folder");
    // Two updates at once would each write half of a case's replicas.
    const OutputLock refsLock((fs::path(cmd.refsDir) / ".relief.lock").string(), cmd.refsDir);
    forEachCase(selected.size(), cmd.jobs, [&](size_t i) {
      const RegressionCase& c = *selected[i];
      std::optional<ReferenceSet> old;
      std::string oldNote;
      try {
        old = loadReference(cmd.refsDir, c.name);
      } catch (const InputError& e) {
        oldNote = std::string("; the old reference was unreadable: ") + e.what();
      }
      const auto caseStart = std::chrono::steady_clock::now();
      const ReferenceSet fresh = renderReference(c, ro);
      writeReference(cmd.refsDir, c.name, fresh);
      const double seconds =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - caseStart).count();
      const ReferencePaths paths = referencePaths(cmd.refsDir, c.name);
      std::lock_guard<std::mutex> lock(printMutex);
      ++done;
      std::printf("relief regress: [%zu/%zu] updated %s (%d replicas x %d spp, %.1f s): %s%s\n",
                  done, selected.size(), c.name.c_str(), c.replicas, c.spp, seconds,
                  old ? describeReferenceChange(*old, fresh).c_str() : "new reference",
                  oldNote.c_str());
      std::printf("  wrote %s, %s, %s\n", paths.mean.c_str(), paths.variance.c_str(),
                  paths.info.c_str());
      std::fflush(stdout);
    });
    return 0;
  }

  if (cmd.outDir.empty()) throw InputError("-o DIR is required (unless --update)");
  std::error_code ec;
  fs::create_directories(cmd.outDir, ec);
  if (!fs::is_directory(cmd.outDir, ec))
    throw InputError(cmd.outDir + ": cannot create the output folder");
  // One run per folder (per shard: a job array's shards share it).
  if (shard.active()) fs::create_directories(fs::path(cmd.outDir) / "shards", ec);
  const OutputLock lock(
      shard.active()
          ? (fs::path(cmd.outDir) / "shards" / (".results-" + shard.tag() + ".lock")).string()
          : (fs::path(cmd.outDir) / ".relief.lock").string(),
      shard.active() ? cmd.outDir + " (shard " + cmd.shard + ")" : cmd.outDir);

  std::vector<CaseResult> results(selected.size());
  forEachCase(selected.size(), cmd.jobs, [&](size_t i) {
    results[i] = runCase(*selected[i], cmd, ro);
    const CaseResult& r = results[i];
    std::lock_guard<std::mutex> lock(printMutex);
    ++done;
    if (!cmd.quiet || !r.passed) {
      char reference[64] = "";
      if (r.referenceSeconds > 0)
        std::snprintf(reference, sizeof reference, " (reference %.2f s)", r.referenceSeconds);
      std::fprintf(stderr, "relief regress: [%zu/%zu] %-4s %-28s %6.2f s%s\n", done,
                   selected.size(), r.passed ? (r.perfFlag ? "SLOW" : "pass") : "FAIL",
                   r.spec->name.c_str(), r.seconds, reference);
      if (!r.passed) {
        const std::string why = r.error.empty() ? r.comparison.failureText() : r.error + "\n";
        std::fprintf(stderr, "    %s", why.c_str());
      }
    }
  });

  if (shard.active()) {
    // The verdicts go to DIR/shards/results-I-of-N.json; --merge writes the reports. A shard
    // that ran to the end exits 0 whatever its verdicts, so the merge job (afterok) runs.
    nlohmann::json identity = nlohmann::json::object();
    for (const RegressionCase* c : selected) identity[c->name] = caseIdentity(*c, cmd.refsDir);
    nlohmann::json j{
        {"suite", fs::absolute(cmd.suite).string()},
        {"build", buildIdentity()},
        {"identity", identity},
        {"refs", fs::absolute(cmd.refsDir).string()},
        {"refs_given", cmd.refsGiven},
        {"filter", cmd.filter},
        {"started", started},
        {"jobs", cmd.jobs},
        {"threads", ro.threads},
        {"wall_s", std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()},
        {"cases", nlohmann::json::array()}};
    for (const auto& r : results) j["cases"].push_back(caseResultToJson(r));
    const fs::path file = fs::path(cmd.outDir) / "shards" / ("results-" + shard.tag() + ".json");
    fs::create_directories(file.parent_path(), ec);
    writeFileAtomically(file.string(), j.dump(1) + "\n");
    markShardDone(cmd.outDir, shard);
    int failed = 0;
    for (const auto& r : results) failed += !r.passed;
    std::printf(
        "relief regress: shard %s: %zu cases, %d failed; merge with relief regress --merge %s\n",
        cmd.shard.c_str(), results.size(), failed, cmd.outDir.c_str());
    return 0;
  }

  RunInfo run;
  run.suiteName = suite.name;
  run.suitePath = cmd.suite;
  run.referencesDir = cmd.refsDir;
  run.outputDir = cmd.outDir;
  run.started = started;
  run.threads = ro.threads;
  run.jobs = cmd.jobs;
  run.command = "relief regress " + shellQuote(cmd.suite) + " -o " + shellQuote(cmd.outDir) +
                (cmd.filter.empty() ? "" : " --filter " + shellQuote(cmd.filter)) +
                (cmd.jobs > 1 ? " --jobs " + std::to_string(cmd.jobs) : "");
  run.wallSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  writeReports(run, results);

  int failed = 0, slow = 0, badReferences = 0;
  for (const auto& r : results) {
    failed += !r.passed;
    slow += r.perfFlag;
    badReferences += r.badReference;
  }
  std::printf(
      "relief regress: %s: %zu cases, %zu passed, %d failed, %d performance flag%s, %.1f s; "
      "report %s\n",
      suite.name.c_str(), results.size(), results.size() - size_t(failed), failed, slow,
      slow == 1 ? "" : "s", run.wallSeconds,
      (fs::path(cmd.outDir) / "report.html").string().c_str());
  // A missing or unreadable reference is bad input (2), after the report that lists it.
  if (badReferences)
    std::fprintf(stderr, "relief regress: %d case%s without a usable reference: exit 2\n",
                 badReferences, badReferences == 1 ? "" : "s");
  return badReferences ? 2 : failed ? 1 : 0;
}

// `--merge DIR`: every shard's verdicts, in suite order, as the report, junit.xml and
// results.json one machine writes; exit 1 when any case failed, 2 when a reference was
// missing or unreadable, as a local run.
int mergeRegress(const RegressCommand& cmd) {
  const auto start = std::chrono::steady_clock::now();
  const std::string dir = cmd.merge;
  const int count = shardCountIn(dir, "relief regress");
  requireShardsDone(dir, count);
  const OutputLock lock((fs::path(dir) / ".relief.lock").string(), dir);
  std::vector<nlohmann::json> parts;
  for (int i = 0; i < count; ++i) {
    const fs::path file = fs::path(dir) / "shards" / ("results-" + Shard{i, count}.tag() + ".json");
    try {
      parts.push_back(parseJsonFileChecked(file.string()));
    } catch (const std::exception& e) {
      throw InputError(file.string() + ": unreadable shard results: " + e.what());
    }
  }
  const nlohmann::json& first = parts.front();
  const Suite suite = loadSuite(first.at("suite"));
  const std::vector<const RegressionCase*> selected = selectCases(suite, first.at("filter"));
  const std::vector<int> stale = shardsToRun(dir, count, selected, first.at("refs"));
  if (!stale.empty())
    throw InputError(dir + ": shards " + shardList(stale) + " of " + std::to_string(count) +
                     " were run with another build, scene or reference; run them again");
  std::map<std::string, const nlohmann::json*> byName;
  double wall = 0;
  for (const auto& p : parts) {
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
  run.command = "relief regress " + shellQuote(run.suitePath) + " -o " + shellQuote(dir) + " (" +
                std::to_string(count) + " shards, merged)";
  run.wallSeconds =
      wall + std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  writeReports(run, results);
  int failed = 0, slow = 0, badReferences = 0;
  for (const auto& r : results) {
    failed += !r.passed;
    slow += r.perfFlag;
    badReferences += r.badReference;
    if (!r.passed)
      std::fprintf(stderr, "relief regress: FAIL %s\n    %s", r.spec->name.c_str(),
                   (r.error.empty() ? r.comparison.failureText() : r.error + "\n").c_str());
  }
  std::printf(
      "relief regress: %s: %zu cases, %zu passed, %d failed, %d performance flag%s, merged from %d "
      "shards; report %s\n",
      suite.name.c_str(), results.size(), results.size() - size_t(failed), failed, slow,
      slow == 1 ? "" : "s", count, (fs::path(dir) / "report.html").string().c_str());
  // A missing or unreadable reference is bad input (2), after the report that lists it.
  if (badReferences)
    std::fprintf(stderr, "relief regress: %d case%s without a usable reference: exit 2\n",
                 badReferences, badReferences == 1 ? "" : "s");
  return badReferences ? 2 : failed ? 1 : 0;
}

int submitRegress(const RegressCommand& cmd) {
  if (cmd.update) throw InputError("--slurm does not apply to --update");
  if (cmd.outDir.empty()) throw InputError("-o DIR is required");
  if (cmd.slurm.shards < 1) throw InputError("--shards must be at least 1");
  // Bad input fails here, not on a node.
  const Suite suite = loadSuite(cmd.suite);
  const std::vector<const RegressionCase*> selected = selectCases(suite, cmd.filter);
  for (const RegressionCase* c : selected) c->load(c->seed);
  const std::string dir = fs::absolute(cmd.outDir).lexically_normal().string();
  checkWritableFolder(dir);
  const int n = cmd.slurm.shards;
  checkNoOtherSplit(dir, n);
  std::string refsDir = cmd.refsDir;
  if (refsDir.empty()) refsDir = (fs::path(cmd.suite).parent_path() / "references").string();
  if (refsDir.empty()) refsDir = "references";
  SlurmJob job;
  job.name = "relief-regress";
  job.dir = dir;
  job.count = n;
  job.indices = shardsToRun(dir, n, selected, fs::absolute(refsDir).string());
  job.shardCommand = {
      selfExecutable(),
      "regress",
      fs::absolute(cmd.suite).string(),
      "-o",
      dir,
      "--shard",
      "{I}/" + std::to_string(n),
      "--threads",
      cmd.threads > 0 || cmd.jobs > 1 ? std::to_string(cmd.threads) : std::string("{CPUS}"),
      "--jobs",
      std::to_string(cmd.jobs)};
  if (cmd.quiet) job.shardCommand.push_back("--quiet");
  if (!cmd.refsDir.empty())
    job.shardCommand.insert(job.shardCommand.end(), {"--refs", fs::absolute(cmd.refsDir).string()});
  if (!cmd.filter.empty())
    job.shardCommand.insert(job.shardCommand.end(), {"--filter", cmd.filter});
  job.mergeCommand = {selfExecutable(), "regress", "--merge", dir};
  if (job.indices.empty()) {
    std::printf("relief: all %d shards are done; merging here\n", n);
    RegressCommand merge = cmd;
    merge.merge = dir;
    return mergeRegress(merge);
  }
  return submitToSlurm(job, cmd.slurm);
}

}  // namespace

Command addRegress(CLI::App& app) {
  auto cmd = std::make_shared<RegressCommand>();
  CLI::App* sub = app.add_subcommand(
      "regress", "regression renders checked statistically against stored references");
  sub->add_option("suite", cmd->suite, "suite file (tests/regression/suite.json)");
  sub->add_option("--shard", cmd->shard, "I/N: only shard I of N (verdicts in DIR/shards/)");
  sub->add_option("--merge", cmd->merge, "DIR: merge its shards into one report");
  sub->add_flag("--slurm", cmd->slurm.enabled,
                "submit the shards as a Slurm job array plus a merge job");
  sub->add_option("--shards", cmd->slurm.shards, "--slurm: number of shards (default 4)");
  sub->add_option("--slurm-opts", cmd->slurm.extra, "--slurm: extra sbatch options");
  sub->add_flag("--wait", cmd->slurm.wait, "--slurm: block until merged; exit with its status");
  sub->add_option("-o,--output", cmd->outDir, "output folder: report.html, junit.xml, images");
  sub->add_option("--refs", cmd->refsDir,
                  "references folder (default: references/ next to the suite)");
  sub->add_flag("--update", cmd->update, "re-render the references of the selected cases");
  sub->add_option("--filter", cmd->filter, "cases to run: comma-separated shell patterns");
  sub->add_option("--jobs,-j", cmd->jobs, "cases rendered at the same time (default 1)");
  sub->add_option("--threads", cmd->threads, "threads per render (0 = all cores / jobs)");
  sub->add_flag("--quiet,-q", cmd->quiet, "print only failures and the summary");
  return [cmd] {
    cmd->slurm.quiet = cmd->quiet;
    return runRegress(*cmd);
  };
}

}  // namespace relief::cli
