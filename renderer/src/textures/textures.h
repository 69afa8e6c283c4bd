// Host-side textures and height fields (the plugins see only relief::Texture and
// relief::HeightField). Image lookups go through OpenImageIO's TextureSystem, MIP-mapped
// and filtered by the ray footprint.
#pragma once
#include <relief/plugin.h>

#include <atomic>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace relief {

std::unique_ptr<Texture> makeConstantTexture(const Color& value);

// Opens an image texture. spec: {"texture": "file.png", "wrap": "periodic"|"clamp"|"black",
// "channel": 0.. (pick one channel into RGB), "uv_scale": [su, sv], "uv_offset": [ou, ov]}: the
// image is looked up at uv·uv_scale + uv_offset; "transform": [a, b, c, d, e, f] first maps
// uv to (a·u + b·v + c, d·u + e·v + f) and the footprint by its linear part (glTF's
// KHR_texture_transform); "texcoord": 0 | 1 names the UV set bsdf::lookup passes (the
// mesh's second one, TEXCOORD_1, for 1); "factor": a number, [r, g, b] or [r, g, b, a]
// multiplies the (linear) result. `srgb` decodes 8-bit
// sRGB to linear (colour textures); data textures (normals, roughness) read as stored.
// Throws InputError naming `where` and the file when it is missing or unreadable.
// Details: "wrap" also accepts "mirror"; with `srgb`, any integer-coded file (8/16-bit
// PNG, JPEG, TIFF) not tagged linear is decoded, before filtering (through a linear copy
// in the cache folder); alpha is never decoded and is returned unpremultiplied.
std::unique_ptr<Texture> makeImageTexture(const nlohmann::json& spec, bool srgb,
                                          const std::string& resolvedPath,
                                          const std::string& where);

// A height field from a relief's "height" spec, multiplied by `scale` (scene units).
// spec: "file.png" | {"type": "image", "file": ...} | {"type": "sines", ...} |
//       {"type": "bumps", ...} | {"type": "noise", ...} | {"type": "constant", "value": v}.
// Relative file names are resolved against `baseDir`. Image specs also take "channel",
// "uv_scale" and "interp": "bicubic" (default; OIIO's B-spline, smooth slopes) | "bilinear"
// (interpolates texel values exactly, piecewise-constant slopes). An optional "scale" key in an
// object spec multiplies `scale`. "midlevel" m makes the field (h − m)·scale: the value that is
// the base surface, in the field's own units — default kImageMidlevel (0.5) for images (authored
// around a mid grey, as Blender and Cycles assume) and 0 for procedural fields (signed around 0).
// Unknown keys are warned about once.
constexpr double kImageMidlevel = 0.5;
std::unique_ptr<HeightField> makeHeightField(const nlohmann::json& spec, float scale,
                                             const std::string& baseDir, const std::string& where);

// ---------------------------------------------------------------------------------------
// Host-internal helpers shared by textures, height fields and normal-map generation.

// An image file a render reads and the bytes held for it once read: the TextureSystem cache's
// MIP chain at the file's pixel format, or on the fast path the pyramid of the channels read
// (with heights' slopes). `read` is set by the first lookup, so a file a render never samples
// costs it nothing.
struct TextureFile {
  std::string path;
  std::atomic<size_t> bytes{0};
  std::atomic<bool> read{false};
};
using TextureFiles = std::vector<std::shared_ptr<TextureFile>>;

// While alive, every ImageLookup::open on this thread adds its file to `files` (how a scene's
// resources learn which images its textures and height fields read). Nests.
class TextureFileRecorder {
 public:
  explicit TextureFileRecorder(TextureFiles* files);
  ~TextureFileRecorder();
  TextureFileRecorder(const TextureFileRecorder&) = delete;
  TextureFileRecorder& operator=(const TextureFileRecorder&) = delete;

 private:
  TextureFiles* previous_;
};

// The bytes of the distinct files (by path) among `files` that were read.
size_t textureBytesRead(const TextureFiles& files);
// Forgets that they were read (a render counts what it samples itself, not the scene
// loader's one-off reads such as baking a normal map from a height image).
void forgetTextureReads(const TextureFiles& files);

class MipSampler;
// An image lookup's fast path, built by its first lookup.
struct FastPathSlot {
  std::once_flag built;
  std::shared_ptr<const MipSampler> sampler;  // null: the TextureSystem serves the lookups
};

// One filtered lookup path into an image: the in-memory fast path, else the process-wide
// TextureSystem (OpenImageIO types are kept out of this header). `open` resolves the texture
// handle once and throws InputError ("<where>: cannot read texture '<path>': <reason>") when the
// file is missing/unreadable.
struct ImageLookup {
  std::string path;        // the file as the user named it (resolved)
  void* handle = nullptr;  // OIIO::TextureSystem::TextureHandle*
  int width = 0, height = 0;
  int fileChannels = 0;  // channels in the file
  int nchannels = 0;     // channels fetched per lookup (<= 4)
  int firstChannel = 0;
  int wrap = 3;         // OIIO::TextureOpt::Wrap (3 = WrapPeriodic)
  int interpMode = 1;   // OIIO::TextureOpt::InterpMode (1 = bilinear, 3 = smart bicubic)
  vec2 uvScale{1.0f};   // multiplies uv and its derivatives
  vec2 uvOffset{0.0f};  // added to uv · uvScale
  std::shared_ptr<TextureFile> file;  // memory accounting: marked read by lookup()
  // The in-memory fast path (textures/mip_sampler.h), shared by the copies of this lookup and
  // built on the first lookup; null when off (see setImageFastPath) or the file is too large.
  std::shared_ptr<FastPathSlot> fastPath;
  // Heights: the fast path stores each level's slopes, so minified lookups return smooth
  // derivatives (MipSampler::addSlopes) instead of the bilinear interpolation's staircase.
  bool slopes = false;
  // On the fast path, between two MIP levels look up one, chosen with the probability of its
  // blend weight (MipSampler::Options::stochasticLevels: half the taps, the same value in
  // expectation over a pixel's samples); false blends both, as the TextureSystem does.
  // open() sets it, unless RELIEF_TEXTURE_PATH=blend; heights clear it.
  bool stochasticLevels = false;

  static ImageLookup open(const std::string& path, const std::string& where);
  // Called once nchannels, firstChannel, wrap and slopes are final: later lookups go through an
  // in-memory MIP pyramid of those channels instead of the TextureSystem.
  void enableFastPath();
  // Writes `nchannels` floats to out; with dout_du/dout_dv, also the derivatives of the
  // filtered result with respect to u and v (of the filter itself; for heights on the fast
  // path, where minified, the levels' interpolated slopes).
  void lookup(const vec2& uv, const vec2& duvdx, const vec2& duvdy, float* out,
              float* dout_du = nullptr, float* dout_dv = nullptr) const;
};

// Whether image lookups opened from now on may use the in-memory fast path (default: yes;
// RELIEF_TEXTURE_PATH=oiio in the environment starts with no; RELIEF_TEXTURE_PATH=blend keeps
// the fast path but blends both MIP levels, see ImageLookup::stochasticLevels). Files whose float
// pyramid would exceed kFastPathMaxBytes always go through the TextureSystem, which pages tiles.
void setImageFastPath(bool enabled);
bool imageFastPath();
constexpr size_t kFastPathMaxBytes = size_t(512) << 20;

// TextureSystem statistics (cache hits, memory, files) for --verbose output.
std::string textureSystemStats();

// A writable cache folder <$XDG_CACHE_HOME or ~/.cache or /tmp/relief-cache-UID>/relief/<sub>,
// created if needed. Throws std::runtime_error when none is writable.
std::string reliefCacheDir(const std::string& sub);

// 16 hex digits of a 64-bit FNV-1a hash: cache file names.
std::string hexHash(const std::string& text);
// path + size + mtime: changes whenever the file is rewritten.
std::string fileVersionKey(const std::string& path);

// Cache entries (normal maps derived from heights, linear copies of sRGB textures) record
// what they were made from and a checksum of their pixels, as image metadata.
inline constexpr char kMetaCacheKey[] = "relief:cache_key";  // hexHash of the entry's key
inline constexpr char kMetaChecksum[] = "relief:checksum";   // pixelChecksum of the pixels
// 16 hex digits of a 64-bit FNV-1a hash of the pixels as the file stores them (its own
// pixel format, e.g. the uint16 codes of a 16-bit PNG).
std::string pixelChecksum(const void* data, size_t bytes);
// Whether the cache entry `file` can be used as it is: it decodes whole, its relief:cache_key
// is hexHash(key) and its relief:checksum matches its pixels. Else false, with `why` saying
// what is wrong (a truncated or foreign file, other settings, changed pixels). A file found
// valid once is not read again by this process unless it changes.
bool cacheEntryValid(const std::string& file, const std::string& key, std::string* why);

// A key that changes whenever the height field's values may change: describe() plus, for
// image fields, the file's size and mtime. Used to name cached normal maps.
std::string heightFieldCacheKey(const HeightField& height);

// True when h(u + 1, v) = h(u, v + 1) = h(u, v) everywhere: procedural fields with a whole
// frequency (noise always), constants, and periodic images with a whole uv_scale. False when
// unknown (fields that are not the host's).
bool heightFieldTilesUnitSquare(const HeightField& height);

}  // namespace relief
