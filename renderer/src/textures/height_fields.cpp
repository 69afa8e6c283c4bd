// Height fields h(u, v) for bump mapping, normal maps and displacement: image files (via the
// shared TextureSystem) and procedural fields (sines, spherical bumps, tileable gradient-noise
// fBm, constant) with exact analytic gradients, so the three techniques can be compared on
// a field whose true derivatives are known. Every value is the field's value times `scale`.
#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/texture.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <mutex>
#include <set>
#include <string>

#include "core/error.h"
#include "core/format.h"
#include "core/json_checks.h"
#include "textures/textures.h"

namespace relief {

using nlohmann::json;

namespace {

constexpr float kTwoPi = 2.0f * kPi;

bool isWhole(double v) {
  return std::abs(v - std::round(v)) <= 1e-6 * std::max(1.0, std::abs(v));
}

std::string fmt(double v, int digits = 6) {
  return formatString("%.*g", digits, v);
}

// Base of every host height field: a precise identity for cache keys (describe() rounds).
class KeyedHeightField : public HeightField {
 public:
  const char* describe() const override { return description_.c_str(); }
  virtual std::string cacheKey() const = 0;
  virtual bool tilesUnitSquare() const = 0;  // see heightFieldTilesUnitSquare

 protected:
  std::string description_;
};

// Reads a height spec object strictly: wrong types, non-finite numbers and unknown keys are
// reported with `where`.
class SpecReader {
 public:
  SpecReader(const json& object, std::string where) : object_(object), where_(std::move(where)) {
    used_.insert("type");
  }
  bool has(const char* key) const { return object_.contains(key); }
  double number(const char* key, double def) {
    used_.insert(key);
    if (!object_.contains(key)) return def;
    const json& v = object_[key];
    if (!v.is_number()) fail(std::string("\"") + key + "\" must be a number, got " + quoteJson(v));
    const double d = v.get<double>();
    if (!std::isfinite(d)) fail(std::string("\"") + key + "\" must be finite");
    return d;
  }
  double positive(const char* key, double def) {
    const double d = number(key, def);
    if (!(d > 0)) fail(std::string("\"") + key + "\" must be > 0, got " + fmt(d));
    return d;
  }
  int integer(const char* key, int def, int lo, int hi) {
    const double d = number(key, def);
    if (d != std::floor(d) || d < lo || d > hi)
      fail(std::string("\"") + key + "\" must be an integer in [" + std::to_string(lo) + ", " +
           std::to_string(hi) + "], got " + fmt(d));
    return static_cast<int>(d);
  }
  std::string string(const char* key, const std::string& def) {
    used_.insert(key);
    if (!object_.contains(key)) return def;
    const json& v = object_[key];
    if (!v.is_string()) fail(std::string("\"") + key + "\" must be a string, got " + quoteJson(v));
    return v.get<std::string>();
  }
  void markUsed(const char* key) { used_.insert(key); }
  void warnUnused() const {
    for (auto it = object_.begin(); it != object_.end(); ++it)
      if (!used_.count(it.key()))
        warnOnce(where_ + ": height field ignores the key '" + it.key() + "'");
  }
  [[noreturn]] void fail(const std::string& message) const {
    throw InputError(where_ + ": height: " + message);
  }
  const json& object() const { return object_; }

 private:
  const json& object_;
  std::string where_;
  std::set<std::string> used_;
};

// ---------------------------------------------------------------------------------------
class ConstantHeight final : public KeyedHeightField {
 public:
  ConstantHeight(float value, float scale) : h_(value * scale) {
    description_ = "constant(" + fmt(value) + ") x " + fmt(scale);
    key_ = "constant|" + fmt(value, 9) + "|" + fmt(scale, 9);
  }
  float eval(const vec2&, const vec2&, const vec2&) const override { return h_; }
  bool gradient(const vec2&, vec2* d) const override {
    *d = vec2(0.0f);
    return true;
  }
  // No features at all: any step resolves it; 1 keeps dicing from subdividing.
  float featureSize() const override { return 1.0f; }
  bool tilesUnitSquare() const override { return true; }
  bool range(float* lo, float* hi) const override {
    *lo = *hi = h_;
    return true;
  }
  std::string cacheKey() const override { return key_; }

 private:
  float h_;
  std::string key_;
};

// ---------------------------------------------------------------------------------------
// h = A sin(2πk u) sin(2πk v).
class SinesHeight final : public KeyedHeightField {
 public:
  SinesHeight(float amplitude, float frequency, float scale)
      : amp_(amplitude * scale), omega_(kTwoPi * frequency), k_(frequency) {
    description_ = "sines(k=" + fmt(frequency) + ", A=" + fmt(amplitude) + ") x " + fmt(scale);
    key_ = "sines|" + fmt(frequency, 9) + "|" + fmt(amplitude, 9) + "|" + fmt(scale, 9);
  }
  // The exact mean of h over the bounding box of the pixel footprint (the parallelogram
  // ±duvdx/2 ±duvdy/2): h is separable, and the mean of sin(ωx) over [x−w, x+w] is
  // sin(ωx)·sinc(ωw). A zero footprint gives the point value.
  float eval(const vec2& uv, const vec2& dx, const vec2& dy) const override {
    const float wu = 0.5f * (std::abs(dx.x) + std::abs(dy.x));
    const float wv = 0.5f * (std::abs(dx.y) + std::abs(dy.y));
    return amp_ * std::sin(omega_ * uv.x) * std::sin(omega_ * uv.y) * sinc(omega_ * wu) *
           sinc(omega_ * wv);
  }
  bool gradient(const vec2& uv, vec2* d) const override {
    const float su = std::sin(omega_ * uv.x), cu = std::cos(omega_ * uv.x);
    const float sv = std::sin(omega_ * uv.y), cv = std::cos(omega_ * uv.y);
    *d = amp_ * omega_ * vec2(cu * sv, su * cv);
    return true;
  }
  // A wavelength is 1/k. Eight samples per wavelength keep a piecewise-linear dicing within
  // A·(1 − cos(π/8)) ≈ 8% of the amplitude and a central difference's slope error
  // (1 − sinc(2π/8)) ≈ 10%; finer steps only matter for exactness tests.
  float featureSize() const override { return 1.0f / (8.0f * k_); }
  bool tilesUnitSquare() const override { return isWhole(k_); }
  bool range(float* lo, float* hi) const override {
    *hi = std::abs(amp_);
    *lo = -*hi;
    return true;
  }
  std::string cacheKey() const override { return key_; }

 private:
  static float sinc(float x) { return std::abs(x) < 1e-4f ? 1.0f - x * x / 6.0f : std::sin(x) / x; }
  float amp_, omega_, k_;
  std::string key_;
};

// ---------------------------------------------------------------------------------------
// One spherical cap per cell of size 1/k: h = A·sqrt(max(0, r² − d²))/r, d the distance to
// the cell centre in cell units (so the cap peaks at A and has radius r·cell).
class BumpsHeight final : public KeyedHeightField {
 public:
  BumpsHeight(float frequency, float radius, float amplitude, float scale)
      : k_(frequency), r_(radius), amp_(amplitude * scale) {
    description_ = "bumps(k=" + fmt(frequency) + ", r=" + fmt(radius) + ", A=" + fmt(amplitude) +
                   ") x " + fmt(scale);
    key_ = "bumps|" + fmt(frequency, 9) + "|" + fmt(radius, 9) + "|" + fmt(amplitude, 9) + "|" +
           fmt(scale, 9);
  }
  float eval(const vec2& uv, const vec2&, const vec2&) const override {
    const vec2 c = cellOffset(uv);
    const float q = r_ * r_ - glm::dot(c, c);
    return q > 0 ? amp_ * std::sqrt(q) / r_ : 0.0f;
  }
  // ∂h/∂u = −A·k·x / (r·sqrt(r² − d²)). The true slope is infinite at the rim; the square
  // root is floored at kRimFloor·r, which caps the slope at about A·k/kRimFloor (a normal
  // tilted to within a few degrees of the surface plane) over the thin annulus
  // d > r·sqrt(1 − kRimFloor²) ≈ 0.9987 r. Outside the cap the gradient is 0.
  bool gradient(const vec2& uv, vec2* d) const override {
    const vec2 c = cellOffset(uv);
    const float q = r_ * r_ - glm::dot(c, c);
    if (q <= 0) {
      *d = vec2(0.0f);
      return true;
    }
    const float root = std::max(std::sqrt(q), kRimFloor * r_);
    *d = -amp_ * k_ * c / (r_ * root);
    return true;
  }
  // A cap is 2r/k ≈ 0.8/k across; 1/(16k) puts ~13 samples across it, enough to follow
  // its curvature away from the rim.
  float featureSize() const override { return 1.0f / (16.0f * k_); }
  bool tilesUnitSquare() const override { return isWhole(k_); }
  bool range(float* lo, float* hi) const override {  // caps rise from 0 to A (or sink to it)
    *lo = std::min(0.0f, amp_);
    *hi = std::max(0.0f, amp_);
    return true;
  }
  std::string cacheKey() const override { return key_; }

 private:
  static constexpr float kRimFloor = 0.05f;
  vec2 cellOffset(const vec2& uv) const {
    const vec2 x = uv * k_;
    return x - glm::floor(x) - vec2(0.5f);
  }
  float k_, r_, amp_;
  std::string key_;
};

// ---------------------------------------------------------------------------------------
// Tileable gradient-noise fBm. Octave i is 2D Perlin noise on an integer lattice of period
// P_i = k·2^i over [0,1]^2 (lattice indices are taken mod P_i, so every octave, and their
// sum, is periodic with period 1 in u and v). Gradients are hashed unit vectors; the fade
// is the quintic 6t⁵−15t⁴+10t³, so h is C2 and its gradient is exact and continuous.
class NoiseHeight final : public KeyedHeightField {
 public:
  NoiseHeight(uint32_t seed, int frequency, int octaves, float gain, float amplitude, float scale)
      : seed_(seed), k_(frequency), octaves_(octaves), gain_(gain) {
    // 2D Perlin noise with unit gradients lies within ±√2/2; √2 and the sum of octave
    // weights normalise the fBm into [−A, A].
    float weights = 0, w = 1;
    for (int i = 0; i < octaves; ++i, w *= gain) weights += w;
    norm_ = amplitude * scale * std::sqrt(2.0f) / weights;
    bound_ = std::abs(amplitude * scale);
    description_ = "noise(seed=" + std::to_string(seed) + ", k=" + std::to_string(frequency) +
                   ", octaves=" + std::to_string(octaves) + ", A=" + fmt(amplitude) + ") x " +
                   fmt(scale);
    key_ = "noise|" + std::to_string(seed) + "|" + std::to_string(frequency) + "|" +
           std::to_string(octaves) + "|" + fmt(gain, 9) + "|" + fmt(amplitude, 9) + "|" +
           fmt(scale, 9);
  }
  float eval(const vec2& uv, const vec2&, const vec2&) const override {
    vec2 unused;
    return fbm(uv, &unused);
  }
  bool gradient(const vec2& uv, vec2* d) const override {
    fbm(uv, d);
    return true;
  }
  // The finest octave's lattice cell is 1/(k·2^(o−1)); a cell holds about half a
  // wavelength of noise, so 1/8 of it resolves the finest detail.
  float featureSize() const override {
    return 1.0f / (8.0f * static_cast<float>(k_) * std::ldexp(1.0f, octaves_ - 1));
  }
  bool tilesUnitSquare() const override { return true; }  // whole lattice periods
  bool range(float* lo, float* hi) const override {
    *lo = -bound_;
    *hi = bound_;
    return true;
  }
  std::string cacheKey() const override { return key_; }

 private:
  static uint32_t mix(uint32_t x) {  // "lowbias32" integer hash (good avalanche)
    x ^= x >> 16;
    x *= 0x7feb352dU;
    x ^= x >> 15;
    x *= 0x846ca68bU;
    x ^= x >> 16;
    return x;
  }
  vec2 latticeGradient(int ix, int iy, int octave) const {
    const uint32_t h =
        mix(static_cast<uint32_t>(ix) +
            mix(static_cast<uint32_t>(iy) + mix(static_cast<uint32_t>(octave) + mix(seed_))));
    const float angle = static_cast<float>(h >> 8) * (kTwoPi / 16777216.0f);
    return vec2(std::cos(angle), std::sin(angle));
  }
  // One octave at lattice coordinates x (period P); returns n and writes ∂n/∂x.
  float perlin(const vec2& x, int period, int octave, vec2* dn) const {
    const vec2 cell = glm::floor(x);
    const vec2 f = x - cell;
    auto wrap = [period](float c) {
      int i = static_cast<int>(c) % period;
      return i < 0 ? i + period : i;
    };
    const int x0 = wrap(cell.x), y0 = wrap(cell.y);
    const int x1 = x0 + 1 == period ? 0 : x0 + 1, y1 = y0 + 1 == period ? 0 : y0 + 1;
    const vec2 g00 = latticeGradient(x0, y0, octave), g10 = latticeGradient(x1, y0, octave);
    const vec2 g01 = latticeGradient(x0, y1, octave), g11 = latticeGradient(x1, y1, octave);
    const float a = glm::dot(g00, f), b = glm::dot(g10, f - vec2(1, 0));
    const float c = glm::dot(g01, f - vec2(0, 1)), d = glm::dot(g11, f - vec2(1, 1));
    const vec2 s = f * f * f * (f * (f * 6.0f - 15.0f) + 10.0f);
    const vec2 ds = 30.0f * f * f * (f * (f - 2.0f) + 1.0f);
    const float k1 = b - a, k2 = c - a, k3 = a - b - c + d;
    // n = a + s.x·k1 + s.y·k2 + s.x·s.y·k3, with a..d linear in f (gradients g..).
    *dn = g00 + s.x * (g10 - g00) + s.y * (g01 - g00) + s.x * s.y * (g00 - g10 - g01 + g11) +
          ds * vec2(k1 + s.y * k3, k2 + s.x * k3);
    return a + s.x * k1 + s.y * k2 + s.x * s.y * k3;
  }
  float fbm(const vec2& uv, vec2* d) const {
    float h = 0, w = 1;
    vec2 grad(0.0f);
    int period = k_;
    for (int i = 0; i < octaves_; ++i, w *= gain_, period *= 2) {
      vec2 dn;
      // Reduce uv into [0,1) first so huge uv keep float precision in the lattice coords.
      const vec2 local = uv - glm::floor(uv);
      h += w * perlin(local * static_cast<float>(period), period, i, &dn);
      grad += w * static_cast<float>(period) * dn;
    }
    *d = norm_ * grad;
    return norm_ * h;
  }
  uint32_t seed_;
  int k_, octaves_;
  float gain_, norm_, bound_ = 0;
  std::string key_;
};

// ---------------------------------------------------------------------------------------
class ImageHeight final : public KeyedHeightField {
 public:
  ImageHeight(const ImageLookup& lookup, float scale, const std::string& wrapName,
              const std::string& interpName)
      : lookup_(lookup), bilinear_(lookup), scale_(scale) {
    adaptive_ = interpName == "auto";
    bilinear_.interpMode = OIIO::TextureOpt::InterpBilinear;
    const int size = std::max(lookup.width, lookup.height);
    feature_ = 1.0f / (static_cast<float>(size) * std::max(lookup.uvScale.x, lookup.uvScale.y));
    description_ = "image('" + std::filesystem::path(lookup.path).filename().string() + "' " +
                   std::to_string(lookup.width) + "x" + std::to_string(lookup.height) +
                   (lookup.firstChannel ? ", channel " + std::to_string(lookup.firstChannel) : "") +
                   ") x " + fmt(scale);
    key_ = "image|" + fileVersionKey(lookup.path) + "|" + std::to_string(lookup.firstChannel) +
           "|" + wrapName + "|" + interpName + "|" + fmt(lookup.uvScale.x, 9) + "|" +
           fmt(lookup.uvScale.y, 9) + "|" + fmt(scale, 9);
  }
  float eval(const vec2& uv, const vec2& dx, const vec2& dy) const override {
    float v = 0;
    lookupFor(dx, dy).lookup(uv, dx, dy, &v);
    return v * scale_;
  }
  bool evalWithGradient(const vec2& uv, const vec2& dx, const vec2& dy, float* h,
                        vec2* dhduv) const override {
    float v = 0, dv_du = 0, dv_dv = 0;
    lookupFor(dx, dy).lookup(uv, dx, dy, &v, &dv_du, &dv_dv);
    *h = v * scale_;
    *dhduv = vec2(dv_du, dv_dv) * scale_;
    return std::isfinite(dhduv->x) && std::isfinite(dhduv->y);
  }
  // One texel (after uv_scale).
  float featureSize() const override { return feature_; }
  bool tilesUnitSquare() const override {
    return lookup_.wrap == OIIO::TextureOpt::WrapPeriodic && isWhole(lookup_.uvScale.x) &&
           isWhole(lookup_.uvScale.y);
  }
  // The file's smallest and largest value in the channel, times the scale: read once, when
  // first asked (only parallax occlusion mapping asks).
  bool range(float* lo, float* hi) const override {
    std::call_once(rangeOnce_, [this] {
      OIIO::ImageBuf image(lookup_.path);
      const auto stats = OIIO::ImageBufAlgo::computePixelStats(image);
      const size_t c = size_t(lookup_.firstChannel);
      if (!image.has_error() && c < stats.min.size() && c < stats.max.size()) {
        const float a = stats.min[c] * scale_, b = stats.max[c] * scale_;
        rangeLo_ = std::min(a, b);
        rangeHi_ = std::max(a, b);
        hasRange_ = std::isfinite(rangeLo_) && std::isfinite(rangeHi_);
      }
    });
    *lo = rangeLo_;
    *hi = rangeHi_;
    return hasRange_;
  }
  std::string cacheKey() const override { return key_; }

 private:
  const ImageLookup& lookupFor(const vec2& dx, const vec2& dy) const {
    if (!adaptive_) return lookup_;
    // "auto": bicubic only where the map is magnified (footprint under a texel), where
    // bilinear heights would give faceted finite-difference normals; bilinear elsewhere,
    // where MIP filtering dominates — measured 20x cheaper per lookup on the flagship.
    const vec2 texels(float(lookup_.width) * lookup_.uvScale.x,
                      float(lookup_.height) * lookup_.uvScale.y);
    const float fp = std::max(glm::length(dx * texels), glm::length(dy * texels));
    return fp < 1.0f ? lookup_ : bilinear_;
  }

  ImageLookup lookup_, bilinear_;
  mutable std::once_flag rangeOnce_;
  mutable float rangeLo_ = 0, rangeHi_ = 0;
  mutable bool hasRange_ = false;
  bool adaptive_ = false;
  float scale_, feature_;
  std::string key_;
};

// (h − midlevel)·scale: the field's values moved so that `midlevel` (in the field's own units,
// before scale) is the base surface. Height maps from material libraries are authored around a
// mid grey, and displacing them by h·s would lift the whole surface by the mean; Blender and
// Cycles default to midlevel 0.5 for that reason. Gradients are unchanged.
class MidlevelHeight final : public KeyedHeightField {
 public:
  MidlevelHeight(std::unique_ptr<HeightField> inner, float midlevel, float scale)
      : inner_(std::move(inner)), offset_(midlevel * scale) {
    description_ = std::string(inner_->describe()) + ", midlevel " + fmt(midlevel);
    key_ = heightFieldCacheKey(*inner_) + "|midlevel|" + fmt(midlevel, 9);
  }
  float eval(const vec2& uv, const vec2& dx, const vec2& dy) const override {
    return inner_->eval(uv, dx, dy) - offset_;
  }
  bool gradient(const vec2& uv, vec2* d) const override { return inner_->gradient(uv, d); }
  bool evalWithGradient(const vec2& uv, const vec2& dx, const vec2& dy, float* h,
                        vec2* dhduv) const override {
    if (!inner_->evalWithGradient(uv, dx, dy, h, dhduv)) return false;
    *h -= offset_;
    return true;
  }
  float featureSize() const override { return inner_->featureSize(); }
  bool range(float* lo, float* hi) const override {
    if (!inner_->range(lo, hi)) return false;
    *lo -= offset_;
    *hi -= offset_;
    return true;
  }
  std::string cacheKey() const override { return key_; }
  bool tilesUnitSquare() const override { return heightFieldTilesUnitSquare(*inner_); }

 private:
  std::unique_ptr<HeightField> inner_;
  float offset_;
  std::string key_;
};

std::string resolveAgainst(const std::string& baseDir, const std::string& file) {
  std::filesystem::path p(file);
  if (p.is_absolute() || baseDir.empty()) return p.string();
  return (std::filesystem::path(baseDir) / p).string();
}

std::unique_ptr<HeightField> makeImageHeight(SpecReader* r, const std::string& file, float scale,
                                             const std::string& baseDir, const std::string& where) {
  const std::string path = resolveAgainst(baseDir, file);
  ImageLookup lookup = ImageLookup::open(path, where);
  lookup.nchannels = 1;
  std::string wrapName = "periodic", interpName = "auto";
  if (r) {
    wrapName = r->string("wrap", "periodic");
    static const char* const kWraps[] = {"black", "clamp", "periodic", "mirror"};
    static const int kCodes[] = {OIIO::TextureOpt::WrapBlack, OIIO::TextureOpt::WrapClamp,
                                 OIIO::TextureOpt::WrapPeriodic, OIIO::TextureOpt::WrapMirror};
    bool known = false;
    for (int i = 0; i < 4; ++i)
      if (wrapName == kWraps[i]) lookup.wrap = kCodes[i], known = true;
    if (wrapName == "repeat") lookup.wrap = OIIO::TextureOpt::WrapPeriodic, known = true;
    if (!known)
      r->fail("unknown wrap mode '" + wrapName + "' (use periodic, clamp, black or mirror)");
    lookup.firstChannel = r->integer("channel", 0, 0, lookup.fileChannels - 1);
    interpName = r->string("interp", "auto");
    if (interpName != "bicubic" && interpName != "bilinear" && interpName != "auto")
      r->fail("\"interp\" must be \"auto\", \"bicubic\" or \"bilinear\", got '" + interpName + "'");
    if (r->has("uv_scale")) {
      r->markUsed("uv_scale");
      const json& s = r->object()["uv_scale"];
      auto ok = [](const json& v) {
        return v.is_number() && std::isfinite(v.get<double>()) && v.get<double>() > 0;
      };
      if (ok(s))
        lookup.uvScale = vec2(s.get<float>());
      else if (s.is_array() && s.size() == 2 && ok(s[0]) && ok(s[1]))
        lookup.uvScale = vec2(s[0].get<float>(), s[1].get<float>());
      else
        r->fail("\"uv_scale\" must be a positive number or [su, sv], got " + quoteJson(s));
    }
  }
  // Heights default to OIIO's smart bicubic (a C2 B-spline when magnifying): bump normals
  // are derivatives of h, and bilinear heights would make them piecewise constant
  // (visible texel facets). The price is a slight smoothing of texel-scale detail.
  lookup.interpMode = interpName != "bilinear" ? OIIO::TextureOpt::InterpSmartBicubic
                                               : OIIO::TextureOpt::InterpBilinear;
  lookup.slopes = true;
  // Both MIP levels blended: parallax occlusion mapping searches the heights (the first step
  // below them), and a search over one level or the other is not on average the search over
  // their blend (measured on the flagship: pom's mean moved by 17 of the reference's standard
  // errors; bump gained nothing measurable).
  lookup.stochasticLevels = false;
  lookup.enableFastPath();
  return std::make_unique<ImageHeight>(lookup, scale, wrapName, interpName);
}

}  // namespace

std::unique_ptr<HeightField> makeHeightField(const json& spec, float scale,
                                             const std::string& baseDir, const std::string& where) {
  if (!std::isfinite(scale)) throw InputError(where + ": height scale must be finite");
  if (spec.is_string())
    return std::make_unique<MidlevelHeight>(
        makeImageHeight(nullptr, spec.get<std::string>(), scale, baseDir, where), kImageMidlevel,
        scale);
  if (spec.is_number()) {
    const double v = spec.get<double>();
    if (!std::isfinite(v)) throw InputError(where + ": height value must be finite");
    return std::make_unique<ConstantHeight>(static_cast<float>(v), scale);
  }
  if (!spec.is_object() || !spec.contains("type") || !spec["type"].is_string())
    throw InputError(where +
                     ": a height field is \"file.png\" or {\"type\": \"image\"|\"sines\"|"
                     "\"bumps\"|\"noise\"|\"constant\", ...}, got " +
                     quoteJson(spec));
  SpecReader r(spec, where);
  const std::string type = spec["type"].get<std::string>();
  // An optional "scale" inside the spec multiplies the caller's scale.
  const float s = scale * static_cast<float>(r.number("scale", 1.0));
  std::unique_ptr<HeightField> field;
  if (type == "image") {
    if (!spec.contains("file") || !spec["file"].is_string())
      r.fail("an image height field needs \"file\": \"name.png\"");
    r.markUsed("file");
    field = makeImageHeight(&r, spec["file"].get<std::string>(), s, baseDir, where);
  } else if (type == "sines") {
    const double amplitude = r.number("amplitude", 1.0);
    const double k = r.positive("frequency", 4.0);
    field = std::make_unique<SinesHeight>(amplitude, k, s);
  } else if (type == "bumps") {
    const double k = r.positive("frequency", 8.0);
    const double radius = r.positive("radius", 0.4);
    if (radius > 0.5) r.fail("\"radius\" is a fraction of the cell and must be <= 0.5");
    const double amplitude = r.number("amplitude", 1.0);
    field = std::make_unique<BumpsHeight>(k, radius, amplitude, s);
  } else if (type == "noise") {
    const double seed = r.number("seed", 1.0);
    if (seed != std::floor(seed) || seed < 0 || seed > 4294967295.0)
      r.fail("\"seed\" must be a non-negative integer");
    // Integer frequencies make every octave's lattice fit [0,1] exactly: the noise tiles.
    const int k = r.integer("frequency", 8, 1, 1 << 16);
    const int octaves = r.integer("octaves", 4, 1, 16);
    if (static_cast<double>(k) * std::ldexp(1.0, octaves - 1) > (1 << 24))
      r.fail("frequency·2^(octaves−1) must stay below 2^24");
    const double gain = r.positive("gain", 0.5);
    if (gain > 1) r.fail("\"gain\" must be in (0, 1]");
    const double amplitude = r.number("amplitude", 1.0);
    field =
        std::make_unique<NoiseHeight>(static_cast<uint32_t>(seed), k, octaves, gain, amplitude, s);
  } else if (type == "constant") {
    field = std::make_unique<ConstantHeight>(r.number("value", 0.0), s);
  } else {
    r.fail("unknown type '" + type + "' (use image, sines, bumps, noise or constant)");
  }
  // Image heights are stored in [0, 1] around a mid grey; procedural ones are signed around 0.
  const double midlevel = r.number("midlevel", type == "image" ? kImageMidlevel : 0.0);
  r.warnUnused();
  if (midlevel != 0) field = std::make_unique<MidlevelHeight>(std::move(field), float(midlevel), s);
  return field;
}

std::string heightFieldCacheKey(const HeightField& height) {
  if (auto* keyed = dynamic_cast<const KeyedHeightField*>(&height)) return keyed->cacheKey();
  return height.describe();
}

bool heightFieldTilesUnitSquare(const HeightField& height) {
  auto* keyed = dynamic_cast<const KeyedHeightField*>(&height);
  return keyed && keyed->tilesUnitSquare();
}

}  // namespace relief
