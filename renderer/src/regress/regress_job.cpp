// `relief regress` (regress/regress_job.h): the three ways a run goes, and the shard
// bookkeeping they share: which shards' verdicts are stale and must run again.
#include "regress/regress_job.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>

#include "core/error.h"
#include "core/json_checks.h"
#include "core/output_lock.h"

namespace fs = std::filesystem;

namespace relief::regress {

namespace {

fs::path shardVerdictsFile(const std::string& dir, int i, int count) {
  return fs::path(dir) / "shards" / ("results-" + Shard{i, count}.tag() + ".json");
}

// The shards' verdict files, parsed, in shard order.
std::vector<nlohmann::json> readShardVerdicts(const std::string& dir, int count) {
  std::vector<nlohmann::json> parts;
  for (int i = 0; i < count; ++i) {
    const fs::path file = shardVerdictsFile(dir, i, count);
    try {
      parts.push_back(parseJsonFileChecked(file.string()));
    } catch (const std::exception& e) {
      throw InputError(file.string() + ": unreadable shard results: " + e.what());
    }
  }
  return parts;
}

// `--slurm`: bad input fails here, not on a node; then the unfinished shards are submitted,
// or, when every shard is done already, merged here.
int submitRegress(const RegressJobOptions& options) {
  if (options.update) throw InputError("--slurm does not apply to --update");
  if (options.outDir.empty()) throw InputError("-o DIR is required");
  if (options.slurm.shards < 1) throw InputError("--shards must be at least 1");
  const Suite suite = loadSuite(options.suite);
  const std::vector<const RegressionCase*> selected = selectCases(suite, options.filter);
  for (const RegressionCase* c : selected) c->load(c->seed);
  const std::string dir = fs::absolute(options.outDir).lexically_normal().string();
  checkWritableFolder(dir);
  const int n = options.slurm.shards;
  checkNoOtherSplit(dir, n);
  const std::string refsDir =
      options.refsDir.empty() ? defaultReferencesDir(options.suite) : options.refsDir;
  SlurmJob job = regressSlurmJob(options, dir);
  job.indices = shardsToRun(dir, n, selected, fs::absolute(refsDir).string());
  if (job.indices.empty()) {
    std::printf("relief: all %d shards are done; merging here\n", n);
    return mergeRegressShards(dir);
  }
  return submitToSlurm(job, options.slurm);
}

}  // namespace

std::string buildIdentity() {
  std::error_code ec;
  const fs::path exe = selfExecutable();
  return std::string(RELIEF_VERSION) + "/" + std::to_string(fs::file_size(exe, ec)) + "/" +
         std::to_string(fs::last_write_time(exe, ec).time_since_epoch().count());
}

std::vector<int> shardsToRun(const std::string& dir, int count,
                             const std::vector<const RegressionCase*>& selected,
                             const std::string& refsDir) {
  std::vector<int> todo = missingShards(dir, count);
  const std::string build = buildIdentity();
  for (int i = 0; i < count; ++i) {
    if (std::find(todo.begin(), todo.end(), i) != todo.end()) continue;
    std::vector<const RegressionCase*> cases;
    for (size_t k = 0; k < selected.size(); ++k)
      if (Shard{i, count, true}.owns(k)) cases.push_back(selected[k]);
    bool fresh = false;
    try {
      const auto verdicts = parseJsonFileChecked(shardVerdictsFile(dir, i, count).string());
      fresh = shardVerdictsFresh(verdicts, build, cases, refsDir);
    } catch (const std::exception&) {
      // Unreadable verdicts: the shard runs again.
    }
    if (!fresh) todo.push_back(i);
  }
  std::sort(todo.begin(), todo.end());
  return todo;
}

RunOptions localRunOptions(const RegressJobOptions& options) {
  const Shard shard = options.shard.empty() ? Shard{} : parseShard(options.shard);
  if (shard.active() && options.update) throw InputError("--shard does not apply to --update");
  RunOptions o;
  o.suitePath = options.suite;
  o.outDir = options.outDir;
  o.refsGiven = !options.refsDir.empty();
  o.refsDir = o.refsGiven ? options.refsDir : defaultReferencesDir(options.suite);
  o.filter = options.filter;
  o.update = options.update;
  o.quiet = options.quiet;
  o.jobs = options.jobs;
  o.threads = options.threads;
  o.updateCommand = "relief regress " + shellQuote(options.suite) +
                    (o.refsGiven ? " --refs " + shellQuote(options.refsDir) : "");
  o.command = "relief regress " + shellQuote(options.suite) + " -o " + shellQuote(options.outDir) +
              (options.filter.empty() ? "" : " --filter " + shellQuote(options.filter)) +
              (options.jobs > 1 ? " --jobs " + std::to_string(options.jobs) : "");
  if (shard.active())
    o.shard = {options.shard, shard.tag(), [shard](size_t i) { return shard.owns(i); },
               [shard, dir = options.outDir] { markShardDone(dir, shard); }, buildIdentity()};
  return o;
}

SlurmJob regressSlurmJob(const RegressJobOptions& options, const std::string& dir) {
  const int n = options.slurm.shards;
  SlurmJob job;
  job.name = "relief-regress";
  job.dir = dir;
  job.count = n;
  job.shardCommand = {selfExecutable(),
                      "regress",
                      fs::absolute(options.suite).string(),
                      "-o",
                      dir,
                      "--shard",
                      "{I}/" + std::to_string(n),
                      "--threads",
                      options.threads > 0 || options.jobs > 1 ? std::to_string(options.threads)
                                                              : std::string("{CPUS}"),
                      "--jobs",
                      std::to_string(options.jobs)};
  if (options.quiet) job.shardCommand.push_back("--quiet");
  if (!options.refsDir.empty())
    job.shardCommand.insert(job.shardCommand.end(),
                            {"--refs", fs::absolute(options.refsDir).string()});
  if (!options.filter.empty())
    job.shardCommand.insert(job.shardCommand.end(), {"--filter", options.filter});
  job.mergeCommand = {selfExecutable(), "regress", "--merge", dir};
  return job;
}

int mergeRegressShards(const std::string& dir) {
  const auto start = std::chrono::steady_clock::now();
  const int count = shardCountIn(dir, "relief regress");
  requireShardsDone(dir, count);
  const OutputLock lock((fs::path(dir) / ".relief.lock").string(), dir);
  const std::vector<nlohmann::json> parts = readShardVerdicts(dir, count);
  const nlohmann::json& first = parts.front();
  const Suite suite = loadSuite(first.at("suite"));
  const std::vector<const RegressionCase*> selected = selectCases(suite, first.at("filter"));
  const std::vector<int> stale = shardsToRun(dir, count, selected, first.at("refs"));
  if (!stale.empty())
    throw InputError(dir + ": shards " + shardList(stale) + " of " + std::to_string(count) +
                     " were run with another build, scene or reference; run them again");
  const std::string command = "relief regress " + shellQuote(first.at("suite")) + " -o " +
                              shellQuote(dir) + " (" + std::to_string(count) + " shards, merged)";
  return reportMergedShards(parts, suite, selected, dir, command, start);
}

int runRegressJob(const RegressJobOptions& options) {
  if (options.jobs < 1) throw InputError("--jobs must be at least 1");
  if (options.threads < 0) throw InputError("--threads must be >= 0");
  if (!options.merge.empty()) return mergeRegressShards(options.merge);
  if (options.suite.empty()) throw InputError("a suite file is required (or --merge DIR)");
  if (options.slurm.enabled) return submitRegress(options);
  return runSuite(localRunOptions(options));
}

}  // namespace relief::regress
