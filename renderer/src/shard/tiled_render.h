// A big render split across a Slurm cluster (`relief render --slurm --tiles N`): a job array
// rendering N bands of rows as parts into OUT.parts/, and a merge job writing OUT from them.
#pragma once
#include <string>
#include <vector>

#include "render/render_job.h"
#include "shard/shards.h"

namespace relief {

struct TiledRenderOptions {
  int tiles = 4;  // bands of rows, one array task each
  SlurmOptions slurm;
};

// The job as Slurm runs it: `render` with the scene's arguments, shard I rendering band I into
// PARTS/part-I.exr, and the merge of all N parts into `output` (absolute paths throughout).
SlurmJob tiledRenderJob(const RenderJobOptions& render, int tiles);

// Checks the request (bad input fails here, not on a node), then submits the bands that have
// not finished (submitToSlurm). When every band is rendered already (an earlier submission
// whose merge failed), runs the merge here instead, in place of this process.
int submitTiledRender(const RenderJobOptions& render, const TiledRenderOptions& options);

}  // namespace relief
