#include "core/volume.h"

namespace tressel {

Vec3 CurlyVolume::eval(float u, float v, float t) const {
  auto w = bilinear_weights(u, v);
  Vec3 r(0);
  for (int k = 0; k < 4; ++k) r += w[k] * edge[k].eval(t);
  return r;
}

Vec3 CurlyVolume::tangent(float u, float v, float t) const {
  auto w = bilinear_weights(u, v);
  Vec3 r(0);
  for (int k = 0; k < 4; ++k) r += w[k] * edge[k].derivative(t);
  return r;
}

BezierChain CurlyVolume::hair(float u, float v) const {
  auto w = bilinear_weights(u, v);
  BezierChain c;
  c.points.resize(edge[0].points.size());
  for (size_t i = 0; i < c.points.size(); ++i)
    c.points[i] = w[0] * edge[0].points[i] + w[1] * edge[1].points[i] + w[2] * edge[2].points[i] +
                  w[3] * edge[3].points[i];
  return c;
}

Bounds3 CurlyVolume::bounds() const {
  Bounds3 b;
  for (const auto& e : edge) b.extend(e.bounds());
  return b;
}

}  // namespace tressel
