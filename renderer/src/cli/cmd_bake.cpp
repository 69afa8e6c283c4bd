// `relief bake --low LOW --high HIGH -o NORMAL.png`: a normal map of HIGH over LOW's UV
// layout, by casting rays from LOW; optionally height, ambient-occlusion and miss-mask maps
// from the same rays, and --stats JSON (bake/bake_job.h).
#include <cstdio>

#include "bake/bake_job.h"
#include "cli/commands.h"

namespace relief::cli {

namespace {

int runBake(const BakeJobOptions& options) {
  const BakeResult r = bakeToFiles(options);
  if (!options.bake.quiet)
    std::fprintf(stderr,
                 "relief: baked %s (%dx%d, %zu texels covered, %zu missed, %zu LOW / %zu HIGH "
                 "triangles, %.2f s bake + %.2f s BVH, %.1f M rays/s)\n",
                 options.output.c_str(), r.width, r.height, r.coveredTexels, r.missedTexels,
                 r.lowTriangles, r.highTriangles, r.seconds, r.bvhSeconds,
                 r.seconds > 0 ? double(r.rays) / r.seconds * 1e-6 : 0.0);
  return 0;
}

}  // namespace

Command addBake(CLI::App& app) {
  auto cmd = std::make_shared<BakeJobOptions>();
  CLI::App* sub = app.add_subcommand(
      "bake", "bake a normal map of a high-polygon model over a low-polygon model's UVs");
  sub->add_option("--low", cmd->low, "LOW: glTF or relief scene, with UVs")->required();
  sub->add_option("--high", cmd->high, "HIGH: glTF or relief scene");
  sub->add_flag("--high-displaced", cmd->highDisplaced,
                "HIGH = LOW's relief as true displacement (LOW must be a scene with a relief)");
  sub->add_option("--dicing-rate", cmd->dicingRate,
                  "--high-displaced: max edge length in pixels of LOW's camera (default 1)");
  sub->add_option("-o,--output", cmd->output, "normal map: .png (8/16-bit), .exr, .tif")
      ->required();
  sub->add_option("--size", cmd->size, "map width and height in texels (default 1024)");
  sub->add_option("--bits", cmd->bits, "8 or 16: PNG/TIFF bits per channel (default 8)")
      ->check(CLI::IsMember({8, 16}));
  sub->add_option("--space", cmd->space, "tangent (default; normalmap's TBN) or object")
      ->check(CLI::IsMember({"tangent", "object"}));
  sub->add_option("--cage-distance", cmd->bake.cageDistance,
                  "how far along ±N rays look for HIGH (default 5% of LOW's diagonal)");
  sub->add_option("--cage-hit", cmd->cageHit,
                  "nearest (hit closest to LOW, default) or outside (first hit from the cage)")
      ->check(CLI::IsMember({"nearest", "outside"}));
  sub->add_option("--samples", cmd->bake.samples, "rays per texel (default 1)");
  sub->add_option("--padding", cmd->bake.padding,
                  "texels of edge padding past the UV islands (default 16)");
  sub->add_option("--height-map", cmd->heightMap,
                  "also write the signed distance LOW→HIGH (.exr as is, .png normalised)");
  sub->add_option("--ao-map", cmd->aoMap, "also write ambient occlusion of HIGH");
  sub->add_option("--ao-samples", cmd->bake.aoSamples, "AO rays per hit (default 32)");
  sub->add_option("--ao-distance", cmd->bake.aoDistance,
                  "AO ray length (default 10% of HIGH's diagonal)");
  sub->add_option("--miss-mask", cmd->missMask,
                  "write where rays missed: 1 missed, 0.5 hit, 0 outside the UV islands");
  sub->add_option("--stats", cmd->statsPath, "write counts and timings as JSON");
  sub->add_option("--seed", cmd->seed, "sample pattern seed");
  sub->add_option("--threads", cmd->bake.threads, "worker threads (0 = all cores)");
  sub->add_flag("--quiet,-q", cmd->bake.quiet, "no progress bar or summary");
  return [cmd] { return runBake(*cmd); };
}

}  // namespace relief::cli
