#include "scene/surface.h"

#include <cmath>

namespace relief {

Mesh meshToWorld(const Mesh& m, const glm::mat4& toWorld) {
  Mesh w = m;
  const glm::mat3 linear(toWorld);
  const glm::mat3 normalMat = glm::transpose(glm::inverse(linear));
  for (auto& p : w.positions) p = glm::vec3(toWorld * glm::vec4(p, 1));
  for (auto& n : w.normals) n = glm::normalize(normalMat * n);
  // Mirroring transforms flip the handedness of the tangent frame.
  const float flip = glm::determinant(linear) < 0 ? -1.0f : 1.0f;
  for (auto& t : w.tangents) t = glm::vec4(linear * glm::vec3(t), t.w * flip);
  if (flip < 0) {
    // Keep the winding counter-clockwise so geometric normals still face outward.
    for (size_t i = 0; i + 2 < w.indices.size(); i += 3)
      std::swap(w.indices[i + 1], w.indices[i + 2]);
  }
  return w;
}

void meshSurfaceAt(const Mesh& m, const glm::mat4* toWorld, const glm::mat3& normalToWorld,
                   uint32_t prim, float b1, float b2, ShadingPoint* sp) {
  sp->tangent = glm::vec4(0);
  sp->dndu = sp->dndv = glm::vec3(0);
  const uint32_t i0 = m.indices[3 * prim], i1 = m.indices[3 * prim + 1],
                 i2 = m.indices[3 * prim + 2];
  const float b0 = 1 - b1 - b2;
  const bool instanced = toWorld != nullptr;
  auto toW = [&](const glm::vec3& v) {
    return instanced ? glm::vec3(*toWorld * glm::vec4(v, 0)) : v;
  };
  auto nToW = [&](const glm::vec3& v) { return instanced ? normalToWorld * v : v; };
  const glm::vec3 p0 = m.positions[i0], p1 = m.positions[i1], p2 = m.positions[i2];
  const glm::vec3 e1 = toW(p1 - p0), e2 = toW(p2 - p0);
  glm::vec3 ng = glm::cross(e1, e2);
  const float ngLen = glm::length(ng);
  ng = ngLen > 0 ? ng / ngLen : glm::vec3(0, 0, 1);

  // UVs: the mesh's, or barycentric ones (pbrt's default) when it has none.
  glm::vec2 uv0(0, 0), uv1(1, 0), uv2(1, 1);
  sp->hasUV = !m.uvs.empty();
  if (sp->hasUV) {
    uv0 = m.uvs[i0];
    uv1 = m.uvs[i1];
    uv2 = m.uvs[i2];
  }
  sp->uv = uv0 * b0 + uv1 * b1 + uv2 * b2;
  sp->uv1 = m.uvs1.empty() ? sp->uv : m.uvs1[i0] * b0 + m.uvs1[i1] * b1 + m.uvs1[i2] * b2;
  sp->color =
      m.colors.empty() ? glm::vec4(1) : m.colors[i0] * b0 + m.colors[i1] * b1 + m.colors[i2] * b2;

  // ∂P/∂u, ∂P/∂v: solve e1 = du1·Pu + dv1·Pv, e2 = du2·Pu + dv2·Pv (section III of the CS300
  // course slides "Bump Mapping & Normal Mapping").
  const glm::vec2 duv1 = uv1 - uv0, duv2 = uv2 - uv0;
  const float det = duv1.x * duv2.y - duv1.y * duv2.x;
  bool degenerateUV = !(std::abs(det) > 1e-12f);
  if (!degenerateUV) {
    const float inv = 1.0f / det;
    sp->dpdu = (e1 * duv2.y - e2 * duv1.y) * inv;
    sp->dpdv = (e2 * duv1.x - e1 * duv2.x) * inv;
    degenerateUV = !std::isfinite(sp->dpdu.x + sp->dpdu.y + sp->dpdu.z + sp->dpdv.x + sp->dpdv.y +
                                  sp->dpdv.z) ||
                   glm::length(glm::cross(sp->dpdu, sp->dpdv)) < 1e-20f;
  }
  if (degenerateUV) {
    // Zero-area UV triangle: any frame around ng (no NaN may leave this function).
    const Frame f = Frame::fromNormal(ng);
    sp->dpdu = f.s;
    sp->dpdv = f.t;
  }

  glm::vec3 ns = ng;
  if (!m.normals.empty()) {
    const glm::vec3 n0 = nToW(m.normals[i0]), n1 = nToW(m.normals[i1]), n2 = nToW(m.normals[i2]);
    const glm::vec3 nInterp = n0 * b0 + n1 * b1 + n2 * b2;
    const float len = glm::length(nInterp);
    if (len > 1e-12f && std::isfinite(len)) {
      ns = nInterp / len;
      // ∂N/∂u of the normalised normal, from the vertex normals (pbrt's dndu).
      if (!degenerateUV) {
        const float inv = 1.0f / det;
        const glm::vec3 dn1 = n1 - n0, dn2 = n2 - n0;
        const glm::vec3 dndu = (dn1 * duv2.y - dn2 * duv1.y) * inv / len;
        const glm::vec3 dndv = (dn2 * duv1.x - dn1 * duv2.x) * inv / len;
        sp->dndu = dndu - ns * glm::dot(ns, dndu);
        sp->dndv = dndv - ns * glm::dot(ns, dndv);
      }
    }
    // The shading normal decides which side is "outside"; bring ng to it.
    if (glm::dot(ng, ns) < 0) ng = -ng;
  }
  if (!m.tangents.empty()) {
    const glm::vec4 t = m.tangents[i0] * b0 + m.tangents[i1] * b1 + m.tangents[i2] * b2;
    const glm::vec3 tw = toW(glm::vec3(t));
    const float w = m.tangents[i0].w < 0 ? -1.0f : 1.0f;
    const float flip = instanced && glm::determinant(glm::mat3(*toWorld)) < 0 ? -1.0f : 1.0f;
    if (std::isfinite(tw.x + tw.y + tw.z)) sp->tangent = glm::vec4(tw, w * flip);
  }
  // A diced mesh: the height the vertices were displaced by, interpolated, and its gradient
  // in UV over the triangle (from h_i − h_0 = ∇h · (uv_i − uv_0)).
  if (!m.heights.empty() && sp->hasUV) {
    const float h0 = m.heights[i0], h1 = m.heights[i1], h2 = m.heights[i2];
    sp->geometryHeight = h0 * b0 + h1 * b1 + h2 * b2;
    sp->geometryHeightGradient = glm::vec2(0.0f);
    if (!(std::abs(det) > 1e-12f)) {
      sp->hasGeometryHeight = true;  // no UV area: a height but no slope
    } else {
      const float dh1 = h1 - h0, dh2 = h2 - h0, inv = 1.0f / det;
      const glm::vec2 g((dh1 * duv2.y - dh2 * duv1.y) * inv, (dh2 * duv1.x - dh1 * duv2.x) * inv);
      sp->hasGeometryHeight = std::isfinite(g.x + g.y + sp->geometryHeight);
      if (sp->hasGeometryHeight) sp->geometryHeightGradient = g;
    }
  }
  sp->ng = ng;
  sp->n = ns;
  sp->frame = Frame::fromNormalTangent(ns, sp->dpdu);
}

namespace {

// The UV step (du, dv) whose move along dpdu, dpdv best matches dp (least squares), for each
// of dpdx and dpdy; false when dpdu and dpdv are (nearly) parallel.
bool footprintInUv(const glm::vec3& dpdu, const glm::vec3& dpdv, const glm::vec3& dpdx,
                   const glm::vec3& dpdy, glm::vec2* duvdx, glm::vec2* duvdy) {
  const float a00 = glm::dot(dpdu, dpdu), a01 = glm::dot(dpdu, dpdv), a11 = glm::dot(dpdv, dpdv);
  const float det = a00 * a11 - a01 * a01;
  if (!(std::abs(det) > 1e-20f)) return false;
  const float inv = 1.0f / det;
  auto solve = [&](const glm::vec3& dp) {
    const float b0 = glm::dot(dpdu, dp), b1 = glm::dot(dpdv, dp);
    glm::vec2 d((a11 * b0 - a01 * b1) * inv, (a00 * b1 - a01 * b0) * inv);
    // Clamp absurd footprints (grazing hits) so texture filters stay bounded.
    for (int c = 0; c < 2; ++c) d[c] = std::isfinite(d[c]) ? glm::clamp(d[c], -1e8f, 1e8f) : 0;
    return d;
  };
  *duvdx = solve(dpdx);
  *duvdy = solve(dpdy);
  return true;
}

}  // namespace

void computeSurfaceDifferentials(const Ray& ray, float t, ShadingPoint* sp) {
  sp->hasDifferentials = false;
  sp->dpdx = sp->dpdy = glm::vec3(0);
  sp->dudx = sp->dudy = sp->dvdx = sp->dvdy = 0;
  sp->duv1dx = sp->duv1dy = glm::vec2(0);
  const glm::vec3 n = sp->ng;
  if (ray.hasDifferentials) {
    // Intersect the offset rays with the tangent plane at p.
    const float d = glm::dot(n, sp->p);
    const float denx = glm::dot(n, ray.rxD), deny = glm::dot(n, ray.ryD);
    if (std::abs(denx) < 1e-12f || std::abs(deny) < 1e-12f) return;
    const float tx = (d - glm::dot(n, ray.rxO)) / denx;
    const float ty = (d - glm::dot(n, ray.ryO)) / deny;
    if (!std::isfinite(tx) || !std::isfinite(ty)) return;
    sp->dpdx = ray.rxO + ray.rxD * tx - sp->p;
    sp->dpdy = ray.ryO + ray.ryD * ty - sp->p;
  } else if (ray.hasCone) {
    // Isotropic footprint of the cone's width at this distance, in the tangent plane.
    const float width = ray.coneWidth + ray.coneSpread * t;
    const Frame f = Frame::fromNormal(n);
    sp->dpdx = f.s * width;
    sp->dpdy = f.t * width;
  } else {
    return;
  }
  // Least-squares solve of dpdx = dpdu·dudx + dpdv·dvdx (and likewise for y).
  glm::vec2 duvdx, duvdy;
  if (!footprintInUv(sp->dpdu, sp->dpdv, sp->dpdx, sp->dpdy, &duvdx, &duvdy)) return;
  sp->dudx = duvdx.x;
  sp->dvdx = duvdx.y;
  sp->dudy = duvdy.x;
  sp->dvdy = duvdy.y;
  sp->duv1dx = duvdx;  // the second UV set's, until computeUv1Differentials knows better
  sp->duv1dy = duvdy;
  sp->hasDifferentials = true;
}

void computeUv1Differentials(const Mesh& m, const glm::mat4* toWorld, uint32_t prim,
                             ShadingPoint* sp) {
  if (m.uvs1.empty() || !sp->hasDifferentials) return;
  const uint32_t i0 = m.indices[3 * prim], i1 = m.indices[3 * prim + 1],
                 i2 = m.indices[3 * prim + 2];
  auto toW = [&](const glm::vec3& v) {
    return toWorld ? glm::vec3(*toWorld * glm::vec4(v, 0)) : v;
  };
  const glm::vec3 e1 = toW(m.positions[i1] - m.positions[i0]),
                  e2 = toW(m.positions[i2] - m.positions[i0]);
  const glm::vec2 d1 = m.uvs1[i1] - m.uvs1[i0], d2 = m.uvs1[i2] - m.uvs1[i0];
  const float det = d1.x * d2.y - d1.y * d2.x;
  glm::vec2 duvdx(0), duvdy(0);
  if (std::abs(det) > 1e-12f) {
    const float inv = 1.0f / det;
    const glm::vec3 dpdu1 = (e1 * d2.y - e2 * d1.y) * inv, dpdv1 = (e2 * d1.x - e1 * d2.x) * inv;
    if (!footprintInUv(dpdu1, dpdv1, sp->dpdx, sp->dpdy, &duvdx, &duvdy)) duvdx = duvdy = {};
  }
  sp->duv1dx = duvdx;
  sp->duv1dy = duvdy;
}

}  // namespace relief
