// `relief study STUDY.json -o DIR`: renders every run of a study (study/study_plan.h), scores
// each against the reference render of its scene variant, and charts speed against accuracy.
// What DIR holds: study/runner.h. `--shard I/N`, `--merge DIR` and `--slurm` split the runs
// across machines (study/study_job.h, shard/shards.h).
#include "cli/commands.h"
#include "study/study_job.h"

namespace relief::cli {

Command addStudy(CLI::App& app) {
  auto cmd = std::make_shared<StudyJobOptions>();
  CLI::App* sub = app.add_subcommand(
      "study", "sweep methods and scene parameters; chart speed against accuracy");
  sub->add_option("study", cmd->study, "study file (see scenes/studies/README.md)");
  sub->add_option("-o,--output", cmd->outDir, "output folder (resumes the runs it holds)");
  sub->add_option("--shard", cmd->shard,
                  "I/N: render only shard I of N (results in DIR/shards/; see --merge)");
  sub->add_option("--merge", cmd->merge,
                  "DIR: combine its shards into results.csv, charts and index.html");
  sub->add_flag("--slurm", cmd->slurm.enabled,
                "submit the shards as a Slurm job array plus a merge job");
  sub->add_option("--shards", cmd->slurm.shards, "--slurm: number of shards (default 4)");
  sub->add_option("--slurm-opts", cmd->slurm.extra,
                  "--slurm: extra sbatch options, e.g. \"--partition=gpu --time=2:00:00\"");
  sub->add_flag("--wait", cmd->slurm.wait, "--slurm: block until merged; exit with its status");
  sub->add_flag("--quick", cmd->quick, "the study's small variant (tests, a first look)");
  sub->add_option("--threads", cmd->threads, "worker threads (0 = all cores)");
  sub->add_flag("--no-charts", cmd->noCharts, "results only; no charts or index.html");
  sub->add_flag("--quiet,-q", cmd->quiet, "no progress");
  return [cmd] {
    cmd->slurm.quiet = cmd->quiet;
    return runStudyJob(*cmd);
  };
}

}  // namespace relief::cli
