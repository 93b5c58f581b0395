// MurmurHash3 (x86, 32-bit), as Cryptomatte names its ids with it.
#pragma once

#include <cstdint>
#include <cstring>
#include <string>

namespace tressel {

/// MurmurHash3_x86_32 of `key` (Austin Appleby's public-domain algorithm).
inline uint32_t murmur3_32(const std::string& key, uint32_t seed = 0) {
  auto rotl = [](uint32_t x, int r) { return (x << r) | (x >> (32 - r)); };
  const auto* data = reinterpret_cast<const uint8_t*>(key.data());
  const size_t len = key.size();
  const uint32_t c1 = 0xcc9e2d51u, c2 = 0x1b873593u;
  uint32_t h = seed;
  for (size_t i = 0; i + 4 <= len; i += 4) {
    uint32_t k = uint32_t(data[i]) | uint32_t(data[i + 1]) << 8 | uint32_t(data[i + 2]) << 16 |
                 uint32_t(data[i + 3]) << 24;
    k *= c1, k = rotl(k, 15), k *= c2;
    h ^= k, h = rotl(h, 13), h = h * 5 + 0xe6546b64u;
  }
  const uint8_t* tail = data + (len & ~size_t(3));
  uint32_t k = 0;
  switch (len & 3) {
    case 3:
      k ^= uint32_t(tail[2]) << 16;
      [[fallthrough]];
    case 2:
      k ^= uint32_t(tail[1]) << 8;
      [[fallthrough]];
    case 1:
      k ^= tail[0];
      k *= c1, k = rotl(k, 15), k *= c2;
      h ^= k;
  }
  h ^= uint32_t(len);
  h ^= h >> 16, h *= 0x85ebca6bu, h ^= h >> 13, h *= 0xc2b2ae35u, h ^= h >> 16;
  return h;
}

/// Cryptomatte's id of a name: its hash as float bits, the exponent moved off 0
/// and 255 (no denormals, infinities or NaNs).
inline float cryptomatte_id(const std::string& name) {
  uint32_t h = murmur3_32(name);
  const uint32_t exponent = (h >> 23) & 0xffu;
  if (exponent == 0 || exponent == 255) h ^= 1u << 23;
  float f;
  std::memcpy(&f, &h, sizeof f);
  return f;
}

}  // namespace tressel
