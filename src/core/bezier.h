// Cubic Bézier curves and chains of them (METHOD §1; Farin, Curves and Surfaces for CAGD).
#pragma once

#include <array>
#include <utility>
#include <vector>

#include "core/math.h"

namespace tressel {

/// One cubic Bézier segment, control points p[0..3].
struct CubicBezier {
  std::array<Vec3, 4> p{};

  /// Position at t in [0,1] (Bernstein form).
  Vec3 eval(float t) const;
  /// First derivative dB/dt.
  Vec3 derivative(float t) const;
  /// de Casteljau subdivision at t: [0,t] and [t,1], each reparametrized to [0,1].
  std::pair<CubicBezier, CubicBezier> split(float t) const;
  /// The piece over [t0, t1], reparametrized to [0,1].
  CubicBezier sub(float t0, float t1) const;
  /// Bounds of the control hull (contain the curve by the convex-hull property).
  Bounds3 bounds() const;
  /// Arc length by Gauss-Legendre quadrature on `pieces` sub-intervals.
  float length(int pieces = 8) const;
};

/// Position by repeated linear interpolation (reference for tests and for split).
Vec3 de_casteljau(const CubicBezier& c, float t);

/// A C0-or-better chain of cubic segments: 3*n+1 control points, segment s uses
/// points 3s..3s+3. The chain parameter runs over [0,1], segment s covering [s/n, (s+1)/n].
struct BezierChain {
  std::vector<Vec3> points;

  int segments() const { return points.empty() ? 0 : int(points.size() - 1) / 3; }
  CubicBezier segment(int s) const {
    return {{points[3 * s], points[3 * s + 1], points[3 * s + 2], points[3 * s + 3]}};
  }
  /// Position at chain parameter t in [0,1].
  Vec3 eval(float t) const;
  /// Derivative with respect to the chain parameter.
  Vec3 derivative(float t) const;
  float length() const;
  Bounds3 bounds() const;
};

/// Locates chain parameter t: segment index and local parameter.
std::pair<int, float> chain_locate(int segments, float t);

}  // namespace tressel
