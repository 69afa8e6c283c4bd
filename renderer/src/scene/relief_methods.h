// How a material's relief (one height source) becomes each rendering method.
#pragma once
#include <relief/plugin.h>

#include <glm/glm.hpp>
#include <nlohmann/json.hpp>
#include <string>

#include "scene/mesh.h"

namespace relief {

// How `--relief normal` makes its map: the relief's "normal_map" option.
enum class NormalMapSource {
  Mesh,        // "mesh" (default): baked against each mesh (scene/mesh_normal_map.h)
  ImageSpace,  // "image-space": the CS300 slides' section I formula, one world length per UV
};
// The relief's "normal_map" (default "mesh"); throws InputError naming `where`.
NormalMapSource normalMapSourceOf(const nlohmann::json& relief, const std::string& where);

// Texels per unit of UV for the relief's normal map: "normal_resolution", or enough for ~4 per
// smallest feature of the height, as a power of two in [256, 2048].
int normalMapResolution(const HeightField& height, const nlohmann::json& options,
                        const std::string& where);

// The `normalmap` plugin spec (without "material") for `--relief normal` with "normal_map":
// "image-space": the map is built from the height with the CS300 slides' section I formula
// (cached on disk) and `a` chosen so that, on a surface spanning `worldPerUv` scene units per unit
// of UV in both directions, the normal map and the bump agree. Where UVs are stretched
// (|∂P/∂u| ≠ |∂P/∂v|, or either ≠ worldPerUv) its slopes are off by the ratio: see
// scene/mesh_normal_map.h.
nlohmann::json normalMapSpecFromHeight(const HeightField& height, const nlohmann::json& options,
                                       float worldPerUv, const std::string& where);

// The `normalmap` plugin spec (without "material") for `--relief normal` on `mesh` placed by
// `toWorld` ("normal_map": "mesh"): the map baked against that mesh (cached on disk), looked up
// with the UVs the height uses. A mesh without UVs gets no map (normalmap warns and shades it
// unmapped, as bump shades it unbumped).
nlohmann::json meshNormalMapSpec(const HeightField& height, const nlohmann::json& options,
                                 const Mesh& mesh, const glm::mat4& toWorld,
                                 const std::string& where);

}  // namespace relief
