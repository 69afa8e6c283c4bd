// Shading from a height field, header-only: the bump mapping of the relief wrappers that
// perturb normals from heights (`bump`, `parallax`, `pom`), and of the renderer's normal-map
// bake (renderer/src/relief/mesh_normal_map.cpp), so a baked map shades as `bump` does.
//  * bumpNormal(): the normal of the displaced surface at the hit (Blinn 1978, "Simulation of
//    Wrinkled Surfaces", in pbrt-v4's BumpMap form). For
//        P'(u, v) = P(u, v) + h(u, v) N̂(u, v)
//    the partial derivatives are
//        P'_u = P_u + h_u N̂ + h N̂_u,    P'_v = P_v + h_v N̂ + h N̂_v,    N' = normalize(P'_u × P'_v).
//    P_u, P_v are sp.dpdu, sp.dpdv without their components along sp.n, so a constant height
//    gives back sp.n on smooth-normal meshes (where dpdu × dpdv ∝ ng ≠ n); their lengths are
//    kept: a height in scene units tilts the normal by h_u / |P_u|. N̂_u is sp.dndu without
//    its normal component (the derivative of the *normalised* normal where the interpolated
//    one has unit length, exactly so at the vertices); "normal_variation": false drops the
//    h N̂_u, h N̂_v terms. N' goes on the side of sp.n through the sign of (P_u × P_v)·n, not
//    a dot product with sp.n, so mirrored UV islands and strong slopes both keep their side.
//    The frame's s follows P'_u, so anisotropic materials turn with the bumps. How this
//    relates to the course's formula, and what the derivative options cost and measure:
//    docs/bump-mapping.md.
//  * uvOffset(): a direction in the tangent plane as a step in (u, v), for the view-dependent
//    lookups of parallax and parallax occlusion mapping.
// When the geometry already carries part of the height (sp.hasGeometryHeight: the hybrid
// method's coarse displaced mesh), the normal is perturbed by what is left, h − h_geometry,
// over the displaced surface the hit is on.
#pragma once

#include <relief/plugin.h>

#include <cmath>
#include <string>

namespace relief::heightshading {

// How the height's slopes h_u, h_v are found (parameters of `bump`, `parallax`, `pom`;
// BumpSettings::fromParams reads them). Every lookup is filtered over the hit's footprint
// (sp.duvdx(), sp.duvdy()); a footprint that is not finite becomes a point lookup.
inline constexpr ParamDoc kSlopeParams[] = {
    {"derivatives", "string", "\"filtered\" (\"finite\" with \"step\" or \"difference\")",
     "\"filtered\": the derivative of the filtered height lookup itself, one lookup (fields that "
     "cannot differentiate their lookup use finite differences); \"finite\": finite differences in "
     "UV"},
    {"difference", "string", "\"central\"",
     "finite differences: \"central\" (h(u+Δu) − h(u−Δu)) / 2Δu, second order, or \"forward\" "
     "(h(u+Δu) − h(u)) / Δu"},
    {"step", "float", "the pixel footprint",
     "the finite-difference step Δu = Δv in UV (clamped to >= 1e-5); by default ½(|du/dx| + "
     "|du/dy|) from the ray differentials, or the field's feature size without them"},
    {"normal_variation", "bool", "true",
     "keep the terms h N̂_u, h N̂_v of the curved surface's normal (false: N̂_u = N̂_v = 0, as Blinn "
     "and the CS300 slides simplify)"},
    {"use_gradient", "bool", "false",
     "finite differences: use the height field's exact gradient where it has one (procedural "
     "fields)"},
};
inline constexpr ParamGroup kSlopeGroup =
    paramGroup("slopes of the height (relief/height_shading.h)", kSlopeParams);

struct BumpSettings {
  static constexpr float kMinStep = 1e-5f;  // below this, float round-off dominates
  bool central = true;                      // "difference": "central" | "forward"
  float fixedStep = 0.0f;                   // "step" in UV; 0: from the pixel footprint
  bool normalVariation = true;              // "normal_variation"
  bool useGradient = false;                 // "use_gradient": the field's exact gradient
  // "derivatives": "filtered"; fromParams makes it the default, a default-constructed
  // BumpSettings (the normal-map bake) keeps finite differences.
  bool filtered = false;

  static BumpSettings fromParams(const Params& params) {
    BumpSettings s;
    const std::string difference = params.getString("difference", "central");
    if (difference == "forward") {
      s.central = false;
    } else if (difference != "central") {
      params.fail("'difference' must be \"central\" or \"forward\", got \"" + difference + "\"");
    }
    if (params.has("step")) {
      s.fixedStep = params.getFloat("step", 0.0f);
      if (!(s.fixedStep > 0.0f)) params.fail("'step' must be a positive UV distance");
      if (s.fixedStep < kMinStep) {
        params.warn("'step' " + std::to_string(s.fixedStep) +
                    " is below the round-off limit; using " + std::to_string(kMinStep));
        s.fixedStep = kMinStep;
      }
    }
    // Filtered by default: one lookup instead of four or five, the same error against
    // displacement (the cost study); a "step" or "difference" asks for finite differences.
    const bool finiteAsked = params.has("step") || params.has("difference");
    const std::string derivatives =
        params.getString("derivatives", finiteAsked ? "finite" : "filtered");
    if (derivatives == "filtered") {
      s.filtered = true;
    } else if (derivatives != "finite") {
      params.fail("'derivatives' must be \"finite\" or \"filtered\", got \"" + derivatives + "\"");
    }
    s.normalVariation = params.getBool("normal_variation", true);
    s.useGradient = params.getBool("use_gradient", false);
    return s;
  }
};

inline bool finite2(const vec2& v) {
  return std::isfinite(v.x) && std::isfinite(v.y);
}
inline bool finite3(const vec3& v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

// The hit's footprint in UV, or zero when it has none usable.
inline void footprint(const ShadingPoint& sp, vec2* duvdx, vec2* duvdy) {
  *duvdx = sp.duvdx();
  *duvdy = sp.duvdy();
  if (!sp.hasDifferentials || !finite2(*duvdx) || !finite2(*duvdy)) *duvdx = *duvdy = vec2(0.0f);
}

// P_u, P_v with their components along n removed, and whether they span the tangent plane.
struct TangentPlane {
  vec3 pu{0}, pv{0};
  float lu = 0, lv = 0, area = 0;  // |P_u|, |P_v|, (P_u × P_v)·n (its sign: the UV handedness)
  bool valid = false;

  explicit TangentPlane(const ShadingPoint& sp) {
    const vec3 n = sp.n;
    pu = sp.dpdu - n * glm::dot(n, sp.dpdu);
    pv = sp.dpdv - n * glm::dot(n, sp.dpdv);
    lu = glm::length(pu);
    lv = glm::length(pv);
    area = glm::dot(glm::cross(pu, pv), n);
    // Also false for zero or non-finite derivatives; 1e-6 ≈ P_u and P_v within 1e-6 rad.
    valid = std::fabs(area) > 1e-6f * lu * lv && std::isfinite(area);
  }
};

enum class BumpResult { kBumped, kDegenerateUV };

// The bumped normal N' and tangent P'_u at sp.uv (which a parallax wrapper may have moved).
// kDegenerateUV when P_u, P_v do not span the tangent plane: the caller shades unbumped.
inline BumpResult bumpNormal(const HeightField& height, const ShadingPoint& sp,
                             const BumpSettings& settings, vec3* normal, vec3* tangent) {
  const TangentPlane plane(sp);
  if (!plane.valid) return BumpResult::kDegenerateUV;
  const vec3 n = sp.n;

  vec2 duvdx, duvdy;
  footprint(sp, &duvdx, &duvdy);
  auto stepFor = [&](float dadx, float dady) {
    if (settings.fixedStep > 0.0f) return settings.fixedStep;
    float step = 0.5f * (std::fabs(dadx) + std::fabs(dady));
    if (!(step > 0.0f) || !std::isfinite(step)) step = height.featureSize();
    // Also catches a featureSize() that is 0, negative, NaN or infinite.
    if (!(step >= BumpSettings::kMinStep) || !std::isfinite(step)) step = BumpSettings::kMinStep;
    return step;
  };
  const float du = stepFor(duvdx.x, duvdy.x);
  const float dv = stepFor(duvdx.y, duvdy.y);
  const vec2 uv = sp.uv;
  auto h = [&](const vec2& at) { return height.eval(at, duvdx, duvdy); };

  // N̂_u, N̂_v: only the tangential part of dN/du changes the direction of a unit normal.
  vec3 nu(0.0f), nv(0.0f);
  if (settings.normalVariation) {
    nu = sp.dndu - n * glm::dot(n, sp.dndu);
    nv = sp.dndv - n * glm::dot(n, sp.dndv);
    if (!finite3(nu) || !finite3(nv)) nu = nv = vec3(0.0f);
  }
  float h0 = 0.0f;
  vec2 gradient;
  const bool filtered =
      settings.filtered && height.evalWithGradient(uv, duvdx, duvdy, &h0, &gradient);
  const bool needCentre = !settings.central || nu != vec3(0.0f) || nv != vec3(0.0f);
  if (!filtered && needCentre) h0 = h(uv);

  if (!filtered && !(settings.useGradient && height.gradient(uv, &gradient))) {
    if (settings.central) {
      gradient.x = (h(uv + vec2(du, 0.0f)) - h(uv - vec2(du, 0.0f))) / (2.0f * du);
      gradient.y = (h(uv + vec2(0.0f, dv)) - h(uv - vec2(0.0f, dv))) / (2.0f * dv);
    } else {
      gradient.x = (h(uv + vec2(du, 0.0f)) - h0) / du;
      gradient.y = (h(uv + vec2(0.0f, dv)) - h0) / dv;
    }
  }
  // The geometry carries h_geometry already: bump by the rest, over the displaced surface.
  if (sp.hasGeometryHeight && std::isfinite(sp.geometryHeight) &&
      finite2(sp.geometryHeightGradient)) {
    h0 -= sp.geometryHeight;
    gradient -= sp.geometryHeightGradient;
  }

  // P'_u / |P_u| and P'_v / |P_v|: same directions, scale-free (no overflow for tiny or
  // huge parametrisations).
  const vec3 tu = (plane.pu + gradient.x * n + h0 * nu) / plane.lu;
  const vec3 tv = (plane.pv + gradient.y * n + h0 * nv) / plane.lv;
  vec3 bumped = glm::cross(tu, tv);
  if (plane.area < 0.0f) bumped = -bumped;
  const float len2 = glm::dot(bumped, bumped);
  if (!(len2 > 0.0f) || !std::isfinite(len2)) {
    *normal = n;
    *tangent = sp.dpdu;
    return BumpResult::kBumped;
  }
  *normal = bumped / std::sqrt(len2);
  *tangent = tu;
  return BumpResult::kBumped;
}

// The (u, v) step that moves the hit by `d` (a world vector; its part along sp.n is ignored),
// from d = a P_u + b P_v in the tangent plane. False when the parametrisation is degenerate.
inline bool uvOffset(const ShadingPoint& sp, const vec3& d, vec2* duv) {
  const TangentPlane plane(sp);
  if (!plane.valid) return false;
  // Least squares on the Gram matrix of P_u, P_v (exact: d is in their plane).
  const float a = glm::dot(plane.pu, plane.pu), b = glm::dot(plane.pu, plane.pv),
              c = glm::dot(plane.pv, plane.pv);
  const float det = a * c - b * b;
  if (!(std::fabs(det) > 0.0f) || !std::isfinite(det)) return false;
  const vec3 t = d - sp.n * glm::dot(sp.n, d);
  const float x = glm::dot(plane.pu, t), y = glm::dot(plane.pv, t);
  *duv = vec2(c * x - b * y, a * y - b * x) / det;
  return finite2(*duv);
}

}  // namespace relief::heightshading
