// Tangent generators (see tangents.h). Both work in double precision internally: the
// averaged tangents are compared against analytic ∂P/∂u in the tests, and MikkTSpace's
// grouping is decided on exact float equality of the inputs, not on computed values.
#include "scene/tangents.h"

#include <relief/plugin.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <unordered_map>
#include <vector>

#include "core/error.h"

namespace relief {
namespace {

using glm::dvec2;
using glm::dvec3;

bool isFinite(const dvec3& v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

dvec3 normalizedOrZero(const dvec3& v) {
  const double length = glm::length(v);
  return length > 0 && std::isfinite(length) ? v / length : dvec3(0);
}

// Unit vertex normals: the mesh's own, or area-weighted face normals when it has none.
std::vector<dvec3> unitVertexNormals(const Mesh& mesh) {
  std::vector<dvec3> normals(mesh.vertexCount(), dvec3(0));
  if (!mesh.normals.empty()) {
    for (size_t v = 0; v < normals.size(); ++v) normals[v] = dvec3(mesh.normals[v]);
  } else {
    for (size_t t = 0; t < mesh.triangleCount(); ++t) {
      const uint32_t* tri = &mesh.indices[3 * t];
      const dvec3 p0(mesh.positions[tri[0]]), p1(mesh.positions[tri[1]]),
          p2(mesh.positions[tri[2]]);
      const dvec3 areaNormal = glm::cross(p1 - p0, p2 - p0);  // length = 2 · area
      for (int k = 0; k < 3; ++k) normals[tri[k]] += areaNormal;
    }
  }
  for (dvec3& n : normals) {
    n = normalizedOrZero(n);
    if (n == dvec3(0)) n = dvec3(0, 0, 1);
  }
  return normals;
}

// Any unit vector perpendicular to n: what a vertex gets when its UVs define no direction.
glm::vec4 fallbackTangent(const dvec3& n, float w = 1.0f) {
  return glm::vec4(Frame::fromNormal(glm::vec3(n)).s, w);
}

// Zero area relative to the edges (same criterion as validateMesh's warning).
constexpr double kDegenerateSine = 1e-7;

bool isDegenerate(const dvec2& e1, const dvec2& e2) {
  return !(std::fabs(e1.x * e2.y - e1.y * e2.x) >
           kDegenerateSine * glm::length(e1) * glm::length(e2));
}
bool isDegenerate(const dvec3& e1, const dvec3& e2) {
  return !(glm::length(glm::cross(e1, e2)) > kDegenerateSine * glm::length(e1) * glm::length(e2));
}

}  // namespace

void computeTangentsAveraged(Mesh& mesh) {
  const std::vector<dvec3> normals = unitVertexNormals(mesh);
  mesh.tangents.assign(mesh.vertexCount(), glm::vec4(0));
  if (mesh.uvs.empty()) {
    warnOnce(mesh.name + ": no texture coordinates, tangents are arbitrary");
    for (size_t v = 0; v < normals.size(); ++v) mesh.tangents[v] = fallbackTangent(normals[v]);
    return;
  }

  std::vector<dvec3> sumT(mesh.vertexCount(), dvec3(0)), sumB(mesh.vertexCount(), dvec3(0));
  std::vector<uint32_t> count(mesh.vertexCount(), 0);
  for (size_t t = 0; t < mesh.triangleCount(); ++t) {
    const uint32_t* tri = &mesh.indices[3 * t];
    const dvec3 e(mesh.positions[tri[0]]);
    const dvec3 p = dvec3(mesh.positions[tri[1]]) - e, q = dvec3(mesh.positions[tri[2]]) - e;
    const dvec2 uvE(mesh.uvs[tri[0]]);
    const dvec2 d1 = dvec2(mesh.uvs[tri[1]]) - uvE, d2 = dvec2(mesh.uvs[tri[2]]) - uvE;
    if (isDegenerate(d1, d2) || isDegenerate(p, q)) continue;
    // Cramer's rule on [P Q] = [T B] · [[s1 s2] [t1 t2]].
    const double det = d1.x * d2.y - d2.x * d1.y;
    const dvec3 tangent = (d2.y * p - d1.y * q) / det;
    const dvec3 bitangent = (d1.x * q - d2.x * p) / det;
    if (!isFinite(tangent) || !isFinite(bitangent)) continue;
    for (int k = 0; k < 3; ++k) {
      sumT[tri[k]] += tangent;
      sumB[tri[k]] += bitangent;
      ++count[tri[k]];
    }
  }

  for (size_t v = 0; v < mesh.vertexCount(); ++v) {
    if (count[v] == 0) {
      mesh.tangents[v] = fallbackTangent(normals[v]);
      continue;
    }
    const dvec3 tangent = sumT[v] / double(count[v]);
    const dvec3 dpdv = sumB[v] / double(count[v]);
    const glm::vec3 stored(tangent);
    if (!(glm::dot(stored, stored) > 0) || !std::isfinite(glm::dot(stored, stored))) {
      mesh.tangents[v] = fallbackTangent(normals[v]);
      continue;
    }
    // The glTF bitangent points toward decreasing v, i.e. along -∂P/∂v.
    const double handedness = glm::dot(glm::cross(normals[v], tangent), -dpdv);
    mesh.tangents[v] = glm::vec4(stored, handedness < 0 ? -1.0f : 1.0f);
  }
}

// ---------------------------------------------------------------------------------------
// MikkTSpace. Names follow the reference implementation where that helps to compare.
namespace {

struct MikkFace {
  dvec3 unitDpdu{0};          // unit ∂P/∂u (the reference's vOs after its sign fix)
  bool preserving = false;    // UV winding preserved (after the v flip): w = +1
  bool groupWithAny = false;  // no usable UV direction: joins any neighbour's group
  bool degenerate = false;    // two corners weld to the same vertex: left out entirely
};

struct MikkGroup {
  uint32_t representative;  // weld id of the vertex the group is about
  bool preserving;
  uint32_t firstFace;  // its faces are groupFaces[firstFace, next group's firstFace)
};

// Weld ids: vertices with bit-identical position, normal and UV share one (the smallest
// vertex index among them). Sorting rather than hashing keeps this fast on big meshes.
std::vector<uint32_t> weldVertices(const Mesh& mesh, const std::vector<dvec3>& normals) {
  struct Key {
    float values[8];
    uint32_t vertex;
  };
  std::vector<Key> keys(mesh.vertexCount());
  for (size_t v = 0; v < keys.size(); ++v) {
    const glm::vec3 p = mesh.positions[v], n = glm::vec3(normals[v]);
    const glm::vec2 uv = mesh.uvs[v];
    keys[v] = {{p.x, p.y, p.z, n.x, n.y, n.z, uv.x, uv.y}, uint32_t(v)};
    for (float& x : keys[v].values) x = x == 0.0f ? 0.0f : x;  // -0 welds with +0
  }
  const auto less = [](const Key& a, const Key& b) {
    const int c = std::memcmp(a.values, b.values, sizeof a.values);
    return c != 0 ? c < 0 : a.vertex < b.vertex;
  };
  std::sort(keys.begin(), keys.end(), less);
  std::vector<uint32_t> weld(keys.size());
  for (size_t i = 0; i < keys.size(); ++i) {
    const bool sameAsPrevious =
        i > 0 && std::memcmp(keys[i].values, keys[i - 1].values, sizeof keys[i].values) == 0;
    weld[keys[i].vertex] = sameAsPrevious ? weld[keys[i - 1].vertex] : keys[i].vertex;
  }
  return weld;
}

}  // namespace

namespace {

// What every step of computeTangentsMikk reads: the mesh, its unit vertex normals, and which
// corners share a welded vertex.
struct MikkMesh {
  const Mesh& mesh;
  const std::vector<dvec3>& normals;
  const std::vector<uint32_t>& weldOfVertex;
  size_t faceCount() const { return mesh.triangleCount(); }
  uint32_t weldOfCorner(size_t corner) const { return weldOfVertex[mesh.indices[corner]]; }
  // Which corner k of face f is at welded vertex `weld` (-1: none).
  int cornerOfWeld(size_t f, uint32_t weld) const {
    for (int k = 0; k < 3; ++k) {
      if (weldOfCorner(3 * f + k) == weld) return k;
    }
    return -1;
  }
};

constexpr uint32_t kNoFace = UINT32_MAX;

// Corners grouped by vertex fan: group g's faces are groupFaces[groups[g].firstFace ...].
struct MikkGroups {
  std::vector<MikkGroup> groups;
  std::vector<uint32_t> groupFaces;
  std::vector<int64_t> groupOfCorner;  // -1: in no group
};

// Per-face UV derivatives. glTF's v points down the image while MikkTSpace expects
// OpenGL's t = 1 - v, which flips the orientation test (and nothing else: the sign fix
// below makes the face tangent ∂P/∂u in either case).
std::vector<MikkFace> mikkFaces(const MikkMesh& m) {
  std::vector<MikkFace> faces(m.faceCount());
  for (size_t f = 0; f < m.faceCount(); ++f) {
    MikkFace& face = faces[f];
    const uint32_t w0 = m.weldOfCorner(3 * f), w1 = m.weldOfCorner(3 * f + 1),
                   w2 = m.weldOfCorner(3 * f + 2);
    if (w0 == w1 || w1 == w2 || w2 == w0) {
      face.degenerate = true;
      continue;
    }
    const uint32_t* tri = &m.mesh.indices[3 * f];
    const dvec3 p0(m.mesh.positions[tri[0]]);
    const dvec3 d1 = dvec3(m.mesh.positions[tri[1]]) - p0,
                d2 = dvec3(m.mesh.positions[tri[2]]) - p0;
    const dvec2 uv0(m.mesh.uvs[tri[0]]);
    const dvec2 t21 = dvec2(m.mesh.uvs[tri[1]]) - uv0, t31 = dvec2(m.mesh.uvs[tri[2]]) - uv0;
    const double det = t21.x * t31.y - t21.y * t31.x;  // in (u, v); the flipped one is -det
    const dvec3 os = t31.y * d1 - t21.y * d2;          // det · ∂P/∂u
    const dvec3 ot = t21.x * d2 - t31.x * d1;          // det · ∂P/∂v
    face.preserving = -det > 0;
    const double lengthOs = glm::length(os), lengthOt = glm::length(ot);
    face.groupWithAny = true;
    if (std::fabs(det) > 0 && lengthOs > 0 && lengthOt > 0 && std::isfinite(det) &&
        std::isfinite(lengthOs) && std::isfinite(lengthOt)) {
      face.unitDpdu = os * ((det > 0 ? 1.0 : -1.0) / lengthOs);
      face.groupWithAny = false;
    }
  }
  return faces;
}

// Face adjacency across shared (welded) edges, paired one-to-one with an edge running the
// opposite way, as the reference does: inconsistently wound neighbours do not connect.
// neighbour[3f + k]: the face across the edge from corner k to corner k + 1 of face f.
std::vector<uint32_t> mikkNeighbours(const MikkMesh& m, const std::vector<MikkFace>& faces) {
  std::vector<uint32_t> neighbour(3 * m.faceCount(), kNoFace);
  struct DirectedEdge {
    uint64_t key;  // from << 32 | to
    uint32_t corner;
    bool operator<(const DirectedEdge& o) const {
      return key != o.key ? key < o.key : corner < o.corner;
    }
  };
  std::vector<DirectedEdge> edges;
  edges.reserve(3 * m.faceCount());
  for (size_t f = 0; f < m.faceCount(); ++f) {
    if (faces[f].degenerate) continue;
    for (int k = 0; k < 3; ++k) {
      const uint64_t from = m.weldOfCorner(3 * f + k), to = m.weldOfCorner(3 * f + (k + 1) % 3);
      edges.push_back({(from << 32) | to, uint32_t(3 * f + k)});
    }
  }
  std::sort(edges.begin(), edges.end());
  // Runs of (a, b) pair up in order with the run of (b, a); each pair is visited from
  // its a < b side only.
  for (size_t i = 0; i < edges.size();) {
    size_t end = i;
    while (end < edges.size() && edges[end].key == edges[i].key) ++end;
    const uint64_t from = edges[i].key >> 32, to = edges[i].key & 0xffffffffu;
    if (from < to) {
      const uint64_t reverse = (to << 32) | from;
      auto match = std::lower_bound(edges.begin(), edges.end(), DirectedEdge{reverse, 0});
      for (size_t j = i; j < end && match != edges.end() && match->key == reverse; ++j, ++match) {
        neighbour[edges[j].corner] = match->corner / 3;
        neighbour[match->corner] = edges[j].corner / 3;
      }
    }
    i = end;
  }
  return neighbour;
}

// Groups: for each corner, the fan of faces around its vertex reachable through shared
// edges that has the same UV orientation.
// Faces are changed only in `preserving`, for faces with no UV direction of their own.
MikkGroups mikkGroups(const MikkMesh& m, std::vector<MikkFace>& faces,
                      const std::vector<uint32_t>& neighbour) {
  MikkGroups out;
  std::vector<MikkGroup>& groups = out.groups;
  std::vector<uint32_t>& groupFaces = out.groupFaces;
  std::vector<int64_t>& groupOfCorner = out.groupOfCorner;
  groupOfCorner.assign(3 * m.faceCount(), -1);
  std::vector<uint32_t> pending;
  for (size_t f = 0; f < m.faceCount(); ++f) {
    if (faces[f].degenerate || faces[f].groupWithAny) continue;
    for (int i = 0; i < 3; ++i) {
      if (groupOfCorner[3 * f + i] != -1) continue;
      const int64_t groupId = int64_t(groups.size());
      groups.push_back(
          {m.weldOfCorner(3 * f + i), faces[f].preserving, uint32_t(groupFaces.size())});
      groupFaces.push_back(uint32_t(f));
      groupOfCorner[3 * f + i] = groupId;
      pending.assign({neighbour[3 * f + i], neighbour[3 * f + (i + 2) % 3]});
      while (!pending.empty()) {
        const uint32_t g = pending.back();
        pending.pop_back();
        if (g == kNoFace) continue;
        const MikkGroup& group = groups[size_t(groupId)];
        const int k = m.cornerOfWeld(g, group.representative);
        if (k < 0 || groupOfCorner[3 * g + k] != -1) continue;
        MikkFace& face = faces[g];
        if (face.groupWithAny && groupOfCorner[3 * g] == -1 && groupOfCorner[3 * g + 1] == -1 &&
            groupOfCorner[3 * g + 2] == -1) {
          face.preserving = group.preserving;  // the first group to reach it decides
        }
        if (face.preserving != group.preserving) continue;
        groupFaces.push_back(uint32_t(g));
        groupOfCorner[3 * g + k] = groupId;
        pending.push_back(size_t(neighbour[3 * g + k]));
        pending.push_back(size_t(neighbour[3 * g + (k + 2) % 3]));
      }
    }
  }
  return out;
}

// A group's tangent: its faces' ∂P/∂u projected into the vertex's tangent plane,
// weighted by the face's angle at the vertex (measured in that plane too).
std::vector<glm::vec4> mikkGroupTangents(const MikkMesh& m, const std::vector<MikkFace>& faces,
                                         const MikkGroups& g) {
  std::vector<glm::vec4> groupTangent(g.groups.size());
  for (size_t gi = 0; gi < g.groups.size(); ++gi) {
    const MikkGroup& group = g.groups[gi];
    const uint32_t end =
        gi + 1 < g.groups.size() ? g.groups[gi + 1].firstFace : uint32_t(g.groupFaces.size());
    dvec3 sum(0), anyNormal(0, 0, 1);
    for (uint32_t i = group.firstFace; i < end; ++i) {
      const uint32_t f = g.groupFaces[i];
      if (faces[f].groupWithAny) continue;
      const int k = m.cornerOfWeld(f, group.representative);
      const uint32_t* tri = &m.mesh.indices[3 * f];
      const dvec3 n = m.normals[tri[k]];
      anyNormal = n;
      const auto project = [&](const dvec3& v) { return normalizedOrZero(v - n * glm::dot(n, v)); };
      const dvec3 p1(m.mesh.positions[tri[k]]);
      const dvec3 toPrevious = project(dvec3(m.mesh.positions[tri[(k + 2) % 3]]) - p1);
      const dvec3 toNext = project(dvec3(m.mesh.positions[tri[(k + 1) % 3]]) - p1);
      const double angle = std::acos(std::clamp(glm::dot(toPrevious, toNext), -1.0, 1.0));
      sum += angle * project(faces[f].unitDpdu);
    }
    const float w = group.preserving ? 1.0f : -1.0f;
    const dvec3 tangent = normalizedOrZero(sum);
    groupTangent[gi] =
        tangent == dvec3(0) ? fallbackTangent(anyNormal, w) : glm::vec4(glm::vec3(tangent), w);
  }
  return groupTangent;
}

// Per-corner result; ungrouped corners borrow from a grouped corner of the same vertex.
std::vector<glm::vec4> mikkCornerTangents(const MikkMesh& m, const MikkGroups& g,
                                          const std::vector<glm::vec4>& groupTangent) {
  std::vector<glm::vec4> cornerTangent(3 * m.faceCount());
  std::vector<int64_t> groupOfWeld(m.mesh.vertexCount(), -1);
  for (size_t c = 0; c < 3 * m.faceCount(); ++c) {
    if (g.groupOfCorner[c] >= 0 && groupOfWeld[m.weldOfCorner(c)] < 0) {
      groupOfWeld[m.weldOfCorner(c)] = g.groupOfCorner[c];
    }
  }
  for (size_t c = 0; c < 3 * m.faceCount(); ++c) {
    int64_t group = g.groupOfCorner[c];
    if (group < 0) group = groupOfWeld[m.weldOfCorner(c)];
    cornerTangent[c] =
        group >= 0 ? groupTangent[size_t(group)] : fallbackTangent(m.normals[m.mesh.indices[c]]);
  }
  return cornerTangent;
}

// One tangent per vertex: corners of one vertex that disagree get their own copy.
void assignVertexTangents(Mesh& mesh, const std::vector<dvec3>& normals,
                          const std::vector<glm::vec4>& cornerTangent) {
  const size_t originalVertexCount = mesh.vertexCount();
  mesh.tangents.assign(originalVertexCount, glm::vec4(0));
  std::vector<bool> assigned(originalVertexCount, false);
  std::unordered_map<uint32_t, std::vector<uint32_t>> copies;  // original → duplicates
  for (size_t c = 0; c < cornerTangent.size(); ++c) {
    const uint32_t v = mesh.indices[c];
    const glm::vec4& t = cornerTangent[c];
    if (!assigned[v]) {
      assigned[v] = true;
      mesh.tangents[v] = t;
      continue;
    }
    if (mesh.tangents[v] == t) continue;
    uint32_t target = UINT32_MAX;
    for (uint32_t copy : copies[v]) {
      if (mesh.tangents[copy] == t) target = copy;
    }
    if (target == UINT32_MAX) {
      target = uint32_t(mesh.positions.size());
      const glm::vec3 position = mesh.positions[v];  // copies: push_back may reallocate
      const glm::vec2 uv = mesh.uvs[v];
      mesh.positions.push_back(position);
      if (!mesh.normals.empty()) {
        const glm::vec3 normal = mesh.normals[v];
        mesh.normals.push_back(normal);
      }
      mesh.uvs.push_back(uv);
      mesh.tangents.push_back(t);
      if (!mesh.colors.empty()) {
        const glm::vec4 color = mesh.colors[v];
        mesh.colors.push_back(color);
      }
      if (!mesh.uvs1.empty()) {
        const glm::vec2 uv1 = mesh.uvs1[v];
        mesh.uvs1.push_back(uv1);
      }
      copies[v].push_back(target);
    }
    mesh.indices[c] = target;
  }
  for (size_t v = 0; v < originalVertexCount; ++v) {
    if (!assigned[v]) mesh.tangents[v] = fallbackTangent(normals[v]);  // unused vertex
  }
}

}  // namespace

void computeTangentsMikk(Mesh& mesh) {
  const std::vector<dvec3> normals = unitVertexNormals(mesh);
  if (mesh.uvs.empty()) {
    warnOnce(mesh.name + ": no texture coordinates, tangents are arbitrary");
    mesh.tangents.resize(mesh.vertexCount());
    for (size_t v = 0; v < normals.size(); ++v) mesh.tangents[v] = fallbackTangent(normals[v]);
    return;
  }
  const std::vector<uint32_t> weldOfVertex = weldVertices(mesh, normals);
  std::vector<glm::vec4> cornerTangent;
  {
    const MikkMesh m{mesh, normals, weldOfVertex};
    std::vector<MikkFace> faces = mikkFaces(m);                        // UV derivatives
    const std::vector<uint32_t> neighbour = mikkNeighbours(m, faces);  // adjacency
    const MikkGroups groups = mikkGroups(m, faces, neighbour);         // fans of one orientation
    cornerTangent = mikkCornerTangents(m, groups, mikkGroupTangents(m, faces, groups));
  }
  assignVertexTangents(mesh, normals, cornerTangent);  // splits vertices whose corners differ
}

TangentDifference compareTangents(const Mesh& a, const Mesh& b) {
  if (a.triangleCount() != b.triangleCount()) {
    throw std::invalid_argument("compareTangents: " + a.name + " and " + b.name +
                                " have different triangle counts");
  }
  if (a.tangents.size() != a.vertexCount() || b.tangents.size() != b.vertexCount()) {
    throw std::invalid_argument("compareTangents: both meshes need tangents");
  }
  const std::vector<dvec3> normals = unitVertexNormals(a);
  TangentDifference result;
  double angleSum = 0;
  size_t angleCount = 0, mismatches = 0;
  for (size_t c = 0; c < a.indices.size(); ++c) {
    const glm::vec4 ta = a.tangents[a.indices[c]], tb = b.tangents[b.indices[c]];
    if ((ta.w < 0) != (tb.w < 0)) ++mismatches;
    const dvec3 n = normals[a.indices[c]];
    const auto project = [&](const glm::vec4& t) {
      const dvec3 v = dvec3(glm::vec3(t));
      return normalizedOrZero(v - n * glm::dot(n, v));
    };
    const dvec3 pa = project(ta), pb = project(tb);
    if (pa == dvec3(0) || pb == dvec3(0)) continue;
    const double degrees = std::acos(std::clamp(glm::dot(pa, pb), -1.0, 1.0)) * (180.0 / M_PI);
    angleSum += degrees;
    result.maxDeg = std::max(result.maxDeg, float(degrees));
    ++angleCount;
  }
  result.meanDeg = angleCount ? float(angleSum / double(angleCount)) : 0.0f;
  result.handednessMismatch =
      a.indices.empty() ? 0.0f : float(mismatches) / float(a.indices.size());
  return result;
}

}  // namespace relief
