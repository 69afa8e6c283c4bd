// Running a regression suite (regress/suite.h): every selected case rendered and judged against
// its stored reference (regress/statistics.h), then the reports (regress/report.h); or, with
// `update`, the references of the selected cases re-rendered (regress/reference.h).
//
// Exit status of a run: 0 when every case passes, 1 when any fails (a stale reference fails its
// case), 2 when a reference is missing, incomplete or unreadable (after the report that lists
// it). References are never updated implicitly.
#pragma once
#include <chrono>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "regress/report.h"
#include "regress/suite.h"
#include "render/renderer.h"

namespace relief::regress {

// This process's share of the selected cases: all of them, or one shard's (`--shard I/N`),
// whose verdicts go to DIR/shards/results-I-of-N.json for a merge to report.
struct RunShard {
  std::string name;                  // "I/N", for messages; empty: the whole selection
  std::string tag;                   // "I-of-N", in file names
  std::function<bool(size_t)> owns;  // index into the selected cases → run by this shard
  std::function<void()> markDone;    // called once its verdicts are on disk
  std::string build;                 // the relief build's identity, recorded with the verdicts
  bool active() const { return !name.empty(); }
};

struct RunOptions {
  std::string suitePath;   // as given: reports show it
  std::string outDir;      // report.html, junit.xml, results.json, images/, renders/
  std::string refsDir;     // the references folder
  bool refsGiven = false;  // --refs was given (recorded for a merge)
  std::string filter;      // comma-separated shell patterns; empty: every case
  bool update = false;     // re-render the references instead
  bool quiet = false;      // print only failures and the summary
  int jobs = 1;            // cases rendered at the same time
  int threads = 0;         // threads per render; 0 = all cores / jobs
  // The command a message names to accept a change: "<updateCommand> --update --filter CASE".
  std::string updateCommand;
  std::string command;  // the command line the report shows
  RunShard shard;
};

// The default references folder: references/ beside the suite file.
std::string defaultReferencesDir(const std::string& suitePath);

// The suite's cases that `filter` selects, in suite order; throws InputError, listing the
// cases, when it selects none.
std::vector<const RegressionCase*> selectCases(const Suite& suite, const std::string& filter);

// Runs work(i) for every i in [0, count), at most `jobs` at a time (on a TBB arena of that
// size; each call isolated, so a render's own parallel loops never pick up another case).
// After an exception or a stop request no further case starts; once the running ones end,
// the exception of the first failed case (in case order) is rethrown.
void forEachCase(size_t count, int jobs, const std::function<void(size_t)>& work);

// The suite at options.suitePath run as described above; returns the exit status. A shard
// writes its verdicts and marks itself done instead of reporting, and returns 0 whatever its
// verdicts (so a dependent merge job runs). Throws InputError for bad input found before
// anything renders (the suite, a scene, the options).
int runSuite(const RunOptions& options);

// One case rendered with `ro` and judged against its reference in options.refsDir; its images
// written into options.outDir.
CaseResult runCase(const RegressionCase& c, const RunOptions& options, const RenderOptions& ro);

// What a case's verdict depends on besides the code: its scene, files and settings (the case
// hash) and its stored reference's files. A shard whose verdicts were made with other ones is
// stale and is run again rather than merged.
std::string caseIdentity(const RegressionCase& c, const std::string& refsDir);

// A shard's verdicts file: whether it was made by `build` with the current identity of every
// case in `shardCases`.
bool shardVerdictsFresh(const nlohmann::json& verdicts, const std::string& build,
                        const std::vector<const RegressionCase*>& shardCases,
                        const std::string& refsDir);

// The shards' verdict files (parsed), as the reports one machine writes, into `dir`; returns
// the exit status a local run would. `command` is what the report shows as the run; its wall
// time is the shards' longest plus the merge's since `start`.
int reportMergedShards(const std::vector<nlohmann::json>& shards, const Suite& suite,
                       const std::vector<const RegressionCase*>& selected, const std::string& dir,
                       const std::string& command, std::chrono::steady_clock::time_point start);

}  // namespace relief::regress
