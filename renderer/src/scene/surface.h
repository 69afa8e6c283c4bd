// The surface of a triangle mesh at a point, as every part of relief shades it: the renderer's
// shading points (geometry/scene_geometry.h) and the normal-map bake against a mesh
// (scene/mesh_normal_map.h) call these, so the bake sees exactly the surface the render does.
#pragma once
#include <relief/plugin.h>

#include <glm/glm.hpp>

#include "core/ray.h"
#include "scene/mesh.h"

namespace relief {

// The mesh moved by `toWorld`: positions, normals (by the inverse transpose, renormalised),
// tangents (their handedness flipped by a mirroring transform, whose winding is then swapped
// so geometric normals still face outward).
Mesh meshToWorld(const Mesh& m, const glm::mat4& toWorld);

// Fills sp's uv, hasUV, uv1 (uv without TEXCOORD_1), color (1 without COLOR_0), dpdu, dpdv, dndu,
// dndv, ng, n, tangent, frame and, on a diced mesh, geometryHeight and its gradient, at
// barycentrics (b1, b2) of triangle `prim`. `toWorld` null: the mesh is in world space; otherwise
// its vectors go through toWorld (normals through normalToWorld). Leaves p, wo, frontFace and the
// differentials to the caller.
void meshSurfaceAt(const Mesh& m, const glm::mat4* toWorld, const glm::mat3& normalToWorld,
                   uint32_t prim, float b1, float b2, ShadingPoint* sp);

// Maps the ray's differentials (or cone) onto the surface at sp.p with normal sp.ng and the
// partials sp.dpdu/dpdv: fills dpdx, dpdy, du/dx ... (pbrt-v3 §10.1.1).
// duv1dx/duv1dy are set to the first set's footprint.
void computeSurfaceDifferentials(const Ray& ray, float t, ShadingPoint* sp);

// The footprint in the mesh's second UV set (after computeSurfaceDifferentials): uv1's partials
// on triangle `prim` (through toWorld when not null), then the same least-squares solve. Leaves
// sp alone when the mesh has no TEXCOORD_1 or sp no differentials.
void computeUv1Differentials(const Mesh& m, const glm::mat4* toWorld, uint32_t prim,
                             ShadingPoint* sp);

}  // namespace relief
