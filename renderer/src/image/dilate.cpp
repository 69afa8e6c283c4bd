#include "image/dilate.h"

#include "core/stop.h"

namespace relief {

namespace {

template <class T>
T zeroOf() {
  return T(0);
}

template <class T>
void dilateImpl(int width, int height, const std::vector<TexelState>& state, int padding,
                std::vector<T>* values) {
  const size_t n = size_t(width) * height;
  std::vector<uint8_t> filled(n);
  size_t pendingMisses = 0;
  for (size_t i = 0; i < n; ++i) {
    filled[i] = state[i] == TexelState::Hit;
    pendingMisses += state[i] == TexelState::Miss;
  }
  auto touchesFilled = [&](int x, int y) {
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        const int nx = x + dx, ny = y + dy;
        if (nx >= 0 && ny >= 0 && nx < width && ny < height && filled[size_t(ny) * width + nx])
          return true;
      }
    return false;
  };
  std::vector<size_t> fillNow;
  for (int pass = 1;; ++pass) {
    throwIfStopRequested("filling the map's borders");
    const bool padMore = pass <= padding;
    if (!padMore && pendingMisses == 0) break;
    fillNow.clear();
    for (int y = 0; y < height; ++y)
      for (int x = 0; x < width; ++x) {
        const size_t i = size_t(y) * width + x;
        if (filled[i]) continue;
        if (state[i] == TexelState::Uncovered && !padMore) continue;
        if (touchesFilled(x, y)) fillNow.push_back(i);
      }
    if (fillNow.empty()) break;  // nothing left that touches a filled texel
    // Average from the texels filled before this pass only, so the result does not depend on
    // the scan order.
    std::vector<T> next(fillNow.size());
    for (size_t k = 0; k < fillNow.size(); ++k) {
      const int x = int(fillNow[k] % width), y = int(fillNow[k] / width);
      T sum = zeroOf<T>();
      int count = 0;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int nx = x + dx, ny = y + dy;
          if (nx < 0 || ny < 0 || nx >= width || ny >= height) continue;
          const size_t j = size_t(ny) * width + nx;
          if (!filled[j]) continue;
          sum += (*values)[j];
          ++count;
        }
      next[k] = sum / float(count);
    }
    for (size_t k = 0; k < fillNow.size(); ++k) {
      (*values)[fillNow[k]] = next[k];
      filled[fillNow[k]] = 1;
      pendingMisses -= state[fillNow[k]] == TexelState::Miss;
    }
  }
}

}  // namespace

void dilate(int width, int height, const std::vector<TexelState>& state, int padding,
            std::vector<glm::vec3>* values) {
  dilateImpl(width, height, state, padding, values);
}

void dilate(int width, int height, const std::vector<TexelState>& state, int padding,
            std::vector<float>* values) {
  dilateImpl(width, height, state, padding, values);
}

}  // namespace relief
