// Splitting work across machines. relief has no scheduler of its own: a study, a
// regression suite or a big render splits into N independent, deterministic shards
// (`--shard I/N`), any batch system runs them, and a merge step combines their results.
//
// Slurm is built in (`--slurm`): one job array whose task I runs `--shard I/N`, plus a merge
// job that depends on it (afterok), both written as batch scripts into DIR/slurm/. Running the
// same command again submits only the shards that have not finished.
#pragma once
#include <string>
#include <vector>

namespace relief {

struct Shard {
  int index = 0, count = 1;  // I of N, 0 <= I < N
  bool given = false;        // from --shard (even 0/1: its results still go to DIR/shards/)
  bool active() const { return given; }
  // Item i of a list belongs to this shard: a fixed round-robin over the list's order, so a
  // rerun or a resume with the same list hits the same shard.
  bool owns(size_t i) const { return int(i % size_t(count)) == index; }
  std::string tag() const;  // "I-of-N", for file names
};

// A word for /bin/sh: as is when it holds only safe characters, else in single quotes.
std::string shellQuote(const std::string& s);

// Parses "I/N"; throws InputError naming `flag` otherwise.
Shard parseShard(const std::string& text, const std::string& flag = "--shard");

// The shards whose completion marker DIR/shards/done-I-of-N is missing, in order.
std::vector<int> missingShards(const std::string& dir, int count);
// Throws, naming them, when shards of DIR have not finished (what a merge needs first).
void requireShardsDone(const std::string& dir, int count);
// "0, 2, 5": shard indices for messages.
std::string shardList(const std::vector<int>& indices);
// Writes the completion marker of `shard` (after its results are safely on disk), creating
// DIR/shards/ when needed.
void markShardDone(const std::string& dir, const Shard& shard);
// The N of the shard files in DIR/shards (results-*-of-N.*); throws when there are none
// or they disagree.
int shardCountIn(const std::string& dir, const std::string& what);
// Throws when DIR/shards holds shards of a split other than N (a stale earlier split).
void checkNoOtherSplit(const std::string& dir, int count);

struct SlurmOptions {
  bool enabled = false;
  bool wait = false;
  int shards = 4;
  std::string extra;  // --slurm-opts: passed to both sbatch calls, split at spaces
  bool quiet = false;
};

struct SlurmJob {
  std::string name;          // job name prefix: relief-study, relief-regress, relief-render
  std::string dir;           // absolute; must be on storage every node sees
  std::vector<int> indices;  // array task ids to submit
  int count = 1;             // N
  // Command lines (argv) for shard I ("{I}" replaced by the task id) and for the merge.
  std::vector<std::string> shardCommand, mergeCommand;
};

// Writes DIR/slurm/{shard,merge}.sh, submits them, prints the job ids; with options.wait,
// blocks until the merge job ends and returns its exit status (failed shards are listed,
// with how to resubmit them). Without wait, returns 0 once submitted. Refuses while jobs of
// the previous submission into DIR are still queued or running (two tasks of one shard
// would write the same files).
int submitToSlurm(const SlurmJob& job, const SlurmOptions& options);

// Fails early with a clear message when `dir` cannot be created or written.
void checkWritableFolder(const std::string& dir);

// The absolute path of the running relief executable (what batch jobs run).
std::string selfExecutable();

}  // namespace relief
