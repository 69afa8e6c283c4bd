// What a ray may pass through on a mesh: glTF's alphaMode (cut-outs and stochastic
// transparency) and doubleSided (back faces culled for camera rays). Host-side only: the
// accelerator's filter asks coverageAt at each candidate hit; materials never see it.
#pragma once
#include <relief/plugin.h>

#include <cstdint>
#include <nlohmann/json.hpp>

namespace relief {

struct Mesh;

struct MeshAlpha {
  // glTF 2.0 §3.9.4: OPAQUE ignores alpha; MASK drops the surface where alpha < cutoff;
  // BLEND lets a fraction 1 − alpha of the rays through (stochastic transparency).
  enum class Mode { Opaque, Mask, Blend };
  Mode mode = Mode::Opaque;
  float cutoff = 0.5f;  // MASK's alphaCutoff
  float factor = 1.0f;  // baseColorFactor's alpha
  // The baseColorTexture's texture spec as the glTF loader wrote it ({"texture": file,
  // "wrap": ...}); null when the material has none. The scene loader opens it as `texture`.
  nlohmann::json textureSpec;
  int texCoord = 0;                  // the texture's TEXCOORD_n set (only 0 is read)
  const Texture* texture = nullptr;  // its alpha channel multiplies `factor`; null: 1

  bool cutsOut() const { return mode != Mode::Opaque; }
};

// factor × the texture's alpha at triangle `prim`'s barycentrics (b1, b2): a level-0 point
// lookup at the interpolated TEXCOORD_0 (barycentric UVs when the mesh has none, as shading).
float coverageAt(const Mesh& mesh, uint32_t prim, float b1, float b2);

// Whether a hit on `mesh` is kept. `u` is a uniform number in [0, 1) fixed by the ray and the
// primitive (BLEND keeps the hit when u < alpha).
bool keepsHit(const Mesh& mesh, uint32_t prim, float b1, float b2, float u);

}  // namespace relief
