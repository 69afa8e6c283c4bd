// `relief regress SUITE.json -o DIR [--refs DIR] [--update] [--filter PATTERN] [--jobs N]`:
// nightly regression renders, judged statistically against stored references (regress/run.h:
// what a run writes and its exit status). `--shard I/N`, `--merge DIR` and `--slurm` split the
// cases across machines (regress/regress_job.h, shard/shards.h).
#include "cli/commands.h"
#include "regress/regress_job.h"

namespace relief::cli {

Command addRegress(CLI::App& app) {
  auto cmd = std::make_shared<regress::RegressJobOptions>();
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
    return regress::runRegressJob(*cmd);
  };
}

}  // namespace relief::cli
