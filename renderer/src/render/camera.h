// Perspective pinhole camera with ray differentials.
#pragma once
#include <cmath>
#include <glm/glm.hpp>
#include <glm/gtc/matrix_transform.hpp>

#include "core/film_projection.h"
#include "core/ray.h"

namespace relief {

// The projection half (where points land on the film, its size) is FilmProjection, which
// dicing reads without depending on the renderer.
class Camera : public FilmProjection {
 public:
  Camera() = default;
  // fovY in degrees; toWorld maps camera space (looking down -Z, +Y up) to world.
  Camera(const glm::mat4& toWorld, float fovYDeg, int width, int height) {
    width_ = width;
    height_ = height;
    tanHalf_ = std::tan(glm::radians(fovYDeg) * 0.5f);
    aspect_ = float(width) / float(height);
    origin_ = glm::vec3(toWorld * glm::vec4(0, 0, 0, 1));
    // Image-plane basis at distance 1: one pixel step in x and y.
    right_ =
        glm::vec3(toWorld * glm::vec4(1, 0, 0, 0)) * (2.0f * tanHalf_ * aspect_ / float(width));
    down_ = glm::vec3(toWorld * glm::vec4(0, -1, 0, 0)) * (2.0f * tanHalf_ / float(height));
    topLeft_ = glm::vec3(toWorld * glm::vec4(-tanHalf_ * aspect_, tanHalf_, -1, 0));
    forward_ = glm::normalize(glm::vec3(toWorld * glm::vec4(0, 0, -1, 0)));
    pixelSpread_ = 2.0f * tanHalf_ / float(height);
  }

  static Camera lookAt(const glm::vec3& eye, const glm::vec3& target, const glm::vec3& up,
                       float fovYDeg, int width, int height) {
    const glm::mat4 view = glm::lookAt(eye, target, up);
    return Camera(glm::inverse(view), fovYDeg, width, height);
  }

  // Film position in pixels (x right, y down; pixel (i,j) covers [i,i+1)×[j,j+1)).
  Ray generate(float filmX, float filmY) const {
    Ray r;
    r.o = origin_;
    const glm::vec3 dir = topLeft_ + right_ * filmX + down_ * filmY;
    r.d = glm::normalize(dir);
    r.hasDifferentials = true;
    r.rxO = r.ryO = origin_;
    r.rxD = glm::normalize(dir + right_);
    r.ryD = glm::normalize(dir + down_);
    r.hasCone = true;
    r.coneWidth = 0;
    r.coneSpread = pixelSpread_;
    return r;
  }

 private:
  float tanHalf_ = 0.5f, aspect_ = 1;
};

}  // namespace relief
