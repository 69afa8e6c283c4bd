// Filling the texels a bake or a map did not cover from their neighbours, so MIP levels and
// bilinear lookups do not pull a flat background across UV seams (bake/baker.h and
// scene/mesh_normal_map.h both dilate their maps this way).
#pragma once
#include <cstdint>
#include <glm/glm.hpp>
#include <vector>

namespace relief {

// What a covered texel's rays found.
enum class TexelState : uint8_t { Uncovered = 0, Hit = 1, Miss = 2 };

// Fills texels from their neighbours: every texel whose
// `state` is Miss, and Uncovered texels up to `padding` texels from a covered one, get the
// mean of their already-filled 8-neighbours, pass by pass. Hit texels keep their values;
// Uncovered texels farther out keep theirs (the background).
void dilate(int width, int height, const std::vector<TexelState>& state, int padding,
            std::vector<glm::vec3>* values);
void dilate(int width, int height, const std::vector<TexelState>& state, int padding,
            std::vector<float>* values);

}  // namespace relief
