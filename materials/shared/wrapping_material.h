// The base of the relief plugins (bump, normalmap, parallax, pom): a material that shades the
// one its "material" parameter names, with a perturbed normal or a shifted UV, and emits as
// that one does (relief changes the surface's shape, not its light).
#pragma once

#include <relief/plugin.h>

#include <string>

namespace relief {

class WrappingMaterial : public Material {
 public:
  Color emission(const ShadingPoint& sp) const override { return nested_->emission(sp); }
  bool isEmissive() const override { return nested_->isEmissive(); }
  Color averageEmission() const override { return nested_->averageEmission(); }

 protected:
  // Reads the wrapped material; a scene without one fails naming the plugin ("'bump' needs
  // the \"material\" it perturbs"). Plugins call it where their parameters are read in order.
  void readWrapped(const Params& params, const char* plugin, const char* whatItDoes) {
    nested_ = params.getMaterial("material");
    if (!nested_)
      params.fail("'" + std::string(plugin) + "' needs the \"material\" it " + whatItDoes);
  }

  const Material* nested_ = nullptr;
};

}  // namespace relief
