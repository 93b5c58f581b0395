#include "core/bezier.h"

#include <algorithm>

namespace tressel {

Vec3 CubicBezier::eval(float t) const {
  float s = 1.0f - t;
  return (s * s * s) * p[0] + (3 * s * s * t) * p[1] + (3 * s * t * t) * p[2] + (t * t * t) * p[3];
}

Vec3 CubicBezier::derivative(float t) const {
  float s = 1.0f - t;
  return 3.0f * ((s * s) * (p[1] - p[0]) + (2 * s * t) * (p[2] - p[1]) + (t * t) * (p[3] - p[2]));
}

Vec3 de_casteljau(const CubicBezier& c, float t) {
  Vec3 a = glm::mix(c.p[0], c.p[1], t), b = glm::mix(c.p[1], c.p[2], t),
       d = glm::mix(c.p[2], c.p[3], t);
  Vec3 ab = glm::mix(a, b, t), bd = glm::mix(b, d, t);
  return glm::mix(ab, bd, t);
}

std::pair<CubicBezier, CubicBezier> CubicBezier::split(float t) const {
  Vec3 a = glm::mix(p[0], p[1], t), b = glm::mix(p[1], p[2], t), d = glm::mix(p[2], p[3], t);
  Vec3 ab = glm::mix(a, b, t), bd = glm::mix(b, d, t);
  Vec3 m = glm::mix(ab, bd, t);
  return {CubicBezier{{p[0], a, ab, m}}, CubicBezier{{m, bd, d, p[3]}}};
}

CubicBezier CubicBezier::sub(float t0, float t1) const {
  if (t0 <= 0.0f && t1 >= 1.0f) return *this;
  CubicBezier right = t0 > 0.0f ? split(t0).second : *this;
  if (t1 >= 1.0f) return right;
  float local = (t1 - t0) / (1.0f - t0);
  return right.split(local).first;
}

Bounds3 CubicBezier::bounds() const {
  Bounds3 b;
  for (const Vec3& q : p) b.extend(q);
  return b;
}

float CubicBezier::length(int pieces) const {
  // 5-point Gauss-Legendre on each piece: plenty for the smooth curves used here.
  static const float x[5] = {0.0f, -0.5384693101f, 0.5384693101f, -0.9061798459f, 0.9061798459f};
  static const float w[5] = {0.5688888889f, 0.4786286705f, 0.4786286705f, 0.2369268851f,
                             0.2369268851f};
  float total = 0;
  for (int k = 0; k < pieces; ++k) {
    float a = float(k) / pieces, b = float(k + 1) / pieces, h = 0.5f * (b - a), m = 0.5f * (a + b);
    for (int i = 0; i < 5; ++i) total += h * w[i] * glm::length(derivative(m + h * x[i]));
  }
  return total;
}

std::pair<int, float> chain_locate(int segments, float t) {
  float x = std::clamp(t, 0.0f, 1.0f) * float(segments);
  int s = std::min(int(x), segments - 1);
  return {s, x - float(s)};
}

Vec3 BezierChain::eval(float t) const {
  auto [s, local] = chain_locate(segments(), t);
  return segment(s).eval(local);
}

Vec3 BezierChain::derivative(float t) const {
  auto [s, local] = chain_locate(segments(), t);
  return segment(s).derivative(local) * float(segments());
}

float BezierChain::length() const {
  float total = 0;
  for (int s = 0; s < segments(); ++s) total += segment(s).length();
  return total;
}

Bounds3 BezierChain::bounds() const {
  Bounds3 b;
  for (const Vec3& q : points) b.extend(q);
  return b;
}

}  // namespace tressel
