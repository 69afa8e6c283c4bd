// Params backed by a JSON object from a scene file. Every getter marks its key as used, so
// the scene loader can warn about typos ("roughnes") once the plugin has been created.
#pragma once
#include <relief/plugin.h>

#include <nlohmann/json.hpp>
#include <set>
#include <string>

namespace relief {

// What a material's parameters may refer to; the scene's resource owner implements it and
// keeps everything it returns alive for the whole render.
class ParamContext {
 public:
  virtual ~ParamContext() = default;
  virtual const Texture* constantTexture(const Color& value) = 0;
  // spec is {"texture": "file", ...} (or a procedural texture object).
  virtual const Texture* texture(const nlohmann::json& spec, bool srgb,
                                 const std::string& where) = 0;
  virtual const HeightField* height(const nlohmann::json& spec, const std::string& where) = 0;
  virtual const Material* material(const nlohmann::json& spec, const std::string& where) = 0;
};

class JsonParams final : public Params {
 public:
  // `where` names the file and the object, e.g. "scenes/a.json: materials[\"gold\"]".
  JsonParams(const nlohmann::json& object, std::string where, ParamContext& context);

  bool has(const char* key) const override;
  float getFloat(const char* key, float def) const override;
  int getInt(const char* key, int def) const override;
  bool getBool(const char* key, bool def) const override;
  Color getColor(const char* key, const Color& def) const override;
  std::string getString(const char* key, const std::string& def) const override;
  const Texture* getTexture(const char* key, const Color& def) const override;
  const Texture* getDataTexture(const char* key, const Color& def) const override;
  const HeightField* getHeight(const char* key) const override;
  const Material* getMaterial(const char* key) const override;
  [[noreturn]] void fail(const std::string& message) const override;
  void warn(const std::string& message) const override;

  // Keys present in the object that no getter asked for ("type" excluded).
  std::vector<std::string> unusedKeys() const;
  // Keys a getter asked for, present or not (the plugin's known keys, for suggestions).
  std::vector<std::string> usedKeys() const;
  const std::string& where() const { return where_; }

 private:
  const nlohmann::json* lookup(const char* key) const;
  const Texture* textureImpl(const char* key, const Color& def, bool srgb) const;
  const nlohmann::json& object_;
  std::string where_;
  ParamContext& context_;
  mutable std::set<std::string> used_;
};

// Parses a number or [r,g,b] into a colour; throws InputError naming `where` otherwise.
Color parseColor(const nlohmann::json& value, const std::string& where);

}  // namespace relief
