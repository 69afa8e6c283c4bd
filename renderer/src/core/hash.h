// FNV-1a: a small hash that is the same on every machine, build and run — for cache keys,
// render fingerprints and checksums of files relief wrote (not for security).
#pragma once
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace relief {

inline constexpr uint64_t kFnv1a64Basis = 0xcbf29ce484222325ull;  // FNV's 14695981039346656037
// The basis relief's cache file names and checksums, regression-case hashes and glTF image
// names were first written with: one digit short of FNV's (1469598103934665603). Kept for
// those, so existing caches and stored references stay valid; new uses take kFnv1a64Basis.
inline constexpr uint64_t kStoredHashBasis = 1469598103934665603ull;

// 64-bit FNV-1a of `size` bytes, continuing from `h` (chain calls to hash several pieces).
// (Named apart from the text overload: "text" and a basis would otherwise bind to this one.)
inline uint64_t fnv1a64Bytes(const void* data, size_t size, uint64_t h = kFnv1a64Basis) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (size_t i = 0; i < size; ++i) h = (h ^ p[i]) * 0x100000001b3ull;
  return h;
}
inline uint64_t fnv1a64(std::string_view text, uint64_t h = kFnv1a64Basis) {
  return fnv1a64Bytes(text.data(), text.size(), h);
}

// The 16 lower-case hex digits of h.
std::string hex64(uint64_t h);

}  // namespace relief
