// Running a study (study/study_plan.h): every run rendered, scored against the reference render
// of its scene variant, and written as a row of the results file (study/results_file.h).
//
// The output folder DIR:
//   results.csv   one row per run, appended and flushed as each run ends, so an interrupted
//                 study resumes where it stopped and a killed one leaves a valid file;
//                 results.json is written from it at the end. .relief.lock keeps a second run
//                 out.
//   renders/      each run's EXR and PNG; references/ the references (reused on resume).
//   viewers/      each scene variant's runs beside their reference in compare.html's viewer
//                 (study/viewers.h), which index.html's thumbnails open.
//   study.json    what the results were computed with: a restart with other settings is
//                 refused instead of mixing incomparable rows.
//   shards/       a shard's rows (results-I-of-N.csv) and lock, kept apart until merged.
#pragma once
#include <functional>
#include <string>
#include <vector>

#include "study/study_plan.h"

namespace relief {

// The runs this process renders: the whole study, or one shard's share (`--shard I/N`).
struct StudyShard {
  std::string name;                  // "I/N", for messages; empty: the whole study
  std::string tag;                   // "I-of-N", in file names
  std::function<bool(size_t)> owns;  // index into StudyPlan::runs → rendered by this shard
  std::function<void()> markDone;    // called, under the shard's lock, once its rows are on disk
  bool active() const { return !name.empty(); }
};

struct StudyOptions {
  std::string outDir;
  int threads = 0;     // per render; 0 = all cores
  bool quiet = false;  // no progress lines on stderr
  bool charts = true;  // run the chart script once a whole study is done (study/charts.h)
  StudyShard shard;
};

struct StudyOutcome {
  bool interrupted = false;  // a stop request ended it; the runs done so far are kept
  size_t rows = 0;           // in the results file (the shard's, or the study's)
  int chartStatus = 0;       // the chart script's exit status; 0 when it did not run
};

// Creates DIR, takes its lock, checks (or writes) study.json, then renders every run not yet
// in the results file, in plan order, each scene variant's reference first; writes
// results.json and runs the charts unless sharded (a shard marks itself done instead), all
// under the folder's lock. Progress and the closing lines go to stderr. Throws InputError for
// a folder holding another study, an unwritable folder or a bad scene.
StudyOutcome runStudy(const StudyPlan& plan, const StudyOptions& options);

// DIR/study.json records the plan's settings; a folder holding another study's (or other
// settings') rows is refused with InputError.
void checkOrWriteFingerprint(const StudyPlan& plan, const std::string& dir);

// The shards' rows (their results files), in the plan's order, as the one DIR/results.csv a
// single machine writes, then results.json. Throws InputError naming a run no shard holds.
// Returns the number of rows.
size_t mergeStudyShards(const StudyPlan& plan, const std::string& dir,
                        const std::vector<std::string>& shardResultFiles);

}  // namespace relief
