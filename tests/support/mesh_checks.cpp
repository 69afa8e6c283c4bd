#include "support/mesh_checks.h"

#include <map>
#include <tuple>
#include <vector>

namespace relief::test {

WeldedTopology weldedTopology(const Mesh& mesh) {
  // A map on the float values: -0 and +0 compare equal, as positions they are one point.
  std::map<std::tuple<float, float, float>, uint32_t> idOf;
  std::vector<uint32_t> welded(mesh.vertexCount());
  for (size_t v = 0; v < mesh.vertexCount(); ++v) {
    const glm::vec3& p = mesh.positions[v];
    welded[v] = idOf.emplace(std::make_tuple(p.x, p.y, p.z), uint32_t(idOf.size())).first->second;
  }
  WeldedTopology t;
  std::map<std::pair<uint32_t, uint32_t>, int> directed;
  for (size_t f = 0; f < mesh.triangleCount(); ++f) {
    const uint32_t w[3] = {welded[mesh.indices[3 * f]], welded[mesh.indices[3 * f + 1]],
                           welded[mesh.indices[3 * f + 2]]};
    if (w[0] == w[1] || w[1] == w[2] || w[2] == w[0]) {
      ++t.degenerate;
      continue;
    }
    ++t.faces;
    for (int e = 0; e < 3; ++e) ++directed[{w[e], w[(e + 1) % 3]}];
  }
  std::map<std::pair<uint32_t, uint32_t>, int> undirected;
  for (const auto& [edge, count] : directed) {
    undirected[{std::min(edge.first, edge.second), std::max(edge.first, edge.second)}] += count;
    if (count > 1) ++t.misoriented;
  }
  for (const auto& [edge, count] : undirected) {
    if (count == 1) ++t.boundary;
    if (count > 2) ++t.overused;
  }
  t.vertices = idOf.size();
  t.edges = undirected.size();
  return t;
}

}  // namespace relief::test
