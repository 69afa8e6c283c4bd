// Triangle meshes as the scene holds them: object space, one material per mesh.
#pragma once
#include <cstdint>
#include <glm/glm.hpp>
#include <string>
#include <vector>

#include "scene/mesh_alpha.h"

namespace relief {

struct Mesh {
  std::string name;  // for messages: "file.glb: mesh 'Cube' primitive 0"
  std::vector<glm::vec3> positions;
  std::vector<glm::vec3> normals;   // empty, or one per position (unit)
  std::vector<glm::vec2> uvs;       // empty, or one per position (glTF convention: v down)
  std::vector<glm::vec4> tangents;  // empty, or one per position (xyz, w = ±1 handedness)
  std::vector<glm::vec4> colors;    // empty, or one per position: glTF COLOR_0, linear RGBA
  std::vector<glm::vec2> uvs1;      // empty, or one per position: glTF TEXCOORD_1
  std::vector<uint32_t> indices;    // 3 per triangle
  // Diced meshes only: the height each vertex was displaced by (the geometry's share of the
  // relief, which the hybrid method's bump takes off its own).
  std::vector<float> heights;
  int material = -1;  // index into Scene::materials
  // Cut-outs and culling (scene/mesh_alpha.h). They belong to the mesh, so a scene that gives
  // a glTF object another material keeps its leaves' shapes.
  MeshAlpha alpha;
  bool doubleSided = true;  // false: camera rays pass through its back faces (glTF)

  size_t triangleCount() const { return indices.size() / 3; }
  size_t vertexCount() const { return positions.size(); }
};

struct MeshInstance {
  uint32_t mesh = 0;                 // index into Scene::meshes
  glm::mat4 toWorld = glm::mat4(1);  // object → world
};

// Area-weighted vertex normals, welded: copies of one position (UV seams, hard edges) get
// the same normal, the normalised sum of the facet normals around the point. For meshes
// without normals that are displaced; (0, 0, 0) where no facet has area.
std::vector<glm::vec3> weldedVertexNormals(const Mesh& mesh);

// Checks indices, finiteness, attribute sizes; throws InputError naming mesh.name.
// Warns (once, naming the mesh) about degenerate triangles and missing UVs/normals.
void validateMesh(const Mesh& mesh);

}  // namespace relief
