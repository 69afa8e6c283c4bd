// Image and constant textures on top of OpenImageIO's TextureSystem: one shared, lazily
// created TextureSystem for the process, MIP-mapped on the fly (automip) and filtered by
// the ray footprint. Colour textures stored as 8/16-bit sRGB are linearised *before*
// filtering (see linearisedCopyFor) so minified high-contrast textures keep their mean.
#include "textures/textures.h"

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imageio.h>
#include <OpenImageIO/texture.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <set>
#include <system_error>

#include "core/error.h"
#include "core/hash.h"
#include "core/json_checks.h"
#include "core/stop.h"
#include "image/image_io.h"
#include "textures/mip_sampler.h"

namespace relief {

namespace fs = std::filesystem;
using nlohmann::json;
using OIIO::TextureOpt;
using OIIO::TextureSystem;
using OIIO::ustring;

// ---------------------------------------------------------------------------------------
// Shared infrastructure.

static OIIO::TextureSystem* textureSystem() {
  // Never destroyed: per-thread records handed out by get_perthread_info() live in
  // thread-specific storage owned by the TextureSystem, and worker threads may outlive
  // static destruction order.
  static TextureSystem* ts = [] {
    TextureSystem* t = TextureSystem::create(/*shared=*/false);
    t->attribute("automip", 1);   // plain PNG/JPEG get MIP levels built in memory
    t->attribute("autotile", 0);  // untiled files are read whole (they cannot seek anyway)
    t->attribute("accept_untiled", 1);
    // Keep PNG colour as stored beside its alpha: the BSDF wants the base colour, not colour
    // premultiplied by coverage (and sRGB decoding of premultiplied values would be wrong).
    t->attribute("unassociatedalpha", 1);
    t->attribute("max_memory_MB", 2048.0f);
    return t;
  }();
  return ts;
}

static OIIO::TextureSystem::Perthread* texturePerThread() {
  // get_perthread_info() does a thread-specific-pointer lookup; cache it once per thread.
  thread_local TextureSystem::Perthread* perThread = textureSystem()->get_perthread_info();
  return perThread;
}

namespace {
thread_local TextureFiles* gRecording = nullptr;
}  // namespace

TextureFileRecorder::TextureFileRecorder(TextureFiles* files) : previous_(gRecording) {
  gRecording = files;
}
TextureFileRecorder::~TextureFileRecorder() {
  gRecording = previous_;
}

size_t textureBytesRead(const TextureFiles& files) {
  std::map<std::string, size_t> bytesOf;
  for (const auto& f : files)
    if (f && f->read.load(std::memory_order_relaxed)) bytesOf[f->path] = f->bytes.load();
  size_t total = 0;
  for (const auto& [path, bytes] : bytesOf) total += bytes;
  return total;
}

void forgetTextureReads(const TextureFiles& files) {
  for (const auto& f : files)
    if (f) f->read.store(false, std::memory_order_relaxed);
}

// Bytes of the MIP chain the cache holds for an image: level sizes halve (rounding down, at
// least 1) to 1x1, each at the file's channel count and pixel format.
static size_t mipChainBytes(const OIIO::ImageSpec& spec) {
  const size_t pixel = size_t(spec.nchannels) * spec.format.size();
  size_t w = size_t(std::max(1, spec.width)), h = size_t(std::max(1, spec.height));
  size_t bytes = 0;
  for (;;) {
    bytes += w * h * pixel;
    if (w == 1 && h == 1) break;
    w = std::max<size_t>(1, w / 2);
    h = std::max<size_t>(1, h / 2);
  }
  return bytes;
}

std::string textureSystemStats() {
  return textureSystem()->getstats(1);
}

std::string reliefCacheDir(const std::string& sub) {
  std::vector<fs::path> candidates;
  if (const char* xdg = std::getenv("XDG_CACHE_HOME"); xdg && *xdg)
    candidates.push_back(fs::path(xdg) / "relief" / sub);
  if (const char* home = std::getenv("HOME"); home && *home)
    candidates.push_back(fs::path(home) / ".cache" / "relief" / sub);
  candidates.push_back(fs::path("/tmp") / ("relief-cache-" + std::to_string(getuid())) / sub);
  for (const auto& dir : candidates) {
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (ec) continue;
    // Writable? A directory that exists but is read-only is no cache.
    if (access(dir.c_str(), W_OK) == 0) return dir.string();
  }
  throw std::runtime_error(
      "relief: no writable cache folder (tried $XDG_CACHE_HOME, ~/.cache, /tmp)");
}

std::string hexHash(const std::string& text) {
  return hex64(fnv1a64(text, kStoredHashBasis));
}

std::string fileVersionKey(const std::string& path) {
  std::error_code sizeError, timeError, pathError;
  const auto size = fs::file_size(path, sizeError);
  const auto time = fs::last_write_time(path, timeError);
  const fs::path absolute = fs::absolute(path, pathError);
  return (pathError ? path : absolute.lexically_normal().string()) + "|" +
         std::to_string(sizeError ? 0 : size) + "|" +
         std::to_string(timeError ? 0 : static_cast<long long>(time.time_since_epoch().count()));
}

std::string pixelChecksum(const void* data, size_t bytes) {
  return hex64(fnv1a64Bytes(data, bytes, kStoredHashBasis));
}

namespace {

// The last 12 bytes of every complete PNG: the empty IEND chunk and its CRC.
bool endsWithPngTrailer(const std::string& file) {
  static const unsigned char kTrailer[12] = {0,   0,   0,    0,    'I',  'E',
                                             'N', 'D', 0xAE, 0x42, 0x60, 0x82};
  std::ifstream in(file, std::ios::binary | std::ios::ate);
  if (!in || in.tellg() < std::streamoff(sizeof kTrailer)) return false;
  in.seekg(-std::streamoff(sizeof kTrailer), std::ios::end);
  unsigned char tail[sizeof kTrailer];
  return bool(in.read(reinterpret_cast<char*>(tail), sizeof tail)) &&
         std::equal(tail, tail + sizeof tail, kTrailer);
}

}  // namespace

bool cacheEntryValid(const std::string& file, const std::string& key, std::string* why) {
  static std::mutex mutex;
  static std::set<std::string> valid;  // fileVersionKey of entries checked in this process
  const std::string version = fileVersionKey(file);
  {
    std::lock_guard<std::mutex> lock(mutex);
    if (valid.count(version)) return true;
  }
  // A PNG cut short lacks its closing IEND chunk. Seen here it is refused before decoding:
  // libpng's error exit (a longjmp through OIIO) leaks, and is slower than this.
  if (lowerExtension(file) == ".png" && !endsWithPngTrailer(file)) {
    *why = "truncated (no PNG end chunk)";
    return false;
  }
  std::unique_ptr<OIIO::ImageInput> in = OIIO::ImageInput::open(file);
  if (!in) {
    *why = "unreadable (" + OIIO::geterror() + ")";
    return false;
  }
  const OIIO::ImageSpec& spec = in->spec();
  std::vector<unsigned char> pixels(spec.image_bytes());
  if (!in->read_image(0, 0, 0, spec.nchannels, spec.format, pixels.data())) {
    std::string error = in->geterror();
    std::replace(error.begin(), error.end(), '\n', ' ');  // one warning line
    *why = "truncated or corrupt (" + error + ")";
    return false;
  }
  const std::string storedKey = spec.get_string_attribute(kMetaCacheKey);
  const std::string storedSum = spec.get_string_attribute(kMetaChecksum);
  if (storedKey.empty() || storedSum.empty()) {
    *why = "no relief:cache_key/relief:checksum (written by an older relief or another program)";
    return false;
  }
  if (storedKey != hexHash(key)) {
    *why = "made from other settings (relief:cache_key " + storedKey + ", expected " +
           hexHash(key) + ")";
    return false;
  }
  const std::string sum = pixelChecksum(pixels.data(), pixels.size());
  if (sum != storedSum) {
    *why = "its pixels do not match their checksum (" + sum + ", stored " + storedSum + ")";
    return false;
  }
  std::lock_guard<std::mutex> lock(mutex);
  valid.insert(version);
  return true;
}

namespace {

// The TextureSystem caches files by name forever. A file rewritten since we last looked
// (tests, a user re-exporting a texture between renders in one process) must be reloaded.
void invalidateIfChanged(const std::string& path) {
  static std::mutex mutex;
  static std::map<std::string, std::string> seenVersions;
  const std::string version = fileVersionKey(path);
  std::lock_guard<std::mutex> lock(mutex);
  auto [it, inserted] = seenVersions.emplace(path, version);
  if (!inserted && it->second != version) {
    it->second = version;
    textureSystem()->invalidate(ustring(path), /*force=*/true);
  }
}

float srgbToLinear(float c) {
  return c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f);
}

// --- sRGB handling -----------------------------------------------------------------------
// OIIO 2.4's TextureSystem filters the values stored in the file and has no per-lookup
// colour conversion. Decoding after filtering would be exact at texel centres but biased
// under minification (decode(mean) < mean(decode): a distant black/white checker would
// average to 0.21 instead of 0.5). Instead we decode once: the image is converted to linear
// half floats and written as an OpenEXR in the cache folder (keyed by the source path, size
// and mtime), and the TextureSystem reads and MIP-maps that. The cost is a one-off
// conversion per texture version; if no cache folder is writable we fall back to decoding
// after filtering and say so.
std::string linearisedCopyFor(const std::string& path, const OIIO::ImageSpec& spec,
                              const std::string& where) {
  const std::string key = "srgb-linear-v2|" + fileVersionKey(path);
  const std::string dir = reliefCacheDir("textures");
  const std::string out =
      (fs::path(dir) / (fs::path(path).stem().string() + "-" + hexHash(key) + ".exr")).string();
  std::string why;
  if (fs::exists(out)) {
    if (cacheEntryValid(out, key, &why)) return out;
    warnOnce(out + ": cached linear copy of '" + path + "' is " + why + "; rebuilding it");
  }

  OIIO::ImageSpec readConfig;
  readConfig.attribute("oiio:UnassociatedAlpha", 1);  // as the TextureSystem reads it
  OIIO::ImageBuf src(path, 0, 0, nullptr, &readConfig);
  if (!src.read(0, 0, /*force=*/true, OIIO::TypeDesc::FLOAT))
    throw InputError(where + ": cannot read texture '" + path + "': " + src.geterror());
  throwIfStopRequested("linearising a texture");
  const int colourChannels = std::min(
      3, spec.alpha_channel >= 0 && spec.alpha_channel < 3 ? spec.alpha_channel : spec.nchannels);
  const OIIO::ROI roi = src.roi();
  for (OIIO::ImageBuf::Iterator<float> it(src, roi); !it.done(); ++it)
    for (int c = 0; c < colourChannels; ++c) it[c] = srgbToLinear(it[c]);

  // Half floats keep 8/16-bit sRGB codes to within 2^-11 relative. Scanline (untiled) so the
  // TextureSystem's automip builds the MIP levels from these linear values in memory;
  // ImageBufAlgo::make_texture would store them too but is several times slower to write.
  OIIO::ImageBuf halves;
  if (!halves.copy(src, OIIO::TypeDesc::HALF)) throw std::runtime_error(halves.geterror());
  std::vector<unsigned char> stored(halves.spec().image_bytes());
  halves.get_pixels(halves.roi(), OIIO::TypeDesc::HALF, stored.data());
  OIIO::ImageSpec outSpec = halves.spec();
  outSpec.attribute("compression", "zip");
  outSpec.attribute("oiio:ColorSpace", "linear");
  outSpec.attribute(kMetaCacheKey, hexHash(key));
  outSpec.attribute(kMetaChecksum, pixelChecksum(stored.data(), stored.size()));
  // Atomic: a concurrent process sees the old or the new file whole.
  writeEncodedImage(out, [&](OIIO::ImageOutput& o, const std::string& name) {
    return o.open(name, outSpec) && o.write_image(OIIO::TypeDesc::HALF, stored.data()) && o.close();
  });
  return out;
}

TextureOpt::Wrap parseWrap(const json& spec, const std::string& where) {
  if (!spec.is_object() || !spec.contains("wrap")) return TextureOpt::WrapPeriodic;
  const json& w = spec["wrap"];
  if (!w.is_string())
    throw InputError(where + ": \"wrap\" must be \"periodic\", \"clamp\", \"black\" or \"mirror\"");
  const std::string s = w.get<std::string>();
  if (s == "periodic" || s == "repeat") return TextureOpt::WrapPeriodic;
  if (s == "clamp") return TextureOpt::WrapClamp;
  if (s == "black") return TextureOpt::WrapBlack;
  if (s == "mirror") return TextureOpt::WrapMirror;
  throw InputError(where + ": unknown wrap mode '" + s +
                   "' (use \"periodic\", \"clamp\", \"black\" or \"mirror\")");
}

vec2 parseUvScale(const json& spec, const std::string& where) {
  if (!spec.is_object() || !spec.contains("uv_scale")) return vec2(1.0f);
  const json& s = spec["uv_scale"];
  auto finite = [](const json& v) { return v.is_number() && std::isfinite(v.get<double>()); };
  if (finite(s)) return vec2(s.get<float>());
  if (s.is_array() && s.size() == 2 && finite(s[0]) && finite(s[1]))
    return vec2(s[0].get<float>(), s[1].get<float>());
  throw InputError(where + ": \"uv_scale\" must be a number or [su, sv], got " + quoteJson(s));
}

vec2 parseUvOffset(const json& spec, const std::string& where) {
  if (!spec.is_object() || !spec.contains("uv_offset")) return vec2(0.0f);
  const json& s = spec["uv_offset"];
  auto finite = [](const json& v) { return v.is_number() && std::isfinite(v.get<double>()); };
  if (s.is_array() && s.size() == 2 && finite(s[0]) && finite(s[1]))
    return vec2(s[0].get<float>(), s[1].get<float>());
  throw InputError(where + ": \"uv_offset\" must be [ou, ov], got " + quoteJson(s));
}

// An affine map of UV applied before the lookup (glTF's KHR_texture_transform, which the glTF
// loader turns into one): uv' = linear · uv + offset; footprints go through `linear` alone.
struct UvTransform {
  glm::mat2 linear{1};
  vec2 offset{0};
  bool identity = true;
};

UvTransform parseUvTransform(const json& spec, const std::string& where) {
  UvTransform t;
  if (!spec.is_object() || !spec.contains("transform")) return t;
  const json& m = spec["transform"];
  const bool ok =
      m.is_array() && m.size() == 6 && std::all_of(m.begin(), m.end(), [](const json& v) {
        return v.is_number() && std::isfinite(v.get<double>());
      });
  if (!ok)
    throw InputError(where + ": \"transform\" must be [a, b, c, d, e, f] (u' = a·u + b·v + c, " +
                     "v' = d·u + e·v + f), got " + quoteJson(m));
  // glm is column-major: linear[col][row].
  t.linear = glm::mat2(m[0].get<float>(), m[3].get<float>(), m[1].get<float>(), m[4].get<float>());
  t.offset = vec2(m[2].get<float>(), m[5].get<float>());
  t.identity = t.linear == glm::mat2(1) && t.offset == vec2(0);
  return t;
}

// "factor": a number, [r, g, b] or [r, g, b, a] multiplying every value (glTF's baseColorFactor
// over a baseColorTexture); alpha 1 when not given.
vec4 parseFactor(const json& spec, const std::string& where) {
  if (!spec.is_object() || !spec.contains("factor")) return vec4(1);
  const json& f = spec["factor"];
  auto finite = [](const json& v) { return v.is_number() && std::isfinite(v.get<double>()); };
  if (finite(f)) return vec4(vec3(f.get<float>()), 1);
  if (f.is_array() && (f.size() == 3 || f.size() == 4) && std::all_of(f.begin(), f.end(), finite))
    return vec4(f[0].get<float>(), f[1].get<float>(), f[2].get<float>(),
                f.size() == 4 ? f[3].get<float>() : 1.0f);
  throw InputError(where + ": \"factor\" must be a number, [r, g, b] or [r, g, b, a], got " +
                   quoteJson(f));
}

int parseTexCoordSet(const json& spec, const std::string& where) {
  if (!spec.is_object() || !spec.contains("texcoord")) return 0;
  const json& c = spec["texcoord"];
  if (!c.is_number_integer() || (c.get<int>() != 0 && c.get<int>() != 1))
    throw InputError(where + ": \"texcoord\" must be 0 (the first UV set) or 1 (the second), got " +
                     quoteJson(c));
  return c.get<int>();
}

class ConstantTexture final : public Texture {
 public:
  explicit ConstantTexture(const Color& c) : value_(c, 1.0f) {}
  vec4 eval(const vec2&, const vec2&, const vec2&) const override { return value_; }
  bool isConstant() const override { return true; }

 private:
  vec4 value_;
};

class ImageTexture final : public Texture {
 public:
  ImageTexture(const ImageLookup& lookup, bool decodeAfterFilter, int alphaIndex,
               const UvTransform& transform, int texCoordSet, const vec4& factor)
      : lookup_(lookup),
        decodeAfterFilter_(decodeAfterFilter),
        alphaIndex_(alphaIndex),
        transform_(transform),
        texCoordSet_(texCoordSet),
        factor_(factor) {}

  int texCoordSet() const override { return texCoordSet_; }

  vec4 eval(const vec2& uv, const vec2& duvdx, const vec2& duvdy) const override {
    float v[4] = {0, 0, 0, 1};
    if (transform_.identity)
      lookup_.lookup(uv, duvdx, duvdy, v);
    else
      lookup_.lookup(transform_.linear * uv + transform_.offset, transform_.linear * duvdx,
                     transform_.linear * duvdy, v);
    vec4 out;
    switch (lookup_.nchannels) {
      case 1:
        out = vec4(v[0], v[0], v[0], 1.0f);
        break;
      case 2:
        out = vec4(v[0], v[0], v[0], alphaIndex_ == 1 ? v[1] : 1.0f);
        break;
      case 3:
        out = vec4(v[0], v[1], v[2], 1.0f);
        break;
      default:
        out = vec4(v[0], v[1], v[2], v[3]);
        break;
    }
    if (decodeAfterFilter_)
      for (int c = 0; c < 3; ++c) out[c] = srgbToLinear(out[c]);
    return out * factor_;
  }

 private:
  ImageLookup lookup_;
  bool decodeAfterFilter_;
  int alphaIndex_;
  UvTransform transform_;
  int texCoordSet_ = 0;
  vec4 factor_{1};
};

}  // namespace

// ---------------------------------------------------------------------------------------
// The fast path: one in-memory pyramid per (file, channels), shared process-wide.

namespace {
// RELIEF_TEXTURE_PATH: "oiio" (every lookup through the TextureSystem), "blend" (the fast path,
// both MIP levels blended) or unset.
std::string texturePathSetting() {
  const char* v = std::getenv("RELIEF_TEXTURE_PATH");
  return v ? v : "";
}
std::atomic<bool> gFastPath{texturePathSetting() != "oiio"};
const bool gBlendLevels = texturePathSetting() == "blend";
}  // namespace

void setImageFastPath(bool enabled) {
  gFastPath.store(enabled);
}
bool imageFastPath() {
  return gFastPath.load();
}

// OIIO::TextureOpt::Wrap (1 black, 2 clamp, 3 periodic, 4 mirror) as the sampler's.
static MipSampler::Wrap wrapOf(int oiioWrap) {
  return static_cast<MipSampler::Wrap>(std::clamp(oiioWrap, 1, 4) - 1);
}

namespace {

// Reads the channels once per process: the TextureSystem's MIP levels as floats.
std::shared_ptr<const MipSampler> sharedSampler(const ImageLookup& l) {
  static std::mutex mutex;
  static std::map<std::string, std::weak_ptr<const MipSampler>> samplers;
  const std::string source = l.file ? l.file->path : l.path;  // the file the handle reads
  const bool slopes = l.slopes && l.nchannels == 1;
  const std::string key = fileVersionKey(source) + "|" + std::to_string(l.firstChannel) + "|" +
                          std::to_string(l.nchannels) +
                          (slopes ? "|slopes|" + std::to_string(l.wrap) : "");
  std::lock_guard<std::mutex> lock(mutex);
  if (auto existing = samplers[key].lock()) return existing;
  std::shared_ptr<MipSampler> sampler = MipSampler::fromTextureSystem(
      textureSystem(), l.handle, texturePerThread(), source, l.firstChannel, l.nchannels);
  if (sampler && slopes) sampler->addSlopes(wrapOf(l.wrap));
  samplers[key] = sampler;
  return sampler;
}

}  // namespace

void ImageLookup::enableFastPath() {
  fastPath.reset();
  if (!imageFastPath() || !handle || nchannels < 1 || nchannels > 4) return;
  // The pyramid at its largest: 4/3 of level 0 as floats, heights with two slope floats more.
  const double perTexel = 4.0 * nchannels + (slopes && nchannels == 1 ? 8.0 : 0.0);
  const double bytes = double(width) * double(height) * perTexel * 4.0 / 3.0;
  if (bytes > double(kFastPathMaxBytes)) return;
  fastPath = std::make_shared<FastPathSlot>();
}

// ---------------------------------------------------------------------------------------
// ImageLookup

ImageLookup ImageLookup::open(const std::string& path, const std::string& where) {
  TextureSystem* ts = textureSystem();
  invalidateIfChanged(path);
  ImageLookup l;
  const ustring name(path);
  TextureSystem::TextureHandle* handle = ts->get_texture_handle(name, texturePerThread());
  l.handle = handle;
  OIIO::ImageSpec spec;
  if (!handle || !ts->get_imagespec(handle, texturePerThread(), 0, spec)) {
    std::string err = ts->geterror();
    if (err.empty()) err = fs::exists(path) ? "unreadable image" : "no such file";
    throw InputError(where + ": cannot read texture '" + path + "': " + err);
  }
  l.path = path;
  l.file = std::make_shared<TextureFile>();
  l.file->path = path;
  l.file->bytes.store(mipChainBytes(spec));
  if (gRecording) gRecording->push_back(l.file);
  l.width = spec.width;
  l.height = spec.height;
  l.fileChannels = spec.nchannels;
  l.nchannels = std::min(4, spec.nchannels);
  l.stochasticLevels = !gBlendLevels;
  return l;
}

void ImageLookup::lookup(const vec2& uv, const vec2& duvdx, const vec2& duvdy, float* out,
                         float* dout_du, float* dout_dv) const {
  if (file && !file->read.load(std::memory_order_relaxed))
    file->read.store(true, std::memory_order_relaxed);
  const vec2 p = uv * uvScale + uvOffset, dx = duvdx * uvScale, dy = duvdy * uvScale;
  // Anisotropic (elliptical) filtering with at most 8:1 footprints (OIIO's default allows 32).
  // Measured on the flagship at 480x320 (OIIO path): isotropic trilinear filtering would make
  // bump mapping 1.7x faster but blurs grazing relief, the very region relief studies look
  // at; we keep the quality.
  constexpr int kMaxAniso = 8;
  const MipSampler* sampler = nullptr;
  if (fastPath) {
    std::call_once(fastPath->built, [&] {
      fastPath->sampler = sharedSampler(*this);
      // The render holds the float pyramid (the TextureSystem's tiles of it are evictable).
      if (fastPath->sampler && file) file->bytes.store(fastPath->sampler->bytes());
    });
    sampler = fastPath->sampler.get();
  }
  if (sampler) {
    MipSampler::Options mo;
    mo.wrap = wrapOf(wrap);
    mo.interp = interpMode == TextureOpt::InterpSmartBicubic ? MipSampler::Interp::SmartBicubic
                                                             : MipSampler::Interp::Bilinear;
    mo.maxAniso = kMaxAniso;
    mo.stochasticLevels = stochasticLevels;
    sampler->lookup(mo, p.x, p.y, dx.x, dx.y, dy.x, dy.y, out, dout_du, dout_dv);
  } else {
    TextureOpt opt;
    opt.swrap = opt.twrap = static_cast<TextureOpt::Wrap>(wrap);
    opt.firstchannel = firstChannel;
    opt.interpmode = static_cast<TextureOpt::InterpMode>(interpMode);
    opt.fill = 0.0f;
    opt.anisotropic = kMaxAniso;
    textureSystem()->texture(static_cast<TextureSystem::TextureHandle*>(handle), texturePerThread(),
                             opt, p.x, p.y, dx.x, dx.y, dy.x, dy.y, nchannels, out, dout_du,
                             dout_dv);
  }
  // Derivatives come with respect to (s, t) = uv · uvScale.
  if (dout_du)
    for (int c = 0; c < nchannels; ++c) dout_du[c] *= uvScale.x;
  if (dout_dv)
    for (int c = 0; c < nchannels; ++c) dout_dv[c] *= uvScale.y;
}

// ---------------------------------------------------------------------------------------

std::unique_ptr<Texture> makeConstantTexture(const Color& value) {
  return std::make_unique<ConstantTexture>(value);
}

std::unique_ptr<Texture> makeImageTexture(const json& spec, bool srgb,
                                          const std::string& resolvedPath,
                                          const std::string& where) {
  ImageLookup probe = ImageLookup::open(resolvedPath, where);
  OIIO::ImageSpec spec0;
  textureSystem()->get_imagespec(static_cast<TextureSystem::TextureHandle*>(probe.handle),
                                 texturePerThread(), 0, spec0);

  int channel = -1;
  if (spec.is_object() && spec.contains("channel")) {
    const json& c = spec["channel"];
    if (!c.is_number_integer() || c.get<int>() < 0 || c.get<int>() >= spec0.nchannels)
      throw InputError(where + ": \"channel\" must be an integer in [0, " +
                       std::to_string(spec0.nchannels - 1) + "] for '" + resolvedPath + "', got " +
                       quoteJson(c));
    channel = c.get<int>();
  }

  // Integer-encoded colour images are display-referred (sRGB) by convention; float
  // images (EXR, HDR) and files that declare themselves linear are used as stored.
  const std::string declared = spec0.get_string_attribute("oiio:ColorSpace");
  const bool declaredLinear = declared == "linear" || declared == "Linear" ||
                              declared == "scene_linear" || declared == "lin_srgb";
  const bool needsDecode = srgb && !spec0.format.is_floating_point() && !declaredLinear &&
                           (channel < 0 || channel != spec0.alpha_channel);

  ImageLookup lookup = probe;
  bool decodeAfterFilter = false;
  if (needsDecode) {
    try {
      lookup = ImageLookup::open(linearisedCopyFor(resolvedPath, spec0, where), where);
      lookup.path = resolvedPath;
    } catch (const InputError&) {
      throw;
    } catch (const std::exception& e) {
      warnOnce(where + ": cannot cache a linear copy of '" + resolvedPath + "' (" + e.what() +
               "); decoding sRGB after filtering instead (slightly dark when minified)");
      decodeAfterFilter = true;
    }
  }
  lookup.wrap = parseWrap(spec, where);
  lookup.uvScale = parseUvScale(spec, where);
  lookup.uvOffset = parseUvOffset(spec, where);
  // Bilinear within a MIP level: it interpolates (texel centres return the stored
  // values). OIIO's bicubic is a B-spline, which would blur magnified colour detail.
  lookup.interpMode = TextureOpt::InterpBilinear;
  if (channel >= 0) {
    lookup.firstChannel = channel;
    lookup.nchannels = 1;
  }
  lookup.enableFastPath();
  return std::make_unique<ImageTexture>(
      lookup, decodeAfterFilter, channel >= 0 ? -1 : spec0.alpha_channel,
      parseUvTransform(spec, where), parseTexCoordSet(spec, where), parseFactor(spec, where));
}

}  // namespace relief
