#include "scene/mesh_alpha.h"

#include "scene/mesh.h"

namespace relief {

float coverageAt(const Mesh& mesh, uint32_t prim, float b1, float b2) {
  const MeshAlpha& alpha = mesh.alpha;
  if (!alpha.texture) return alpha.factor;
  const uint32_t i0 = mesh.indices[3 * prim], i1 = mesh.indices[3 * prim + 1],
                 i2 = mesh.indices[3 * prim + 2];
  glm::vec2 uv0(0, 0), uv1(1, 0), uv2(1, 1);
  if (!mesh.uvs.empty()) {
    uv0 = mesh.uvs[i0];
    uv1 = mesh.uvs[i1];
    uv2 = mesh.uvs[i2];
  }
  const glm::vec2 uv = uv0 * (1 - b1 - b2) + uv1 * b1 + uv2 * b2;
  // A zero footprint: the finest level, whatever the distance (a filter has no differentials).
  return alpha.factor * alpha.texture->eval(uv, glm::vec2(0), glm::vec2(0)).a;
}

bool keepsHit(const Mesh& mesh, uint32_t prim, float b1, float b2, float u) {
  switch (mesh.alpha.mode) {
    case MeshAlpha::Mode::Opaque:
      return true;
    case MeshAlpha::Mode::Mask:
      return !(coverageAt(mesh, prim, b1, b2) < mesh.alpha.cutoff);
    case MeshAlpha::Mode::Blend:
      return u < coverageAt(mesh, prim, b1, b2);
  }
  return true;
}

}  // namespace relief
