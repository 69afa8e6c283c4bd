// Height fields sampled for normal maps run on the caller's TBB arena: one thread under an
// arena of one (what --threads 1 gives scene loading), the same values under any other.
#include <OpenImageIO/imagebuf.h>
#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <cmath>
#include <mutex>
#include <set>
#include <thread>
#include <vector>

#include "textures/normalmap_from_height.h"

namespace relief {
namespace {

// A smooth field that notes which threads evaluate it.
class RecordingField : public HeightField {
 public:
  float eval(const vec2& uv, const vec2&, const vec2&) const override {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      threads_.insert(std::this_thread::get_id());
    }
    return std::sin(6.0f * uv.x) * std::cos(4.0f * uv.y);
  }
  float featureSize() const override { return 0.1f; }
  const char* describe() const override { return "recording field"; }
  size_t threadCount() const { return threads_.size(); }

 private:
  mutable std::mutex mutex_;
  mutable std::set<std::thread::id> threads_;
};

std::vector<float> values(const OIIO::ImageBuf& image) {
  std::vector<float> v(size_t(image.spec().width) * image.spec().height);
  image.get_pixels(image.roi(), OIIO::TypeFloat, v.data());
  return v;
}

TEST(SampleHeightField, AnArenaOfOneThreadSamplesOnOneThread) {
  RecordingField field;
  OIIO::ImageBuf sampled;
  // 256² samples: enough work for several threads when the arena has them.
  tbb::task_arena(1).execute([&] { sampled = sampleHeightField(field, 256, 256); });
  EXPECT_EQ(field.threadCount(), 1u);
}

TEST(SampleHeightField, TheValuesDoNotDependOnTheThreadCount) {
  RecordingField one, four;
  OIIO::ImageBuf a, b;
  tbb::task_arena(1).execute([&] { a = sampleHeightField(one, 200, 120); });
  tbb::task_arena(4).execute([&] { b = sampleHeightField(four, 200, 120); });
  EXPECT_EQ(values(a), values(b));
}

}  // namespace
}  // namespace relief
