// The curly volumetric texture T(u,v,t) of METHOD §1: four edge curves, bilinear across.
#pragma once

#include <array>

#include "core/bezier.h"

namespace tressel {

/// A curly volume grown from one scalp quad. edge[a + 2*b] is E_ab, the edge curve at
/// quad corner (u=a, v=b); all four chains have the same number of segments, and
/// their first control points lie on the scalp.
struct CurlyVolume {
  std::array<BezierChain, 4> edge;

  int segments() const { return edge[0].segments(); }
  /// T(u,v,t) = sum_ab B1_a(u) B1_b(v) E_ab(t).
  Vec3 eval(float u, float v, float t) const;
  /// dT/dt: the fibre direction (Kajiya-Kay tangent) at (u,v,t).
  Vec3 tangent(float u, float v, float t) const;
  /// The exact Bézier chain of the hair at (u,v): the bilinear blend of the corners' control
  /// points.
  BezierChain hair(float u, float v) const;
  Bounds3 bounds() const;
};

/// Bilinear weights for corners (0,0), (1,0), (0,1), (1,1).
inline std::array<float, 4> bilinear_weights(float u, float v) {
  return {(1 - u) * (1 - v), u * (1 - v), (1 - u) * v, u * v};
}

}  // namespace tressel
