// glTF 2.0 import (.gltf with external or embedded buffers, and .glb): triangle meshes,
// their node instances, PBR materials mapped onto relief's material plugins, and the first
// perspective camera. Everything else (animation, skins, morph targets, lights) is ignored
// with a warning.
#pragma once
#include <glm/glm.hpp>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "scene/mesh.h"

namespace relief {

struct GltfCamera {
  glm::mat4 toWorld{1};  // camera → world; the camera looks down its local -Z, +Y up
  float yfov = 0;        // vertical field of view, radians
  float aspect = 0;      // width / height, 0 when the file leaves it to the renderer
  float znear = 0;
  std::string name;
};

struct GltfContent {
  std::vector<Mesh> meshes;               // one per (glTF mesh, triangle primitive)
  std::vector<nlohmann::json> materials;  // relief material specs; Mesh::material indexes them
  std::vector<MeshInstance> instances;    // one per (node, primitive); world transforms
  std::optional<GltfCamera> camera;       // the first node with a perspective camera
  // The glTF name of each of `materials` ("" when unnamed), which scenes address them by.
  std::vector<std::string> materialNames;
};

// Loads `path` (.gltf or .glb, told apart by the binary magic). Meshes are named
// "<path>: mesh '<name>' primitive <i>" and pass validateMesh; COLOR_0 becomes Mesh::colors
// (RGB or RGBA, normalized integers decoded), TEXCOORD_1 Mesh::uvs1. Materials:
//   metallic-roughness → {"type": "gltf_pbr", "base_color": C, "metallic": m, "roughness": r,
//                         "metallic_roughness": T, "emission": E·strength,
//                         "emission_texture": T, "ior": n, "specular": s}
//   KHR_materials_transmission ≥ 0.5, no texture
//                      → {"type": "dielectric", "ior": n, "roughness": r, "transmittance": C}
//                        (warned as an approximation)
//   normalTexture      → {"type": "normalmap", "normals": T, "scale": s, "material": base}
//   no material        → {"type": "diffuse", "color": [0.8, 0.8, 0.8]} (appended once)
// C is baseColorFactor (rgb), or the baseColorTexture's T with "factor": baseColorFactor when
// that is not 1; m and r are the factors, which the plugin multiplies by the metallicRoughness
// texture's B and G channels; emission, ior and specular appear only when the file gives them.
// occlusionTexture is not applied (a path tracer computes its own occlusion); clearcoat and
// other extensions are warned about and ignored. A texture T is {"texture": file, "wrap": mode},
// with "texcoord": 1 when it reads TEXCOORD_1 and "transform": [a, b, c, d, e, f] for
// KHR_texture_transform (see addTextureTransform for the rotation's sign). Texture files are
// absolute paths.
//
// Images embedded in a .glb or as data: URIs are written once to relief's cache folder,
// <$XDG_CACHE_HOME or ~/.cache>/relief/gltf-images/<hash of the bytes>.<ext>
// (textures.h reliefCacheDir), never to the system temp folder, and read from there through
// the same texture path as any file: the sRGB linearisation, the MIP cache and the
// TextureSystem key on file names, so one code path serves both (OIIO's in-memory IOProxy
// would need a second one). Named by content, the same image embedded twice (in one file or
// in several) is one file and is loaded once. Entries unchanged for 30 days are removed, and
// the oldest beyond 512 MiB; an entry in use is renewed after 15 days, so it is never pruned
// while a render may read it. Sampler wrap modes map to "wrap": "periodic" | "clamp" | "mirror".
//
// Per mesh (Mesh::alpha, Mesh::doubleSided; scene/mesh_alpha.h), from its material:
//   alphaMode MASK  → the surface is cut out where alpha < alphaCutoff (default 0.5);
//   alphaMode BLEND → stochastic transparency: a ray passes with probability 1 − alpha;
//   alpha = baseColorFactor.a × the baseColorTexture's alpha (read at TEXCOORD_0).
// The cut-out applies to every ray (camera, shadow, bounce), through the accelerator's filter
// callbacks. doubleSided false (glTF's default, and the default material's): camera rays pass
// through back faces (seen from the side the counter-clockwise winding faces away from, after
// the node transform, mirrored ones included); shadow and bounce rays see both sides, as
// culling them would let light leak through closed single-sided models. Light sampling of
// emissive meshes ignores the cut-out. Both belong to the mesh, so a scene that gives the
// glTF object another "material" keeps them.
// Throws InputError naming the file: missing or unreadable, malformed JSON or binary (with
// tinygltf's message), accessors outside their buffers, invalid geometry.
// External files (buffer and image URIs) are read only from the glTF's folder and the
// `searchPaths` folders, after ".." and symlinks are resolved; absolute paths, escapes and
// URI schemes other than data: are InputErrors naming the URI (README: what a glTF may read).
GltfContent loadGltf(const std::string& path, const std::vector<std::string>& searchPaths = {});

}  // namespace relief
