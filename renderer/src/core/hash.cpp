#include "core/hash.h"

#include "core/format.h"

namespace relief {

std::string hex64(uint64_t h) {
  return formatString("%016llx", static_cast<unsigned long long>(h));
}

}  // namespace relief
