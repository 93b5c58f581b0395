// Clipping a ray's parameter interval to convex regions: a box and a set of planes.
#pragma once

#include <algorithm>
#include <array>

#include "core/math.h"

namespace tressel {

/// Narrows [*t0, *t1] to where o + t d lies in box b; false if nothing is left.
inline bool clip_to_box(const Bounds3& b, const Vec3& o, const Vec3& d, float* t0, float* t1) {
  for (int a = 0; a < 3; ++a) {
    if (d[a] == 0) {
      if (o[a] < b.lo[a] || o[a] > b.hi[a]) return false;
      continue;
    }
    const float inv = 1.0f / d[a];
    float ta = (b.lo[a] - o[a]) * inv, tb = (b.hi[a] - o[a]) * inv;
    if (ta > tb) std::swap(ta, tb);
    *t0 = std::max(*t0, ta), *t1 = std::min(*t1, tb);
  }
  return *t0 <= *t1;
}

/// Narrows [*t0, *t1] to where o + t d lies inside every plane (n, w): n . x <= w + grow
/// (n of unit length); false if nothing is left. Branch-free: which way a ray faces a
/// texel's six planes is a coin toss from texel to texel, and the branches on it were
/// mispredicted (the texel march tests every candidate texel so).
template <size_t N>
inline bool clip_to_planes(const std::array<Vec4, N>& planes, float grow, const Vec3& o,
                           const Vec3& d, float* t0, float* t1) {
  float lo = *t0, hi = *t1;
  bool parallel_outside = false;
  for (const Vec4& p : planes) {
    const float dn = p.x * d.x + p.y * d.y + p.z * d.z;
    const float dist = p.w + grow - (p.x * o.x + p.y * o.y + p.z * o.z);  // >= 0 inside
    parallel_outside |= dn == 0 && dist < 0;
    const float t = dist / (dn == 0 ? 1.0f : dn);
    hi = dn > 0 ? std::min(hi, t) : hi;
    lo = dn < 0 ? std::max(lo, t) : lo;
  }
  *t0 = lo, *t1 = hi;
  return !parallel_outside && lo <= hi;
}

}  // namespace tressel
