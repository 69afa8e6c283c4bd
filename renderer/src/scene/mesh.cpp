// validateMesh: the one gate every mesh passes before the accelerator and the materials see
// it, so that a broken input file fails with a message naming the mesh instead of producing
// NaN pixels or crashing Embree. Problems that still render (degenerate triangles, missing
// attributes) only warn.
#include "scene/mesh.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>
#include <tuple>
#include <vector>

#include "core/error.h"

namespace relief {
namespace {

bool isFinite(float x) {
  return std::isfinite(x);
}
bool isFinite(const glm::vec2& v) {
  return isFinite(v.x) && isFinite(v.y);
}
bool isFinite(const glm::vec3& v) {
  return isFinite(v.x) && isFinite(v.y) && isFinite(v.z);
}
bool isFinite(const glm::vec4& v) {
  return isFinite(glm::vec3(v)) && isFinite(v.w);
}

std::string formatPoint(const glm::vec3& p) {
  std::ostringstream out;
  out << "(" << p.x << ", " << p.y << ", " << p.z << ")";
  return out.str();
}

[[noreturn]] void fail(const Mesh& mesh, const std::string& problem) {
  throw InputError(mesh.name + ": " + problem);
}

template <class Vec>
void checkAttribute(const Mesh& mesh, const std::vector<Vec>& values, const char* what) {
  if (!values.empty() && values.size() != mesh.positions.size()) {
    fail(mesh, std::string(what) + " has " + std::to_string(values.size()) +
                   " entries but there are " + std::to_string(mesh.positions.size()) +
                   " positions");
  }
  for (size_t i = 0; i < values.size(); ++i) {
    if (!isFinite(values[i])) {
      fail(mesh, std::string(what) + " of vertex " + std::to_string(i) + " is not finite");
    }
  }
}

// "Zero area" relative to the edge lengths, so that tiny but well-shaped triangles of a
// finely tessellated model do not count; exactly collinear or repeated corners do.
constexpr float kDegenerateSine = 1e-7f;

bool isDegenerate(const glm::vec3& e1, const glm::vec3& e2) {
  const float crossLength = glm::length(glm::cross(e1, e2));
  return !(crossLength > kDegenerateSine * glm::length(e1) * glm::length(e2));
}

bool isDegenerate(const glm::vec2& e1, const glm::vec2& e2) {
  const float det = std::fabs(e1.x * e2.y - e1.y * e2.x);
  return !(det > kDegenerateSine * glm::length(e1) * glm::length(e2));
}

}  // namespace

std::vector<glm::vec3> weldedVertexNormals(const Mesh& mesh) {
  // Welded by position value (so -0 and +0 are one point).
  std::map<std::tuple<float, float, float>, uint32_t> firstAt;
  std::vector<uint32_t> weld(mesh.positions.size());
  for (uint32_t v = 0; v < mesh.positions.size(); ++v) {
    const glm::vec3& p = mesh.positions[v];
    weld[v] = firstAt.emplace(std::make_tuple(p.x, p.y, p.z), v).first->second;
  }
  std::vector<glm::vec3> sum(mesh.positions.size(), glm::vec3(0));
  for (size_t t = 0; t + 2 < mesh.indices.size(); t += 3) {
    const uint32_t a = mesh.indices[t], b = mesh.indices[t + 1], c = mesh.indices[t + 2];
    // |cross| is twice the area: the sum is area-weighted.
    const glm::vec3 n =
        glm::cross(mesh.positions[b] - mesh.positions[a], mesh.positions[c] - mesh.positions[a]);
    if (!isFinite(n)) continue;
    sum[weld[a]] += n;
    sum[weld[b]] += n;
    sum[weld[c]] += n;
  }
  std::vector<glm::vec3> normals(mesh.positions.size());
  for (size_t v = 0; v < normals.size(); ++v) {
    const glm::vec3 n = sum[weld[v]];
    const float len = glm::length(n);
    normals[v] = len > 0 && std::isfinite(len) ? n / len : glm::vec3(0);
  }
  return normals;
}

void validateMesh(const Mesh& mesh) {
  if (mesh.indices.size() % 3 != 0) {
    fail(mesh, "index count " + std::to_string(mesh.indices.size()) + " is not a multiple of 3");
  }
  if (mesh.indices.empty()) fail(mesh, "has no triangles");

  for (size_t i = 0; i < mesh.positions.size(); ++i) {
    if (!isFinite(mesh.positions[i])) {
      fail(mesh, "position of vertex " + std::to_string(i) + " is not finite");
    }
  }
  checkAttribute(mesh, mesh.normals, "normal");
  checkAttribute(mesh, mesh.uvs, "texture coordinate");
  checkAttribute(mesh, mesh.tangents, "tangent");
  checkAttribute(mesh, mesh.colors, "vertex colour");
  checkAttribute(mesh, mesh.uvs1, "second texture coordinate");
  for (size_t i = 0; i < mesh.normals.size(); ++i) {
    // A zero normal turns into NaN shading frames; the loaders repair them before this.
    if (!(glm::dot(mesh.normals[i], mesh.normals[i]) > 0)) {
      fail(mesh, "normal of vertex " + std::to_string(i) + " has zero length");
    }
  }

  const size_t vertexCount = mesh.positions.size();
  for (size_t i = 0; i < mesh.indices.size(); ++i) {
    if (mesh.indices[i] >= vertexCount) {
      fail(mesh, "index " + std::to_string(i) + " refers to vertex " +
                     std::to_string(mesh.indices[i]) + " but there are only " +
                     std::to_string(vertexCount) + " vertices");
    }
  }

  // Edges are between vertex indices: vertices duplicated at UV seams are distinct, as
  // the renderer and the displacement dicer see them. Sorting the undirected edges puts
  // the uses of one edge next to each other (faster than hashing on big meshes).
  std::vector<uint64_t> edges;
  edges.reserve(mesh.indices.size());
  size_t degenerateTriangles = 0, degenerateUvTriangles = 0;
  for (size_t t = 0; t < mesh.triangleCount(); ++t) {
    const uint32_t a = mesh.indices[3 * t], b = mesh.indices[3 * t + 1],
                   c = mesh.indices[3 * t + 2];
    const glm::vec3 &pa = mesh.positions[a], &pb = mesh.positions[b], &pc = mesh.positions[c];
    if (isDegenerate(pb - pa, pc - pa)) ++degenerateTriangles;
    if (!mesh.uvs.empty() && isDegenerate(mesh.uvs[b] - mesh.uvs[a], mesh.uvs[c] - mesh.uvs[a])) {
      ++degenerateUvTriangles;
    }
    if (a == b || b == c || c == a) continue;  // no real edges; counted as degenerate
    for (auto [u, v] : {std::pair{a, b}, std::pair{b, c}, std::pair{c, a}}) {
      edges.push_back(u < v ? (uint64_t(u) << 32) | v : (uint64_t(v) << 32) | u);
    }
  }
  std::sort(edges.begin(), edges.end());
  for (size_t i = 2; i < edges.size(); ++i) {
    if (edges[i] == edges[i - 2]) {
      const uint32_t u = uint32_t(edges[i] >> 32), v = uint32_t(edges[i]);
      fail(mesh, "non-manifold edge: more than two triangles share the edge between vertex " +
                     std::to_string(u) + " " + formatPoint(mesh.positions[u]) + " and vertex " +
                     std::to_string(v) + " " + formatPoint(mesh.positions[v]));
    }
  }

  if (degenerateTriangles > 0) {
    warnOnce(mesh.name + ": " + std::to_string(degenerateTriangles) + " of " +
             std::to_string(mesh.triangleCount()) + " triangles have zero area");
  }
  if (mesh.normals.empty()) {
    warnOnce(mesh.name + ": no vertex normals, shading with the flat geometric normal");
  }
  if (mesh.uvs.empty()) {
    warnOnce(mesh.name +
             ": no texture coordinates, textures see uv = (0, 0) (a relief is skipped)");
  } else if (degenerateUvTriangles > 0) {
    warnOnce(mesh.name + ": " + std::to_string(degenerateUvTriangles) + " of " +
             std::to_string(mesh.triangleCount()) +
             " triangles have zero area in UV space (no tangent frame there)");
  }
}

}  // namespace relief
