// Shading-time warnings for plugins, header-only. Params::warn only exists while a material is
// created; a problem found while shading (an object without UVs, say) is printed to stderr in
// the host's warning format, once per (problem, object), however often the object is hit.
#pragma once

#include <atomic>
#include <cstdint>
#include <cstdio>
#include <mutex>
#include <set>

namespace relief {

class ObjectWarnings {
 public:
  // `plugin` names the material in the message ("bump"); it must outlive this object.
  explicit ObjectWarnings(const char* plugin) : plugin_(plugin) {}

  // `problem` tells apart different warnings about one object (any small number).
  void warn(uint32_t problem, uint32_t objectId, const char* message) const {
    const uint64_t key = (uint64_t(problem) << 32) | objectId;
    // Fast path for the common case of one offending object hit over and over.
    if (last_.load(std::memory_order_relaxed) == key) return;
    std::lock_guard<std::mutex> lock(mutex_);
    last_.store(key, std::memory_order_relaxed);
    if (!seen_.insert(key).second) return;
    std::fprintf(stderr, "relief: warning: %s: object %u %s\n", plugin_, objectId, message);
  }

 private:
  const char* plugin_;
  mutable std::mutex mutex_;
  mutable std::set<uint64_t> seen_;
  mutable std::atomic<uint64_t> last_{~uint64_t(0)};
};

}  // namespace relief
