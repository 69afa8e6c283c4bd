// Case renders and reference replicas through the C++ API, and the reference files (see
// reference.h for the layout and why the variance comes from replicas).
#include "regress/reference.h"

#include <Imath/half.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <sstream>
#include <thread>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/json_checks.h"
#include "image/image_io.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace relief::regress {

namespace {

// Scene loading (plugins, the normal-map cache, OpenImageIO's texture system) and the
// Renderer's set-up run one at a time; only tracing runs side by side.
std::mutex gSetupMutex;

double secondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

const std::vector<std::string> kMeanChannels = {"R", "G", "B", "A"};
const std::vector<std::string> kVarianceChannels = {"variance.R", "variance.G", "variance.B",
                                                    "variance.A"};

void requireChannels(const Image& image, const std::vector<std::string>& names,
                     const std::string& file) {
  for (const auto& n : names)
    if (image.channelIndex(n) < 0)
      throw InputError(file + ": not a relief reference (no channel " + n + ")");
}

}  // namespace

CaseRender renderCase(const RegressionCase& c, uint32_t seed, const RenderOptions& options) {
  CaseRender out;
  std::unique_lock<std::mutex> lock(gSetupMutex);
  auto start = std::chrono::steady_clock::now();
  Scene scene = c.load(seed);
  out.loadSeconds = secondsSince(start);
  start = std::chrono::steady_clock::now();
  Renderer renderer(scene, options);
  out.buildSeconds = secondsSince(start);
  lock.unlock();
  out.image = renderer.render(&out.stats);
  out.renderSeconds = out.stats.renderSeconds;
  return out;
}

// Copies the renderer's kSurfaceChannels of `from` (same size) after `to`'s own channels.
void appendSurfaceChannels(const Image& from, Image* to) {
  std::vector<int> src;
  for (const std::string& name : kSurfaceChannels) {
    src.push_back(from.channelIndex(name));
    if (src.back() < 0) return;  // a render without them (none to keep)
  }
  const size_t oldChannels = to->channels.size(), nc = oldChannels + src.size();
  const size_t npix = size_t(to->width) * to->height;
  std::vector<float> pixels(npix * nc);
  for (size_t i = 0; i < npix; ++i) {
    std::copy_n(&to->pixels[i * oldChannels], oldChannels, &pixels[i * nc]);
    for (size_t c = 0; c < src.size(); ++c)
      pixels[i * nc + oldChannels + c] = from.pixels[i * from.channels.size() + size_t(src[c])];
  }
  to->pixels = std::move(pixels);
  to->channels.insert(to->channels.end(), kSurfaceChannels.begin(), kSurfaceChannels.end());
}

namespace {

// The running mean and spread of the replicas, per pixel and channel (Welford), and what a
// reference keeps of each replica besides.
struct ReplicaStats {
  int w = 0, h = 0;
  std::vector<double> mean, m2;                   // R G B A interleaved
  std::vector<double> renderTimes;                // per replica
  std::vector<std::vector<float>> filmVariances;  // per replica, R G B interleaved, as halves
  Image surfaces;  // the first replica (its centre-ray surface channels do not depend on the seed)

  ReplicaStats(int width, int height)
      : w(width), h(height), mean(size_t(w) * h * 4, 0.0), m2(size_t(w) * h * 4, 0.0) {}

  // Replica k (0, 1, ... in order).
  void add(const Image& image, int k, double renderSeconds) {
    renderTimes.push_back(renderSeconds);
    int idx[4], vidx[3];
    for (int i = 0; i < 4; ++i) idx[i] = image.channelIndex(kMeanChannels[size_t(i)]);
    for (int i = 0; i < 3; ++i) vidx[i] = image.channelIndex(kVarianceChannels[size_t(i)]);
    std::vector<float> film(size_t(w) * h * 3);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x)
        for (int i = 0; i < 3; ++i)
          film[(size_t(y) * w + x) * 3 + size_t(i)] = float(Imath::half(image.at(x, y, vidx[i])));
    filmVariances.push_back(std::move(film));
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x)
        for (int i = 0; i < 4; ++i) {
          const size_t j = (size_t(y) * w + x) * 4 + size_t(i);
          const double v = image.at(x, y, idx[i]);
          const double delta = v - mean[j];
          mean[j] += delta / (k + 1);
          m2[j] += delta * (v - mean[j]);
        }
    if (k == 0) surfaces = image;
  }
};

// The stored images of K replicas: their mean, with the first replica's surface channels, and
// the variance of that mean; both rounded to half floats. Returns the image mean per channel.
std::array<double, 4> storeReplicaImages(const ReplicaStats& stats, int K, Reference& data) {
  const size_t count = stats.mean.size();
  for (Image* img : {&data.mean, &data.variance}) {
    img->width = stats.w;
    img->height = stats.h;
    img->pixels.assign(count, 0.0f);
  }
  data.mean.channels = kMeanChannels;
  data.variance.channels = kVarianceChannels;
  std::array<double, 4> channelMean = {0, 0, 0, 0};
  for (size_t j = 0; j < count; ++j) {
    data.mean.pixels[j] = float(stats.mean[j]);
    // Variance of the mean of K replicas: the between-replica sample variance / K.
    data.variance.pixels[j] = float(stats.m2[j] / (K - 1) / K);
    channelMean[j % 4] += stats.mean[j];
  }
  // As stored: the comparison must see the reference exactly as a later run reads it.
  roundToHalf(data.mean, kMeanChannels);
  appendSurfaceChannels(stats.surfaces, &data.mean);
  roundToHalf(data.variance, kVarianceChannels);
  for (double& m : channelMean) m /= double(stats.w) * stats.h;
  return channelMean;
}

// The noise figure: each replica's film / replica variance ratio, computed as a later render's
// will be (regress/statistics.h), sorted; their median is what a render of unchanged noise
// shows.
std::vector<double> replicaNoiseRatios(const ReplicaStats& stats, const Image& variance, int K) {
  std::vector<double> ratios;
  for (const auto& film : stats.filmVariances)
    ratios.push_back(filmToReplicaVarianceRatio(film, variance, K));
  std::sort(ratios.begin(), ratios.end());
  return ratios;
}

}  // namespace

ReferenceSet renderReference(const RegressionCase& c, const RenderOptions& options,
                             const std::function<void(int)>& onReplica) {
  std::unique_lock<std::mutex> lock(gSetupMutex);
  auto start = std::chrono::steady_clock::now();
  Scene scene = c.load(kReferenceSeedBase);
  const double loadSeconds = secondsSince(start);
  start = std::chrono::steady_clock::now();
  Renderer renderer(scene, options);
  const double buildSeconds = secondsSince(start);
  lock.unlock();

  const int K = c.replicas;
  ReplicaStats stats(c.width, c.height);
  for (int k = 0; k < K; ++k) {
    // Only the seed changes between replicas; the Renderer reads it at render time, so one
    // set-up serves all of them (tests/regress checks a replica against a fresh render).
    scene.render.seed = kReferenceSeedBase + uint32_t(k);
    RenderStats renderStats;
    const Image image = renderer.render(&renderStats);
    stats.add(image, k, renderStats.renderSeconds);
    if (onReplica) onReplica(k);
  }

  ReferenceSet out;
  out.data.replicas = K;
  out.data.spp = c.spp;
  const std::array<double, 4> channelMean = storeReplicaImages(stats, K, out.data);
  const std::vector<double> ratios = replicaNoiseRatios(stats, out.data.variance, K);
  out.data.filmToReplicaVariance = ratios[ratios.size() / 2];

  std::vector<double> sorted = stats.renderTimes;
  std::sort(sorted.begin(), sorted.end());
  const double medianRender = sorted[sorted.size() / 2];
  json meanJson = json::array();
  for (double m : channelMean) meanJson.push_back(m);
  out.info = {
      {"case", c.name},
      {"relief_version", RELIEF_VERSION},
      {"scene", c.sceneLabel},
      {"scene_hash", c.hash},
      {"settings", c.settings()},
      {"replicas", K},
      {"reference_spp", int64_t(K) * c.spp},
      {"seeds", {{"base", kReferenceSeedBase}, {"count", K}}},
      {"load_s", loadSeconds},
      {"build_s", buildSeconds},
      {"render_s", medianRender},
      {"first_render_s", stats.renderTimes.front()},
      {"timed_s", buildSeconds + medianRender},
      {"threads", options.threads > 0 ? options.threads : int(std::thread::hardware_concurrency())},
      {"created", utcNow()},
      {"mean", meanJson},
      {"noise",
       {{"film_to_replica_variance", out.data.filmToReplicaVariance},
        {"min", ratios.front()},
        {"max", ratios.back()}}}};
  return out;
}

ReferencePaths referencePaths(const std::string& dir, const std::string& caseName) {
  const fs::path d(dir);
  return {(d / (caseName + ".mean.exr")).string(), (d / (caseName + ".var.exr")).string(),
          (d / (caseName + ".json")).string()};
}

std::optional<ReferenceSet> loadReference(const std::string& dir, const std::string& caseName) {
  const ReferencePaths paths = referencePaths(dir, caseName);
  std::error_code ec;
  const bool any =
      fs::exists(paths.mean, ec) || fs::exists(paths.variance, ec) || fs::exists(paths.info, ec);
  if (!any) return std::nullopt;
  for (const auto& p : {paths.mean, paths.variance, paths.info})
    if (!fs::exists(p, ec))
      throw InputError(p + ": missing (the reference of '" + caseName +
                       "' is incomplete; run --update for it)");
  ReferenceSet ref;
  ref.data.mean = readImage(paths.mean);
  ref.data.variance = readImage(paths.variance);
  requireChannels(ref.data.mean, kMeanChannels, paths.mean);
  requireChannels(ref.data.variance, kVarianceChannels, paths.variance);
  if (ref.data.mean.width != ref.data.variance.width ||
      ref.data.mean.height != ref.data.variance.height)
    throw InputError(paths.variance + ": its size differs from " + paths.mean);
  ref.info = parseJsonFileChecked(paths.info);  // InputError naming the file and line
  try {
    ref.data.replicas = ref.info.at("replicas").get<int>();
    ref.data.spp = ref.info.at("settings").at("spp").get<int>();
  } catch (const json::exception& e) {
    throw InputError(paths.info + ": not a relief reference description: " + e.what());
  }
  if (ref.info.contains("noise"))
    ref.data.filmToReplicaVariance = ref.info["noise"].value("film_to_replica_variance", 0.0);
  if (ref.data.replicas < 2) throw InputError(paths.info + ": \"replicas\" must be at least 2");
  return ref;
}

void writeReference(const std::string& dir, const std::string& caseName, const ReferenceSet& ref) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (!fs::is_directory(dir, ec)) throw InputError(dir + ": cannot create the references folder");
  const ReferencePaths paths = referencePaths(dir, caseName);
  // Temporary names in the same folder (hidden, with the process id), renamed only once all
  // three are complete.
  const std::string tag = "." + caseName + ".update" + std::to_string(getpid());
  const ReferencePaths tmp{(fs::path(dir) / (tag + ".mean.exr")).string(),
                           (fs::path(dir) / (tag + ".var.exr")).string(),
                           (fs::path(dir) / (tag + ".json")).string()};
  try {
    WriteOptions half;
    half.halfFloat = true;
    // No time stamp in the images (an empty DateTime makes OpenEXR leave capDate out): an
    // update that renders the same pixels writes the same bytes, so git sees no change.
    Image mean = ref.data.mean, variance = ref.data.variance;
    for (Image* img : {&mean, &variance}) {
      img->metadata["DateTime"] = "";
      img->metadata["relief:case"] = caseName;
    }
    writeImage(mean, tmp.mean, half);
    writeImage(variance, tmp.variance, half);
    writeFileAtomically(tmp.info, ref.info.dump(2) + "\n");
  } catch (...) {
    for (const auto& p : {tmp.mean, tmp.variance, tmp.info}) fs::remove(p, ec);
    throw;
  }
  for (const auto& [from, to] :
       {std::pair{tmp.mean, paths.mean}, std::pair{tmp.variance, paths.variance},
        std::pair{tmp.info, paths.info}}) {
    fs::rename(from, to, ec);
    if (ec) {
      for (const auto& p : {tmp.mean, tmp.variance, tmp.info}) fs::remove(p, ec);
      throw InputError(to + ": cannot replace the file: " + ec.message());
    }
  }
}

std::string referenceMismatch(const RegressionCase& c, const ReferenceSet& ref) {
  const json want = c.settings();
  const json have = ref.info.value("settings", json::object());
  std::string diff;
  for (const auto& [key, value] : want.items()) {
    const std::string had = have.contains(key) ? have[key].dump() : "(none)";
    if (had != value.dump())
      diff += (diff.empty() ? "" : ", ") + key + " " + had + " -> " + value.dump();
  }
  for (const auto& [key, value] : have.items())
    if (!want.contains(key))
      diff += (diff.empty() ? "" : ", ") + key + " " + value.dump() + " -> (none)";
  if (diff.empty() && (ref.data.mean.width != c.width || ref.data.mean.height != c.height))
    diff = "image size differs from the settings";
  return diff;
}

std::string describeReferenceChange(const ReferenceSet& before, const ReferenceSet& after) {
  const Image &a = before.data.mean, &b = after.data.mean;
  if (a.width != b.width || a.height != b.height)
    return "size " + std::to_string(a.width) + "x" + std::to_string(a.height) + " -> " +
           std::to_string(b.width) + "x" + std::to_string(b.height);
  const double n = double(a.width) * a.height;
  const double critical = familyCriticalZ(1e-4, 4, Correction::Sidak);
  std::ostringstream ss;
  ss.precision(4);
  bool changed = false;
  const char* names[4] = {"R", "G", "B", "A"};
  for (int c = 0; c < 4; ++c) {
    const int ia = a.channelIndex(names[c]), ib = b.channelIndex(names[c]);
    const int va = before.data.variance.channelIndex(std::string("variance.") + names[c]);
    const int vb = after.data.variance.channelIndex(std::string("variance.") + names[c]);
    double sa = 0, sb = 0, var = 0;
    for (int y = 0; y < a.height; ++y)
      for (int x = 0; x < a.width; ++x) {
        sa += a.at(x, y, ia);
        sb += b.at(x, y, ib);
        var += before.data.variance.at(x, y, va) + after.data.variance.at(x, y, vb);
      }
    const double ma = sa / n, mb = sb / n, d = mb - ma;
    const double z = d == 0 ? 0 : (var > 0 ? (sb - sa) / std::sqrt(var) : INFINITY);
    if (std::fabs(z) > critical) changed = true;
    char buf[160];
    std::snprintf(buf, sizeof buf, "%s%s %.4f -> %.4f (%+.2f%%, z %+.1f)", c ? ", " : "", names[c],
                  ma, mb, ma != 0 ? 100 * d / std::fabs(ma) : 0.0, z);
    ss << buf;
  }
  ss << (changed ? "; CHANGED beyond the references' noise"
                 : "; consistent with the old reference");
  if (before.info.value("scene_hash", "") != after.info.value("scene_hash", ""))
    ss << "; the scene changed";
  return ss.str();
}

}  // namespace relief::regress
