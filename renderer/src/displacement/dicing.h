// True displacement: P' = P + h(u,v)·N on a mesh refined only as finely as the pixels need.
//
// Refinement is our own rather than Embree's subdivision geometry: the diced triangles are
// ordinary Embree triangles (the fast path, robust traversal, exact triangle counts and memory
// in --stats), the split rule is one we can test for watertightness, and the same vertices
// feed the shading normals. Measured on scenes/flagship.json at 480x320, dicing rate 1
// (`relief bench scenes/flagship.json --json`, 2 cores), before the rule below measured edges
// after displacement: 3,970 → 1,294,854 triangles, dicing 2.3 s, BVH build 0.31 s, 148 MB of
// meshes + BVH, and the render itself 2.1x the time of no relief — against 4.7x for bump and
// 2.7x for normal mapping (their filtered texture lookups) in the same run. With it
// (`relief render scenes/flagship.json --relief displacement --spp 1 --stats`): 2,292,988
// triangles, 69 MB of meshes + 196 MB of Embree, 54 MB of dicing tables at their peak, the
// p99 edge 0.98 px (2,929 of 2.6 M on-screen edges — 2,685 on the ball, 244 on the 8x8
// floor's two triangles — stop at the depth cap of 12, up to 3.6 px). Embree's subdivision path was
// not measured against it.
//
// Rule: an edge is split at its midpoint while
//   - its projection in the render camera *after displacement* is longer than `rate` pixels
//     (so the rate bounds the edges as rendered, steep walls included), or
//   - its projection before displacement is longer than `rate` and its UV length is above the
//     height field's feature size (a texel, or a fraction of a wavelength): a flat-looking
//     edge may still hide relief between its endpoints,
// up to `maxDepth` halvings. Edges off screen or behind the camera are judged by their
// distance instead and diced `offscreenFactor` times coarser (enough for shadows and
// reflections). Triangles split into 2, 3 or 4 by how many of their edges split, and recurse.
//
// No cracks: the decision is made once per *welded* edge (vertices that share a position, as
// the copies of a UV seam do, are one vertex to it) from inputs both copies share: the
// welded endpoints' positions and displaced positions, the longest UV length of the copies,
// and the edge's own depth. Both copies of a seam edge therefore always split together, their
// midpoints are one position (bit-identical), and every copy of a point is displaced by the
// same height along the same direction (the normalised sum of the copies' normals).
#pragma once
#include <relief/plugin.h>

#include <string>
#include <vector>

#include "core/film_projection.h"
#include "scene/mesh.h"

namespace relief {

class ParallaxPredictor;

struct DicingOptions {
  float rate = 1.0f;                // max projected edge length, pixels
  int maxDepth = 12;                // halvings per original edge
  size_t maxTriangles = 16u << 20;  // over the whole scene; the rate is coarsened to fit
  float offscreenFactor = 8.0f;
  // --relief auto (parallax_predictor.h): an edge between `rate` and `coarseRate` pixels long
  // is split only where the predicted parallax of the height range along it exceeds
  // `autoThreshold` pixels, so geometry is fine where relief shows and coarse elsewhere (the
  // rule is per welded edge, from what every copy shares, so no cracks at the transitions).
  // Null: `rate` everywhere.
  const ParallaxPredictor* autoPredictor = nullptr;
  float autoThreshold = 0.5f;
  float coarseRate = 4.0f;
};

// What dicing one mesh achieved.
struct DicedMeshReport {
  // Projected length in pixels, after displacement, of every edge of the result with both
  // ends in front of the camera and at least one inside the frame (welded: one per edge).
  std::vector<float> onScreenEdgePixels;
  // Of those, the ones still longer than the rate because they reached maxDepth.
  size_t atMaxDepth = 0;
  // Bytes of the dicer's own tables at their peak (midpoints, edge decisions, work list,
  // per-vertex displacement, normals), counted by their allocator; the output mesh is not
  // included (it is the diced mesh, counted as geometry).
  size_t peakBytes = 0;
  // The base surface's area, and the part of it diced finely (auto: every triangle of the
  // result that no coarse edge bounds; else all of it), before displacement.
  double area = 0, fineArea = 0;
};

struct DicingStats {
  double seconds = 0;
  size_t trianglesBefore = 0, trianglesAfter = 0;
  float rateRequested = 0;  // the scene's dicing rate (hybrid: its coarse rate)
  float rateUsed = 0;       // may exceed the requested rate when maxTriangles forced it
  int maxDepth = 0;
  size_t maxTriangles = 0;
  // Achieved edge lengths in pixels over the on-screen edges of every displaced mesh
  // (DicedMeshReport), nearest-rank percentiles; 0 when nothing was diced.
  size_t edgesOnScreen = 0;
  float edgePxMedian = 0, edgePxP99 = 0, edgePxMax = 0;
  size_t edgesOverRate = 0;    // on-screen edges longer than the requested rate
  size_t edgesAtMaxDepth = 0;  // of those, stopped by maxDepth (the rest: the budget)
  size_t peakBytes = 0;        // the largest DicedMeshReport::peakBytes
  float fineAreaFraction = 0;  // over every diced mesh: fineArea / area (auto's share)
};

// `worldMesh` must be in world space; without normals, the displacement follows its
// area-weighted, welded vertex normals and the result has no normals either (shaded flat,
// like the base mesh). The result is the refined, displaced mesh with per-vertex normals of
// the displaced surface (the base's own normals turned by what displacement did to the
// facets). `triangleBudget` bounds the output: over it, returns false and leaves `out`
// unspecified. `report` (optional) receives the achieved edge lengths and memory.
bool diceAndDisplace(const Mesh& worldMesh, const HeightField& height, const FilmProjection& camera,
                     const DicingOptions& options, size_t triangleBudget, Mesh* out,
                     DicedMeshReport* report = nullptr);

// Fills stats->edgesOnScreen, edgesOverRate (against rateRequested) and the percentiles from
// the achieved lengths of every diced mesh.
void summariseEdgePixels(std::vector<float> pixels, DicingStats* stats);

// The warning for a dicing that did not reach its requested rate (which cap stopped it, and
// the setting that moves it), or "" when every on-screen edge is within the rate.
std::string dicingShortfall(const DicingStats& stats, const std::string& method);

}  // namespace relief
