// Topology of a displaced mesh after welding vertices by position: the checks that tell a
// closed surface from one with cracks or T-junctions.
#pragma once
#include <cstddef>

#include "scene/mesh.h"

namespace relief::test {

struct WeldedTopology {
  size_t vertices = 0, edges = 0, faces = 0;  // after welding; faces without degenerate ones
  size_t boundary = 0;     // edges used by one triangle: a crack or T-junction in a closed mesh
  size_t overused = 0;     // edges used by more than two triangles
  size_t misoriented = 0;  // edges used twice in the same direction (a flipped neighbour)
  size_t degenerate = 0;   // triangles with two corners at one position
  long long euler() const { return (long long)vertices - (long long)edges + (long long)faces; }
  // A closed, consistently wound 2-manifold: every edge in exactly two triangles, once in
  // each direction.
  bool closed() const { return boundary == 0 && overused == 0 && misoriented == 0; }
};

// Welds by exact position value (-0 == +0), then counts edge uses.
WeldedTopology weldedTopology(const Mesh& mesh);

}  // namespace relief::test
