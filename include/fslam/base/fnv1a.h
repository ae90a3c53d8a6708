// 64-bit FNV-1a, the one content hash of the tree (cache keys, weight digests): fast, stable across platforms and
// versions, not cryptographic.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string_view>

namespace fslam::base {

constexpr uint64_t kFnv1aOffsetBasis = 14695981039346656037ULL;

// Continues the hash `h` over `size` bytes at `data` (start with kFnv1aOffsetBasis). Named apart from the text
// overload: fnv1a("text", h) must not read h bytes.
inline uint64_t fnv1a_bytes(const void* data, std::size_t size, uint64_t h = kFnv1aOffsetBasis) {
  const auto* bytes = static_cast<const unsigned char*>(data);
  for (std::size_t k = 0; k < size; ++k) {
    h ^= bytes[k];
    h *= 1099511628211ULL;
  }
  return h;
}

inline uint64_t fnv1a(std::string_view text, uint64_t h = kFnv1aOffsetBasis) {
  return fnv1a_bytes(text.data(), text.size(), h);
}

}  // namespace fslam::base
