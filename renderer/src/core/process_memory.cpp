#include "core/process_memory.h"

#include <sys/resource.h>

namespace relief {

size_t peakMemoryBytes() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return size_t(usage.ru_maxrss) * 1024;  // Linux reports kilobytes
}

}  // namespace relief
