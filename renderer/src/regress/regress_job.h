// `relief regress` as one call (cli/cmd_regress.cpp only parses its options): a run on this
// machine (or one shard of it), a Slurm submission of the shards plus a merge job, or the merge
// of the shards' verdicts into the reports one machine writes (regress/run.h: what a run writes
// and its exit status; shard/shards.h: how work splits across machines).
#pragma once
#include <string>
#include <vector>

#include "regress/run.h"
#include "regress/suite.h"
#include "shard/shards.h"

namespace relief::regress {

struct RegressJobOptions {
  std::string suite;    // the suite file, as given
  std::string outDir;   // -o DIR
  std::string refsDir;  // --refs; empty: references/ beside the suite
  std::string filter;   // --filter: comma-separated shell patterns
  bool update = false, quiet = false;
  int jobs = 1, threads = 0;
  std::string shard;  // "I/N": only this shard's cases; verdicts into DIR/shards/
  std::string merge;  // DIR: the shards' verdicts as one report
  SlurmOptions slurm;
};

// Checks the options, then merges (options.merge), submits (options.slurm.enabled) or runs the
// suite here; returns the exit status. Throws InputError for bad input.
int runRegressJob(const RegressJobOptions& options);

// The relief executable itself (version, size and modification time): verdicts of another
// build are stale too.
std::string buildIdentity();

// The run a local `relief regress` (or one `--shard I/N` of it) makes of `options`: the
// references folder, the commands its report and messages name, the shard it runs.
RunOptions localRunOptions(const RegressJobOptions& options);

// The shards of DIR (of `count`) whose verdicts are missing, unreadable, or stale for the
// `selected` cases (another build, scene or reference; shardVerdictsFresh), in order.
std::vector<int> shardsToRun(const std::string& dir, int count,
                             const std::vector<const RegressionCase*>& selected,
                             const std::string& refsDir);

// The Slurm job of `options` into the absolute folder `dir`: shard I runs `regress --shard
// I/N` with the same suite, references, filter, jobs and threads; the merge runs `--merge
// DIR`. Its indices are left empty.
SlurmJob regressSlurmJob(const RegressJobOptions& options, const std::string& dir);

// `--merge DIR`: every shard's verdicts, in suite order, as the report, junit.xml and
// results.json one machine writes; exit 1 when any case failed, 2 when a reference was
// missing or unreadable, as a local run. Throws InputError when a shard is missing or stale.
int mergeRegressShards(const std::string& dir);

}  // namespace relief::regress
