// The tangent frame [T B N] of a hit, as the `normalmap` plugin reads tangent-space normals
// with it and `relief bake` writes them with it. One definition, so a baked map renders back
// with the frame it was baked in (no seams from two slightly different TBNs).
//
//   * T: sp.tangent.xyz when the host supplies per-vertex tangents (sp.tangent.w ≠ 0), else
//     sp.dpdu (the triangle's own solution of P = s1 T + t1 B, Q = s2 T + t2 B).
//   * T is made orthogonal to N = sp.n and unit length (Gram-Schmidt); B = (N × T)·w with
//     w = sp.tangent.w, or, from dpdu, w = sign((N × dP/du)·(−dP/dv)): the glTF bitangent
//     points toward decreasing v, so a mirrored UV island gets w = −1.
//   * Degenerate T (zero, NaN, parallel to N): Frame::fromNormal(N), arbitrary but finite.
#pragma once
#include <relief/plugin.h>

#include <cmath>

namespace relief {

struct TangentBasis {
  vec3 t, b, n;
  // World direction → tangent-space coordinates (the frame is orthonormal).
  vec3 toTangent(const vec3& v) const { return {glm::dot(v, t), glm::dot(v, b), glm::dot(v, n)}; }
  vec3 toWorld(const vec3& v) const { return t * v.x + b * v.y + n * v.z; }
};

// `v` without its component along the unit `n`, normalised; false when that is degenerate.
inline bool orthonormalTo(const vec3& n, const vec3& v, vec3* out) {
  const float len2 = glm::dot(v, v);
  if (!(len2 > 0.0f) || !std::isfinite(len2)) return false;
  const vec3 unit = v / std::sqrt(len2);
  const vec3 projected = unit - n * glm::dot(n, unit);
  const float plen2 = glm::dot(projected, projected);
  // 1e-10: T within 1e-5 rad of N carries no usable direction.
  if (!(plen2 > 1e-10f) || !std::isfinite(plen2)) return false;
  *out = projected / std::sqrt(plen2);
  return true;
}

inline TangentBasis tangentBasis(const ShadingPoint& sp) {
  const vec3 n = sp.n;
  vec3 t;
  if (sp.tangent.w != 0.0f && std::isfinite(sp.tangent.w) &&
      orthonormalTo(n, vec3(sp.tangent), &t)) {
    const float w = sp.tangent.w < 0.0f ? -1.0f : 1.0f;
    return {t, glm::cross(n, t) * w, n};
  }
  if (orthonormalTo(n, sp.dpdu, &t)) {
    // NaN or 0 (dpdv degenerate) keeps the unmirrored w = +1.
    const float side = glm::dot(glm::cross(n, sp.dpdu), -sp.dpdv);
    const float w = side < 0.0f ? -1.0f : 1.0f;
    return {t, glm::cross(n, t) * w, n};
  }
  const Frame f = Frame::fromNormal(n);
  return {f.s, f.t, n};
}

}  // namespace relief
