// Per-vertex tangent generators for normal mapping, and a way to compare them. Normal maps
// are only correct with the tangent frame they were baked with; glTF assets are baked
// against MikkTSpace, the CS300 course slides "Bump Mapping & Normal Mapping" derive the
// simpler averaged frame. Having both lets the renderer show (and the tests measure) how far
// apart they are.
//
// Conventions (plugin.h): tangent.xyz follows ∂P/∂u; w = ±1 selects the bitangent
// cross(N, T)·w, which points toward decreasing v (the glTF/OpenGL normal-map "up").
#pragma once
#include "scene/mesh.h"

namespace relief {

// The CS300 slides' construction (section III): per triangle E, F, G with P = F - E, Q = G - E
// and UV deltas (s1, t1), (s2, t2), solve P = s1·T + t1·B, Q = s2·T + t2·B for T = ∂P/∂u
// and B = ∂P/∂v. Each vertex gets the plain average of T over the triangles that use it
// (not normalised, not orthogonalised: the length carries the texture's scale on the
// surface); w = sign(dot(cross(N, T), -B)) with B averaged the same way. Triangles with
// zero UV area are skipped. A vertex left without a usable T (all its triangles
// degenerate in UV, or no UVs at all) gets a unit vector perpendicular to N
// (Frame::fromNormal's s) and w = +1. Without vertex normals, N is the area-weighted face
// normal. Never produces NaN.
void computeTangentsAveraged(Mesh& mesh);

// MikkTSpace-compatible tangents (Mikkelsen 2008 and the reference mikktspace.c), with the
// v flip glTF applies: corners with identical position, normal and UV are welded; per
// vertex the faces around it are grouped by connectivity and UV orientation (mirrored
// islands never mix); a group's tangent is the corner-angle-weighted sum of its faces'
// unit ∂P/∂u, each projected into N's plane, then normalised; w = +1 for faces whose UV
// winding is preserved, -1 for mirrored ones. When one vertex index ends up in several
// groups (a mirror seam with shared vertices) the vertex is duplicated, so vertexCount()
// may grow; triangle order and count are unchanged. Corners that belong to no group
// (degenerate faces) borrow a welded neighbour's tangent, else the fallback above.
void computeTangentsMikk(Mesh& mesh);

struct TangentDifference {
  float meanDeg = 0;             // mean angle between the tangents (degrees)
  float maxDeg = 0;              // largest angle
  float handednessMismatch = 0;  // fraction of samples whose w signs differ
};

// Compares a and b over triangle corners (so meshes whose vertices were split by
// computeTangentsMikk still line up): both tangents are projected into the plane of a's
// normal before measuring the angle; corners where either projection vanishes are left
// out of the angles. Throws std::invalid_argument when the meshes' triangle counts differ
// or either has no tangents.
TangentDifference compareTangents(const Mesh& a, const Mesh& b);

}  // namespace relief
