// How much memory this process has used, for the memory figures of render, bench, compare and
// study.
#pragma once
#include <cstddef>

namespace relief {

// Peak resident memory of this process so far, in bytes.
size_t peakMemoryBytes();

}  // namespace relief
