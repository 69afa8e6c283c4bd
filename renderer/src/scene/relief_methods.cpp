#include "scene/relief_methods.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "core/json_checks.h"
#include "scene/mesh_normal_map.h"
#include "textures/normalmap_from_height.h"

namespace relief {

NormalMapSource normalMapSourceOf(const nlohmann::json& relief, const std::string& where) {
  if (!relief.is_object() || !relief.contains("normal_map")) return NormalMapSource::Mesh;
  const nlohmann::json& v = relief["normal_map"];
  if (v == "mesh") return NormalMapSource::Mesh;
  if (v == "image-space") return NormalMapSource::ImageSpace;
  throw InputError(where + ".normal_map: expected \"mesh\" or \"image-space\", got " +
                   quoteJson(v));
}

int normalMapResolution(const HeightField& height, const nlohmann::json& options,
                        const std::string& where) {
  if (options.contains("normal_resolution")) {
    const nlohmann::json& r = options["normal_resolution"];
    if (!r.is_number() || r.get<double>() != std::floor(r.get<double>()) ||
        !(r.get<double>() >= 2 && r.get<double>() <= 16384))
      throw InputError(where + ": normal_resolution must be an integer in 2..16384, got " +
                       quoteJson(r));
    return int(r.get<double>());
  }
  // Enough texels for ~4 per smallest feature, as a power of two in [256, 2048].
  const float want = 4.0f / std::max(height.featureSize(), 1e-6f);
  int resolution = 256;
  while (resolution < want && resolution < 2048) resolution *= 2;
  return resolution;
}

nlohmann::json normalMapSpecFromHeight(const HeightField& height, const nlohmann::json& options,
                                       float worldPerUv, const std::string& where) {
  const int resolution = normalMapResolution(height, options, where);
  // Heights are already in scene units (scale applied), hence heightScale = 1.
  const float a = normalMapStrengthFor(1.0f, resolution, worldPerUv);
  const std::string path = cachedNormalMapFor(height, resolution, a, true);
  nlohmann::json spec = options.value("normal", nlohmann::json::object());
  spec["type"] = "normalmap";
  spec["normals"] = {{"texture", path}, {"wrap", "periodic"}};
  return spec;
}

nlohmann::json meshNormalMapSpec(const HeightField& height, const nlohmann::json& options,
                                 const Mesh& mesh, const glm::mat4& toWorld,
                                 const std::string& where) {
  const int resolution = normalMapResolution(height, options, where);
  nlohmann::json spec = options.value("normal", nlohmann::json::object());
  spec["type"] = "normalmap";
  if (mesh.uvs.empty() || mesh.triangleCount() == 0) return spec;
  // A midlevel shifts h by a constant, which no slope sees; keyed anyway, so the cache never
  // has to know that.
  const std::string extraKey =
      options.contains("midlevel") ? "midlevel=" + options["midlevel"].dump() : "";
  const CachedMeshNormalMap map =
      cachedMeshNormalMapFor(mesh, toWorld, height, resolution, extraKey);
  const vec2 scale = map.layout.uvScale(), offset = map.layout.uvOffset();
  spec["normals"] = {{"texture", map.path},
                     {"wrap", map.layout.periodic() ? "periodic" : "clamp"},
                     {"uv_scale", {scale.x, scale.y}},
                     {"uv_offset", {offset.x, offset.y}}};
  return spec;
}

}  // namespace relief
