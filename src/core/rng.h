// Counter-based random numbers: every stream is keyed by what it is for, e.g.
// (scene seed, volume, hair) or (scene seed, pixel, sample), so results never
// depend on thread count or scheduling.
#pragma once

#include <cstdint>

namespace tressel {

/// SplitMix64 finalizer: a strong 64-bit mix.
inline uint64_t mix64(uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

/// Small PCG-like generator seeded from a key; cheap to construct per pixel or per hair.
class Rng {
 public:
  explicit Rng(uint64_t a, uint64_t b = 0, uint64_t c = 0, uint64_t d = 0)
      : state_(mix64(mix64(mix64(mix64(a) ^ b) ^ c) ^ d)) {}
  uint64_t next_u64() {
    state_ += 0x9e3779b97f4a7c15ull;
    return mix64(state_);
  }
  /// Uniform float in [0, 1).
  float uniform() { return float(next_u64() >> 40) * (1.0f / 16777216.0f); }

 private:
  uint64_t state_;
};

}  // namespace tressel
