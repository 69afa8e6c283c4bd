// `relief bake`: normal maps (and height and ambient-occlusion maps) of a high-polygon model
// HIGH over the UV layout of a low-polygon model LOW, by casting rays — section II of the
// CS300 course slides "Bump Mapping & Normal Mapping": "cast rays from the low polygon version to
// the high polygon version, and return the normal that collided with each ray".
//
// The algorithm, per texel of a width × height map over LOW's UV square:
//   1. Coverage: LOW's triangles are rasterised in UV (texel centre, or `samples` Sobol
//      points per texel); a sample inside a triangle gets its barycentrics there.
//   2. Surface: the point P and smooth normal N of LOW at the sample, and the tangent frame
//      [T B N] — SceneGeometry::shadingPoint and relief/tangent_frame.h, i.e. exactly the
//      frame the `normalmap` plugin reads with, so a baked map renders back seamlessly.
//   3. Ray: along ±N within the cage distance d. "nearest": the hit closest to P on either
//      side; "outside": the first hit coming in from the cage P + d·N (what bakers with an
//      explicit cage do; it prefers the outer layer where HIGH folds over).
//   4. Value: HIGH's smooth normal at the hit, in [T B N] (tangent space) or as is (object
//      space, i.e. world space of the baked scene); the signed distance along N (height);
//      the unoccluded fraction of cosine-distributed rays from the hit (ambient occlusion).
//      Samples of one texel are averaged (normals renormalised).
//   5. Misses (covered texels none of whose rays hit HIGH) are counted, marked in the mask and
//      filled from their neighbours; then the map is dilated `padding` texels past the UV
//      islands' edges, so MIP levels do not average background into the borders.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "image/dilate.h"
#include "scene/scene.h"

namespace relief {

struct BakeOptions {
  int width = 1024, height = 1024;
  float cageDistance = 0;  // scene units; 0 = 5% of LOW's bounding-box diagonal
  enum class CageHit { Nearest, Outside } cageHit = CageHit::Nearest;
  enum class Space { Tangent, Object } space = Space::Tangent;
  int samples = 1;       // per texel
  int padding = 16;      // texels of dilation past the UV islands
  int aoSamples = 0;     // rays per hit for the ambient-occlusion map; 0 = no AO map
  float aoDistance = 0;  // AO ray length; 0 = 10% of HIGH's bounding-box diagonal
  uint32_t seed = 0;
  int threads = 0;  // 0 = all cores
  bool quiet = false;
};

struct BakeResult {
  int width = 0, height = 0;
  // Row-major, row 0 = v in [0, 1/height) (the top of the image, as textures are read).
  std::vector<glm::vec3>
      normals;  // unit: tangent-space (x along T, y along B, z along N) or object-space
  std::vector<float> heights;     // signed distance from LOW along N (scene units)
  std::vector<float> occlusion;   // unoccluded fraction in [0, 1]; empty without AO
  std::vector<TexelState> state;  // before filling: which texels were covered, hit or missed

  size_t coveredTexels = 0, missedTexels = 0;    // texels
  size_t missedSamples = 0, flippedNormals = 0;  // samples (HIGH normal facing away from N)
  size_t trianglesOutsideUnitSquare = 0;         // LOW triangles with UVs outside [0,1]², skipped
  size_t lowTriangles = 0, highTriangles = 0;
  float cageDistance = 0, aoDistance = 0;
  float heightMin = 0, heightMax = 0;  // over the texels that hit
  uint64_t rays = 0;
  double seconds = 0;  // the bake itself (rasterise, trace, fill), not loading or BVH
  double bvhSeconds = 0;
};

// Bakes HIGH onto LOW. Both are scenes as the renderer loads them (world space after their
// instance transforms; LOW's tangents as the renderer would generate them). Every object
// of each scene takes part. Throws InputError when LOW has no triangles or no UVs, HIGH
// has no triangles, or no ray hits HIGH (meshes that do not overlap within the cage).
BakeResult bake(const Scene& low, const Scene& high, const BakeOptions& options);

}  // namespace relief
