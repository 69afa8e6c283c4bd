// relief material plugin interface — the one header a plugin needs.
//
// A plugin is a loadable module (materials/<name>.cpp → <name>.so) that exports
// `relief_plugin_info()`. The host (the renderer) finds it by name on the plugin
// search path, checks `apiVersion == kPluginApiVersion`, and calls `create` with the
// material's parameters. Plugins never see Embree, JSON or OpenImageIO: everything
// they need from the host (textures, height fields, nested materials) comes through
// the abstract classes below.
//
// Conventions (shared by every plugin and the host):
//  * Colours are linear RGB (`Color`).
//  * UVs follow glTF: u to the right, v *down* the image (v = 0 is the top row).
//    The tangent-space bitangent used by normal maps points toward decreasing v
//    ("+Y up in the image", glTF/OpenGL normal maps).
//  * Bsdf::eval returns f(wo, wi) · |cos θi| (cosine against the BSDF's shading normal),
//    sample() returns that divided by the pdf — as Mitsuba does. Directions point away
//    from the surface and are unit length, in world space.
//  * BSDFs live in a per-thread Arena that the host resets after every sample: they must
//    be trivially destructible and must not allocate on the heap.
//
// What else a plugin built outside this tree may include: the other headers of this folder,
// all header-only and versioned with this one —
//  * relief/bsdf_math.h: hemisphere warps, GGX with visible-normal sampling, Fresnel terms;
//  * relief/height_shading.h: the normal of a surface displaced by a HeightField (bump
//    mapping) and tangent-plane steps in UV; the renderer bakes normal maps with it too;
//  * relief/tangent_frame.h: the [T B N] frame tangent-space normal maps are read and baked in.
// The fixes for perturbed normals and the microfacet normal mapping of the relief plugins
// (materials/shared/) are not part of this interface: they change with those plugins.
//
// Versioning: bump kPluginApiVersion whenever a class layout or a virtual signature
// here changes. Adding a non-virtual inline helper does not need a bump.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <glm/glm.hpp>
#include <iterator>
#include <memory>
#include <new>
#include <string>
#include <utility>
#include <vector>

namespace relief {

// 2: HeightField::evalWithGradient and range, ShadingPoint::geometryHeight.
// 3: PluginInfo's parameter table and scene example (ParamDoc, ParamGroup).
// 4: ShadingPoint::color (glTF COLOR_0) and uv1 with its footprint (TEXCOORD_1);
//    Texture::texCoordSet, which bsdf::lookup follows.
inline constexpr int kPluginApiVersion = 4;

using glm::vec2;
using glm::vec3;
using glm::vec4;
using Color = glm::vec3;

inline constexpr float kPi = 3.14159265358979323846f;
inline constexpr float kInvPi = 0.31830988618379067154f;

// ---------------------------------------------------------------------------------------
// Orthonormal frame: s, t tangents and n normal.
struct Frame {
  vec3 s{1, 0, 0}, t{0, 1, 0}, n{0, 0, 1};

  // Branchless orthonormal basis around a unit normal (Duff et al. 2017).
  static Frame fromNormal(const vec3& n) {
    const float sign = std::copysign(1.0f, n.z);
    const float a = -1.0f / (sign + n.z);
    const float b = n.x * n.y * a;
    Frame f;
    f.s = vec3(1.0f + sign * n.x * n.x * a, sign * b, -sign * n.x);
    f.t = vec3(b, sign + n.y * n.y * a, -n.y);
    f.n = n;
    return f;
  }
  // Frame whose s follows `tangent` projected into the plane of `n` (Gram-Schmidt);
  // falls back to fromNormal when the tangent is degenerate or parallel to n.
  static Frame fromNormalTangent(const vec3& n, const vec3& tangent) {
    vec3 s = tangent - n * glm::dot(n, tangent);
    const float len2 = glm::dot(s, s);
    if (!(len2 > 1e-20f) || !std::isfinite(len2)) return fromNormal(n);
    Frame f;
    f.n = n;
    f.s = s / std::sqrt(len2);
    f.t = glm::cross(n, f.s);
    return f;
  }
  vec3 toLocal(const vec3& v) const { return {glm::dot(v, s), glm::dot(v, t), glm::dot(v, n)}; }
  vec3 toWorld(const vec3& v) const { return s * v.x + t * v.y + n * v.z; }
};

// ---------------------------------------------------------------------------------------
// Bump allocator for per-sample objects (BSDFs). Blocks are kept across reset(), so after
// warm-up the hot loop allocates nothing.
class Arena {
 public:
  explicit Arena(size_t blockBytes = 16 * 1024) : blockBytes_(blockBytes) {}
  Arena(const Arena&) = delete;
  Arena& operator=(const Arena&) = delete;

  void* allocate(size_t bytes, size_t align) {
    for (;;) {
      if (current_ < blocks_.size()) {
        Block& b = blocks_[current_];
        size_t p = (used_ + align - 1) & ~(align - 1);
        if (p + bytes <= b.size) {
          used_ = p + bytes;
          return b.data.get() + p;
        }
        ++current_;
        used_ = 0;
        continue;
      }
      const size_t size = bytes + align > blockBytes_ ? bytes + align : blockBytes_;
      blocks_.push_back(Block{std::unique_ptr<std::byte[]>(new std::byte[size]), size});
    }
  }
  template <class T, class... Args>
  T* make(Args&&... args) {
    static_assert(std::is_trivially_destructible<T>::value || std::has_virtual_destructor<T>::value,
                  "arena objects are never destroyed");
    return new (allocate(sizeof(T), alignof(T))) T(std::forward<Args>(args)...);
  }
  void reset() {
    current_ = 0;
    used_ = 0;
  }

 private:
  struct Block {
    std::unique_ptr<std::byte[]> data;
    size_t size;
  };
  std::vector<Block> blocks_;
  size_t blockBytes_;
  size_t current_ = 0, used_ = 0;
};

// ---------------------------------------------------------------------------------------
// The hit, as a material sees it. Filled by the host; relief wrappers copy it, change
// `n`/`frame`, and hand the copy to the material they wrap.
struct ShadingPoint {
  vec3 p{0};     // world-space position
  vec3 wo{0};    // unit direction toward the viewer (world)
  vec3 ng{0};    // unit geometric normal, on the side of n (not flipped toward wo)
  vec3 n{0};     // unit shading normal (interpolated vertex normal, or ng), same side as ng
  vec3 dpdu{0};  // ∂P/∂u from the triangle's positions and UVs (world)
  vec3 dpdv{0};  // ∂P/∂v
  vec3 dndu{0};  // ∂N/∂u of the (unnormalised) interpolated shading normal; 0 when flat
  vec3 dndv{0};
  vec2 uv{0};
  bool hasUV = false;
  vec4 tangent{0};  // per-vertex tangent (xyz, handedness w = ±1); w == 0 when absent
  vec4 color{1};    // interpolated vertex colour (glTF COLOR_0, linear RGBA); 1 when absent
  // The second UV set (glTF TEXCOORD_1) and its footprint; uv and its footprint when absent.
  vec2 uv1{0};
  vec2 duv1dx{0}, duv1dy{0};

  // Ray differentials mapped onto the surface (pbrt's dpdx, dudx, ...). When a ray carries
  // none, hasDifferentials is false and the values are 0.
  vec3 dpdx{0}, dpdy{0};
  float dudx = 0, dvdx = 0, dudy = 0, dvdy = 0;
  bool hasDifferentials = false;

  // The part of the relief's height the geometry already carries (the hybrid method: a coarse
  // displaced mesh): h at the vertices, interpolated over the triangle, and its constant UV
  // gradient there. Relief wrappers perturb the normal by the rest (relief/height_shading.h).
  float geometryHeight = 0;
  vec2 geometryHeightGradient{0};
  bool hasGeometryHeight = false;

  bool frontFace = true;  // dot(wo, ng) > 0
  Frame frame;            // shading frame: frame.n == n, frame.s along dpdu
  uint32_t objectId = 0;  // for warnings only

  vec2 duvdx() const { return {dudx, dvdx}; }
  vec2 duvdy() const { return {dudy, dvdy}; }
  // Replace the shading normal (keeps s along dpdu).
  void setShadingNormal(const vec3& newN) {
    n = newN;
    frame = Frame::fromNormalTangent(newN, dpdu);
  }
};

// ---------------------------------------------------------------------------------------
// BSDFs.
enum BsdfFlags : uint32_t {
  kReflection = 1u << 0,
  kTransmission = 1u << 1,
  kDiffuse = 1u << 2,
  kGlossy = 1u << 3,
  kSpecular = 1u << 4,  // Dirac delta lobe: eval/pdf are 0, only sample() reaches it
};

struct BsdfSample {
  vec3 wi{0};         // sampled incident direction (world)
  Color weight{0};    // f · |cos θi| / pdf (for a delta lobe: the lobe's throughput)
  float pdf = 0;      // solid-angle pdf (for a delta lobe: the discrete lobe probability)
  uint32_t lobe = 0;  // BsdfFlags of the sampled lobe
  float eta = 1;      // relative IOR crossed (1 for reflection)
};

class Bsdf {
 public:
  virtual ~Bsdf() = default;
  virtual Color eval(const vec3& wo, const vec3& wi) const = 0;  // f · |cos θi|
  virtual float pdf(const vec3& wo, const vec3& wi) const = 0;
  // u: three uniform numbers in [0,1): u.x usually picks a lobe, (u.y, u.z) the direction.
  virtual bool sample(const vec3& wo, const vec3& u, BsdfSample* out) const = 0;
  virtual uint32_t flags() const = 0;
  virtual Color albedo() const = 0;        // for the albedo AOV and denoisers
  virtual vec3 shadingNormal() const = 0;  // for the normal AOV
};

// Most BSDFs are written in a local frame (z = shading normal). This adapter does the
// change of basis; subclasses implement the *Local functions.
class LocalBsdf : public Bsdf {
 public:
  explicit LocalBsdf(const Frame& frame) : frame_(frame) {}
  Color eval(const vec3& wo, const vec3& wi) const final {
    return evalLocal(frame_.toLocal(wo), frame_.toLocal(wi));
  }
  float pdf(const vec3& wo, const vec3& wi) const final {
    return pdfLocal(frame_.toLocal(wo), frame_.toLocal(wi));
  }
  bool sample(const vec3& wo, const vec3& u, BsdfSample* out) const final {
    if (!sampleLocal(frame_.toLocal(wo), u, out)) return false;
    out->wi = frame_.toWorld(out->wi);
    return true;
  }
  vec3 shadingNormal() const final { return frame_.n; }
  const Frame& frame() const { return frame_; }

 protected:
  virtual Color evalLocal(const vec3& wo, const vec3& wi) const = 0;
  virtual float pdfLocal(const vec3& wo, const vec3& wi) const = 0;
  virtual bool sampleLocal(const vec3& wo, const vec3& u, BsdfSample* out) const = 0;
  Frame frame_;
};

// ---------------------------------------------------------------------------------------
// Host services.

// Filtered texture lookup. `duvdx`/`duvdy` are the footprint of a pixel in UV (zero for a
// point lookup). Returns RGBA; single-channel textures replicate into RGB, alpha = 1.
// texCoordSet: the UV set the texture is mapped by (0: ShadingPoint::uv, 1: uv1), which
// bsdf::lookup follows; eval itself takes whichever UV it is given.
class Texture {
 public:
  virtual ~Texture() = default;
  virtual vec4 eval(const vec2& uv, const vec2& duvdx, const vec2& duvdy) const = 0;
  virtual bool isConstant() const { return false; }
  virtual int texCoordSet() const { return 0; }
};

// A scalar height field h(u, v) in scene units (the relief's `scale` is already applied).
// The same field drives bump, normal mapping and displacement.
class HeightField {
 public:
  virtual ~HeightField() = default;
  // Filtered height over the footprint (zero footprint = point value).
  virtual float eval(const vec2& uv, const vec2& duvdx, const vec2& duvdy) const = 0;
  // Exact ∂h/∂u, ∂h/∂v when the field is procedural; false for images.
  virtual bool gradient(const vec2& uv, vec2* dhduv) const { return false; }
  // The filtered height and the derivative of that filtered lookup with respect to u and v,
  // in one lookup (image fields: the TextureSystem differentiates its own filter); false
  // when the field cannot, and the caller falls back to finite differences of eval().
  virtual bool evalWithGradient(const vec2& uv, const vec2& duvdx, const vec2& duvdy, float* h,
                                vec2* dhduv) const {
    return false;
  }
  // The smallest feature worth resolving, in UV units (a texel, or a fraction of a
  // wavelength): the default finite-difference step and the dicing limit.
  virtual float featureSize() const = 0;
  // Bounds of h over the whole field (scene units): the shell parallax occlusion mapping
  // marches through. False when unknown.
  virtual bool range(float* lo, float* hi) const { return false; }
  virtual const char* describe() const = 0;
};

class Material;

// A material's parameters, as the scene gave them. Getters return the default when the
// key is absent and report (via fail) when it has the wrong type. The host warns about
// keys nobody asked for.
class Params {
 public:
  virtual ~Params() = default;
  virtual bool has(const char* key) const = 0;
  virtual float getFloat(const char* key, float def) const = 0;
  virtual int getInt(const char* key, int def) const = 0;
  virtual bool getBool(const char* key, bool def) const = 0;
  virtual Color getColor(const char* key, const Color& def) const = 0;  // number or [r,g,b]
  virtual std::string getString(const char* key, const std::string& def) const = 0;
  // A number, [r,g,b], or {"texture": "file.png", ...}: never null.
  virtual const Texture* getTexture(const char* key, const Color& def) const = 0;
  // Same, but the texture holds data (normals, roughness): no sRGB decoding.
  virtual const Texture* getDataTexture(const char* key, const Color& def) const = 0;
  virtual const HeightField* getHeight(const char* key) const = 0;       // null when absent
  virtual const Material* getMaterial(const char* key) const = 0;        // null when absent
  [[noreturn]] virtual void fail(const std::string& message) const = 0;  // throws
  virtual void warn(const std::string& message) const = 0;
};

// ---------------------------------------------------------------------------------------
class Material {
 public:
  virtual ~Material() = default;
  // The BSDF at a hit, allocated in `arena`; null means "no scattering" (pure emitter).
  virtual const Bsdf* bsdf(const ShadingPoint& sp, Arena& arena) const = 0;
  // Radiance emitted toward sp.wo (front side only for one-sided emitters).
  virtual Color emission(const ShadingPoint& sp) const { return Color(0); }
  virtual bool isEmissive() const { return false; }
  // Mean emitted radiance over the surface, for light-selection weights.
  virtual Color averageEmission() const { return Color(0); }
};

// ---------------------------------------------------------------------------------------
// A plugin's parameters, documented once, in the plugin: the doc block at the top of each
// plugin refers to this table, `relief plugins --doc NAME` prints it, and a test checks that
// it names every key the plugin reads (tests/materials/param_table_test.cpp).
struct ParamDoc {
  const char* name;     // the key in the material's JSON object
  const char* type;     // what the value may be: "float", "colour or texture", ...
  const char* def;      // the default, or "required"
  const char* meaning;  // what it does
};

// Parameters several plugins share (the height's slopes, the fixes for perturbed normals) are
// one group, written once beside the code that reads them; a plugin lists its own first.
struct ParamGroup {
  const char* title;  // "" for the plugin's own parameters; else what the group is and where
  const ParamDoc* params;
  size_t count;
};

template <size_t N>
constexpr ParamGroup paramGroup(const char* title, const ParamDoc (&params)[N]) {
  return {title, params, N};
}

// ---------------------------------------------------------------------------------------
// The plugin entry point.
struct PluginInfo {
  int apiVersion;
  const char* name;     // the scene's "type": the module's file name (RELIEF_PLUGIN_NAME)
  const char* summary;  // one line for `relief plugins`
  Material* (*create)(const Params& params);
  void (*destroy)(Material* material);
  const ParamGroup* paramGroups;  // the parameter table, the plugin's own group first
  size_t paramGroupCount;
  const char* example;  // a scene snippet using the plugin (JSON), for `relief plugins --doc`
};

}  // namespace relief

#define RELIEF_PLUGIN_ENTRY_NAME "relief_plugin_info"

// One per plugin file, after the plugin's parameter groups and scene example:
//     RELIEF_REGISTER_MATERIAL(DiffuseMaterial, "Lambertian reflector", kParamGroups, kExample)
// where the class has a constructor taking `const relief::Params&`. The plugin's name is not
// written here: it is RELIEF_PLUGIN_NAME, which materials/CMakeLists.txt defines from the file
// name (bump.cpp → "bump", built as bump.so); a plugin built elsewhere defines it the same way
// (-DRELIEF_PLUGIN_NAME=\"name\"), and the host refuses a module whose file name differs.
#define RELIEF_REGISTER_MATERIAL(Class, SUMMARY, PARAM_GROUPS, EXAMPLE)            \
  extern "C" __attribute__((visibility("default"))) const relief::PluginInfo*      \
  relief_plugin_info() {                                                           \
    static const relief::PluginInfo info{                                          \
        relief::kPluginApiVersion,                                                 \
        RELIEF_PLUGIN_NAME,                                                        \
        SUMMARY,                                                                   \
        [](const relief::Params& p) -> relief::Material* { return new Class(p); }, \
        [](relief::Material* m) { delete m; },                                     \
        PARAM_GROUPS,                                                              \
        std::size(PARAM_GROUPS),                                                   \
        EXAMPLE};                                                                  \
    return &info;                                                                  \
  }
