// `--relief auto`: where a surface needs true geometry, predicted before rendering.
//
// Bump mapping shades the right normals at the wrong place: it cannot move what the camera
// sees. How far true relief would move it is the parallax of the height range at that point:
// a point lifted by Δh along its normal n moves on the film by
//     camera  Δh · sin θv / (d · pixelSpread)        θv between n and the way to the camera,
//                                                    d the distance to it;
// and its shadow moves along the surface by Δh · tan θl for each light (θl between n and the
// way to the light), seen from the camera at
//     shadow  Δh · tan θl · |t − (t·v) v| / (d · pixelSpread)   t the shadow's direction on
//                                                               the surface, v toward the eye.
// A plane seen head-on gets 0 (bump is exact there but for the shadows), the same plane at
// grazing Δh / (d · pixelSpread), a sphere's outline band the width where sin θv exceeds
// the threshold's share. Points the camera does not frame (10% margin, as dicing's) predict 0:
// off-screen and hidden parts, which only shadows and reflections see, get auto's coarse mesh
// and its bump. The environment casts no predicted shadow (no one direction to judge), and
// the shadow term is 0 on faces turned from a light (the base shadows them already); tan θl is
// capped at kMaxShadowSlope, so that grazing light, where shadows are longest, still counts.
#pragma once
#include <glm/glm.hpp>
#include <vector>

#include "core/film_projection.h"
#include "scene/scene.h"

namespace relief {

class ParallaxPredictor {
 public:
  static constexpr float kMaxShadowSlope = 8;  // tan θl at most: the light 7° above the surface

  // `heightRange`: max − min of the relief's height (scene units; HeightField::range).
  // Point, sphere and directional lights cast predicted shadows.
  ParallaxPredictor(const FilmProjection& camera, float heightRange,
                    const std::vector<LightDesc>& lights);

  // Film pixels the true relief would move what the camera sees at p (unit normal n): the
  // larger of the camera and shadow terms above; 0 off screen.
  float pixels(const glm::vec3& p, const glm::vec3& n) const {
    return heightRange_ * pixelsPerHeight(p, n);
  }
  // The same per unit of height: what a local height range Δh is multiplied by.
  float pixelsPerHeight(const glm::vec3& p, const glm::vec3& n) const;
  float heightRange() const { return heightRange_; }

 private:
  struct Caster {
    bool directional = false;
    glm::vec3 where{0};  // unit direction toward the light, or its position
  };
  bool framed(const glm::vec3& p) const;
  float shadowSlope(const glm::vec3& p, const glm::vec3& n, const glm::vec3& v) const;

  const FilmProjection& camera_;
  float heightRange_;
  std::vector<Caster> casters_;
};

}  // namespace relief
