// Owns what materials refer to: textures, height fields and the materials themselves, for
// the lifetime of a render. Implements ParamContext for JsonParams.
#pragma once
#include <relief/plugin.h>

#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "plugins/json_params.h"
#include "plugins/registry.h"
#include "textures/textures.h"

namespace relief {

// Wrapper materials deeper than this are refused (each level recurses through its plugin).
constexpr int kMaxMaterialNesting = 64;

class SceneResources final : public ParamContext {
 public:
  // baseDir resolves relative file names (the scene file's folder).
  explicit SceneResources(std::string baseDir);
  ~SceneResources() override;

  // Named materials from the scene's "materials" object; created on first use.
  void declareMaterial(const std::string& name, const nlohmann::json& spec,
                       const std::string& where);
  const Material* namedMaterial(const std::string& name, const std::string& where);

  // ParamContext
  const Texture* constantTexture(const Color& value) override;
  const Texture* texture(const nlohmann::json& spec, bool srgb, const std::string& where) override;
  const HeightField* height(const nlohmann::json& spec, const std::string& where) override;
  const Material* material(const nlohmann::json& spec, const std::string& where) override;

  // Takes ownership of a material created outside (relief wrappers).
  const Material* adopt(MaterialPtr material);
  const Texture* adopt(std::unique_ptr<Texture> texture);
  const HeightField* adopt(std::unique_ptr<HeightField> height);
  const std::string& baseDir() const { return baseDir_; }
  // Relative names: the scene's folder first, then each search path where the file exists.
  std::string resolvePath(const std::string& file) const;
  void setSearchPaths(std::vector<std::string> paths) { searchPaths_ = std::move(paths); }
  const std::vector<std::string>& searchPaths() const { return searchPaths_; }
  // Every file resolvePath has resolved (the scene's textures, heights, environment maps and
  // meshes): the files a render reads, which its outputs must not overwrite.
  std::vector<std::string> inputFiles() const;

  // Memory of the image files the textures and height fields made here have read since the
  // last forgetTextureReads() (normal maps generated from heights included): TextureFile.
  size_t textureBytes() const { return textureBytesRead(textureFiles_); }
  void forgetTextureReads() const { relief::forgetTextureReads(textureFiles_); }

 private:
  std::string resolveName(const std::string& file) const;

  std::string baseDir_;
  std::vector<std::string> searchPaths_;
  mutable std::mutex inputMutex_;
  mutable std::vector<std::string> inputFiles_;
  std::vector<std::unique_ptr<Texture>> textures_;
  std::vector<std::unique_ptr<HeightField>> heights_;
  std::vector<MaterialPtr> materials_;
  TextureFiles textureFiles_;
  struct Named {
    nlohmann::json spec;
    std::string where;
    const Material* created = nullptr;
    bool creating = false;
  };
  std::map<std::string, Named> named_;
  int nesting_ = 0;  // material() calls in progress (wrappers inside wrappers)
};

}  // namespace relief
