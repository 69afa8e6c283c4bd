#include "relief/dicing.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <memory>
#include <unordered_map>

namespace relief {

namespace {

// The bytes the dicer's own tables hold, and their peak (single-threaded: plain counters).
struct ByteCounter {
  size_t current = 0, peak = 0;
};

template <class T>
struct Counted {
  using value_type = T;
  ByteCounter* counter;
  explicit Counted(ByteCounter* c) noexcept : counter(c) {}
  template <class U>
  Counted(const Counted<U>& other) noexcept : counter(other.counter) {}
  T* allocate(size_t n) {
    T* p = std::allocator<T>().allocate(n);
    counter->current += n * sizeof(T);
    counter->peak = std::max(counter->peak, counter->current);
    return p;
  }
  void deallocate(T* p, size_t n) noexcept {
    counter->current -= n * sizeof(T);
    std::allocator<T>().deallocate(p, n);
  }
  template <class U>
  bool operator==(const Counted<U>& other) const noexcept {
    return counter == other.counter;
  }
  template <class U>
  bool operator!=(const Counted<U>& other) const noexcept {
    return counter != other.counter;
  }
};

template <class T>
using CountedVector = std::vector<T, Counted<T>>;
template <class K, class V, class Hash = std::hash<K>, class Eq = std::equal_to<K>>
using CountedMap = std::unordered_map<K, V, Hash, Eq, Counted<std::pair<const K, V>>>;

// Positions compared by value: -0 and +0 are one point.
struct PositionHash {
  size_t operator()(const glm::vec3& p) const {
    const glm::vec3 q = p + glm::vec3(0.0f);  // -0 + 0 = +0
    uint32_t b[3];
    std::memcpy(b, &q, sizeof b);
    return size_t(b[0]) * 73856093u ^ size_t(b[1]) * 19349663u ^ size_t(b[2]) * 83492791u;
  }
};
struct PositionEq {
  bool operator()(const glm::vec3& a, const glm::vec3& b) const { return a == b; }
};

uint64_t pairKey(uint32_t a, uint32_t b) {
  return a < b ? (uint64_t(a) << 32 | b) : (uint64_t(b) << 32 | a);
}

constexpr uint32_t kNone = ~0u;

// One welded edge: what both copies of it (UV seams) decide from.
struct Edge {
  uint64_t firstCopy = 0;  // the copy (vertex pair) that made the midpoint `mid`
  float uvLength = 0;      // the longest of its copies' UV lengths
  uint32_t mid = kNone;    // the welded midpoint once split
  uint16_t level = 0;      // halvings since a base edge (inner edges: see run())
  enum State : uint8_t { Undecided, Split, Kept, AtMaxDepth } state = Undecided;
  // Triangles on each side of it (two inside a closed surface, one on a border), and how many
  // of them are done with it (split it, or were output with it whole): then it is retired.
  uint8_t sides = 0, done = 0;
};

class Dicer {
 public:
  Dicer(const Mesh& base, const HeightField& height, const Camera& camera,
        const DicingOptions& options)
      : base_(base),
        height_(height),
        camera_(camera),
        options_(options),
        canon_(Counted<uint32_t>(&bytes_)),
        direction_(Counted<glm::vec3>(&bytes_)),
        displaced_(Counted<glm::vec3>(&bytes_)),
        vertexHeight_(Counted<float>(&bytes_)),
        edges_(Counted<std::pair<const uint64_t, Edge>>(&bytes_)),
        copyMidpoints_(Counted<std::pair<const uint64_t, uint32_t>>(&bytes_)),
        work_(Counted<Tri>(&bytes_)),
        edgePixels_(Counted<float>(&bytes_)) {
    out_.name = base.name + " (diced)";
    out_.material = base.material;
    out_.positions = base.positions;
    out_.normals = base.normals;
    out_.uvs = base.uvs;
    hasNormals_ = !base.normals.empty();
    if (out_.uvs.empty()) out_.uvs.assign(base.positions.size(), glm::vec2(0));
    if (!hasNormals_) out_.normals = weldedVertexNormals(base);
    feature_ = std::max(height.featureSize(), 1e-7f);

    // Weld the base vertices by position; each welded point moves along the normalised sum
    // of its copies' normals, by the height at its first copy's UV.
    const size_t n = base.positions.size();
    canon_.resize(n);
    direction_.assign(n, glm::vec3(0));
    displaced_.resize(n);
    vertexHeight_.assign(n, 0.0f);
    {
      CountedMap<glm::vec3, uint32_t, PositionHash, PositionEq> first{
          Counted<std::pair<const glm::vec3, uint32_t>>(&bytes_)};
      for (uint32_t v = 0; v < n; ++v)
        canon_[v] = first.emplace(out_.positions[v], v).first->second;
    }
    for (uint32_t v = 0; v < n; ++v) direction_[canon_[v]] += unit(out_.normals[v]);
    for (uint32_t v = 0; v < n; ++v) {
      if (canon_[v] != v) continue;
      glm::vec3 d = unit(direction_[v]);
      if (d == glm::vec3(0)) d = unit(out_.normals[v]);  // opposite copies cancelled
      direction_[v] = d;
      displace(v);
    }
    // Base edges: the longest UV length of any copy.
    for (size_t t = 0; t < base.triangleCount(); ++t)
      for (int e = 0; e < 3; ++e) {
        const uint32_t i = base.indices[3 * t + e], j = base.indices[3 * t + (e + 1) % 3];
        Edge& edge = edges_[pairKey(canon_[i], canon_[j])];
        edge.uvLength = std::max(edge.uvLength, glm::length(out_.uvs[i] - out_.uvs[j]));
        edge.sides = uint8_t(std::min(edge.sides + 1, 255));
      }
  }

  bool run(size_t budget, Mesh* result, DicedMeshReport* report) {
    report_ = report;
    for (size_t t = 0; t < base_.triangleCount(); ++t)
      work_.push_back(
          {{base_.indices[3 * t], base_.indices[3 * t + 1], base_.indices[3 * t + 2]}, 0});
    while (!work_.empty()) {
      const Tri tri = work_.back();
      work_.pop_back();
      int mid[3];
      int splits = 0, splitLevel = 0;
      uint64_t key[3];
      for (int e = 0; e < 3; ++e) {
        key[e] = pairKey(canon_[tri.v[e]], canon_[tri.v[(e + 1) % 3]]);
        mid[e] = midpoint(tri.v[e], tri.v[(e + 1) % 3], key[e], &splitLevel);
        splits += mid[e] >= 0;
      }
      // This side is done with the edges it splits, and with all three when output whole.
      for (int e = 0; e < 3; ++e)
        if (splits == 0 || mid[e] >= 0) retireSide(key[e]);
      const uint32_t a = tri.v[0], b = tri.v[1], c = tri.v[2];
      const int d = tri.depth + 1;
      // Inner edges rank with the halves of the edges split: one level below the deepest.
      // (Each edge splits once, so each level holds finitely many edges: dicing ends.)
      const int inner = splitLevel + 1;
      if (splits == 0) {
        out_.indices.insert(out_.indices.end(), {a, b, c});
        if (out_.indices.size() / 3 > budget) return false;
        continue;
      }
      if (splits == 3) {
        const uint32_t ab = uint32_t(mid[0]), bc = uint32_t(mid[1]), ca = uint32_t(mid[2]);
        innerEdge(ab, bc, inner);
        innerEdge(bc, ca, inner);
        innerEdge(ca, ab, inner);
        work_.push_back({{a, ab, ca}, d});
        work_.push_back({{ab, b, bc}, d});
        work_.push_back({{ca, bc, c}, d});
        work_.push_back({{ab, bc, ca}, d});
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
      innerEdge(m01, v2, inner);
      if (splits == 1) {
        work_.push_back({{v0, m01, v2}, d});
        work_.push_back({{m01, v1, v2}, d});
      } else {
        const uint32_t m12 = uint32_t(mid[(r + 1) % 3]);
        innerEdge(m01, m12, inner);
        work_.push_back({{v0, m01, v2}, d});
        work_.push_back({{m01, v1, m12}, d});
        work_.push_back({{m01, m12, v2}, d});
      }
    }
    if (report) {
      report->onScreenEdgePixels.assign(edgePixels_.begin(), edgePixels_.end());
      report->atMaxDepth = atMaxDepth_;
    }
    // The decisions are done with (edges left are those of open or non-manifold borders):
    // free them before the normals need their arrays.
    CountedVector<float>(edgePixels_.get_allocator()).swap(edgePixels_);
    CountedMap<uint64_t, Edge>(edges_.get_allocator()).swap(edges_);
    CountedMap<uint64_t, uint32_t>(copyMidpoints_.get_allocator()).swap(copyMidpoints_);
    CountedVector<Tri>(work_.get_allocator()).swap(work_);
    finish();
    if (report) report->peakBytes = bytes_.peak;
    *result = std::move(out_);
    return true;
  }

 private:
  struct Tri {
    uint32_t v[3];
    int depth;
  };

  static glm::vec3 unit(const glm::vec3& v) {
    const float len = glm::length(v);
    return len > 0 && std::isfinite(len) ? v / len : glm::vec3(0);
  }

  // Moves welded vertex v along its direction by h at its UV.
  void displace(uint32_t v) {
    // A point lookup: the surface must pass through h exactly (a filtered value would
    // shrink procedural crests).
    const float h = height_.eval(out_.uvs[v], glm::vec2(0), glm::vec2(0));
    vertexHeight_[v] = std::isfinite(h) ? h : 0.0f;
    // Midpoints carry the linear interpolation of their ends' directions: normalised here.
    displaced_[v] = out_.positions[v] + vertexHeight_[v] * unit(direction_[v]);
  }

  uint32_t addVertex(const glm::vec3& p, const glm::vec2& uv, const glm::vec3& normal,
                     uint32_t canonical) {
    const uint32_t v = uint32_t(out_.positions.size());
    out_.positions.push_back(p);
    out_.uvs.push_back(uv);
    out_.normals.push_back(normal);
    canon_.push_back(canonical == kNone ? v : canonical);
    direction_.push_back(glm::vec3(0));
    displaced_.push_back(glm::vec3(0));
    vertexHeight_.push_back(0.0f);
    return v;
  }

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

  // Decides a welded edge from what its copies share.
  void decide(Edge& e, uint32_t ci, uint32_t cj) const {
    const bool hidesRelief =
        e.uvLength > feature_ && edgePixels(out_.positions[ci], out_.positions[cj]) > options_.rate;
    const bool renderedLong = edgePixels(displaced_[ci], displaced_[cj]) > options_.rate;
    if (!hidesRelief && !renderedLong)
      e.state = Edge::Kept;
    else
      e.state = e.level < options_.maxDepth ? Edge::Split : Edge::AtMaxDepth;
  }

  // The midpoint vertex of this copy (i, j) of the welded edge `key`; -1 when the edge stays
  // whole. A split raises *splitLevel to the edge's level.
  int midpoint(uint32_t i, uint32_t j, uint64_t key, int* splitLevel) {
    const uint32_t ci = canon_[i], cj = canon_[j];
    // Every edge of a queued triangle has its entry: base edges, halves and inner edges are
    // entered when they are made, and retired only once no triangle holds them.
    // (References into an unordered_map survive rehashing.)
    Edge& e = edges_[key];
    if (e.state == Edge::Undecided) decide(e, ci, cj);
    if (e.state != Edge::Split) return -1;
    *splitLevel = std::max(*splitLevel, int(e.level));
    const uint64_t copy = pairKey(i, j);
    const glm::vec2 uv = 0.5f * (out_.uvs[i] + out_.uvs[j]);
    const glm::vec3 normal = 0.5f * (out_.normals[i] + out_.normals[j]);
    if (e.mid == kNone) {
      // The welded midpoint, from the welded ends (bit-identical for every copy).
      const glm::vec3 p = 0.5f * (out_.positions[ci] + out_.positions[cj]);
      const uint32_t m = addVertex(p, uv, normal, kNone);
      direction_[m] = 0.5f * (direction_[ci] + direction_[cj]);
      displace(m);
      e.mid = m;
      e.firstCopy = copy;
      Edge half;
      half.uvLength = 0.5f * e.uvLength;
      half.level = uint16_t(e.level + 1);
      half.sides = e.sides;  // each side of the edge is a side of both halves
      edges_.emplace(pairKey(ci, m), half);
      edges_.emplace(pairKey(m, cj), half);
      return int(m);
    }
    if (copy == e.firstCopy) return int(e.mid);
    // Another copy (the other side of a seam): its own UV and normal, the shared position.
    auto [it, inserted] = copyMidpoints_.try_emplace(copy, kNone);
    if (inserted) it->second = addVertex(out_.positions[e.mid], uv, normal, e.mid);
    return int(it->second);
  }

  // An edge made inside a triangle by splitting it: one copy only.
  void innerEdge(uint32_t a, uint32_t b, int level) {
    Edge e;
    e.uvLength = glm::length(out_.uvs[a] - out_.uvs[b]);
    e.level = uint16_t(std::min(level, 0xffff));
    e.sides = 2;  // the two triangles the split made on either side of it
    auto [it, inserted] = edges_.emplace(pairKey(canon_[a], canon_[b]), e);
    if (!inserted) it->second.sides = uint8_t(std::min(it->second.sides + 2, 255));  // coincident
  }

  // One triangle is done with the edge; once all are, its length is recorded (if it stayed
  // whole) and its entry freed, so the table holds only the edges still in the work list.
  void retireSide(uint64_t key) {
    auto it = edges_.find(key);
    Edge& e = it->second;
    if (++e.done < e.sides) return;
    if (e.state != Edge::Split && report_) record(key, e);
    edges_.erase(it);
  }

  // Achieved length of an edge left whole, if on screen: both ends in front of the camera,
  // one inside the frame.
  void record(uint64_t key, const Edge& e) {
    const uint32_t i = uint32_t(key >> 32), j = uint32_t(key);
    const float w = float(camera_.width()), h = float(camera_.height());
    auto inFrame = [&](const glm::vec2& f) { return f.x >= 0 && f.x <= w && f.y >= 0 && f.y <= h; };
    glm::vec2 fi, fj;
    if (!camera_.project(displaced_[i], &fi) || !camera_.project(displaced_[j], &fj)) return;
    if (!inFrame(fi) && !inFrame(fj)) return;
    // The function the decision used, on the same points: within the rate unless capped.
    const float px = edgePixels(displaced_[i], displaced_[j]);
    edgePixels_.push_back(px);
    if (e.state == Edge::AtMaxDepth && px > options_.rate) ++atMaxDepth_;
  }

  // Moves every copy to its welded point's displaced position, then the shading normals.
  void finish() {
    const size_t n = out_.positions.size();
    out_.heights.resize(n);
    for (size_t v = 0; v < n; ++v) out_.heights[v] = vertexHeight_[canon_[v]];
    // Shading normals: each copy's smooth normal turned by what displacement did to the
    // facets, n = normalize(n_smooth + n_displaced − n_flat), with n_displaced and n_flat the
    // welded, area-weighted facet normals after and before displacing. A zero height gives
    // back the base mesh's smooth shading (hard edges stay hard) instead of diced facets.
    auto facetNormals = [&](const std::vector<glm::vec3>& positions) {
      CountedVector<glm::vec3> accum(n, glm::vec3(0), Counted<glm::vec3>(&bytes_));
      for (size_t t = 0; t + 2 < out_.indices.size(); t += 3) {
        const uint32_t a = out_.indices[t], b = out_.indices[t + 1], c = out_.indices[t + 2];
        const glm::vec3 fn = glm::cross(positions[b] - positions[a], positions[c] - positions[a]);
        if (!std::isfinite(fn.x + fn.y + fn.z)) continue;
        accum[canon_[a]] += fn;
        accum[canon_[b]] += fn;
        accum[canon_[c]] += fn;
      }
      for (auto& v : accum) v = unit(v);
      return accum;
    };
    const CountedVector<glm::vec3> flat = facetNormals(out_.positions);
    for (size_t v = 0; v < n; ++v) out_.positions[v] = displaced_[canon_[v]];
    if (!hasNormals_) {
      out_.normals.clear();  // shaded flat, like the base mesh without normals
    } else {
      const CountedVector<glm::vec3> bumped = facetNormals(out_.positions);
      for (size_t v = 0; v < n; ++v) {
        const uint32_t c = canon_[v];
        glm::vec3 smooth = unit(out_.normals[v]);
        if (smooth == glm::vec3(0)) smooth = flat[c];
        const glm::vec3 nv = smooth + bumped[c] - flat[c];
        const float len = glm::length(nv);
        out_.normals[v] = len > 1e-6f && std::isfinite(len)
                              ? nv / len
                              : (glm::length(bumped[c]) > 0 ? bumped[c] : glm::vec3(0, 1, 0));
      }
    }
    out_.tangents.clear();  // recomputed by the caller if needed
  }

  const Mesh& base_;
  const HeightField& height_;
  const Camera& camera_;
  DicingOptions options_;
  ByteCounter bytes_;  // declared before the tables it counts
  Mesh out_;
  bool hasNormals_ = true;
  float feature_ = 0;
  // Per vertex of out_ (direction_, displaced_ and vertexHeight_ at welded vertices only).
  CountedVector<uint32_t> canon_;  // the welded vertex: the first at this position
  CountedVector<glm::vec3> direction_;
  CountedVector<glm::vec3> displaced_;
  CountedVector<float> vertexHeight_;
  CountedMap<uint64_t, Edge> edges_;              // welded vertex pair → decision
  CountedMap<uint64_t, uint32_t> copyMidpoints_;  // further copies' midpoints (seams)
  CountedVector<Tri> work_;
  DicedMeshReport* report_ = nullptr;
  CountedVector<float> edgePixels_;  // achieved lengths of the retired on-screen edges
  size_t atMaxDepth_ = 0;
};

// Nearest rank: the smallest value with at least p of the values at or below it.
float percentile(std::vector<float>& values, double p) {
  if (values.empty()) return 0;
  size_t rank = size_t(std::ceil(p * double(values.size())));
  rank = std::clamp<size_t>(rank, 1, values.size());
  std::nth_element(values.begin(), values.begin() + (rank - 1), values.end());
  return values[rank - 1];
}

std::string formatNumber(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", v);
  return buf;
}

}  // namespace

bool diceAndDisplace(const Mesh& worldMesh, const HeightField& height, const Camera& camera,
                     const DicingOptions& options, size_t triangleBudget, Mesh* out,
                     DicedMeshReport* report) {
  Dicer dicer(worldMesh, height, camera, options);
  return dicer.run(triangleBudget, out, report);
}

void summariseEdgePixels(std::vector<float> pixels, DicingStats* stats) {
  stats->edgesOnScreen = pixels.size();
  stats->edgesOverRate = size_t(std::count_if(pixels.begin(), pixels.end(),
                                              [&](float px) { return px > stats->rateRequested; }));
  stats->edgePxMax = pixels.empty() ? 0 : *std::max_element(pixels.begin(), pixels.end());
  stats->edgePxP99 = percentile(pixels, 0.99);
  stats->edgePxMedian = percentile(pixels, 0.5);
}

std::string dicingShortfall(const DicingStats& s, const std::string& method) {
  if (s.edgesOverRate == 0) return "";
  std::string why;
  if (s.edgesAtMaxDepth > 0)
    why += std::to_string(s.edgesAtMaxDepth) + " reached the maximum depth of " +
           std::to_string(s.maxDepth) + " halvings per edge (raise render.dicing_max_depth)";
  if (s.edgesOverRate > s.edgesAtMaxDepth) {
    if (!why.empty()) why += "; ";
    why += std::to_string(s.edgesOverRate - s.edgesAtMaxDepth) + " were left by the triangle " +
           "budget of " + std::to_string(s.maxTriangles) + ", which coarsened the rate to " +
           formatNumber(s.rateUsed) + " px (raise render.dicing_max_triangles)";
  }
  const std::string setting =
      method == "hybrid" ? "render.hybrid_dicing_rate" : "render.dicing_rate";
  return method + ": " + std::to_string(s.edgesOverRate) + " of " +
         std::to_string(s.edgesOnScreen) + " on-screen edges are longer than the requested " +
         setting + " of " + formatNumber(s.rateRequested) + " px (median " +
         formatNumber(s.edgePxMedian) + ", p99 " + formatNumber(s.edgePxP99) + ", max " +
         formatNumber(s.edgePxMax) + " px): " + why;
}

}  // namespace relief
