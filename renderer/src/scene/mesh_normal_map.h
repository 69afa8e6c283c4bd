// `--relief normal`'s default map: a tangent-space normal map baked against the mesh it is
// drawn on, so that the `normalmap` plugin reading it gives back `bump`'s normal there.
//
// Why not the image-space formula of the CS300 course slides "Bump Mapping & Normal Mapping"
// (normalmap_from_height.h, kept as the relief option "normal_map": "image-space")? It turns
// height differences into slopes with ONE world length per unit of UV, so wherever |∂P/∂u| or
// |∂P/∂v| differs from that length the map's slopes are off by the ratio: on a UV sphere u spans
// 2πR·sinθ and v spans πR against sqrt(4πR²) = 3.54R for the whole sphere, so slopes along u
// are 1.77·sinθ times too strong (1.77x at the equator, fading toward the poles) and along v 0.89x;
// on a 2×1 plane 1.41x along u and 0.71x along v (tests/scene/mesh_normal_map_test.cpp measures
// both).
//
// The bake, per texel of the map (its centre's uv):
//   1. where that uv is on the mesh: the mesh's triangles rasterised in UV (binned);
//   2. the renderer's own ShadingPoint there (SceneGeometry::shadingPoint, the mesh in world
//      space: P, N, ∂P/∂u, ∂P/∂v, ∂N/∂u, ∂N/∂v, the per-vertex tangent);
//   3. bump's normal of P + h·N there (heightshading::bumpNormal with bump's defaults: central
//      differences, N's variation included, lookups filtered over one texel of the map);
//   4. that normal in the frame [T B N] of relief/tangent_frame.h, the one `normalmap` reads
//      with, stored as 0.5·(n + 1) in a 16-bit PNG.
// Texels that several triangles cover (UV islands sharing texels, e.g. mirrored halves, whose
// tangent-space values are the same) get the normalised mean of their values; texels no
// triangle covers are filled from their neighbours `padding` texels past the islands' edges
// (bake/baker.h's dilate), so MIP levels do not pull the flat background across seams.
// Where they still differ: triangles with no UV area (bump shades them unbumped; normalmap
// reads whatever texels their collapsed UVs land on, in a fallback frame), and within a texel of
// edges across which bump's own normal jumps (∂P/∂u changes from one triangle to the next: the
// UV sphere's quads next to the poles), which a bilinear lookup blends.
//
// Layouts (which UVs the map covers and how it is looked up):
//   * Tile: the mesh is affine in UV (one ∂P/∂u, ∂P/∂v, N and tangent everywhere: a plane)
//     and the height tiles the unit square, so the map depends on uv only through h: one tile
//     over [0,1]², wrapped periodically, serves any UV range (the flagship floor's uv_scale 4
//     repeats it 16 times). No rasterisation: every texel is on the surface.
//   * Unit: the UVs lie in [0,1]²: the map covers the unit square, wrapped periodically (a UV
//     sphere's seam stays closed).
//   * Box: otherwise, the UVs' bounding box rounded out to whole units, looked up through the
//     texture's uv_scale and uv_offset and clamped at its edges. Texels per unit of UV are
//     halved until the map fits 16 Mtexels (with a warning).
#pragma once
#include <relief/plugin.h>

#include <glm/glm.hpp>
#include <string>
#include <vector>

#include "scene/mesh.h"

namespace relief {

struct MeshNormalMapLayout {
  enum class Kind { Tile, Unit, Box } kind = Kind::Unit;
  int width = 0, height = 0;
  vec2 origin{0.0f}, extent{1.0f};  // the UV rectangle the map covers

  bool periodic() const { return kind != Kind::Box; }
  // The texture lookup's uv · uvScale + uvOffset puts the rectangle on [0,1]².
  vec2 uvScale() const { return vec2(1.0f) / extent; }
  vec2 uvOffset() const { return -origin / extent; }
};

// The layout for `mesh` (object space; affinity does not depend on the transform) and
// `height`, at `density` texels per unit of UV.
MeshNormalMapLayout meshNormalMapLayout(const Mesh& mesh, const HeightField& height, int density);

struct MeshNormalMap {
  MeshNormalMapLayout layout;
  // Unit tangent-space normals (x along T, y along B, z along N), row-major, row 0 at the
  // top of the image (t = 0), as textures are read.
  std::vector<vec3> normals;
  size_t coveredTexels = 0;     // on the surface (every texel for a Tile layout)
  size_t degenerateTexels = 0;  // on triangles without usable UVs: flat, as bump shades them
};

// Bakes the map of `mesh` placed by `toWorld` (see above). Throws InputError when the mesh has
// no UVs or `layout` is empty.
MeshNormalMap bakeMeshNormalMap(const Mesh& mesh, const glm::mat4& toWorld,
                                const HeightField& height, const MeshNormalMapLayout& layout,
                                int padding = 16);

// bakeMeshNormalMap at meshNormalMapLayout(mesh, height, density), cached as a 16-bit PNG in
// relief/normalmaps/ under a hash of everything the map depends on: the height's cache key,
// `extraKey` (relief options the height does not carry, e.g. its midlevel), the mesh in world
// space (positions, normals, UVs, tangents, indices), the layout, the padding and the format
// version. Written to a temporary file and renamed. Returns the file and its layout.
struct CachedMeshNormalMap {
  std::string path;
  MeshNormalMapLayout layout;
};
CachedMeshNormalMap cachedMeshNormalMapFor(const Mesh& mesh, const glm::mat4& toWorld,
                                           const HeightField& height, int density,
                                           const std::string& extraKey = "");

}  // namespace relief
