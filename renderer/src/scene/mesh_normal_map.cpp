// Normal maps baked against a mesh (see the header for the method and the layouts).
#include "scene/mesh_normal_map.h"

#include <OpenImageIO/imagebuf.h>
#include <relief/height_shading.h>
#include <relief/tangent_frame.h>
#include <tbb/blocked_range.h>
#include <tbb/combinable.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <limits>
#include <mutex>

#include "core/error.h"
#include "core/format.h"
#include "core/stop.h"
#include "image/dilate.h"
#include "scene/surface.h"
#include "textures/normalmap_from_height.h"
#include "textures/textures.h"

namespace relief {

namespace fs = std::filesystem;

namespace {

constexpr int kFormatVersion = 1;  // bump when the bake's output changes for the same input
constexpr int64_t kMaxTexels = int64_t(1) << 24;

// ∂P/∂u, ∂P/∂v of triangle `t` from positions and UVs (as meshSurfaceAt (scene/surface.h) solves
// them); false when its UVs have no area.
bool uvDerivatives(const Mesh& m, size_t t, glm::vec3* dpdu, glm::vec3* dpdv) {
  const uint32_t i0 = m.indices[3 * t], i1 = m.indices[3 * t + 1], i2 = m.indices[3 * t + 2];
  const glm::vec3 e1 = m.positions[i1] - m.positions[i0], e2 = m.positions[i2] - m.positions[i0];
  const glm::vec2 d1 = m.uvs[i1] - m.uvs[i0], d2 = m.uvs[i2] - m.uvs[i0];
  const float det = d1.x * d2.y - d1.y * d2.x;
  if (!(std::abs(det) > 1e-12f)) return false;
  *dpdu = (e1 * d2.y - e2 * d1.y) / det;
  *dpdv = (e2 * d1.x - e1 * d2.x) / det;
  return std::isfinite(dpdu->x + dpdu->y + dpdu->z + dpdv->x + dpdv->y + dpdv->z);
}

// One ∂P/∂u, ∂P/∂v, vertex normal and tangent over the whole mesh (within float round-off):
// every shading point then differs only in uv.
bool affineInUv(const Mesh& m) {
  if (m.uvs.empty() || m.triangleCount() == 0) return false;
  glm::vec3 pu0, pv0;
  if (!uvDerivatives(m, 0, &pu0, &pv0)) return false;
  const float scale = std::max(glm::length(pu0), glm::length(pv0));
  for (size_t t = 1; t < m.triangleCount(); ++t) {
    glm::vec3 pu, pv;
    if (!uvDerivatives(m, t, &pu, &pv)) return false;
    if (glm::length(pu - pu0) > 1e-4f * scale || glm::length(pv - pv0) > 1e-4f * scale)
      return false;
  }
  for (const auto& n : m.normals)
    if (glm::length(n - m.normals[0]) > 1e-5f) return false;
  for (const auto& t : m.tangents)
    if (glm::length(glm::vec3(t - m.tangents[0])) > 1e-4f * glm::length(glm::vec3(m.tangents[0])) ||
        (t.w < 0) != (m.tangents[0].w < 0))
      return false;
  return true;
}

// A UV triangle in texel space.
struct TexelTriangle {
  uint32_t prim = 0;
  glm::vec2 a, b, c, lo, hi;
  float area2 = 0;
};

// Barycentrics (b1, b2) of p, true when inside (edges included, with a sliver of tolerance so
// the shared edge of two triangles leaves no texel between them).
bool inside(const TexelTriangle& t, const glm::vec2& p, float* b1, float* b2) {
  auto cross2 = [](const glm::vec2& u, const glm::vec2& v) { return u.x * v.y - u.y * v.x; };
  const float w1 = cross2(p - t.a, t.c - t.a) / t.area2;
  const float w2 = cross2(t.b - t.a, p - t.a) / t.area2;
  constexpr float eps = -1e-6f;
  if (w1 < eps || w2 < eps || 1.0f - w1 - w2 < eps) return false;
  *b1 = w1;
  *b2 = w2;
  return true;
}

std::string fmt(double v) {
  return exactNumber(v);
}

template <class T>
void appendBytes(std::string* out, const std::vector<T>& values) {
  out->append(std::to_string(values.size())).push_back('|');
  out->append(reinterpret_cast<const char*>(values.data()), values.size() * sizeof(T));
}

}  // namespace

MeshNormalMapLayout meshNormalMapLayout(const Mesh& mesh, const HeightField& height, int density) {
  if (density < 1 || density > 16384)
    throw InputError(mesh.name +
                     ": normal map resolution must be in 1..16384 texels per unit of "
                     "UV, got " +
                     std::to_string(density));
  if (mesh.uvs.empty()) throw InputError(mesh.name + ": no UVs to bake a normal map over");
  MeshNormalMapLayout layout;
  layout.width = layout.height = density;
  if (affineInUv(mesh) && heightFieldTilesUnitSquare(height)) {
    layout.kind = MeshNormalMapLayout::Kind::Tile;
    return layout;
  }
  glm::vec2 lo(std::numeric_limits<float>::max()), hi(-std::numeric_limits<float>::max());
  for (uint32_t i : mesh.indices) {
    lo = glm::min(lo, mesh.uvs[i]);
    hi = glm::max(hi, mesh.uvs[i]);
  }
  constexpr float tol = 1e-4f;
  if (!(lo.x <= hi.x) || (lo.x >= -tol && lo.y >= -tol && hi.x <= 1 + tol && hi.y <= 1 + tol)) {
    layout.kind = MeshNormalMapLayout::Kind::Unit;
    return layout;
  }
  layout.kind = MeshNormalMapLayout::Kind::Box;
  layout.origin = glm::floor(lo + tol);
  layout.extent = glm::max(glm::ceil(hi - tol) - layout.origin, glm::vec2(1.0f));
  int d = density;
  auto side = [&](float extent) { return int64_t(d) * int64_t(extent); };
  while (d > 1 && (side(layout.extent.x) * side(layout.extent.y) > kMaxTexels ||
                   side(layout.extent.x) > 16384 || side(layout.extent.y) > 16384))
    d /= 2;
  if (d < density)
    warnOnce(mesh.name + ": its UVs span " + fmt(layout.extent.x) + " x " + fmt(layout.extent.y) +
             " units, so its normal map has " + std::to_string(d) + " texels per unit instead of " +
             std::to_string(density));
  layout.width = int(std::max<int64_t>(1, side(layout.extent.x)));
  layout.height = int(std::max<int64_t>(1, side(layout.extent.y)));
  return layout;
}

namespace {

// The shading point the renderer makes for a hit on the world-space mesh
// (SceneGeometry::shadingPoint), from a ray of zero length: no differentials, which the bake
// then sets to one texel.
ShadingPoint shadingPointOnMesh(const Mesh& world, uint32_t prim, float b1, float b2) {
  const float b0 = 1.0f - b1 - b2;
  Ray at;
  at.o = world.positions[world.indices[3 * prim]] * b0 +
         world.positions[world.indices[3 * prim + 1]] * b1 +
         world.positions[world.indices[3 * prim + 2]] * b2;
  ShadingPoint sp;
  sp.objectId = 0;
  sp.wo = -at.d;
  sp.p = at.o + at.d * 0.0f;
  meshSurfaceAt(world, nullptr, glm::mat3(1), prim, b1, b2, &sp);
  sp.frontFace = glm::dot(sp.wo, sp.ng) > 0;
  computeSurfaceDifferentials(at, 0.0f, &sp);
  return sp;
}

// The mesh's triangles with UV area in the map's texel space, and for each cell of
// kCell × kCell texels the triangles whose bounds reach a texel centre in it.
struct TexelBins {
  static constexpr int kCell = 8;
  std::vector<TexelTriangle> triangles;
  std::vector<std::vector<uint32_t>> cells;  // row-major, cellsX per row
  int cellsX = 0;
};

TexelBins binTexelTriangles(const Mesh& world, const MeshNormalMapLayout& layout) {
  constexpr int kCell = TexelBins::kCell;
  const int W = layout.width, H = layout.height;
  TexelBins bins;
  bins.cellsX = (W + kCell - 1) / kCell;
  const int cellsX = bins.cellsX, cellsY = (H + kCell - 1) / kCell;
  std::vector<TexelTriangle>& triangles = bins.triangles;
  std::vector<std::vector<uint32_t>>& cells = bins.cells;
  cells.resize(size_t(cellsX) * cellsY);
  const vec2 toTexels = vec2(W, H) / layout.extent;
  for (uint32_t prim = 0; prim < world.triangleCount(); ++prim) {
    TexelTriangle t;
    t.prim = prim;
    t.a = (world.uvs[world.indices[3 * prim]] - layout.origin) * toTexels;
    t.b = (world.uvs[world.indices[3 * prim + 1]] - layout.origin) * toTexels;
    t.c = (world.uvs[world.indices[3 * prim + 2]] - layout.origin) * toTexels;
    const glm::vec2 e1 = t.b - t.a, e2 = t.c - t.a;
    t.area2 = e1.x * e2.y - e1.y * e2.x;
    if (!(std::abs(t.area2) > 0) || !std::isfinite(t.area2)) continue;  // no UV area: no texels
    t.lo = glm::min(t.a, glm::min(t.b, t.c));
    t.hi = glm::max(t.a, glm::max(t.b, t.c));
    // Texel centres x + 0.5 inside [lo, hi].
    const int x0 = std::max(0, int(std::ceil(t.lo.x - 0.5f))),
              x1 = std::min(W - 1, int(std::floor(t.hi.x - 0.5f)));
    const int y0 = std::max(0, int(std::ceil(t.lo.y - 0.5f))),
              y1 = std::min(H - 1, int(std::floor(t.hi.y - 0.5f)));
    if (x0 > x1 || y0 > y1) continue;
    for (int cy = y0 / kCell; cy <= y1 / kCell; ++cy)
      for (int cx = x0 / kCell; cx <= x1 / kCell; ++cx)
        cells[size_t(cy) * cellsX + cx].push_back(uint32_t(triangles.size()));
    triangles.push_back(t);
  }

  return bins;
}

void requireBakeableSize(const Mesh& mesh, const MeshNormalMapLayout& layout) {
  const int W = layout.width, H = layout.height;
  if (W < 1 || H < 1 || W > 16384 || H > 16384 || int64_t(W) * H > (int64_t(1) << 26))
    throw InputError(mesh.name + ": normal map size " + std::to_string(W) + "x" +
                     std::to_string(H) + " is out of range");
  if (mesh.uvs.empty()) throw InputError(mesh.name + ": no UVs to bake a normal map over");
}

// Bump's normal at a shading point, over a footprint of one texel, in the frame normalmap reads
// with.
struct TexelNormal {
  const HeightField& height;
  vec2 texelUv;
  // Finite differences over one texel (a default BumpSettings): the bake differentiates the
  // height itself, as bump's filtered lookup does where the map is magnified.
  heightshading::BumpSettings settings;

  vec3 operator()(ShadingPoint sp, bool* degenerate) const {
    sp.hasDifferentials = true;
    sp.dudx = texelUv.x;
    sp.dvdy = texelUv.y;
    sp.dudy = sp.dvdx = 0.0f;
    vec3 normal, tangent;
    if (heightshading::bumpNormal(height, sp, settings, &normal, &tangent) !=
        heightshading::BumpResult::kBumped) {
      *degenerate = true;  // bump shades these unbumped: so does a flat texel
      return vec3(0, 0, 1);
    }
    const vec3 t = tangentBasis(sp).toTangent(normal);
    const float len = glm::length(t);
    return len > 0 && std::isfinite(len) ? t / len : vec3(0, 0, 1);
  }
};

// Affine in uv: one shading point, moved to each texel's uv. Returns the degenerate texels.
size_t bakeTile(const Mesh& world, const MeshNormalMapLayout& layout, const TexelNormal& normalAt,
                std::vector<vec3>* normals) {
  const int W = layout.width, H = layout.height;
  tbb::combinable<size_t> degenerateCount([] { return size_t(0); });
  const ShadingPoint templ = shadingPointOnMesh(world, 0, 1.0f / 3.0f, 1.0f / 3.0f);
  tbb::parallel_for(tbb::blocked_range<int>(0, H), [&](const tbb::blocked_range<int>& rows) {
    throwIfStopRequested("baking a normal map");
    for (int y = rows.begin(); y != rows.end(); ++y)
      for (int x = 0; x < W; ++x) {
        ShadingPoint sp = templ;
        sp.uv = layout.origin + vec2((x + 0.5f) / W, (y + 0.5f) / H) * layout.extent;
        bool degenerate = false;
        (*normals)[size_t(y) * W + x] = normalAt(sp, &degenerate);
        degenerateCount.local() += degenerate;
      }
  });
  return degenerateCount.combine(std::plus<size_t>());
}

// Rasterises the triangles in texel space: each texel whose centre some triangle covers gets
// the normalised sum of their normals and is marked Hit. Returns the degenerate texels.
size_t rasteriseTexels(const Mesh& world, const MeshNormalMapLayout& layout,
                       const TexelNormal& normalAt, std::vector<vec3>* normals,
                       std::vector<TexelState>* state) {
  const int W = layout.width, H = layout.height;
  tbb::combinable<size_t> degenerateCount([] { return size_t(0); });
  const TexelBins bins = binTexelTriangles(world, layout);
  constexpr int kCell = TexelBins::kCell;
  tbb::parallel_for(tbb::blocked_range<int>(0, H), [&](const tbb::blocked_range<int>& rows) {
    throwIfStopRequested("baking a normal map");
    for (int y = rows.begin(); y != rows.end(); ++y)
      for (int x = 0; x < W; ++x) {
        const auto& candidates = bins.cells[size_t(y / kCell) * bins.cellsX + x / kCell];
        const glm::vec2 p(x + 0.5f, y + 0.5f);
        vec3 sum(0.0f);
        int count = 0;
        bool degenerate = false;
        for (uint32_t k : candidates) {
          const TexelTriangle& t = bins.triangles[k];
          float b1, b2;
          if (p.x < t.lo.x || p.x > t.hi.x || p.y < t.lo.y || p.y > t.hi.y ||
              !inside(t, p, &b1, &b2))
            continue;
          sum += normalAt(shadingPointOnMesh(world, t.prim, b1, b2), &degenerate);
          ++count;
        }
        if (count == 0) continue;
        const size_t i = size_t(y) * W + x;
        const float len = glm::length(sum);
        (*normals)[i] = len > 0 ? sum / len : vec3(0, 0, 1);
        (*state)[i] = TexelState::Hit;
        degenerateCount.local() += degenerate;
      }
  });
  return degenerateCount.combine(std::plus<size_t>());
}

}  // namespace

MeshNormalMap bakeMeshNormalMap(const Mesh& mesh, const glm::mat4& toWorld,
                                const HeightField& height, const MeshNormalMapLayout& layout,
                                int padding) {
  requireBakeableSize(mesh, layout);
  const int W = layout.width, H = layout.height;
  // The mesh in world space exactly as the renderer shades it (geometry/scene_geometry.h
  // flattens a mesh with one instance the same way).
  const Mesh world = meshToWorld(mesh, toWorld);
  const TexelNormal normalAt{height, layout.extent / vec2(W, H), {}};

  MeshNormalMap out;
  out.layout = layout;
  out.normals.assign(size_t(W) * H, vec3(0, 0, 1));
  if (layout.kind == MeshNormalMapLayout::Kind::Tile) {
    out.degenerateTexels = bakeTile(world, layout, normalAt, &out.normals);
    out.coveredTexels = size_t(W) * H;
    return out;
  }

  std::vector<TexelState> state(size_t(W) * H, TexelState::Uncovered);
  out.degenerateTexels = rasteriseTexels(world, layout, normalAt, &out.normals, &state);
  for (TexelState s : state) out.coveredTexels += s == TexelState::Hit;
  dilate(W, H, state, padding, &out.normals);
  for (auto& n : out.normals) {
    const float len = glm::length(n);
    n = len > 0 && std::isfinite(len) ? n / len : vec3(0, 0, 1);
  }
  return out;
}

CachedMeshNormalMap cachedMeshNormalMapFor(const Mesh& mesh, const glm::mat4& toWorld,
                                           const HeightField& height, int density,
                                           const std::string& extraKey) {
  constexpr int kPadding = 16;
  CachedMeshNormalMap result;
  result.layout = meshNormalMapLayout(mesh, height, density);
  const MeshNormalMapLayout& l = result.layout;
  std::string key =
      "meshnormalmap-v" + std::to_string(kFormatVersion) + "|" + heightFieldCacheKey(height) + "|" +
      extraKey + "|" + std::to_string(int(l.kind)) + "|" + std::to_string(l.width) + "x" +
      std::to_string(l.height) + "|" + fmt(l.origin.x) + "," + fmt(l.origin.y) + "|" +
      fmt(l.extent.x) + "," + fmt(l.extent.y) + "|pad" + std::to_string(kPadding) + "|";
  // The geometry as bytes: any change to the mesh or its placement is a new map.
  appendBytes(&key, mesh.positions);
  appendBytes(&key, mesh.normals);
  appendBytes(&key, mesh.uvs);
  appendBytes(&key, mesh.tangents);
  appendBytes(&key, mesh.indices);
  key.append(reinterpret_cast<const char*>(&toWorld[0][0]), sizeof(glm::mat4));
  const fs::path file =
      fs::path(reliefCacheDir("normalmaps")) / ("nm-mesh-" + hexHash(key) + ".png");
  result.path = file.string();
  // One writer per process at a time; across processes the atomic rename keeps readers safe.
  static std::mutex mutex;
  std::lock_guard<std::mutex> lock(mutex);
  std::string why;
  if (fs::exists(file)) {
    if (cacheEntryValid(result.path, key, &why)) return result;
    warnOnce(result.path + ": cached mesh normal map is " + why + "; rebuilding it");
  }
  const MeshNormalMap map = bakeMeshNormalMap(mesh, toWorld, height, l, kPadding);
  std::vector<float> encoded(map.normals.size() * 3);
  for (size_t i = 0; i < map.normals.size(); ++i)
    for (int c = 0; c < 3; ++c) encoded[3 * i + c] = 0.5f * (map.normals[i][c] + 1.0f);
  OIIO::ImageBuf image(OIIO::ImageSpec(l.width, l.height, 3, OIIO::TypeFloat));
  image.set_pixels(OIIO::ROI(0, l.width, 0, l.height, 0, 1, 0, 3), OIIO::TypeFloat, encoded.data());
  writeNormalMap(image, result.path, 16, key);
  return result;
}

}  // namespace relief
