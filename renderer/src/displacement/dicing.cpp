#include "displacement/dicing.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>
#include <tbb/task_arena.h>
#include <tbb/task_group.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <memory>
#include <unordered_map>

#include "core/format.h"
#include "core/stop.h"
#include "displacement/parallax_predictor.h"

namespace relief {

namespace {

// The bytes the merge's own tables hold, and their peak (touched by one thread only).
struct ByteCounter {
  size_t current = 0, peak = 0;
  void add(size_t n) {
    current += n;
    peak = std::max(peak, current);
  }
  void remove(size_t n) { current -= n; }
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
    counter->add(n * sizeof(T));
    return p;
  }
  void deallocate(T* p, size_t n) noexcept {
    counter->remove(n * sizeof(T));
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

template <class V>
size_t capacityBytes(const V& v) {
  return v.capacity() * sizeof(typename V::value_type);
}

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
// A shared edge's length in fixed point: its midpoints after up to 30 halvings stay exact.
constexpr uint32_t kFracOne = 1u << 31;
constexpr int kMaxHalvings = 30;
// A piece is cut further while one of its split edges is longer than this many rates: pieces
// of at most a few thousand triangles, enough of them for every thread.
constexpr float kPieceRates = 32.0f;
// Estimated triangles diced between two merges (and pieces at most): bounds the buffers.
constexpr double kWindowTriangles = 65536;
constexpr size_t kWindowPieces = 4096;

glm::vec3 unit(const glm::vec3& v) {
  const float len = glm::length(v);
  return len > 0 && std::isfinite(len) ? v / len : glm::vec3(0);
}

// Coarse: kept whole by --relief auto's coarse rate (within it, but longer than the fine one).
enum class State : uint8_t { Undecided, Split, Kept, Coarse, AtMaxDepth };

// One copy of a vertex with its welded point's data (every copy of a point carries the same
// position, direction, displaced position and height, bit for bit).
struct Vertex {
  glm::vec2 uv{0};
  glm::vec3 normal{0};
  glm::vec4 color{1};  // the base's vertex colours and second UVs, interpolated like uv
  glm::vec2 uv1{0};
  glm::vec3 position{0}, direction{0}, displaced{0};
  float height = 0;
};

// Where a segment lies on an edge that other pieces hold too: a base edge (shared with the
// other base triangles around it) or an edge a plan cut inside one base triangle. Midpoints
// are named by (edge, position along it), so every side finds the same vertex.
struct Shared {
  uint32_t table = 0;  // base edge index, or the plan's edge index
  bool planEdge = false;
  bool owner = false;  // this side reaches the edge first: it makes the midpoints and records
  uint64_t copy = 0;   // this side's copy: its base vertex pair (0 on plan edges: one copy)
  // At the segment's two ends (the order depends on the holder, see Edge and PieceEdge):
  uint32_t frac[2] = {0, 0};  // the position along the edge, kFracOne long
  glm::vec2 ownerUv[2];       // the UV of the edge's first copy: where midpoints look h up
};

// A piece's corner: a base vertex or a vertex its base triangle's plan made.
struct Corner {
  Vertex v;
  uint32_t source = 0;  // base vertex index, or plan vertex index
  bool planned = false;
};

// A piece's edge from corner e to corner e + 1 (Shared ends in that order).
struct PieceEdge {
  float uvLength = 0;
  uint16_t level = 0;
  State state = State::Undecided;
  Shared shared;
};

// A triangle diced by one task, alone: a base triangle, or a part of a big one.
struct Piece {
  uint32_t triangle = 0;  // its base triangle
  Corner corner[3];
  PieceEdge edge[3];
  double estimate = 1;              // triangles it will make, roughly (window sizes)
  uint32_t planVerticesBefore = 0;  // its plan's vertices made before it, in dicing order
};

// A midpoint made on a shared edge: the merge finds or makes its global vertex.
struct Tag {
  uint32_t vertex = 0;  // the piece's local vertex
  uint32_t table = 0, frac = 0;
  bool planEdge = false, owner = false;
  uint64_t copy = 0;
};

// A vertex as the output mesh stores it (normal: final inside a piece, else the copy's smooth
// normal until every facet around the point is known).
struct VertexOut {
  glm::vec3 position, normal;
  glm::vec2 uv;
  float height;
  glm::vec4 color;
  glm::vec2 uv1;
};

// A facet's normals, before and after displacing, for a corner on the piece's boundary.
struct Contribution {
  uint32_t vertex;
  glm::vec3 flat, bumped;
};

// What dicing a piece made. Local vertices 0..2 are its corners, 3 + k is vertices[k].
struct DicedPiece {
  std::vector<VertexOut> vertices;
  std::vector<Tag> tags;  // of the vertices on shared edges, in vertex order
  std::vector<uint32_t> triangles;
  std::vector<Contribution> contributions;
  std::vector<float> edgePixels;
  size_t atMaxDepth = 0;
  double area = 0, fineArea = 0;  // of its triangles before displacement (DicedMeshReport)
  bool overBudget = false;
  size_t scratchBytes = 0;  // the dicer's tables at their peak (freed when it ends)
  size_t bytes() const {
    return capacityBytes(vertices) + capacityBytes(tags) + capacityBytes(triangles) +
           capacityBytes(contributions) + capacityBytes(edgePixels);
  }
};

// A big base triangle cut into pieces: the vertices the cuts made, then the pieces.
struct Plan {
  uint32_t triangle = 0;
  std::vector<VertexOut> vertices;
  std::vector<Tag> tags;  // one per vertex (all lie on shared edges)
  std::vector<Piece> pieces;
  uint32_t planEdges = 0;
  size_t bytes = 0;  // its arrays, and its dicer's tables while it planned
};

glm::vec3 finalNormal(const glm::vec3& copyNormal, const glm::vec3& flat, const glm::vec3& bumped) {
  // n = normalize(n_smooth + n_displaced − n_flat): the copy's smooth normal turned by what
  // displacement did to the welded facets around it.
  glm::vec3 smooth = unit(copyNormal);
  if (smooth == glm::vec3(0)) smooth = flat;
  const glm::vec3 nv = smooth + bumped - flat;
  const float len = glm::length(nv);
  return len > 1e-6f && std::isfinite(len)
             ? nv / len
             : (glm::length(bumped) > 0 ? bumped : glm::vec3(0, 1, 0));
}

bool finite(const glm::vec3& v) {
  return std::isfinite(v.x + v.y + v.z);
}

// What every piece reads: the camera, the options and the height field (thread-safe).
struct Context {
  const HeightField& height;
  const FilmProjection& camera;
  DicingOptions options;
  float feature = 0;
  bool normals = true;  // the base has normals (else the result has none)
  bool colors = false;  // the base has vertex colours (COLOR_0), and so has the result
  bool uvs1 = false;    // the base has a second UV set (TEXCOORD_1), and so has the result
  bool report = false;  // collect the achieved edge lengths
  size_t budget = 0;

  // Projected length of an edge in pixels (distance-based and coarser when off screen).
  float edgePixels(const glm::vec3& p, const glm::vec3& q) const {
    glm::vec2 fp(0), fq(0);
    const bool inP = camera.project(p, &fp), inQ = camera.project(q, &fq);
    const float w = float(camera.width()), h = float(camera.height());
    auto onScreen = [&](const glm::vec2& f) {
      return f.x >= -0.1f * w && f.x <= 1.1f * w && f.y >= -0.1f * h && f.y <= 1.1f * h;
    };
    if (inP && inQ && (onScreen(fp) || onScreen(fq))) return glm::length(fp - fq);
    const float dist = std::max(
        1e-6f, std::min(glm::length(p - camera.position()), glm::length(q - camera.position())));
    return glm::length(p - q) / (dist * camera.pixelSpread()) / options.offscreenFactor;
  }

  // The split rule (dicing.h), from what every copy of the edge shares; `uvA`, `uvB` are
  // where its ends look h up (the owner copy's UVs on shared edges).
  State decide(float uvLength, int level, const Vertex& a, const Vertex& b, glm::vec2 uvA,
               glm::vec2 uvB) const {
    const float before = uvLength > feature ? edgePixels(a.position, b.position) : 0.0f;
    const float after = edgePixels(a.displaced, b.displaced);
    // Longer than `rate` before displacement while hiding relief, or as rendered.
    auto longer = [&](float rate) { return before > rate || after > rate; };
    if (!longer(options.rate)) return State::Kept;
    if (options.autoPredictor && !longer(options.coarseRate) && !needsGeometry(a, b, uvA, uvB))
      return State::Coarse;
    return level < options.maxDepth ? State::Split : State::AtMaxDepth;
  }

  // Auto: would the relief along the edge move what the camera sees by more than the
  // threshold? The predictor at both ends and the midpoint bounds how many pixels a unit of
  // height moves; the height range is sampled along the edge, about a feature apart, in an
  // order both copies share, and stops as soon as it is enough.
  bool needsGeometry(const Vertex& a, const Vertex& b, glm::vec2 uvA, glm::vec2 uvB) const {
    const ParallaxPredictor& predictor = *options.autoPredictor;
    const float perHeight = std::max({predictor.pixelsPerHeight(a.position, unit(a.direction)),
                                      predictor.pixelsPerHeight(b.position, unit(b.direction)),
                                      predictor.pixelsPerHeight(0.5f * (a.position + b.position),
                                                                unit(a.direction + b.direction))});
    if (!(perHeight * predictor.heightRange() > options.autoThreshold)) return false;
    const float enough = options.autoThreshold / perHeight;
    float lo = std::min(a.height, b.height), hi = std::max(a.height, b.height);
    if (hi - lo > enough) return true;
    if (uvB.x < uvA.x || (uvB.x == uvA.x && uvB.y < uvA.y)) std::swap(uvA, uvB);
    constexpr int kMaxSteps = 16;
    const int steps = std::clamp(int(std::ceil(glm::length(uvB - uvA) / feature)), 1, kMaxSteps);
    for (int k = 1; k < steps; ++k) {
      const float h =
          height.eval(uvA + (float(k) / float(steps)) * (uvB - uvA), glm::vec2(0), glm::vec2(0));
      if (!std::isfinite(h)) continue;
      lo = std::min(lo, h);
      hi = std::max(hi, h);
      if (hi - lo > enough) return true;
    }
    return false;
  }

  // About how many pieces of `rate` a split edge ends in (a piece's size).
  float splitRates(float uvLength, int level, const Vertex& a, const Vertex& b) const {
    float px = edgePixels(a.displaced, b.displaced);
    if (uvLength > feature) px = std::max(px, edgePixels(a.position, b.position));
    const float halvings = std::ldexp(1.0f, std::max(0, options.maxDepth - level));
    return std::min(px / std::max(options.rate, 1e-6f), halvings);
  }

  // Moves a point along its direction by h at `uv`. A point lookup: the surface must pass
  // through h exactly (a filtered value would shrink procedural crests).
  void displace(const glm::vec2& uv, Vertex* v) const {
    const float h = height.eval(uv, glm::vec2(0), glm::vec2(0));
    v->height = std::isfinite(h) ? h : 0.0f;
    // Midpoints carry the linear interpolation of their ends' directions: normalised here.
    v->displaced = v->position + v->height * unit(v->direction);
  }
};

// Open addressing from a vertex pair to an edge index; a piece's edges are never erased.
class EdgeIndex {
 public:
  // The index stored for `key`, or `value` stored and returned when there was none.
  uint32_t findOrAdd(uint64_t key, uint32_t value, bool* added) {
    if (2 * (count_ + 1) > keys_.size()) grow();
    size_t i = slot(key);
    *added = keys_[i] == kEmpty;
    if (*added) {
      keys_[i] = key;
      values_[i] = value;
      ++count_;
    }
    return values_[i];
  }
  size_t bytes() const { return capacityBytes(keys_) + capacityBytes(values_); }

 private:
  static constexpr uint64_t kEmpty = ~uint64_t(0);  // pairKey never makes it
  size_t slot(uint64_t key) const {
    const size_t mask = keys_.size() - 1;
    size_t i = size_t((key * 0x9E3779B97F4A7C15ull) >> 20) & mask;
    while (keys_[i] != kEmpty && keys_[i] != key) i = (i + 1) & mask;
    return i;
  }
  void grow() {
    std::vector<uint64_t> keys;
    std::vector<uint32_t> values;
    keys.swap(keys_);
    values.swap(values_);
    keys_.assign(std::max<size_t>(64, 2 * keys.size()), kEmpty);
    values_.resize(keys_.size());
    for (size_t i = 0; i < keys.size(); ++i)
      if (keys[i] != kEmpty) {
        const size_t j = slot(keys[i]);
        keys_[j] = keys[i];
        values_[j] = values[i];
      }
  }
  std::vector<uint64_t> keys_;
  std::vector<uint32_t> values_;
  size_t count_ = 0;
};

// Refines one piece as the serial rule did (same stack order, same decisions), either to
// the end (dice) or only while it is big, handing the rest on as smaller pieces (plan).
// Edges are keyed by the piece's own vertex pair: inside a piece every point has one copy.
class PieceDicer {
 public:
  PieceDicer(const Context& ctx, const Piece& piece) : ctx_(ctx), piece_(piece) {
    for (int k = 0; k < 3; ++k) verts_.push_back(piece.corner[k].v);
    for (int e = 0; e < 3; ++e) {
      const uint32_t i = uint32_t(e), j = uint32_t((e + 1) % 3);
      const PieceEdge& pe = piece.edge[e];
      Edge edge;
      edge.uvLength = pe.uvLength;
      edge.level = pe.level;
      edge.state = pe.state;
      edge.sides = 1;
      edge.shared = true;
      edge.where = pe.shared;
      if (i > j) {  // Edge keeps its ends in (lower, higher) vertex order
        std::swap(edge.where.frac[0], edge.where.frac[1]);
        std::swap(edge.where.ownerUv[0], edge.where.ownerUv[1]);
      }
      add(pairKey(i, j), edge);
    }
  }

  void dice(DicedPiece* out) {
    out_ = out;
    work_.push_back({{0, 1, 2}, 0});
    while (!work_.empty()) {
      const Tri tri = work_.back();
      work_.pop_back();
      int mid[3];
      int splits = 0, splitLevel = 0;
      uint64_t key[3];
      uint32_t edge[3];
      for (int e = 0; e < 3; ++e) {
        const uint32_t i = tri.v[e], j = tri.v[(e + 1) % 3];
        key[e] = pairKey(i, j);
        edge[e] = findOrAdd(key[e]);
        mid[e] = midpoint(i, j, edge[e], &splitLevel, edges_[edge[e]].where.owner);
        splits += mid[e] >= 0;
      }
      // This side is done with the edges it splits, and with all three when output whole.
      for (int e = 0; e < 3; ++e)
        if (splits == 0 || mid[e] >= 0) retireSide(key[e], edge[e]);
      if (splits == 0) {
        out->triangles.insert(out->triangles.end(), {tri.v[0], tri.v[1], tri.v[2]});
        countArea(tri, edge, out);
        if (out->triangles.size() / 3 > ctx_.budget) {
          out->overBudget = true;
          break;
        }
        continue;
      }
      split(tri, mid, splits, splitLevel);
    }
    if (!out->overBudget) finishDice();
  }

  void plan(Plan* out) {
    plan_ = out;
    uint8_t owners = 0;
    for (int e = 0; e < 3; ++e) owners |= uint8_t(piece_.edge[e].shared.owner) << e;
    work_.push_back({{0, 1, 2}, owners});
    for (size_t step = 0; !work_.empty(); ++step) {
      if (step % 4096 == 0) throwIfStopRequested("dicing");  // a huge base triangle
      const Tri tri = work_.back();
      work_.pop_back();
      uint32_t edge[3];
      float rates = 0;
      for (int e = 0; e < 3; ++e) {
        const uint32_t i = tri.v[e], j = tri.v[(e + 1) % 3];
        edge[e] = findOrAdd(pairKey(i, j));
        Edge& ed = edges_[edge[e]];
        if (ed.state == State::Undecided) ed.state = decide(ed, i, j);
        if (ed.state == State::Split)
          rates = std::max(rates, ctx_.splitRates(ed.uvLength, ed.level, verts_[i], verts_[j]));
      }
      if (rates <= kPieceRates) {
        emitPiece(tri, edge, rates);
        continue;
      }
      int mid[3];
      int splits = 0, splitLevel = 0;
      for (int e = 0; e < 3; ++e) {
        mid[e] = midpoint(tri.v[e], tri.v[(e + 1) % 3], edge[e], &splitLevel, tri.owners >> e & 1);
        splits += mid[e] >= 0;
      }
      split(tri, mid, splits, splitLevel);
    }
    out->planEdges = planEdges_;
  }

  // The tables' bytes (they only grow, so this is their peak).
  size_t scratchBytes() const {
    return capacityBytes(verts_) + capacityBytes(edges_) + index_.bytes() + capacityBytes(work_) +
           capacityBytes(boundary_);
  }

 private:
  struct Edge {
    float uvLength = 0;
    uint32_t mid = kNone;
    uint16_t level = 0;  // halvings since a base edge (inner edges: see split())
    State state = State::Undecided;
    // Triangles on each side of it, and how many of them are done with it (split it, or
    // were output with it whole): then its length is recorded.
    uint8_t sides = 0, done = 0;
    bool shared = false;  // on the piece's boundary (or, planning, between its parts)
    Shared where;         // ends in (lower, higher) vertex order
  };
  struct Tri {
    uint32_t v[3];
    uint8_t owners;  // planning: bit e set when this side owns its shared edge e
  };

  uint32_t add(uint64_t key, const Edge& e) {
    bool added;
    const uint32_t index = index_.findOrAdd(key, uint32_t(edges_.size()), &added);
    if (added) edges_.push_back(e);
    return index;
  }
  // Every edge of a queued triangle has its entry; a default one stands in otherwise, as it
  // did in the serial dicer.
  uint32_t findOrAdd(uint64_t key) { return add(key, Edge()); }

  // A finished triangle's area, and whether auto diced it finely (no coarse edge bounds it).
  void countArea(const Tri& tri, const uint32_t edge[3], DicedPiece* out) const {
    const glm::vec3& p = verts_[tri.v[0]].position;
    const double area = 0.5 * double(glm::length(glm::cross(verts_[tri.v[1]].position - p,
                                                            verts_[tri.v[2]].position - p)));
    if (!std::isfinite(area)) return;
    out->area += area;
    bool coarse = false;
    for (int e = 0; e < 3; ++e) coarse |= edges_[edge[e]].state == State::Coarse;
    if (!coarse) out->fineArea += area;
  }

  // The split rule for edge (i, j): shared edges look h up at their owner copy's UVs.
  State decide(const Edge& e, uint32_t i, uint32_t j) const {
    const glm::vec2 uvA = e.shared ? e.where.ownerUv[0] : verts_[i].uv;
    const glm::vec2 uvB = e.shared ? e.where.ownerUv[1] : verts_[j].uv;
    return ctx_.decide(e.uvLength, e.level, verts_[i], verts_[j], uvA, uvB);
  }

  // The midpoint vertex of edge (i, j); -1 when it stays whole. A split raises *splitLevel
  // to the edge's level. `owner`: this side makes the midpoint first (shared edges).
  int midpoint(uint32_t i, uint32_t j, uint32_t index, int* splitLevel, bool owner) {
    {
      Edge& e = edges_[index];
      if (e.state == State::Undecided) e.state = decide(e, i, j);
      if (e.state != State::Split) return -1;
      *splitLevel = std::max(*splitLevel, int(e.level));
      if (e.mid != kNone) return int(e.mid);
    }
    const Edge e = edges_[index];  // a copy: the tables grow below
    const Vertex a = verts_[i], b = verts_[j];
    Vertex m;
    m.uv = 0.5f * (a.uv + b.uv);
    m.color = 0.5f * (a.color + b.color);
    m.uv1 = 0.5f * (a.uv1 + b.uv1);
    m.normal = 0.5f * (a.normal + b.normal);
    // The welded midpoint, from the welded ends (bit-identical for every copy).
    m.position = 0.5f * (a.position + b.position);
    m.direction = 0.5f * (a.direction + b.direction);
    // On a shared edge h is looked up where the edge's first copy has its midpoint, so every
    // side displaces it alike (UV seams).
    const glm::vec2 hUv = e.shared ? 0.5f * (e.where.ownerUv[0] + e.where.ownerUv[1]) : m.uv;
    ctx_.displace(hUv, &m);
    const uint32_t mi = uint32_t(verts_.size());
    verts_.push_back(m);
    edges_[index].mid = mi;
    Edge half;
    half.uvLength = 0.5f * e.uvLength;
    half.level = uint16_t(e.level + 1);
    half.sides = e.sides;  // each side of the edge is a side of both halves
    half.shared = e.shared;
    Edge halfI = half, halfJ = half;
    if (e.shared) {
      const uint32_t frac = uint32_t((uint64_t(e.where.frac[0]) + e.where.frac[1]) / 2);
      // mi is the newest vertex: the higher end of both halves.
      const int endI = i < j ? 0 : 1, endJ = 1 - endI;
      halfI.where = halfJ.where = e.where;
      halfI.where.frac[0] = e.where.frac[endI];
      halfI.where.ownerUv[0] = e.where.ownerUv[endI];
      halfJ.where.frac[0] = e.where.frac[endJ];
      halfJ.where.ownerUv[0] = e.where.ownerUv[endJ];
      halfI.where.frac[1] = halfJ.where.frac[1] = frac;
      halfI.where.ownerUv[1] = halfJ.where.ownerUv[1] = hUv;
      Tag tag;
      tag.vertex = mi;
      tag.table = e.where.table;
      tag.frac = frac;
      tag.planEdge = e.where.planEdge;
      tag.owner = owner;
      tag.copy = e.where.copy;
      if (out_) out_->tags.push_back(tag);
      if (plan_) plan_->tags.push_back(tag);
    }
    add(pairKey(i, mi), halfI);
    add(pairKey(mi, j), halfJ);
    return int(mi);
  }

  // Splits a triangle into 2, 3 or 4 by its split edges and queues the parts. Planning, a
  // part's owner bits say which side of each shared edge is diced first: halves keep the
  // parent's, and an inner edge belongs to the part popped first (the last pushed).
  void split(const Tri& tri, const int mid[3], int splits, int splitLevel) {
    const uint32_t a = tri.v[0], b = tri.v[1], c = tri.v[2];
    const uint8_t o = tri.owners;
    auto bit = [&](int e) { return uint8_t(o >> (e % 3) & 1); };
    // Inner edges rank with the halves of the edges split: one level below the deepest.
    // (Each edge splits once, so each level holds finitely many edges: dicing ends.)
    const int inner = splitLevel + 1;
    if (splits == 3) {
      const uint32_t ab = uint32_t(mid[0]), bc = uint32_t(mid[1]), ca = uint32_t(mid[2]);
      innerEdge(ab, bc, inner);
      innerEdge(bc, ca, inner);
      innerEdge(ca, ab, inner);
      work_.push_back({{a, ab, ca}, uint8_t(bit(0) | bit(2) << 2)});
      work_.push_back({{ab, b, bc}, uint8_t(bit(0) | bit(1) << 1)});
      work_.push_back({{ca, bc, c}, uint8_t(bit(1) << 1 | bit(2) << 2)});
      work_.push_back({{ab, bc, ca}, 7});
      return;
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
      work_.push_back({{v0, m01, v2}, uint8_t(bit(r) | bit(r + 2) << 2)});
      work_.push_back({{m01, v1, v2}, uint8_t(bit(r) | bit(r + 1) << 1 | 4)});
    } else {
      const uint32_t m12 = uint32_t(mid[(r + 1) % 3]);
      innerEdge(m01, m12, inner);
      work_.push_back({{v0, m01, v2}, uint8_t(bit(r) | bit(r + 2) << 2)});
      work_.push_back({{m01, v1, m12}, uint8_t(bit(r) | bit(r + 1) << 1)});
      work_.push_back({{m01, m12, v2}, uint8_t(1 | bit(r + 1) << 1 | 4)});
    }
  }

  // An edge made inside a triangle by splitting it: one copy only. Planning, it lies between
  // two parts that may become different pieces: a shared edge of the plan's own.
  void innerEdge(uint32_t a, uint32_t b, int level) {
    Edge e;
    e.uvLength = glm::length(verts_[a].uv - verts_[b].uv);
    e.level = uint16_t(std::min(level, 0xffff));
    e.sides = 2;  // the two triangles the split made on either side of it
    if (plan_) {
      const uint32_t lo = std::min(a, b), hi = std::max(a, b);
      e.shared = true;
      e.where.table = planEdges_;
      e.where.planEdge = true;
      e.where.frac[0] = 0;
      e.where.frac[1] = kFracOne;
      e.where.ownerUv[0] = verts_[lo].uv;
      e.where.ownerUv[1] = verts_[hi].uv;
    }
    bool added;
    const uint32_t index = index_.findOrAdd(pairKey(a, b), uint32_t(edges_.size()), &added);
    if (added) {
      edges_.push_back(e);
      planEdges_ += plan_ != nullptr;
    } else {
      edges_[index].sides = uint8_t(std::min(edges_[index].sides + 2, 255));  // coincident
    }
  }

  // One triangle is done with the edge; once all are, its length is recorded if it stayed
  // whole. A shared edge is recorded by its owner side only: once over the mesh.
  void retireSide(uint64_t key, uint32_t index) {
    Edge& e = edges_[index];
    if (++e.done < e.sides) return;
    if (e.state != State::Split && ctx_.report && (!e.shared || e.where.owner)) record(key, e);
  }

  // Achieved length of an edge left whole, if on screen: both ends in front of the camera,
  // one inside the frame.
  void record(uint64_t key, const Edge& e) {
    const uint32_t i = uint32_t(key >> 32), j = uint32_t(key);
    const FilmProjection& camera = ctx_.camera;
    const float w = float(camera.width()), h = float(camera.height());
    auto inFrame = [&](const glm::vec2& f) { return f.x >= 0 && f.x <= w && f.y >= 0 && f.y <= h; };
    glm::vec2 fi, fj;
    if (!camera.project(verts_[i].displaced, &fi) || !camera.project(verts_[j].displaced, &fj))
      return;
    if (!inFrame(fi) && !inFrame(fj)) return;
    // The function the decision used, on the same points: within the rate unless capped.
    const float px = ctx_.edgePixels(verts_[i].displaced, verts_[j].displaced);
    if (e.state == State::Coarse) return;  // auto's coarse mesh: its rate is not `rate`
    out_->edgePixels.push_back(px);
    if (e.state == State::AtMaxDepth && px > ctx_.options.rate) ++out_->atMaxDepth;
  }

  // A part small enough to dice alone: its corners, and its edges as they stand.
  void emitPiece(const Tri& tri, const uint32_t edge[3], float rates) {
    Piece p;
    p.triangle = piece_.triangle;
    for (int k = 0; k < 3; ++k) {
      const uint32_t v = tri.v[k];
      if (v < 3) {
        p.corner[k] = piece_.corner[v];
      } else {
        p.corner[k].v = verts_[v];
        p.corner[k].source = v - 3;
        p.corner[k].planned = true;
      }
    }
    for (int e = 0; e < 3; ++e) {
      const Edge& ed = edges_[edge[e]];
      PieceEdge& pe = p.edge[e];
      pe.uvLength = ed.uvLength;
      pe.level = ed.level;
      pe.state = ed.state;
      pe.shared = ed.where;
      pe.shared.owner = tri.owners >> e & 1;
      if (tri.v[e] > tri.v[(e + 1) % 3]) {  // corner order, from (lower, higher)
        std::swap(pe.shared.frac[0], pe.shared.frac[1]);
        std::swap(pe.shared.ownerUv[0], pe.shared.ownerUv[1]);
      }
    }
    p.estimate = std::max(1.0, double(rates) * double(rates));
    p.planVerticesBefore = uint32_t(verts_.size() - 3);
    plan_->pieces.push_back(p);
    // Every vertex made so far is one the plan hands on, in the order it made them.
    for (size_t v = plan_->vertices.size() + 3; v < verts_.size(); ++v)
      plan_->vertices.push_back({verts_[v].displaced, verts_[v].normal, verts_[v].uv,
                                 verts_[v].height, verts_[v].color, verts_[v].uv1});
  }

  // Output vertices; shading normals of the points inside the piece (every facet around them
  // is here), and the facets' normals for the corners shared with other pieces.
  void finishDice() {
    const size_t n = verts_.size();
    boundary_.assign(n, 0);
    for (int k = 0; k < 3; ++k) boundary_[k] = 1;
    for (const Tag& t : out_->tags) boundary_[t.vertex] = 1;
    std::vector<glm::vec3> flat, bumped;
    if (ctx_.normals) {
      flat.assign(n, glm::vec3(0));
      bumped.assign(n, glm::vec3(0));
      const auto& tris = out_->triangles;
      for (size_t t = 0; t + 2 < tris.size(); t += 3) {
        const uint32_t a = tris[t], b = tris[t + 1], c = tris[t + 2];
        const glm::vec3& pa = verts_[a].position;
        const glm::vec3& da = verts_[a].displaced;
        const glm::vec3 fnFlat = glm::cross(verts_[b].position - pa, verts_[c].position - pa);
        const glm::vec3 fnBumped = glm::cross(verts_[b].displaced - da, verts_[c].displaced - da);
        for (const uint32_t v : {a, b, c}) {
          if (boundary_[v]) {
            out_->contributions.push_back({v, fnFlat, fnBumped});
            continue;
          }
          if (finite(fnFlat)) flat[v] += fnFlat;
          if (finite(fnBumped)) bumped[v] += fnBumped;
        }
      }
    }
    out_->vertices.reserve(n - 3);
    for (size_t v = 3; v < n; ++v) {
      const Vertex& x = verts_[v];
      glm::vec3 normal = x.normal;
      if (ctx_.normals && !boundary_[v])
        normal = finalNormal(x.normal, unit(flat[v]), unit(bumped[v]));
      out_->vertices.push_back({x.displaced, normal, x.uv, x.height, x.color, x.uv1});
    }
    out_->scratchBytes = scratchBytes() + capacityBytes(flat) + capacityBytes(bumped);
  }

  const Context& ctx_;
  const Piece& piece_;
  DicedPiece* out_ = nullptr;
  Plan* plan_ = nullptr;
  std::vector<Vertex> verts_;
  std::vector<Edge> edges_;
  EdgeIndex index_;
  std::vector<Tri> work_;
  std::vector<uint8_t> boundary_;
  uint32_t planEdges_ = 0;
};

// The midpoints made so far on one shared edge, by position along it.
struct Midpoint {
  uint32_t frac, vertex, slot;  // slot: the welded point's normal accumulators
  uint64_t copy;                // the copy that made it
};
struct EdgeMidpoints {
  explicit EdgeMidpoints(ByteCounter* bytes) : entries(Counted<Midpoint>(bytes)) {}
  CountedVector<Midpoint> entries;
  size_t sorted = 0;
  const Midpoint* find(uint32_t frac) {
    auto byFrac = [](const Midpoint& a, const Midpoint& b) { return a.frac < b.frac; };
    if (sorted != entries.size()) {
      std::sort(entries.begin(), entries.end(), byFrac);
      sorted = entries.size();
    }
    auto it = std::lower_bound(entries.begin(), entries.end(), Midpoint{frac, 0, 0, 0}, byFrac);
    return it != entries.end() && it->frac == frac ? &*it : nullptr;
  }
};

// A further copy of a midpoint (the other side of a UV seam): base edge, position, copy.
struct CopyKey {
  uint64_t where, copy;
  bool operator==(const CopyKey& o) const { return where == o.where && copy == o.copy; }
};
struct CopyKeyHash {
  size_t operator()(const CopyKey& k) const {
    return size_t(k.where * 0x9E3779B97F4A7C15ull ^ k.copy * 0xC2B2AE3D27D4EB4Full);
  }
};

// One welded base edge: what its copies share, and which copy is diced first.
struct BaseEdge {
  float uvLength = 0;      // the longest of its copies' UV lengths
  uint32_t owner = 0;      // the first copy diced: 3·triangle + edge (highest triangle)
  uint32_t lowest = 0;     // the last triangle diced with it (its midpoints are freed then)
  bool ownerAlone = true;  // the owner's triangle holds no other copy of it
};

// Pieces diced together, and what they made.
struct Window {
  std::vector<Piece> pieces;
  std::vector<std::shared_ptr<Plan>> planOf;  // the plan each piece came from, if any
  std::vector<DicedPiece> diced;
  size_t bytes = 0;  // all of it, the plans it reads, and the dicers' tables while dicing
};

// Dices a mesh: pieces in parallel, merged in the serial dicer's order, so the vertex and
// index arrays are the same whatever the thread count.
class Dicer {
 public:
  Dicer(const Mesh& base, const HeightField& height, const FilmProjection& camera,
        const DicingOptions& options, size_t budget, bool report)
      : base_(base),
        ctx_{height, camera, options},
        canon_(Counted<uint32_t>(&bytes_)),
        baseVertex_(Counted<Vertex>(&bytes_)),
        edgeOf_(Counted<uint32_t>(&bytes_)),
        baseEdges_(Counted<BaseEdge>(&bytes_)),
        estimate_(Counted<float>(&bytes_)),
        baseTables_(Counted<EdgeMidpoints>(&bytes_)),
        planTables_(Counted<EdgeMidpoints>(&bytes_)),
        planVertex_(Counted<uint32_t>(&bytes_)),
        planSlot_(Counted<uint32_t>(&bytes_)),
        copies_(Counted<std::pair<const CopyKey, uint32_t>>(&bytes_)),
        flat_(Counted<glm::vec3>(&bytes_)),
        bumped_(Counted<glm::vec3>(&bytes_)),
        boundary_(Counted<std::pair<uint32_t, uint32_t>>(&bytes_)) {
    ctx_.options.maxDepth = std::clamp(options.maxDepth, 0, kMaxHalvings);
    ctx_.feature = std::max(height.featureSize(), 1e-7f);
    ctx_.normals = !base.normals.empty();
    ctx_.colors = !base.colors.empty();
    ctx_.uvs1 = !base.uvs1.empty();
    ctx_.report = report;
    ctx_.budget = budget;
    out_.name = base.name + " (diced)";
    out_.material = base.material;
    // The displaced surface keeps the base's cut-out and culling (its UVs are interpolated).
    out_.alpha = base.alpha;
    out_.doubleSided = base.doubleSided;
    out_.positions = base.positions;
    out_.normals = base.normals;
    out_.uvs = base.uvs;
    out_.colors = base.colors;
    out_.uvs1 = base.uvs1;
    if (out_.uvs.empty()) out_.uvs.assign(base.positions.size(), glm::vec2(0));
    if (!ctx_.normals) out_.normals = weldedVertexNormals(base);
    weldBase();
    groupBaseEdges();
  }

  bool run(Mesh* result, DicedMeshReport* report) {
    report_ = report;
    const size_t triangles = base_.triangleCount();
    nextTriangle_ = triangles;
    estimate_.resize(triangles);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, triangles), [&](const auto& range) {
      throwIfStopRequested("dicing");
      for (size_t t = range.begin(); t != range.end(); ++t) estimate_[t] = pieceRates(t);
    });
    size_t peak = bytes_.peak;
    // The serial dicer's order: base triangles from the last to the first, each one's parts
    // depth first. A window of pieces is diced in parallel while the window before it is
    // merged, in that order, by one task (the only one that touches the merge's tables).
    // What the merge task writes is declared before waitForMerge, so it outlives that task
    // when a stop request unwinds the loop (ASan caught the task writing `merged` after its
    // scope had ended).
    bool merged = true;
    size_t mergePeak = 0, mergingBytes = 0;
    Window windows[2];
    tbb::task_group merging;
    // A stop request throws from the loop below: the merge in flight finishes first.
    struct WaitForMerge {
      tbb::task_group& group;
      ~WaitForMerge() {
        try {
          group.wait();
        } catch (...) {
        }
      }
    } waitForMerge{merging};
    for (size_t k = 0;; ++k) {
      throwIfStopRequested("dicing");
      Window& w = windows[k % 2];
      fill(&w);
      if (w.pieces.empty()) break;
      dice(&w);
      merging.wait();
      if (!merged) return false;
      // Alive together: the merge's tables, the window merged and the one diced meanwhile.
      peak = std::max(peak, mergePeak + mergingBytes + w.bytes);
      mergingBytes = w.bytes;
      merging.run([&, window = &w] {
        bytes_.peak = bytes_.current;
        merged = mergeWindow(window);
        mergePeak = bytes_.peak;
      });
    }
    merging.wait();
    if (!merged) return false;
    peak = std::max(peak, mergePeak + mergingBytes);
    finishTriangle();
    finishNormals();
    if (report) {
      report->atMaxDepth = atMaxDepth_;
      report->peakBytes = peak;
      report->area = area_;
      report->fineArea = fineArea_;
    }
    *result = std::move(out_);
    return true;
  }

 private:
  // The next pieces in dicing order, about kWindowTriangles of output (planning big base
  // triangles as they come). Reads only what merging leaves alone.
  void fill(Window* w) {
    w->pieces.clear();
    w->planOf.clear();
    double estimate = 0;
    while (estimate < kWindowTriangles && w->pieces.size() < kWindowPieces) {
      if (plan_ && planPiece_ < plan_->pieces.size()) {
        w->pieces.push_back(plan_->pieces[planPiece_++]);
        w->planOf.push_back(plan_);
        estimate += w->pieces.back().estimate;
        if (planPiece_ == plan_->pieces.size()) plan_.reset();  // the windows hold it now
        continue;
      }
      if (nextTriangle_ == 0) break;
      const uint32_t t = uint32_t(--nextTriangle_);
      if (estimate_[t] > kPieceRates) {
        plan_ = makePlan(t);
        planPiece_ = 0;
        continue;
      }
      w->pieces.push_back(basePiece(t));
      w->pieces.back().estimate = std::max(1.0, double(estimate_[t]) * estimate_[t]);
      w->planOf.push_back(nullptr);
      estimate += w->pieces.back().estimate;
    }
  }

  void dice(Window* w) const {
    w->diced.clear();
    w->diced.resize(w->pieces.size());
    tbb::parallel_for(tbb::blocked_range<size_t>(0, w->pieces.size(), 1), [&](const auto& range) {
      for (size_t i = range.begin(); i != range.end(); ++i) {
        throwIfStopRequested("dicing");
        PieceDicer dicer(ctx_, w->pieces[i]);
        dicer.dice(&w->diced[i]);
      }
    });
    const size_t threads = size_t(std::max(1, tbb::this_task_arena::max_concurrency()));
    size_t scratch = 0;
    w->bytes = capacityBytes(w->pieces) + capacityBytes(w->planOf) + capacityBytes(w->diced);
    for (const DicedPiece& d : w->diced) {
      w->bytes += d.bytes();
      scratch = std::max(scratch, d.scratchBytes);
    }
    w->bytes += std::min(threads, w->pieces.size()) * scratch;
    const Plan* counted = nullptr;
    for (const auto& plan : w->planOf)
      if (plan && plan.get() != counted) w->bytes += (counted = plan.get())->bytes;
  }

  // Merges a window's pieces in order (and frees their results); false over the budget.
  bool mergeWindow(Window* w) {
    for (size_t i = 0; i < w->pieces.size(); ++i) {
      if (!merge(w->pieces[i], w->planOf[i], w->diced[i])) return false;
      w->diced[i] = DicedPiece();
    }
    return true;
  }

  // Welds the base vertices by position; each welded point moves along the normalised sum
  // of its copies' normals, by the height at its first copy's UV.
  void weldBase() {
    const size_t n = base_.positions.size();
    canon_.resize(n);
    {
      CountedMap<glm::vec3, uint32_t, PositionHash, PositionEq> first{
          Counted<std::pair<const glm::vec3, uint32_t>>(&bytes_)};
      for (uint32_t v = 0; v < n; ++v)
        canon_[v] = first.emplace(out_.positions[v], v).first->second;
    }
    baseVertex_.assign(n, Vertex());
    for (uint32_t v = 0; v < n; ++v) baseVertex_[canon_[v]].direction += unit(out_.normals[v]);
    tbb::parallel_for(tbb::blocked_range<uint32_t>(0, uint32_t(n)), [&](const auto& range) {
      for (uint32_t v = range.begin(); v != range.end(); ++v) {
        if (canon_[v] != v) continue;
        Vertex& w = baseVertex_[v];
        glm::vec3 d = unit(w.direction);
        if (d == glm::vec3(0)) d = unit(out_.normals[v]);  // opposite copies cancelled
        w.direction = d;
        w.position = out_.positions[v];
        ctx_.displace(out_.uvs[v], &w);
      }
    });
    // Every copy carries its welded point's data; the output starts with them, displaced.
    out_.heights.resize(n);
    for (size_t v = 0; v < n; ++v) {
      Vertex& x = baseVertex_[v];
      if (canon_[v] != v) x = baseVertex_[canon_[v]];
      x.uv = out_.uvs[v];
      x.normal = out_.normals[v];
      if (ctx_.colors) x.color = out_.colors[v];
      if (ctx_.uvs1) x.uv1 = out_.uvs1[v];
      out_.positions[v] = x.displaced;
      out_.heights[v] = x.height;
    }
    flat_.assign(n, glm::vec3(0));
    bumped_.assign(n, glm::vec3(0));
  }

  // Welded base edges: copies sorted by their welded pair, then by copy (deterministic).
  void groupBaseEdges() {
    const size_t copies = 3 * base_.triangleCount();
    CountedVector<std::pair<uint64_t, uint32_t>> byEdge(
        copies, Counted<std::pair<uint64_t, uint32_t>>(&bytes_));
    for (uint32_t c = 0; c < copies; ++c) {
      const uint32_t i = base_.indices[c], j = base_.indices[c - c % 3 + (c + 1) % 3];
      byEdge[c] = {pairKey(canon_[i], canon_[j]), c};
    }
    tbb::parallel_sort(byEdge.begin(), byEdge.end());
    edgeOf_.resize(copies);
    for (size_t first = 0; first < copies;) {
      size_t last = first;
      while (last < copies && byEdge[last].first == byEdge[first].first) ++last;
      BaseEdge edge;
      const uint32_t index = uint32_t(baseEdges_.size());
      // The owner is diced first: the highest triangle, and in it the first edge (the order
      // its corners are split in).
      uint32_t owner = byEdge[first].second;
      for (size_t k = first; k < last; ++k) {
        const uint32_t c = byEdge[k].second;
        if (c / 3 > owner / 3 || (c / 3 == owner / 3 && c < owner)) owner = c;
      }
      edge.owner = owner;
      edge.lowest = byEdge[first].second / 3;
      for (size_t k = first; k < last; ++k) {
        const uint32_t c = byEdge[k].second;
        const uint32_t i = base_.indices[c], j = base_.indices[c - c % 3 + (c + 1) % 3];
        edge.uvLength = std::max(edge.uvLength, glm::length(out_.uvs[i] - out_.uvs[j]));
        edge.lowest = std::min(edge.lowest, c / 3);
        if (c != owner && c / 3 == owner / 3) edge.ownerAlone = false;
        edgeOf_[c] = index;
      }
      baseEdges_.push_back(edge);
      first = last;
    }
    baseTables_.assign(baseEdges_.size(), EdgeMidpoints(&bytes_));
  }

  // Base triangle t as a piece: its corners' copies and welded points, its edges' shares.
  Piece basePiece(uint32_t t) const {
    Piece p;
    p.triangle = t;
    for (int k = 0; k < 3; ++k) {
      const uint32_t v = base_.indices[3 * t + k];
      p.corner[k].v = baseVertex_[v];
      p.corner[k].source = v;
    }
    for (int e = 0; e < 3; ++e) {
      const uint32_t c = 3 * t + e;
      const uint32_t i = base_.indices[c], j = base_.indices[3 * t + (e + 1) % 3];
      const BaseEdge& be = baseEdges_[edgeOf_[c]];
      PieceEdge& pe = p.edge[e];
      pe.uvLength = be.uvLength;
      pe.shared.table = edgeOf_[c];
      pe.shared.owner = be.owner == c;
      pe.shared.copy = pairKey(i, j);
      // Along the edge from its lower welded end; UVs from the owner's copy.
      const bool forward = canon_[i] <= canon_[j];
      pe.shared.frac[0] = forward ? 0 : kFracOne;
      pe.shared.frac[1] = forward ? kFracOne : 0;
      const uint32_t oi = base_.indices[be.owner],
                     oj = base_.indices[be.owner - be.owner % 3 + (be.owner + 1) % 3];
      auto ownerUv = [&](uint32_t v) {
        return canon_[oi] == canon_[v] ? baseVertex_[oi].uv : baseVertex_[oj].uv;
      };
      pe.shared.ownerUv[0] = ownerUv(i);
      pe.shared.ownerUv[1] = ownerUv(j);
    }
    return p;
  }

  // The longest split edge of base triangle t, in rates: pieces are cut from what is bigger.
  float pieceRates(uint32_t t) const {
    const Piece p = basePiece(t);
    float rates = 0;
    for (int e = 0; e < 3; ++e) {
      const Vertex& a = p.corner[e].v;
      const Vertex& b = p.corner[(e + 1) % 3].v;
      if (ctx_.decide(p.edge[e].uvLength, 0, a, b, p.edge[e].shared.ownerUv[0],
                      p.edge[e].shared.ownerUv[1]) == State::Split)
        rates = std::max(rates, ctx_.splitRates(p.edge[e].uvLength, 0, a, b));
    }
    return rates;
  }

  std::shared_ptr<Plan> makePlan(uint32_t t) {
    auto plan = std::make_shared<Plan>();
    plan->triangle = t;
    const Piece root = basePiece(t);
    PieceDicer dicer(ctx_, root);
    dicer.plan(plan.get());
    plan->bytes = sizeof(Plan) + capacityBytes(plan->vertices) + capacityBytes(plan->tags) +
                  capacityBytes(plan->pieces) + dicer.scratchBytes();
    return plan;
  }

  // Starts merging base triangle t (its plan's tables, if it has one).
  void startTriangle(uint32_t t, std::shared_ptr<const Plan> plan) {
    triangle_ = t;
    merging_ = std::move(plan);
    planMerged_ = planTag_ = 0;
    if (merging_) {
      planTables_.assign(merging_->planEdges, EdgeMidpoints(&bytes_));
      planVertex_.assign(merging_->vertices.size(), kNone);
      planSlot_.assign(merging_->vertices.size(), kNone);
    }
  }

  // Base triangle done: free what no later triangle reads.
  void finishTriangle() {
    if (triangle_ == kNone) return;
    if (merging_) mergePlanVertices(uint32_t(merging_->vertices.size()));
    for (int e = 0; e < 3; ++e) {
      const uint32_t edge = edgeOf_[3 * triangle_ + e];
      if (baseEdges_[edge].lowest == triangle_)
        CountedVector<Midpoint>(Counted<Midpoint>(&bytes_)).swap(baseTables_[edge].entries);
    }
    if (merging_) {
      CountedVector<EdgeMidpoints>(Counted<EdgeMidpoints>(&bytes_)).swap(planTables_);
      CountedVector<uint32_t>(Counted<uint32_t>(&bytes_)).swap(planVertex_);
      CountedVector<uint32_t>(Counted<uint32_t>(&bytes_)).swap(planSlot_);
    }
    triangle_ = kNone;
    merging_.reset();
  }

  uint32_t push(const VertexOut& v) {
    const uint32_t index = uint32_t(out_.positions.size());
    out_.positions.push_back(v.position);
    if (ctx_.normals) out_.normals.push_back(v.normal);
    out_.uvs.push_back(v.uv);
    out_.heights.push_back(v.height);
    if (ctx_.colors) out_.colors.push_back(v.color);
    if (ctx_.uvs1) out_.uvs1.push_back(v.uv1);
    return index;
  }

  uint32_t newSlot() {
    flat_.push_back(glm::vec3(0));
    bumped_.push_back(glm::vec3(0));
    return uint32_t(flat_.size() - 1);
  }

  // The global vertex of a midpoint on a shared edge, made by the first side to reach it
  // (as the serial dicer did); *slot: its welded point's normal accumulators.
  uint32_t resolve(const Tag& tag, const VertexOut& v, uint32_t* slot) {
    EdgeMidpoints& table = tag.planEdge ? planTables_[tag.table] : baseTables_[tag.table];
    const bool first = tag.owner && (tag.planEdge || baseEdges_[tag.table].ownerAlone);
    const Midpoint* m = first ? nullptr : table.find(tag.frac);
    if (!m) {
      const uint32_t vertex = push(v);
      *slot = newSlot();
      table.entries.push_back({tag.frac, vertex, *slot, tag.copy});
      boundary_.push_back({vertex, *slot});
      return vertex;
    }
    *slot = m->slot;
    if (m->copy == tag.copy) return m->vertex;
    // Another copy (the other side of a seam): its own UV and normal, the shared point.
    auto [it, inserted] =
        copies_.try_emplace(CopyKey{uint64_t(tag.table) << 32 | tag.frac, tag.copy}, 0u);
    if (inserted) {
      it->second = push(v);
      boundary_.push_back({it->second, m->slot});
    }
    return it->second;
  }

  // A vertex no other piece names (boundary all the same: its facets come from several).
  uint32_t loose(const VertexOut& v, uint32_t* slot) {
    const uint32_t vertex = push(v);
    *slot = newSlot();
    boundary_.push_back({vertex, *slot});
    return vertex;
  }

  // The plan's vertices made before piece number `end` was, in the order they were made.
  void mergePlanVertices(uint32_t end) {
    for (; planMerged_ < end; ++planMerged_) {
      const uint32_t local = 3 + planMerged_;
      const VertexOut& v = merging_->vertices[planMerged_];
      uint32_t slot;
      if (planTag_ < merging_->tags.size() && merging_->tags[planTag_].vertex == local)
        planVertex_[planMerged_] = resolve(merging_->tags[planTag_++], v, &slot);
      else
        planVertex_[planMerged_] = loose(v, &slot);
      planSlot_[planMerged_] = slot;
    }
  }

  // Appends a diced piece in the serial order; false over the triangle budget.
  bool merge(const Piece& piece, const std::shared_ptr<Plan>& plan, const DicedPiece& d) {
    if (piece.triangle != triangle_) {
      finishTriangle();
      startTriangle(piece.triangle, plan);
    }
    if (merging_) mergePlanVertices(piece.planVerticesBefore);
    if (d.overBudget) return false;
    const size_t n = 3 + d.vertices.size();
    vertexOf_.resize(n);
    slotOf_.resize(n);
    for (int k = 0; k < 3; ++k) {
      const Corner& c = piece.corner[k];
      vertexOf_[k] = c.planned ? planVertex_[c.source] : c.source;
      slotOf_[k] = c.planned ? planSlot_[c.source] : canon_[c.source];
    }
    size_t tag = 0;
    for (size_t k = 0; k < d.vertices.size(); ++k) {
      const uint32_t local = uint32_t(3 + k);
      if (tag < d.tags.size() && d.tags[tag].vertex == local)
        vertexOf_[local] = resolve(d.tags[tag++], d.vertices[k], &slotOf_[local]);
      else
        vertexOf_[local] = push(d.vertices[k]);
    }
    for (const uint32_t v : d.triangles) out_.indices.push_back(vertexOf_[v]);
    if (out_.indices.size() / 3 > ctx_.budget) return false;
    for (const Contribution& c : d.contributions) {
      const uint32_t slot = slotOf_[c.vertex];
      if (finite(c.flat)) flat_[slot] += c.flat;
      if (finite(c.bumped)) bumped_[slot] += c.bumped;
    }
    if (report_) {
      auto& px = report_->onScreenEdgePixels;
      const size_t before = capacityBytes(px);
      px.insert(px.end(), d.edgePixels.begin(), d.edgePixels.end());
      bytes_.add(capacityBytes(px) - before);  // held until the caller takes them
    }
    atMaxDepth_ += d.atMaxDepth;
    area_ += d.area;
    fineArea_ += d.fineArea;
    return true;
  }

  // The shading normals of the points on piece boundaries, now that their facets are known.
  void finishNormals() {
    if (!ctx_.normals) {
      out_.normals.clear();  // shaded flat, like the base mesh without normals
    } else {
      auto finish = [&](uint32_t vertex, uint32_t slot) {
        out_.normals[vertex] =
            finalNormal(out_.normals[vertex], unit(flat_[slot]), unit(bumped_[slot]));
      };
      tbb::parallel_for(tbb::blocked_range<uint32_t>(0, uint32_t(canon_.size())),
                        [&](const auto& r) {
                          for (uint32_t v = r.begin(); v != r.end(); ++v) finish(v, canon_[v]);
                        });
      tbb::parallel_for(tbb::blocked_range<size_t>(0, boundary_.size()), [&](const auto& r) {
        for (size_t b = r.begin(); b != r.end(); ++b)
          finish(boundary_[b].first, boundary_[b].second);
      });
    }
    out_.tangents.clear();  // recomputed by the caller if needed
  }

  const Mesh& base_;
  Context ctx_;
  ByteCounter bytes_;  // declared before the tables it counts
  Mesh out_;
  DicedMeshReport* report_ = nullptr;
  // Per base vertex: its welded point (the first copy at its position), and the copy with
  // that point's direction, displaced position and height (what pieces start from).
  CountedVector<uint32_t> canon_;
  CountedVector<Vertex> baseVertex_;
  CountedVector<uint32_t> edgeOf_;  // per triangle edge (3·t + e): its welded base edge
  CountedVector<BaseEdge> baseEdges_;
  CountedVector<float> estimate_;            // per base triangle: its longest split edge in rates
  CountedVector<EdgeMidpoints> baseTables_;  // per base edge, until its last triangle is merged
  // Filling windows: base triangles not yet cut into pieces ([0, nextTriangle_)), and the
  // plan whose pieces are being handed out.
  size_t nextTriangle_ = 0;
  std::shared_ptr<Plan> plan_;
  size_t planPiece_ = 0;
  // The base triangle being merged, its plan, and the plan's edges and vertices merged so far.
  uint32_t triangle_ = kNone;
  std::shared_ptr<const Plan> merging_;
  uint32_t planMerged_ = 0, planTag_ = 0;
  CountedVector<EdgeMidpoints> planTables_;
  CountedVector<uint32_t> planVertex_, planSlot_;
  CountedMap<CopyKey, uint32_t, CopyKeyHash> copies_;  // further copies' midpoints (seams)
  // Normal accumulators per welded point on a piece boundary (base points at their index),
  // and the (vertex, slot) of every boundary copy after the base vertices.
  CountedVector<glm::vec3> flat_, bumped_;
  CountedVector<std::pair<uint32_t, uint32_t>> boundary_;
  std::vector<uint32_t> vertexOf_, slotOf_;  // a piece's local vertices while merging it
  size_t atMaxDepth_ = 0;
  double area_ = 0, fineArea_ = 0;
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
  return formatString("%.3g", v);
}

}  // namespace

bool diceAndDisplace(const Mesh& worldMesh, const HeightField& height, const FilmProjection& camera,
                     const DicingOptions& options, size_t triangleBudget, Mesh* out,
                     DicedMeshReport* report) {
  if (report) *report = DicedMeshReport();
  Dicer dicer(worldMesh, height, camera, options, triangleBudget, report != nullptr);
  return dicer.run(out, report);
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
