// Header-only BSDF building blocks shared by the material plugins (and by tests that need
// independent reference values): hemisphere warps, the GGX microfacet distribution with
// visible-normal sampling, Fresnel terms and reflect/refract.
//
// It lives next to plugin.h so that a plugin compiled outside this tree can use it with no
// extra dependency; everything is inline and allocation-free.
//
// Local-frame conventions (as in plugin.h's LocalBsdf): z is the shading normal, directions
// point away from the surface and are unit length. "eta" is always the relative index of
// refraction interior / exterior (the side the normal points to is the exterior).
#pragma once

#include <relief/plugin.h>

#include <algorithm>
#include <cmath>

namespace relief {
namespace bsdf {

// ---------------------------------------------------------------------------------------
// Small helpers.

inline float sqr(float x) {
  return x * x;
}
inline float safeSqrt(float x) {
  return std::sqrt(std::max(x, 0.0f));
}
inline float luminance(const Color& c) {
  return 0.2126f * c.x + 0.7152f * c.y + 0.0722f * c.z;
}

inline float cosTheta(const vec3& w) {
  return w.z;
}
inline float absCosTheta(const vec3& w) {
  return std::abs(w.z);
}
inline bool sameHemisphere(const vec3& a, const vec3& b) {
  return a.z * b.z > 0;
}

// ---------------------------------------------------------------------------------------
// Warps from the unit square. Each has a matching solid-angle pdf.

// Shirley–Chiu concentric map: keeps strata compact, which helps stratified samplers.
inline vec2 squareToConcentricDisk(const vec2& u) {
  const float a = 2.0f * u.x - 1.0f, b = 2.0f * u.y - 1.0f;
  if (a == 0 && b == 0) return vec2(0);
  float r, phi;
  if (std::abs(a) > std::abs(b)) {
    r = a;
    phi = (kPi / 4) * (b / a);
  } else {
    r = b;
    phi = kPi / 2 - (kPi / 4) * (a / b);
  }
  return vec2(r * std::cos(phi), r * std::sin(phi));
}

// Cosine-weighted upper hemisphere (Malley's method); pdf = cos θ / π.
inline vec3 squareToCosineHemisphere(const vec2& u) {
  const vec2 d = squareToConcentricDisk(u);
  const float z = safeSqrt(1.0f - d.x * d.x - d.y * d.y);
  return vec3(d.x, d.y, z);
}
inline float cosineHemispherePdf(const vec3& w) {
  return w.z > 0 ? w.z * kInvPi : 0.0f;
}

inline vec3 squareToUniformHemisphere(const vec2& u) {
  const float z = u.x;
  const float r = safeSqrt(1.0f - z * z);
  const float phi = 2.0f * kPi * u.y;
  return vec3(r * std::cos(phi), r * std::sin(phi), z);
}
inline float uniformHemispherePdf(const vec3& w) {
  return w.z >= 0 ? 0.5f * kInvPi : 0.0f;
}

inline vec3 squareToUniformSphere(const vec2& u) {
  const float z = 1.0f - 2.0f * u.x;
  const float r = safeSqrt(1.0f - z * z);
  const float phi = 2.0f * kPi * u.y;
  return vec3(r * std::cos(phi), r * std::sin(phi), z);
}
inline float uniformSpherePdf() {
  return 0.25f * kInvPi;
}

// ---------------------------------------------------------------------------------------
// Reflection and refraction about an arbitrary unit normal n (not necessarily +z).

// Mirror of w about n; w and the result both point away from the surface.
inline vec3 reflect(const vec3& w, const vec3& n) {
  return 2.0f * glm::dot(w, n) * n - w;
}

// Refracts w (pointing away from the surface, on either side of n) through the interface
// whose normal n points to the exterior; eta = interior / exterior. Returns false on total
// internal reflection. On success *wt points away from the surface on the other side and
// *etaRel is the index ratio crossed (transmitted side / incident side).
inline bool refract(const vec3& w, const vec3& n, float eta, vec3* wt, float* etaRel = nullptr) {
  float cosI = glm::dot(w, n);
  vec3 nn = n;
  float ratio = eta;
  if (cosI < 0) {  // arriving from the interior
    ratio = 1.0f / eta;
    cosI = -cosI;
    nn = -n;
  }
  const float sin2T = std::max(0.0f, 1.0f - cosI * cosI) / (ratio * ratio);
  if (sin2T >= 1.0f) return false;
  const float cosT = safeSqrt(1.0f - sin2T);
  *wt = -w / ratio + (cosI / ratio - cosT) * nn;
  if (etaRel) *etaRel = ratio;
  return true;
}

// ---------------------------------------------------------------------------------------
// Fresnel.

// Unpolarised Fresnel reflectance of a dielectric interface, exact. cosThetaI is the cosine
// of the incident direction with the exterior-facing normal: negative means the light
// arrives from the interior, where eta acts as 1/eta and total internal reflection (return
// 1) can happen. If cosThetaT is given it receives the cosine of the transmitted direction
// with the same normal (so of opposite sign to cosThetaI; 0 under total internal reflection).
inline float fresnelDielectric(float cosThetaI, float eta, float* cosThetaT = nullptr) {
  if (eta == 1.0f) {
    if (cosThetaT) *cosThetaT = -cosThetaI;
    return 0.0f;
  }
  const bool fromOutside = cosThetaI >= 0;
  const float ratio = fromOutside ? eta : 1.0f / eta;  // n_transmitted / n_incident
  const float cosI = std::min(std::abs(cosThetaI), 1.0f);
  const float sin2T = (1.0f - cosI * cosI) / (ratio * ratio);
  if (sin2T >= 1.0f) {
    if (cosThetaT) *cosThetaT = 0.0f;
    return 1.0f;
  }
  const float cosT = safeSqrt(1.0f - sin2T);
  const float rs = (cosI - ratio * cosT) / (cosI + ratio * cosT);
  const float rp = (ratio * cosI - cosT) / (ratio * cosI + cosT);
  if (cosThetaT) *cosThetaT = fromOutside ? -cosT : cosT;
  return 0.5f * (rs * rs + rp * rp);
}

// Unpolarised Fresnel reflectance of a conductor with complex index eta + i k (relative to
// the exterior), exact, for one wavelength. cosThetaI is clamped to [0, 1].
inline float fresnelConductor(float cosThetaI, float eta, float k) {
  const float c = std::clamp(cosThetaI, 0.0f, 1.0f);
  const float c2 = c * c, s2 = 1.0f - c2;
  const float eta2 = eta * eta, k2 = k * k;
  const float t0 = eta2 - k2 - s2;
  const float a2b2 = safeSqrt(t0 * t0 + 4.0f * eta2 * k2);  // a^2 + b^2
  const float a = safeSqrt(0.5f * (a2b2 + t0));
  const float t1 = a2b2 + c2, t2 = 2.0f * c * a;
  const float rs = (t1 - t2) / (t1 + t2);
  const float t3 = c2 * a2b2 + s2 * s2, t4 = t2 * s2;
  const float rp = rs * (t3 - t4) / (t3 + t4);
  return 0.5f * (rs + rp);
}
inline Color fresnelConductor(float cosThetaI, const Color& eta, const Color& k) {
  return Color(fresnelConductor(cosThetaI, eta.x, k.x), fresnelConductor(cosThetaI, eta.y, k.y),
               fresnelConductor(cosThetaI, eta.z, k.z));
}

// Schlick's approximation with normal-incidence reflectance f0 (glTF's metallic model).
inline Color fresnelSchlick(float cosThetaI, const Color& f0) {
  const float m = std::clamp(1.0f - std::abs(cosThetaI), 0.0f, 1.0f);
  const float m2 = m * m;
  return f0 + (Color(1.0f) - f0) * (m2 * m2 * m);
}

// Cosine-weighted hemispherical average of fresnelDielectric for light arriving from the
// exterior side (pass 1/eta for the interior side): 2 ∫ F(μ) μ dμ. Integrated numerically,
// so call it once per material, not per shading point.
inline float fresnelDielectricAverage(float eta, int steps = 2048) {
  double sum = 0;
  for (int i = 0; i < steps; ++i) {
    const float mu = (i + 0.5f) / steps;
    sum += fresnelDielectric(mu, eta) * mu;
  }
  return static_cast<float>(2.0 * sum / steps);
}

// ---------------------------------------------------------------------------------------
// GGX (Trowbridge–Reitz) microfacet distribution, optionally anisotropic. Shadowing uses
// Smith's *height-correlated* form for G2 (Heitz 2014): G2 = 1 / (1 + Λ(wo) + Λ(wi)).
// Only the magnitude of the direction cosines matters to D, Λ and G1; the caller discards
// back-facing microfacets (the χ+ terms) because what "back-facing" means depends on
// whether the lobe reflects or transmits.
struct Ggx {
  float alphaX, alphaY;

  Ggx(float alphaX_, float alphaY_) : alphaX(alphaX_), alphaY(alphaY_) {}
  explicit Ggx(float alpha) : alphaX(alpha), alphaY(alpha) {}

  // Below this α the lobe is narrower than float precision handles well; materials then
  // switch to a Dirac lobe (pbrt-v4 uses the same threshold).
  static constexpr float kSmoothAlpha = 1e-3f;
  bool effectivelySmooth() const { return std::max(alphaX, alphaY) < kSmoothAlpha; }

  // Normal distribution D(m), normalised so that ∫ D(m) cos θm dm = 1.
  float D(const vec3& m) const {
    const float x = m.x / alphaX, y = m.y / alphaY, z = m.z;
    const float d = x * x + y * y + z * z;
    if (d <= 0) return 0.0f;
    return 1.0f / (kPi * alphaX * alphaY * d * d);
  }
  // Smith Λ for direction w.
  float lambda(const vec3& w) const {
    const float z2 = w.z * w.z;
    if (z2 <= 0) return 1e30f;  // grazing: fully shadowed
    const float a2tan2 = (sqr(alphaX * w.x) + sqr(alphaY * w.y)) / z2;
    return 0.5f * (std::sqrt(1.0f + a2tan2) - 1.0f);
  }
  float G1(const vec3& w) const { return 1.0f / (1.0f + lambda(w)); }
  float G2(const vec3& wo, const vec3& wi) const { return 1.0f / (1.0f + lambda(wo) + lambda(wi)); }

  // Distribution of normals visible from w: D_w(m) = G1(w) |w·m| D(m) / |cos θw|, for m in
  // the upper hemisphere. w may lie on either side; it is treated as its mirror -w when
  // below (what a transmissive lobe seen from inside needs).
  float visiblePdf(const vec3& w, const vec3& m) const {
    if (w.z == 0 || m.z <= 0) return 0.0f;
    return G1(w) * std::abs(glm::dot(w, m)) * D(m) / std::abs(w.z);
  }
  // Samples m ~ D_w (Heitz 2018, "Sampling the GGX Distribution of Visible Normals").
  vec3 sampleVisible(const vec3& w, const vec2& u) const {
    const vec3 wUp = w.z < 0 ? -w : w;
    // Stretch to the hemisphere configuration where α = 1.
    const vec3 vh = glm::normalize(vec3(alphaX * wUp.x, alphaY * wUp.y, wUp.z));
    const float lensq = vh.x * vh.x + vh.y * vh.y;
    const vec3 t1 = lensq > 0 ? vec3(-vh.y, vh.x, 0) / std::sqrt(lensq) : vec3(1, 0, 0);
    const vec3 t2 = glm::cross(vh, t1);
    // Uniform disk point, warped onto the projected visible half disk.
    const float r = std::sqrt(u.x);
    const float phi = 2.0f * kPi * u.y;
    const float p1 = r * std::cos(phi);
    float p2 = r * std::sin(phi);
    const float s = 0.5f * (1.0f + vh.z);
    p2 = (1.0f - s) * safeSqrt(1.0f - p1 * p1) + s * p2;
    const vec3 nh = p1 * t1 + p2 * t2 + safeSqrt(1.0f - p1 * p1 - p2 * p2) * vh;
    // Unstretch.
    return glm::normalize(vec3(alphaX * nh.x, alphaY * nh.y, std::max(1e-7f, nh.z)));
  }
};

// The artist's "roughness" r in [0, 1] maps to GGX α = r² (Burley 2012, glTF): perceptually
// more uniform than using α directly.
inline float roughnessToAlpha(float roughness) {
  const float r = std::clamp(roughness, 0.0f, 1.0f);
  return r * r;
}

// ---------------------------------------------------------------------------------------
// Plugin conveniences.

// A texture lookup at the shading point's UV and footprint, in the UV set the texture uses.
inline vec4 lookup(const Texture& texture, const ShadingPoint& sp) {
  if (texture.texCoordSet() == 1) return texture.eval(sp.uv1, sp.duv1dx, sp.duv1dy);
  return texture.eval(sp.uv, sp.duvdx(), sp.duvdy());
}

// The shading frame turned toward the viewer's side of the geometric surface. Opaque
// materials are two-sided: seen from the back they behave as if the surface were flipped.
// s is kept and t flipped, so the frame stays right-handed.
inline Frame viewerSideFrame(const ShadingPoint& sp) {
  if (sp.frontFace) return sp.frame;
  Frame f = sp.frame;
  f.n = -f.n;
  f.t = -f.t;
  return f;
}

}  // namespace bsdf
}  // namespace relief
