// `relief study` as one call (cli/cmd_study.cpp only parses its options): the study rendered
// here (or one shard of it), a Slurm submission of the shards plus a merge job, or the merge of
// the shards' rows into the results one machine writes (study/runner.h: what DIR holds;
// shard/shards.h: how work splits across machines).
#pragma once
#include <string>

#include "shard/shards.h"
#include "study/runner.h"

namespace relief {

struct StudyJobOptions {
  std::string study;   // the study file
  std::string outDir;  // -o DIR
  bool quick = false, quiet = false, noCharts = false;
  int threads = 0;
  std::string shard;  // "I/N": only this shard's runs, into DIR/shards/
  std::string merge;  // DIR: combine its shards into results.csv, charts and index.html
  SlurmOptions slurm;
};

// Checks the options, then merges (options.merge), submits (options.slurm.enabled) or renders
// the study here; returns the exit status (130 when interrupted, 1 when the charts failed).
// Throws InputError for bad input.
int runStudyJob(const StudyJobOptions& options);

// The runs `--shard I/N` names (all of them without it) and its completion marker in outDir.
// Throws InputError for a malformed --shard.
StudyShard studyShardOf(const StudyJobOptions& options);

// The Slurm job of `options` for the study file `study` into the folder `dir` (both absolute):
// shard I runs `study --shard I/N --quiet` with the same threads and --quick, the merge runs
// `--merge DIR` with --no-charts and --quiet as given. Its indices are left empty.
SlurmJob studySlurmJob(const StudyJobOptions& options, const std::string& study,
                       const std::string& dir);

// `--merge DIR`: the shards' rows, in the plan's order, as the one results.csv a single
// machine writes; then results.json and, unless noCharts, the charts and index.html. Returns
// the exit status (1 when the charts failed). Throws InputError when DIR is not a study folder
// or a shard has not finished.
int mergeStudyFolder(const std::string& dir, bool quiet, bool noCharts);

}  // namespace relief
