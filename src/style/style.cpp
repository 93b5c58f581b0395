#include "style/style.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace tressel::style {

namespace {

Vec3 horizontal(float azimuth) {
  return Vec3(std::sin(azimuth), 0.0f, std::cos(azimuth));
}

float smoothstep01(float x) {
  x = std::clamp(x, 0.0f, 1.0f);
  return x * x * (3 - 2 * x);
}

/// Cuts a cubic at arc length `len` from its start (bisection on the parameter).
float param_at_length(const CubicBezier& c, float len) {
  float lo = 0, hi = 1;
  for (int it = 0; it < 40; ++it) {
    float mid = 0.5f * (lo + hi);
    (c.sub(0, mid).length(4) < len ? lo : hi) = mid;
  }
  return 0.5f * (lo + hi);
}

/// Horizontal distance from the axis to the head's outer surface at height y, azimuth phi.
float head_reach(const accel::MeshQuery& head, const Ellipse& e, float phi, float y) {
  Vec3 o(e.axis.x, y, e.axis.z);
  auto hit = head.outermost_hit(o, horizontal(phi));
  if (!hit) return 0.0f;
  return glm::length(Vec2(hit->x - o.x, hit->z - o.z));
}

}  // namespace

Ellipse fit_ellipse(const accel::MeshQuery& head, const Vec3& center) {
  Ellipse e;
  e.axis = center;
  e.yc = center.y;
  float sum = 0;
  int n = 0;
  for (int k = 0; k < 32; ++k) {
    float phi = 2 * kPi * k / 32;
    if (auto hit = head.outermost_hit(center, horizontal(phi))) {
      sum += glm::length(*hit - center);
      ++n;
    }
  }
  auto top = head.outermost_hit(center, Vec3(0, 1, 0));
  if (n == 0 || !top)
    throw InputError("scalp centre " + std::to_string(center.x) + "," + std::to_string(center.y) +
                     "," + std::to_string(center.z) + " is not inside the head (rays miss it)");
  e.a = sum / n;
  e.b = top->y - center.y;
  return e;
}

BezierChain model_curve(const Ellipse& e, const Vec3& dir, float length, float c) {
  // Work in the (r, y) half-plane of the direction's azimuth; x of Vec2 is r.
  Vec3 d = glm::normalize(dir);
  float horiz = std::sqrt(d.x * d.x + d.z * d.z);
  // Ellipse point whose outward normal (cos/a, sin/b) has the elevation of d.
  float theta0 = std::atan2(e.b * d.y, e.a * std::max(horiz, 1e-6f));
  const float A = e.a + c, B = e.b + c;  // the clearance-offset ellipse
  auto on = [&](float th, float sa, float sb) {
    return Vec2(sa * std::cos(th), e.yc + sb * std::sin(th));
  };
  std::array<Vec2, 7> p;
  CubicBezier first2d;
  float h;  // handle length at the join (vertical)
  if (theta0 > 1e-4f) {
    // Arc from theta0 down to the widest point: the affine image of the circle-arc
    // cubic, handle 4/3 tan(angle/4); the root lies on the head ellipse itself.
    float k = 4.0f / 3.0f * std::tan(theta0 / 4);
    Vec2 root = on(theta0, e.a, e.b);
    Vec2 a0 = on(theta0, A, B);
    Vec2 p1 = a0 + k * Vec2(A * std::sin(theta0), -B * std::cos(theta0));
    h = k * B;
    p[0] = root, p[1] = p1, p[2] = Vec2(A, e.yc + h), p[3] = Vec2(A, e.yc);
  } else {
    // Root at or below the widest point: leave the head along its normal, then fall.
    Vec2 root = on(theta0, e.a, e.b);
    float drop = std::min(0.25f * length, 0.3f);
    h = drop / 3;
    p[0] = root, p[1] = root + Vec2(std::cos(theta0), std::sin(theta0)) * (1.5f * c);
    p[3] = Vec2(root.x + c, root.y - drop), p[2] = p[3] + Vec2(0, h);
  }
  auto to3 = [](const Vec2& q) { return Vec3(q.x, q.y, 0); };
  CubicBezier first{{to3(p[0]), to3(p[1]), to3(p[2]), to3(p[3])}};
  float s1 = first.length();
  BezierChain chain;
  if (length <= s1) {
    // Short hair ends on the arc: keep [0, t], then split it in two (the halves
    // of a de Casteljau split join C1 under the chain's uniform parametrization).
    CubicBezier kept = first.sub(0, param_at_length(first, length));
    auto [l, r] = kept.split(0.5f);
    chain.points = {l.p[0], l.p[1], l.p[2], l.p[3], r.p[1], r.p[2], r.p[3]};
  } else {
    float l2 = length - s1;
    // C1 at the join: the second segment's first handle mirrors the first's last.
    if (h > 0.5f * l2) {
      h = 0.5f * l2;
      first.p[2] = first.p[3] + Vec3(0, h, 0);
    }
    Vec3 j = first.p[3];
    Vec3 tip = j - Vec3(0, l2, 0);
    chain.points = {
        first.p[0], first.p[1], first.p[2], j, j - Vec3(0, h, 0), tip + Vec3(0, l2 / 3, 0), tip};
  }
  // Revolve into 3D about the vertical axis at the direction's azimuth.
  float phi = horiz > 1e-6f ? std::atan2(d.x, d.z) : 0.0f;
  Vec3 hdir = horizontal(phi);
  for (Vec3& q : chain.points) q = Vec3(e.axis.x, q.y, e.axis.z) + hdir * q.x;
  return chain;
}

namespace {

/// Signed distance to the head (negative inside).
float signed_distance(const accel::MeshQuery& head, const Vec3& x, Vec3* normal) {
  Vec3 cp = head.closest_point(x, nullptr, normal);
  float d = glm::length(x - cp);
  return glm::dot(x - cp, *normal) < 0 ? -d : d;
}

/// The clearance a hair point at chain parameter t must keep: 0 at the root,
/// which sits on the scalp, ramping to the full clearance by t = 0.15.
float required_clearance(float clearance, float t) {
  return clearance * smoothstep01(t / 0.15f);
}

/// The edge curve of a hair falling in direction `dir` from scalp vertex P
/// (METHOD §3): the model curve, conformed to the head in XZ, placed at P, and
/// pushed out wherever it comes closer to the head than the clearance.
BezierChain edge_curve(const accel::MeshQuery& head, const Ellipse& e, const StyleParams& params,
                       const Vec3& P, const Vec3& dir, float length) {
  BezierChain c = model_curve(e, dir, length, params.clearance);
  // XZ correction: shift each control point horizontally by how far the head
  // reaches beyond the ellipse at its height; below the widest point keep the
  // shift of the widest point, so the hair keeps falling along gravity.
  float phi = std::atan2(dir.x, dir.z);
  Vec3 h = horizontal(phi);
  float reach_c = head_reach(head, e, phi, e.yc);
  for (Vec3& q : c.points) {
    float shift;
    if (q.y >= e.yc) {
      float s = std::clamp((q.y - e.yc) / e.b, 0.0f, 0.95f);
      shift =
          head_reach(head, e, phi, std::min(q.y, e.yc + 0.95f * e.b)) - e.a * std::sqrt(1 - s * s);
    } else {
      shift = std::max(reach_c - e.a, head_reach(head, e, phi, q.y) - e.a);
    }
    q += h * shift;
  }
  Vec3 offset = P - c.points[0];
  for (Vec3& q : c.points) q += offset;
  // Guarantee the clearance: push every non-root control point out along the
  // head normal where a sample is too close.
  for (int iter = 0; iter < 16; ++iter) {
    float worst = 0;
    Vec3 push(0);
    for (int k = 1; k <= 32; ++k) {
      float t = float(k) / 32;
      Vec3 n;
      float deficit =
          required_clearance(params.clearance, t) - signed_distance(head, c.eval(t), &n);
      if (deficit > worst) worst = deficit, push = n;
    }
    if (worst <= 0) break;
    for (size_t i = 1; i < c.points.size(); ++i) c.points[i] += push * (1.2f * worst + 1e-5f);
  }
  return c;
}

/// Direction in which hair combs down from a point with scalp normal N at
/// azimuth pos_phi about the axis: the normal, or, where the normal is vertical,
/// away from the axis.
Vec3 comb_direction(const Vec3& N, float pos_phi) {
  if (N.x * N.x + N.z * N.z < 1e-6f) return glm::normalize(N + 1e-3f * horizontal(pos_phi));
  return N;
}

}  // namespace

Styled comb_down(const scalp::Scalp& scalp, const accel::MeshQuery& head,
                 const StyleParams& params) {
  Styled out;
  out.ellipse = fit_ellipse(head, scalp.center);
  const Ellipse& e = out.ellipse;
  const size_t nv = scalp.positions.size();
  std::vector<uint8_t> used(nv, 0);
  for (uint32_t q : scalp.hair_quads)
    for (uint32_t v : scalp.sphere.quads[q]) used[v] = 1;

  auto length_at = [&](const Vec3& P) {
    Vec3 rel = P - e.axis;
    // Hair that would fall in front of the face (azimuth within ~40 degrees of
    // +Z) takes length_front; from ~75 degrees back, length_back.
    float front = smoothstep01((std::cos(std::atan2(rel.x, rel.z)) - 0.26f) / (0.77f - 0.26f));
    return params.length_back + (params.length_front - params.length_back) * front;
  };
  auto pos_phi = [&](const Vec3& P) { return std::atan2(P.x - e.axis.x, P.z - e.axis.z); };

  // The curve pool: entry v < nv is the edge curve of scalp vertex v, shared by
  // every hair quad that uses v; later entries belong to one quad alone.
  // Every curve depends only on its own inputs, so the parallel loops below
  // give the same result on any thread count.
  std::vector<BezierChain> pool(nv);
  std::vector<Vec3> fall(nv, Vec3(0));  // horizontal fall direction per vertex
  tbb::parallel_for(size_t(0), nv, [&](size_t v) {
    if (!used[v]) return;
    Vec3 dir = comb_direction(scalp.normals[v], pos_phi(scalp.positions[v]));
    fall[v] = glm::normalize(Vec3(dir.x, 0, dir.z));
    pool[v] = edge_curve(head, e, params, scalp.positions[v], dir, length_at(scalp.positions[v]));
  });

  // Where combing by the scalp normal diverges inside one quad (at the crown,
  // and on the ridge where hair falls front on one side and back on the
  // other), the bilinear blend of its corner curves would cut through the
  // head. Such a quad combs all four corners in the direction of its centre,
  // with curves of its own: a lock with a natural parting around it.
  const float max_divergence = std::cos(radians(20.0f));
  std::vector<std::array<uint32_t, 4>> corners;
  std::vector<size_t> locks;  // quads that get curves of their own
  for (uint32_t q : scalp.hair_quads) {
    const auto& quad = scalp.sphere.quads[q];
    // Corner (u, v): (0,0) = quad[0], (1,0) = quad[1], (0,1) = quad[3], (1,1) = quad[2].
    std::array<uint32_t, 4> c{quad[0], quad[1], quad[3], quad[2]};
    float min_dot = 1;
    for (int a = 0; a < 4; ++a)
      for (int b = a + 1; b < 4; ++b) min_dot = std::min(min_dot, glm::dot(fall[c[a]], fall[c[b]]));
    if (min_dot < max_divergence) {
      locks.push_back(corners.size());
      for (auto& idx : c) {
        pool.emplace_back();
        idx = uint32_t(pool.size() - 1);
      }
    }
    corners.push_back(c);
  }
  tbb::parallel_for(size_t(0), locks.size(), [&](size_t k) {
    const auto& quad = scalp.sphere.quads[scalp.hair_quads[locks[k]]];
    Vec3 n(0), centre(0);
    for (uint32_t v : quad) n += scalp.normals[v], centre += 0.25f * scalp.positions[v];
    Vec3 dir = comb_direction(glm::normalize(n), pos_phi(centre));
    const uint32_t corner_vertex[4] = {quad[0], quad[1], quad[3], quad[2]};
    for (int i = 0; i < 4; ++i)
      pool[corners[locks[k]][i]] =
          edge_curve(head, e, params, scalp.positions[corner_vertex[i]], dir, length_at(centre));
  });

  // The blend of corner curves that each keep the clearance may still dip
  // toward the head between them (over the ears, in concave places): check
  // the interior of every volume and push its corner curves out where needed.
  // Each pass measures all active volumes in parallel, then applies the pushes
  // in volume order, so the result is independent of thread count; the next
  // pass checks only volumes with a curve that moved.
  std::vector<uint8_t> active(corners.size(), 1);
  std::vector<Vec3> push(corners.size());
  for (int pass = 0; pass < 8; ++pass) {
    tbb::parallel_for(size_t(0), corners.size(), [&](size_t q) {
      push[q] = Vec3(0);
      if (!active[q]) return;
      const auto& c = corners[q];
      float worst = 0;
      for (float u : {0.0f, 1 / 3.0f, 2 / 3.0f, 1.0f})
        for (float v : {0.0f, 1 / 3.0f, 2 / 3.0f, 1.0f}) {
          auto w = bilinear_weights(u, v);
          for (int k = 1; k <= 16; ++k) {
            float t = float(k) / 16;
            Vec3 x(0);
            for (int i = 0; i < 4; ++i) x += w[i] * pool[c[i]].eval(t);
            Vec3 n;
            float deficit =
                0.5f * required_clearance(params.clearance, t) - signed_distance(head, x, &n);
            if (deficit > worst) worst = deficit, push[q] = n * (1.2f * deficit + 1e-5f);
          }
        }
    });
    // A curve shared by several volumes takes the largest push any of them asks
    // for, not the sum, so neighbours do not make the hair flare.
    std::vector<Vec3> curve_push(pool.size(), Vec3(0));
    std::vector<uint8_t> moved(pool.size(), 0);
    bool any = false;
    for (size_t q = 0; q < corners.size(); ++q) {
      if (push[q] == Vec3(0)) continue;
      any = true;
      for (uint32_t idx : corners[q]) {
        if (glm::dot(push[q], push[q]) > glm::dot(curve_push[idx], curve_push[idx]))
          curve_push[idx] = push[q];
        moved[idx] = 1;
      }
    }
    for (size_t idx = 0; idx < pool.size(); ++idx)
      if (moved[idx])
        for (size_t i = 1; i < pool[idx].points.size(); ++i) pool[idx].points[i] += curve_push[idx];
    if (!any) break;
    for (size_t q = 0; q < corners.size(); ++q)
      active[q] =
          moved[corners[q][0]] | moved[corners[q][1]] | moved[corners[q][2]] | moved[corners[q][3]];
  }

  out.volumes.reserve(scalp.hair_quads.size());
  for (size_t k = 0; k < scalp.hair_quads.size(); ++k) {
    CurlyVolume vol;
    for (int i = 0; i < 4; ++i) vol.edge[i] = pool[corners[k][i]];
    out.volumes.push_back(std::move(vol));
    out.volume_quad.push_back(scalp.hair_quads[k]);
    out.volume_area.push_back(scalp.quad_area(scalp.hair_quads[k]));
  }
  return out;
}

}  // namespace tressel::style
