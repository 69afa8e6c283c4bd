#include "relief/dicing.h"

#include <cstring>
#include <unordered_map>

namespace relief {

namespace {

struct VertexKeyHash {
  size_t operator()(const glm::vec3& p) const {
    uint32_t b[3];
    std::memcpy(b, &p, sizeof b);
    return size_t(b[0]) * 73856093u ^ size_t(b[1]) * 19349663u ^ size_t(b[2]) * 83492791u;
  }
};
struct VertexKeyEq {
  bool operator()(const glm::vec3& a, const glm::vec3& b) const {
    return std::memcmp(&a, &b, sizeof a) == 0;
  }
};

class Dicer {
 public:
  Dicer(const Mesh& base, const HeightField& height, const Camera& camera,
        const DicingOptions& options)
      : base_(base), height_(height), camera_(camera), options_(options), out_() {
    out_.name = base.name + " (diced)";
    out_.material = base.material;
    out_.positions = base.positions;
    out_.normals = base.normals;
    out_.uvs = base.uvs;
    if (out_.uvs.empty()) out_.uvs.assign(base.positions.size(), glm::vec2(0));
    if (out_.normals.empty()) out_.normals.assign(base.positions.size(), glm::vec3(0));
    feature_ = std::max(height.featureSize(), 1e-7f);
  }

  bool run(size_t budget, Mesh* result) {
    struct Tri {
      uint32_t v[3];
      int depth;
    };
    std::vector<Tri> work;
    for (size_t t = 0; t < base_.triangleCount(); ++t)
      work.push_back(
          {{base_.indices[3 * t], base_.indices[3 * t + 1], base_.indices[3 * t + 2]}, 0});
    while (!work.empty()) {
      const Tri tri = work.back();
      work.pop_back();
      int mid[3];
      int splits = 0;
      for (int e = 0; e < 3; ++e) {
        mid[e] = tri.depth < options_.maxDepth ? midpoint(tri.v[e], tri.v[(e + 1) % 3]) : -1;
        splits += mid[e] >= 0;
      }
      const uint32_t a = tri.v[0], b = tri.v[1], c = tri.v[2];
      const int d = tri.depth + 1;
      if (splits == 0) {
        out_.indices.insert(out_.indices.end(), {a, b, c});
        if (out_.indices.size() / 3 > budget) return false;
        continue;
      }
      if (splits == 3) {
        const uint32_t ab = uint32_t(mid[0]), bc = uint32_t(mid[1]), ca = uint32_t(mid[2]);
        work.push_back({{a, ab, ca}, d});
        work.push_back({{ab, b, bc}, d});
        work.push_back({{ca, bc, c}, d});
        work.push_back({{ab, bc, ca}, d});
        continue;
      }
      // Rotate so the split edges come first: edge 0 always splits.
      int r = 0;
      if (splits == 1)
        r = mid[0] >= 0 ? 0 : mid[1] >= 0 ? 1 : 2;
      else
        r = mid[0] < 0 ? 1 : mid[1] < 0 ? 2 : 0;  // two splits: edges r and r+1 split
      const uint32_t v0 = tri.v[r], v1 = tri.v[(r + 1) % 3], v2 = tri.v[(r + 2) % 3];
      const uint32_t m01 = uint32_t(mid[r]);
      if (splits == 1) {
        work.push_back({{v0, m01, v2}, d});
        work.push_back({{m01, v1, v2}, d});
      } else {
        const uint32_t m12 = uint32_t(mid[(r + 1) % 3]);
        work.push_back({{v0, m01, v2}, d});
        work.push_back({{m01, v1, m12}, d});
        work.push_back({{m01, m12, v2}, d});
      }
    }
    displace();
    *result = std::move(out_);
    return true;
  }

 private:
  // Projected length of an edge in pixels (distance-based and coarser when off screen).
  float edgePixels(const glm::vec3& p, const glm::vec3& q) const {
    glm::vec2 fp, fq;
    const bool inP = camera_.project(p, &fp), inQ = camera_.project(q, &fq);
    const float w = float(camera_.width()), h = float(camera_.height());
    auto onScreen = [&](const glm::vec2& f) {
      return f.x >= -0.1f * w && f.x <= 1.1f * w && f.y >= -0.1f * h && f.y <= 1.1f * h;
    };
    if (inP && inQ && (onScreen(fp) || onScreen(fq))) return glm::length(fp - fq);
    const float dist = std::max(
        1e-6f, std::min(glm::length(p - camera_.position()), glm::length(q - camera_.position())));
    return glm::length(p - q) / (dist * camera_.pixelSpread()) / options_.offscreenFactor;
  }

  // The midpoint vertex of edge (i, j), created once per edge; -1 when the edge stays whole.
  int midpoint(uint32_t i, uint32_t j) {
    const uint64_t key = i < j ? (uint64_t(i) << 32 | j) : (uint64_t(j) << 32 | i);
    auto it = midpoints_.find(key);
    if (it != midpoints_.end()) return it->second;
    // Canonical order so both sides compute bit-identical midpoints.
    const uint32_t lo = std::min(i, j), hi = std::max(i, j);
    const glm::vec3 p = out_.positions[lo], q = out_.positions[hi];
    const glm::vec2 uvp = out_.uvs[lo], uvq = out_.uvs[hi];
    int result = -1;
    const bool pixelsNeed = edgePixels(p, q) > options_.rate;
    const bool heightNeeds = glm::length(uvp - uvq) > feature_;
    if (pixelsNeed && heightNeeds) {
      result = int(out_.positions.size());
      out_.positions.push_back(0.5f * (p + q));
      out_.uvs.push_back(0.5f * (uvp + uvq));
      out_.normals.push_back(0.5f * (out_.normals[lo] + out_.normals[hi]));
    }
    midpoints_.emplace(key, result);
    return result;
  }

  // Moves every vertex along its (interpolated, normalised) normal by h(u,v), welding copies
  // that share a position (UV seams) so they move identically, then recomputes normals from
  // the displaced triangles.
  void displace() {
    std::unordered_map<glm::vec3, uint32_t, VertexKeyHash, VertexKeyEq> canonical;
    std::vector<uint32_t> canon(out_.positions.size());
    for (uint32_t v = 0; v < out_.positions.size(); ++v)
      canon[v] = canonical.emplace(out_.positions[v], v).first->second;
    std::vector<glm::vec3> displaced(out_.positions.size());
    out_.heights.assign(out_.positions.size(), 0.0f);
    for (uint32_t v = 0; v < out_.positions.size(); ++v) {
      if (canon[v] != v) continue;
      glm::vec3 n = out_.normals[v];
      const float len = glm::length(n);
      n = len > 0 ? n / len : glm::vec3(0);
      // A point lookup: the surface must pass through h exactly (a filtered value would
      // shrink procedural crests), and dicing never goes finer than one feature anyway.
      const float h = height_.eval(out_.uvs[v], glm::vec2(0), glm::vec2(0));
      out_.heights[v] = std::isfinite(h) ? h : 0.0f;
      displaced[v] = out_.positions[v] + out_.heights[v] * n;
    }
    for (uint32_t v = 0; v < out_.positions.size(); ++v) out_.heights[v] = out_.heights[canon[v]];
    // Shading normals: the smooth base normal turned by what displacement did to the facets,
    // n = normalize(n_smooth + n_displaced − n_flat), with n_displaced and n_flat the
    // area-weighted facet normals after and before displacing. A zero height therefore gives
    // back the smooth shading of the base mesh instead of its diced flat facets.
    auto facetNormals = [&](const std::vector<glm::vec3>& positions) {
      std::vector<glm::vec3> accum(positions.size(), glm::vec3(0));
      for (size_t t = 0; t + 2 < out_.indices.size(); t += 3) {
        const uint32_t a = out_.indices[t], b = out_.indices[t + 1], c = out_.indices[t + 2];
        const glm::vec3 fn = glm::cross(positions[b] - positions[a], positions[c] - positions[a]);
        if (!std::isfinite(fn.x + fn.y + fn.z)) continue;
        accum[canon[a]] += fn;
        accum[canon[b]] += fn;
        accum[canon[c]] += fn;
      }
      for (auto& n : accum) {
        const float len = glm::length(n);
        n = len > 0 ? n / len : glm::vec3(0);
      }
      return accum;
    };
    const std::vector<glm::vec3> flat = facetNormals(out_.positions);
    for (uint32_t v = 0; v < out_.positions.size(); ++v) out_.positions[v] = displaced[canon[v]];
    const std::vector<glm::vec3> bumped = facetNormals(out_.positions);
    for (uint32_t v = 0; v < out_.positions.size(); ++v) {
      const uint32_t c = canon[v];
      glm::vec3 smooth = out_.normals[c];
      const float sl = glm::length(smooth);
      smooth = sl > 0 ? smooth / sl : flat[c];
      glm::vec3 n = smooth + bumped[c] - flat[c];
      const float len = glm::length(n);
      out_.normals[v] = len > 1e-6f && std::isfinite(len)
                            ? n / len
                            : (glm::length(bumped[c]) > 0 ? bumped[c] : glm::vec3(0, 1, 0));
    }
    out_.tangents.clear();  // recomputed by the caller if needed
  }

  const Mesh& base_;
  const HeightField& height_;
  const Camera& camera_;
  DicingOptions options_;
  Mesh out_;
  float feature_;
  std::unordered_map<uint64_t, int> midpoints_;
};

}  // namespace

bool diceAndDisplace(const Mesh& worldMesh, const HeightField& height, const Camera& camera,
                     const DicingOptions& options, size_t triangleBudget, Mesh* out) {
  Dicer dicer(worldMesh, height, camera, options);
  return dicer.run(triangleBudget, out);
}

}  // namespace relief
