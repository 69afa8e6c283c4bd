#include "bake/baker.h"

#include <relief/tangent_frame.h>
#include <tbb/blocked_range.h>
#include <tbb/combinable.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <chrono>
#include <cmath>
#include <limits>

#include "accel/embree_accel.h"
#include "core/error.h"
#include "core/progress.h"
#include "core/sampler.h"
#include "core/stop.h"
#include "geometry/scene_geometry.h"
#include "render/renderer.h"

namespace relief {

namespace {

// One LOW triangle in texel space (x = u·width, y = v·height).
struct UvTriangle {
  uint32_t record = 0, prim = 0;
  glm::vec2 a, b, c;
  float area2 = 0;   // twice the signed area
  glm::vec2 lo, hi;  // bounding box
};

struct Bounds {
  glm::vec3 lo{std::numeric_limits<float>::max()}, hi{-std::numeric_limits<float>::max()};
  void add(const glm::vec3& p) {
    lo = glm::min(lo, p);
    hi = glm::max(hi, p);
  }
  float diagonal() const { return hi.x >= lo.x ? glm::length(hi - lo) : 0.0f; }
};

glm::vec3 vertexWorld(const GeometryRecord& r, uint32_t index) {
  const glm::vec3 p = r.mesh->positions[index];
  return r.instanced ? glm::vec3(r.toWorld * glm::vec4(p, 1)) : p;
}

Bounds boundsOf(const SceneGeometry& g) {
  Bounds b;
  for (const auto& r : g.records())
    if (r.kind == GeometryRecord::Kind::Triangles)
      for (size_t i = 0; i < r.mesh->positions.size(); ++i) b.add(vertexWorld(r, uint32_t(i)));
  return b;
}

// Barycentrics (b1, b2) of p in t, true when inside (edges included, with a sliver of
// tolerance so the shared edge of two triangles leaves no uncovered texel between them).
bool barycentricsOf(const UvTriangle& t, const glm::vec2& p, float* b1, float* b2) {
  auto cross2 = [](const glm::vec2& u, const glm::vec2& v) { return u.x * v.y - u.y * v.x; };
  const float w1 = cross2(p - t.a, t.c - t.a) / t.area2;  // weight of b
  const float w2 = cross2(t.b - t.a, p - t.a) / t.area2;  // weight of c
  const float w0 = 1.0f - w1 - w2;
  constexpr float eps = -1e-6f;
  if (w0 < eps || w1 < eps || w2 < eps) return false;
  *b1 = w1;
  *b2 = w2;
  return true;
}

// Cosine-distributed direction around n (Malley's method).
glm::vec3 cosineDirection(const glm::vec3& n, const glm::vec2& u) {
  const float r = std::sqrt(u.x), phi = 2.0f * kPi * u.y;
  const Frame f = Frame::fromNormal(n);
  return f.toWorld(
      glm::vec3(r * std::cos(phi), r * std::sin(phi), std::sqrt(std::max(0.0f, 1.0f - u.x))));
}

}  // namespace

namespace {

void checkBakeOptions(const BakeOptions& options) {
  if (options.width < 1 || options.height < 1 || options.width > 16384 || options.height > 16384)
    throw InputError("bake: the map size (--size) must be 1..16384 texels a side");
  if (options.samples < 1 || options.samples > 1024)
    throw InputError("bake: samples per texel (--samples) must be 1..1024");
  if (options.padding < 0) throw InputError("bake: --padding must be >= 0");
  if (options.aoSamples < 0 || options.aoSamples > 4096)
    throw InputError("bake: --ao-samples must be 1..4096");
  if (!(options.cageDistance >= 0) || !std::isfinite(options.cageDistance))
    throw InputError("bake: --cage-distance must be a finite number >= 0");
}

void checkModels(const Scene& lowScene, const Scene& highScene, const SceneGeometry& low,
                 const SceneGeometry& high) {
  if (low.triangleCount() == 0) throw InputError(lowScene.path + ": LOW has no triangles");
  if (high.triangleCount() == 0) throw InputError(highScene.path + ": HIGH has no triangles");
  for (const auto& r : low.records())
    if (r.kind == GeometryRecord::Kind::Triangles && r.mesh->uvs.empty())
      throw InputError(r.mesh->name +
                       ": LOW has no UVs (texture coordinates), so there is no "
                       "layout to bake into");
}

// LOW's triangles in texel space, binned by the rows they overlap.
struct UvLayout {
  std::vector<UvTriangle> triangles;
  std::vector<std::vector<uint32_t>> rows;  // per texel row: indices into triangles
  size_t outsideUnitSquare = 0;             // skipped: a tiling UV layout
};

UvLayout layOutUvs(const SceneGeometry& low, int W, int H) {
  UvLayout layout;
  layout.rows.resize(H);
  for (uint32_t rec = 0; rec < low.records().size(); ++rec) {
    const GeometryRecord& r = low.records()[rec];
    if (r.kind != GeometryRecord::Kind::Triangles) continue;
    const Mesh& m = *r.mesh;
    for (uint32_t prim = 0; prim < m.triangleCount(); ++prim) {
      UvTriangle t;
      t.record = rec;
      t.prim = prim;
      const glm::vec2 scale(W, H);
      t.a = m.uvs[m.indices[3 * prim]] * scale;
      t.b = m.uvs[m.indices[3 * prim + 1]] * scale;
      t.c = m.uvs[m.indices[3 * prim + 2]] * scale;
      const glm::vec2 e1 = t.b - t.a, e2 = t.c - t.a;
      t.area2 = e1.x * e2.y - e1.y * e2.x;
      if (!(std::abs(t.area2) > 0) || !std::isfinite(t.area2)) continue;  // no UV area
      t.lo = glm::min(t.a, glm::min(t.b, t.c));
      t.hi = glm::max(t.a, glm::max(t.b, t.c));
      if (t.lo.x < -1e-3f || t.lo.y < -1e-3f || t.hi.x > W + 1e-3f || t.hi.y > H + 1e-3f) {
        ++layout.outsideUnitSquare;  // a tiling UV layout: not one map's worth
        continue;
      }
      const int y0 = std::max(0, int(std::floor(t.lo.y))),
                y1 = std::min(H - 1, int(std::floor(t.hi.y)));
      for (int y = y0; y <= y1; ++y) layout.rows[y].push_back(uint32_t(layout.triangles.size()));
      layout.triangles.push_back(t);
    }
  }
  return layout;
}

// Per-thread tallies.
struct Counts {
  size_t missedSamples = 0, flipped = 0;
  uint64_t rays = 0;
};

// What one texel's samples found.
struct TexelValue {
  glm::vec3 normalSum{0};
  float heightSum = 0, openSum = 0;
  int covered = 0, hits = 0;
};

// Steps 2–4 of the algorithm (baker.h) for the samples of one texel.
class TexelBaker {
 public:
  TexelBaker(const SceneGeometry& low, const SceneGeometry& high, const EmbreeAccel& accel,
             const UvLayout& layout, const BakeOptions& options, float cage, float aoDistance)
      : low_(low),
        high_(high),
        accel_(accel),
        layout_(layout),
        options_(options),
        cage_(cage),
        lead_(1e-3f * cage),
        aoDistance_(aoDistance) {}

  TexelValue bake(int x, int y, const std::vector<uint32_t>& candidates, Counts& c) const {
    TexelValue v;
    for (int s = 0; s < options_.samples; ++s) sample(x, y, s, candidates, c, &v);
    return v;
  }

 private:
  // 2. Where in LOW this sample falls: the first candidate triangle holding it.
  const UvTriangle* locate(const glm::vec2& p, const std::vector<uint32_t>& candidates, float* b1,
                           float* b2) const {
    for (uint32_t k : candidates) {
      const UvTriangle& t = layout_.triangles[k];
      if (p.x < t.lo.x - 1e-3f || p.x > t.hi.x + 1e-3f) continue;
      if (barycentricsOf(t, p, b1, b2)) return &t;
    }
    return nullptr;
  }

  // 3. The ray(s) from P along ±N to HIGH: the hit and the ray that found it, and the signed
  // distance along N. False when nothing lies within the cage.
  bool castToHigh(const glm::vec3& P, const glm::vec3& N, Counts& c, Hit* best, Ray* ray,
                  float* signedDistance) const {
    auto cast = [&](const glm::vec3& o, const glm::vec3& d, float tMax, Hit* h) {
      Ray q;
      q.o = o;
      q.d = d;
      q.tMax = tMax;
      ++c.rays;
      if (!accel_.intersect(q, h)) return false;
      *ray = q;
      return true;
    };
    if (options_.cageHit == BakeOptions::CageHit::Outside) {
      Hit h;
      if (!cast(P + N * cage_, -N, 2 * cage_, &h)) return false;
      *best = h;
      *signedDistance = cage_ - h.t;
      return true;
    }
    Hit up, down;
    Ray upRay, downRay;
    const bool hitUp = cast(P - N * lead_, N, cage_ + lead_, &up);
    if (hitUp) upRay = *ray;
    const bool hitDown = cast(P + N * lead_, -N, cage_ + lead_, &down);
    if (hitDown) downRay = *ray;
    const float dUp = up.t - lead_, dDown = down.t - lead_;
    if (hitUp && (!hitDown || std::abs(dUp) <= std::abs(dDown))) {
      *best = up;
      *ray = upRay;
      *signedDistance = dUp;
      return true;
    }
    if (hitDown) {
      *best = down;
      *ray = downRay;
      *signedDistance = -dDown;
      return true;
    }
    return false;
  }

  // The unoccluded fraction of cosine-distributed rays from HIGH's hit.
  float openFraction(int x, int y, int s, const ShadingPoint& highSp, const glm::vec3& Nh,
                     Counts& c) const {
    const glm::vec3 ng = glm::dot(highSp.ng, Nh) < 0 ? -highSp.ng : highSp.ng;
    const glm::vec3 origin = highSp.p + ng * lead_;
    int open = 0;
    for (int k = 0; k < options_.aoSamples; ++k) {
      Sampler sampler(uint32_t(x), uint32_t(y), uint32_t(s * options_.aoSamples + k),
                      options_.seed);
      const glm::vec3 d = cosineDirection(Nh, sampler.get2D(4));
      ++c.rays;
      // Directions below the facet are blocked by the surface itself.
      if (glm::dot(d, ng) > 0 && !accel_.occluded(origin, d, 0.0f, aoDistance_)) ++open;
    }
    return float(open) / float(options_.aoSamples);
  }

  void sample(int x, int y, int s, const std::vector<uint32_t>& candidates, Counts& c,
              TexelValue* v) const {
    glm::vec2 p(x + 0.5f, y + 0.5f);
    if (options_.samples > 1) {
      Sampler sampler(uint32_t(x), uint32_t(y), uint32_t(s), options_.seed);
      p = glm::vec2(x, y) + sampler.get2D(dims::kPixel);
    }
    float b1 = 0, b2 = 0;
    const UvTriangle* tri = locate(p, candidates, &b1, &b2);
    if (!tri) return;
    ++v->covered;
    const GeometryRecord& r = low_.records()[tri->record];
    const Mesh& m = *r.mesh;
    const float b0 = 1.0f - b1 - b2;
    const glm::vec3 P = vertexWorld(r, m.indices[3 * tri->prim]) * b0 +
                        vertexWorld(r, m.indices[3 * tri->prim + 1]) * b1 +
                        vertexWorld(r, m.indices[3 * tri->prim + 2]) * b2;
    Hit lowHit;
    lowHit.record = tri->record;
    lowHit.prim = tri->prim;
    lowHit.b1 = b1;
    lowHit.b2 = b2;
    Ray at;
    at.o = P;
    ShadingPoint lowSp;
    low_.shadingPoint(lowHit, at, &lowSp);
    const glm::vec3 N = lowSp.n;

    Hit best;
    Ray ray;
    float signedDistance = 0;
    if (!castToHigh(P, N, c, &best, &ray, &signedDistance)) {
      ++c.missedSamples;
      return;
    }
    // 4. HIGH's normal there, in LOW's frame.
    ShadingPoint highSp;
    high_.shadingPoint(best, ray, &highSp);
    glm::vec3 Nh = highSp.n;
    if (glm::dot(Nh, N) < 0) {
      Nh = -Nh;  // HIGH wound the other way (or an overhang seen from below)
      ++c.flipped;
    }
    v->normalSum +=
        options_.space == BakeOptions::Space::Tangent ? tangentBasis(lowSp).toTangent(Nh) : Nh;
    v->heightSum += signedDistance;
    ++v->hits;
    if (options_.aoSamples > 0) v->openSum += openFraction(x, y, s, highSp, Nh, c);
  }

  const SceneGeometry& low_;
  const SceneGeometry& high_;
  const EmbreeAccel& accel_;
  const UvLayout& layout_;
  const BakeOptions& options_;
  const float cage_;
  const float lead_;  // rays start this far behind P so a HIGH surface through P is found
  const float aoDistance_;
};

// The texel's state and averaged values (normals renormalised).
void storeTexel(const TexelValue& v, size_t i, bool ao, BakeResult* result) {
  if (v.covered == 0) return;
  if (v.hits == 0) {
    result->state[i] = TexelState::Miss;
    return;
  }
  result->state[i] = TexelState::Hit;
  const float len = glm::length(v.normalSum);
  result->normals[i] = len > 0 ? v.normalSum / len : glm::vec3(0, 0, 1);
  result->heights[i] = v.heightSum / float(v.hits);
  if (ao) result->occlusion[i] = v.openSum / float(v.hits);
}

// Every row of the map on `threads` cores, with a progress bar and a stop poll per row.
void bakeRows(const TexelBaker& baker, const UvLayout& layout, const BakeOptions& options,
              BakeResult* result) {
  const int W = options.width, H = options.height;
  tbb::combinable<Counts> counts;
  const int threads =
      options.threads > 0 ? options.threads : tbb::this_task_arena::max_concurrency();
  tbb::task_arena arena(threads);
  Progress progress("bake", uint64_t(H), options.quiet);
  arena.execute([&] {
    tbb::parallel_for(tbb::blocked_range<int>(0, H, 1), [&](const tbb::blocked_range<int>& range) {
      Counts& c = counts.local();
      for (int y = range.begin(); y != range.end(); ++y) {
        throwIfStopRequested("baking");
        const auto& candidates = layout.rows[y];
        for (int x = 0; x < W && !candidates.empty(); ++x)
          storeTexel(baker.bake(x, y, candidates, c), size_t(y) * W + x, options.aoSamples > 0,
                     result);
        progress.advance();
      }
    });
  });
  progress.finish();
  counts.combine_each([&](const Counts& c) {
    result->missedSamples += c.missedSamples;
    result->flippedNormals += c.flipped;
    result->rays += c.rays;
  });
}

// Covered and missed texels and the height range over the hits; false when nothing hit.
bool tallyTexels(BakeResult* result) {
  bool anyHit = false;
  result->heightMin = std::numeric_limits<float>::max();
  result->heightMax = -std::numeric_limits<float>::max();
  for (size_t i = 0; i < result->state.size(); ++i) {
    if (result->state[i] == TexelState::Uncovered) continue;
    ++result->coveredTexels;
    if (result->state[i] == TexelState::Miss) {
      ++result->missedTexels;
      continue;
    }
    anyHit = true;
    result->heightMin = std::min(result->heightMin, result->heights[i]);
    result->heightMax = std::max(result->heightMax, result->heights[i]);
  }
  return anyHit;
}

// 5. Fill misses and pad the islands.
void fillAndPad(const BakeOptions& options, BakeResult* result) {
  const int W = options.width, H = options.height;
  dilate(W, H, result->state, options.padding, &result->normals);
  for (auto& n : result->normals) {
    const float len = glm::length(n);
    n = len > 0 ? n / len : glm::vec3(0, 0, 1);
  }
  dilate(W, H, result->state, options.padding, &result->heights);
  if (!result->occlusion.empty()) dilate(W, H, result->state, options.padding, &result->occlusion);
}

}  // namespace

BakeResult bake(const Scene& lowScene, const Scene& highScene, const BakeOptions& options) {
  checkBakeOptions(options);
  // LOW as the renderer sees it (no relief: its own smooth normals and tangents); HIGH
  // possibly diced and displaced.
  const Camera lowCamera = makeCamera(lowScene), highCamera = makeCamera(highScene);
  SceneGeometry low(lowScene, lowCamera);
  SceneGeometry high(highScene, highCamera);
  checkModels(lowScene, highScene, low, high);
  throwIfStopRequested("setting up the bake");
  EmbreeAccel accel(high);

  BakeResult result;
  result.width = options.width;
  result.height = options.height;
  result.lowTriangles = low.triangleCount();
  result.highTriangles = high.triangleCount();
  result.bvhSeconds = accel.buildSeconds();
  const float lowDiagonal = boundsOf(low).diagonal(), highDiagonal = boundsOf(high).diagonal();
  result.cageDistance = options.cageDistance > 0 ? options.cageDistance : 0.05f * lowDiagonal;
  result.aoDistance = options.aoDistance > 0 ? options.aoDistance : 0.1f * highDiagonal;

  const auto start = std::chrono::steady_clock::now();
  // 1. Coverage: LOW's triangles in texel space.
  const UvLayout layout = layOutUvs(low, options.width, options.height);
  result.trianglesOutsideUnitSquare = layout.outsideUnitSquare;
  if (layout.triangles.empty())
    throw InputError(lowScene.path +
                     ": LOW's UVs cover no area inside [0,1]² (degenerate or tiling UVs)");
  const size_t texels = size_t(options.width) * options.height;
  result.normals.assign(texels, glm::vec3(0, 0, 1));
  result.heights.assign(texels, 0.0f);
  if (options.aoSamples > 0) result.occlusion.assign(texels, 1.0f);
  result.state.assign(texels, TexelState::Uncovered);

  const TexelBaker baker(low, high, accel, layout, options, result.cageDistance, result.aoDistance);
  bakeRows(baker, layout, options, &result);
  if (!tallyTexels(&result))
    throw InputError(highScene.path + ": no ray from LOW (" + lowScene.path +
                     ") reached HIGH within the cage distance " +
                     std::to_string(result.cageDistance) +
                     ": the models do not overlap (move them together, or raise --cage-distance)");
  fillAndPad(options, &result);
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace relief
