#include "shard/shards.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>
#include <regex>
#include <set>
#include <sstream>
#include <thread>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/json_checks.h"

extern char** environ;

namespace fs = std::filesystem;

namespace relief {

namespace {

std::string readText(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void writeText(const fs::path& p, const std::string& text) {
  writeFileAtomically(p.string(), text);
}

struct Captured {
  int status = -1;  // exit status, -1 when it could not run
  std::string out, err;
};

// Runs argv (PATH lookup), capturing stdout and stderr through files (no pipe deadlocks).
Captured capture(const std::vector<std::string>& argv) {
  Captured c;
  char outName[] = "/tmp/relief-sbatch-out-XXXXXX", errName[] = "/tmp/relief-sbatch-err-XXXXXX";
  const int outFd = mkostemp(outName, O_CLOEXEC), errFd = mkostemp(errName, O_CLOEXEC);
  if (outFd < 0 || errFd < 0) {
    for (int fd : {outFd, errFd})
      if (fd >= 0) ::close(fd);
    if (outFd >= 0) ::unlink(outName);
    if (errFd >= 0) ::unlink(errName);
    throw std::runtime_error("cannot create temporary files in /tmp");
  }
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, outFd, 1);
  posix_spawn_file_actions_adddup2(&actions, errFd, 2);
  std::vector<char*> args;
  std::vector<std::string> copy = argv;
  for (auto& a : copy) args.push_back(a.data());
  args.push_back(nullptr);
  pid_t pid = 0;
  const int rc = posix_spawnp(&pid, copy[0].c_str(), &actions, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc == 0) {
    int status = 0;
    waitpid(pid, &status, 0);
    c.status = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  }
  ::close(outFd);
  ::close(errFd);
  c.out = readText(outName);
  c.err = readText(errName);
  ::unlink(outName);
  ::unlink(errName);
  return c;
}

// A command line for /bin/sh; "{I}" becomes the array task id and "{CPUS}" the cores Slurm
// gave the task (0, all cores, outside Slurm).
std::string shellLine(const std::vector<std::string>& argv) {
  std::string line;
  for (const auto& a : argv) {
    std::string word;
    size_t from = 0;
    for (size_t at; (at = a.find('{', from)) != std::string::npos;) {
      const bool task = a.compare(at, 3, "{I}") == 0, cpus = a.compare(at, 6, "{CPUS}") == 0;
      if (!task && !cpus) {
        word += shellQuote(a.substr(from, at + 1 - from));
        from = at + 1;
        continue;
      }
      if (at > from) word += shellQuote(a.substr(from, at - from));
      word += task ? "\"$SLURM_ARRAY_TASK_ID\"" : "\"${SLURM_CPUS_ON_NODE:-0}\"";
      from = at + (task ? 3 : 6);
    }
    if (from < a.size() || word.empty()) word += shellQuote(a.substr(from));
    line += (line.empty() ? "" : " ") + word;
  }
  return line;
}

// A batch script: runs `command`, then records its exit status in the file `exitFile` (a
// shell word) through a temporary name and a rename, so a reader never sees half a number.
std::string batchScript(const std::string& what, const std::string& command,
                        const std::string& exitFile) {
  return "#!/bin/sh\n# Written by relief: " + what + ".\n" + command +
         "\ncode=$?\nexit_file=" + exitFile +
         "\necho $code > \"$exit_file.tmp.$$\" && mv \"$exit_file.tmp.$$\" \"$exit_file\"\n"
         "exit $code\n";
}

std::vector<std::string> splitWords(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string w;
  while (ss >> w) out.push_back(w);
  return out;
}

std::string jobIdOf(const Captured& c, const std::string& what) {
  if (c.status == -1)
    throw InputError("--slurm: cannot run sbatch (is Slurm installed? see README: Slurm)");
  if (c.status != 0)
    throw InputError("--slurm: sbatch refused the " + what + ": " +
                     (c.err.empty() ? c.out : c.err));
  std::string id = c.out.substr(0, c.out.find_first_of(";\n"));
  if (id.empty() || id.find_first_not_of("0123456789") != std::string::npos)
    throw InputError("--slurm: unexpected sbatch output '" + c.out + "'");
  return id;
}

// "JobState=X" of a job, or "" when Slurm no longer knows it.
std::string jobState(const std::string& id) {
  const Captured c = capture({"scontrol", "show", "job", "-o", id});
  if (c.status != 0) return "";
  std::smatch m;
  static const std::regex state("JobState=([A-Z_]+)");
  return std::regex_search(c.out, m, state) ? m[1].str() : "";
}

bool terminal(const std::string& state) {
  static const std::set<std::string> done = {"COMPLETED", "FAILED",    "CANCELLED",
                                             "TIMEOUT",   "NODE_FAIL", "OUT_OF_MEMORY",
                                             "PREEMPTED", "BOOT_FAIL", "DEADLINE"};
  return done.count(state) > 0;
}

std::string joinInts(const std::vector<int>& v, const char* sep) {
  std::string s;
  for (int i : v) s += (s.empty() ? "" : sep) + std::to_string(i);
  return s;
}

}  // namespace

std::string shellQuote(const std::string& s) {
  if (!s.empty() && s.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"
                                        "0123456789-_./=:,") == std::string::npos)
    return s;
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

std::string Shard::tag() const {
  return std::to_string(index) + "-of-" + std::to_string(count);
}

Shard parseShard(const std::string& text, const std::string& flag) {
  int64_t i = -1, n = 0;
  if (!parseIntegerPair(text, "/", &i, &n) || n < 1 || n > INT32_MAX || i >= n)
    throw InputError(flag + ": expected I/N with 0 <= I < N (e.g. 0/4), got '" + text + "'");
  return Shard{int(i), int(n), true};
}

std::vector<int> missingShards(const std::string& dir, int count) {
  std::vector<int> missing;
  std::error_code ec;
  for (int i = 0; i < count; ++i)
    if (!fs::exists(fs::path(dir) / "shards" / ("done-" + Shard{i, count}.tag()), ec))
      missing.push_back(i);
  return missing;
}

std::string shardList(const std::vector<int>& indices) {
  return joinInts(indices, ", ");
}

void requireShardsDone(const std::string& dir, int count) {
  const std::vector<int> missing = missingShards(dir, count);
  if (!missing.empty())
    throw InputError(dir + ": shards not finished: " + shardList(missing) + " of " +
                     std::to_string(count) + " (run them with --shard I/" + std::to_string(count) +
                     ", or the same --slurm command again)");
}

void markShardDone(const std::string& dir, const Shard& shard) {
  std::error_code ec;
  fs::create_directories(fs::path(dir) / "shards", ec);
  writeText(fs::path(dir) / "shards" / ("done-" + shard.tag()), "done\n");
}

int shardCountIn(const std::string& dir, const std::string& what) {
  std::set<int> counts;
  std::error_code ec;
  static const std::regex name(R"((results|done)-(\d+)-of-(\d+)(\..*)?)");
  for (const auto& e : fs::directory_iterator(fs::path(dir) / "shards", ec)) {
    std::smatch m;
    const std::string file = e.path().filename().string();
    if (std::regex_match(file, m, name)) counts.insert(std::stoi(m[3].str()));
  }
  if (counts.empty())
    throw InputError(dir + ": no shards to merge (run " + what + " with --shard I/N first)");
  if (counts.size() > 1)
    throw InputError(
        dir + "/shards: holds shards of different splits (N = " + std::to_string(*counts.begin()) +
        " and " + std::to_string(*counts.rbegin()) + "); remove the stale ones");
  return *counts.begin();
}

void checkNoOtherSplit(const std::string& dir, int count) {
  std::error_code ec;
  if (!fs::is_directory(fs::path(dir) / "shards", ec) || fs::is_empty(fs::path(dir) / "shards", ec))
    return;
  const int found = shardCountIn(dir, "");
  if (found != count)
    throw InputError(dir + "/shards: holds shards of a split into " + std::to_string(found) +
                     ", not " + std::to_string(count) + " (use --shards " + std::to_string(found) +
                     ", or remove " + dir + "/shards)");
}

void checkWritableFolder(const std::string& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  const fs::path probe = fs::path(dir) / (".relief-write-test-" + std::to_string(getpid()));
  std::ofstream out(probe);
  out << "x";
  const bool ok = bool(out);
  out.close();
  fs::remove(probe, ec);
  if (!ok || !fs::is_directory(dir))
    throw InputError(dir +
                     ": cannot create or write the output folder (with --slurm it must be on "
                     "storage every node can write)");
}

std::string selfExecutable() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  return ec ? std::string("relief") : exe.string();
}

namespace {

// Refuses while a job of the previous submission into DIR is still queued or running: a
// second task of one shard would write the same files.
void refuseWhilePreviousJobsLive(const SlurmJob& job, const fs::path& jobsFile) {
  std::error_code ec;
  if (!fs::exists(jobsFile, ec)) return;
  std::stringstream ids(readText(jobsFile));
  for (std::string id; ids >> id;) {
    // Only live states: some Slurm versions list a finished job asked for by id.
    const Captured q = capture({"squeue", "-h", "-j", id, "-o", "%i %T", "--states",
                                "PENDING,CONFIGURING,RUNNING,COMPLETING,SUSPENDED,REQUEUED"});
    if (q.status == 0 && q.out.find_first_not_of(" \n") != std::string::npos)
      throw InputError(job.dir + ": job " + id +
                       " of the previous submission is still queued or running; wait for it "
                       "(or scancel " +
                       id + ") before submitting again");
  }
}

// Each script records its exit status next to its log, so waiting and resubmitting need
// nothing from Slurm's accounting. Old exit files of what is resubmitted are removed.
void writeBatchScripts(const SlurmJob& job, const fs::path& slurmDir) {
  const std::string shardScript =
      batchScript("array task $SLURM_ARRAY_TASK_ID runs one shard", shellLine(job.shardCommand),
                  shellQuote((slurmDir / "shard-").string()) + "\"$SLURM_ARRAY_TASK_ID\".exit");
  const std::string mergeScript = batchScript("merges the shards", shellLine(job.mergeCommand),
                                              shellQuote((slurmDir / "merge.exit").string()));
  writeText(slurmDir / "shard.sh", shardScript);
  writeText(slurmDir / "merge.sh", mergeScript);
  std::error_code ec;
  fs::remove(slurmDir / "merge.exit", ec);
  for (int i : job.indices) fs::remove(slurmDir / ("shard-" + std::to_string(i) + ".exit"), ec);
}

struct Submitted {
  std::string arrayId, mergeId;
};

// The job array of the shards, then the merge job that runs once all of them succeeded.
Submitted submitArrayAndMerge(const SlurmJob& job, const SlurmOptions& options,
                              const fs::path& slurmDir) {
  const std::vector<std::string> extra = splitWords(options.extra);
  std::vector<std::string> shards = {"sbatch",
                                     "--parsable",
                                     "--job-name",
                                     job.name + "-shards",
                                     "--array=" + joinInts(job.indices, ","),
                                     "--output",
                                     (slurmDir / "shard-%a.out").string()};
  shards.insert(shards.end(), extra.begin(), extra.end());
  shards.push_back((slurmDir / "shard.sh").string());
  Submitted ids;
  ids.arrayId = jobIdOf(capture(shards), "shard array");
  std::vector<std::string> merge = {"sbatch",
                                    "--parsable",
                                    "--job-name",
                                    job.name + "-merge",
                                    "--dependency=afterok:" + ids.arrayId,
                                    "--kill-on-invalid-dep=yes",
                                    "--output",
                                    (slurmDir / "merge.out").string()};
  merge.insert(merge.end(), extra.begin(), extra.end());
  merge.push_back((slurmDir / "merge.sh").string());
  ids.mergeId = jobIdOf(capture(merge), "merge job");
  return ids;
}

// The shards that failed or did not run: no exit file, or a non-zero status in it.
std::vector<int> failedShards(const SlurmJob& job, const fs::path& slurmDir) {
  std::vector<int> failed;
  std::error_code ec;
  for (int i : job.indices) {
    const fs::path f = slurmDir / ("shard-" + std::to_string(i) + ".exit");
    if (!fs::exists(f, ec) || std::atoi(readText(f).c_str()) != 0) failed.push_back(i);
  }
  return failed;
}

// Polls until the merge's exit file appears, or Slurm says the merge ended without running
// (a shard failed): then it names the failed shards and returns nothing.
std::optional<int> waitForMerge(const SlurmJob& job, const SlurmOptions& options,
                                const fs::path& slurmDir, const std::string& mergeId) {
  const auto start = std::chrono::steady_clock::now();
  std::error_code ec;
  std::string state;
  int unknown = 0;  // polls in a row where scontrol did not answer
  bool completedWithoutFile = false;
  for (int tick = 0;; ++tick) {
    if (fs::exists(slurmDir / "merge.exit", ec)) break;
    state = jobState(mergeId);
    unknown = state.empty() ? unknown + 1 : 0;
    // A restarting controller may not answer for a while; a job unknown for a minute ended
    // long enough ago for Slurm to forget it.
    if (terminal(state) || unknown >= 240) {
      // A merge that ran may take a moment to show its exit file on network storage; one
      // cancelled for a failed shard never writes it.
      const bool ran = state == "COMPLETED" || state == "FAILED" || state.empty();
      for (int i = 0; ran && i < 40 && !fs::exists(slurmDir / "merge.exit", ec); ++i)
        std::this_thread::sleep_for(std::chrono::milliseconds(250));
      if (fs::exists(slurmDir / "merge.exit", ec)) break;
      if (state == "COMPLETED") {
        completedWithoutFile = true;  // exit 0 by Slurm's word
        break;
      }
      const std::vector<int> failed = failedShards(job, slurmDir);
      std::fprintf(stderr,
                   "relief: error: the merge job %s ended as %s without merging; shards that "
                   "failed or did not run: %s (logs: %s/shard-<I>.out). Run the same command "
                   "again to resubmit only the unfinished shards.\n",
                   mergeId.c_str(), state.empty() ? "unknown" : state.c_str(),
                   failed.empty() ? "none" : joinInts(failed, ", ").c_str(), slurmDir.c_str());
      return std::nullopt;
    }
    if (!options.quiet && tick % 20 == 0 && tick > 0)
      std::fprintf(stderr, "relief: waiting for the merge job %s (%s, %.0f s)\n", mergeId.c_str(),
                   state.c_str(),
                   std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    std::this_thread::sleep_for(std::chrono::milliseconds(250));
  }
  return completedWithoutFile ? 0 : std::atoi(readText(slurmDir / "merge.exit").c_str());
}

}  // namespace

int submitToSlurm(const SlurmJob& job, const SlurmOptions& options) {
  const fs::path slurmDir = fs::path(job.dir) / "slurm";
  checkWritableFolder(slurmDir.string());
  if (job.indices.empty()) throw std::logic_error("submitToSlurm: no shard to submit");
  const fs::path jobsFile = slurmDir / "jobs";
  refuseWhilePreviousJobsLive(job, jobsFile);
  writeBatchScripts(job, slurmDir);
  const Submitted ids = submitArrayAndMerge(job, options, slurmDir);
  writeText(jobsFile, ids.arrayId + "\n" + ids.mergeId + "\n");
  std::printf("relief: submitted %zu of %d shards as job array %s (tasks %s), merge as job %s\n",
              job.indices.size(), job.count, ids.arrayId.c_str(),
              joinInts(job.indices, ",").c_str(), ids.mergeId.c_str());
  std::printf("relief: logs and batch scripts in %s\n", slurmDir.c_str());
  std::fflush(stdout);
  if (!options.wait) return 0;
  const std::optional<int> code = waitForMerge(job, options, slurmDir, ids.mergeId);
  if (!code) return 1;
  // The merge's own report (what it printed), so --wait reads like a local run.
  std::fputs(readText(slurmDir / "merge.out").c_str(), stdout);
  std::fflush(stdout);
  return *code;
}

}  // namespace relief
