// Where a world point lands on a pinhole camera's film, and the film's size: what dicing
// (displacement/dicing.h) needs of the camera, without the renderer's ray generation
// (render/camera.h's Camera is a FilmProjection that also makes rays).
#pragma once
#include <glm/glm.hpp>

namespace relief {

class FilmProjection {
 public:
  // Projects a world point to film pixels; false when behind the camera.
  bool project(const glm::vec3& p, glm::vec2* film) const {
    const glm::vec3 v = p - origin_;
    const float z = glm::dot(v, forward_);
    if (z <= 1e-6f) return false;
    const glm::vec3 onPlane = v / z - topLeft_;
    const float rl2 = glm::dot(right_, right_), dl2 = glm::dot(down_, down_);
    *film = glm::vec2(glm::dot(onPlane, right_) / rl2, glm::dot(onPlane, down_) / dl2);
    return true;
  }

  const glm::vec3& position() const { return origin_; }
  const glm::vec3& forward() const { return forward_; }
  float pixelSpread() const { return pixelSpread_; }  // radians per pixel at the centre
  int width() const { return width_; }
  int height() const { return height_; }

 protected:
  int width_ = 1, height_ = 1;
  // Image-plane basis at distance 1: one pixel step in x and y, the top-left corner's direction.
  glm::vec3 origin_{0}, right_{1, 0, 0}, down_{0, -1, 0}, topLeft_{0}, forward_{0, 0, -1};
  float pixelSpread_ = 0.001f;
};

}  // namespace relief
