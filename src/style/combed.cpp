// The combed-down hairstyle (METHOD §3, paper Fig. 2): the head ellipse, the
// two-segment model curve, the XZ correction that conforms it to the head, and
// the push that keeps each edge curve its clearance.
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>

#include "core/error.h"
#include "core/rng.h"
#include "style/phases.h"

namespace tressel::style {

namespace {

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

ModelCurve model_curve_parts(const Ellipse& e, const Vec3& dir, float length, float c,
                             float min_theta, int arc_pieces) {
  // Work in the (r, y) half-plane of the direction's azimuth; x of Vec2 is r.
  Vec3 d = glm::normalize(dir);
  float horiz = std::sqrt(d.x * d.x + d.z * d.z);
  // Ellipse point whose outward normal (cos/a, sin/b) has the elevation of d;
  // never below the root's own height on the ellipse (a direction turned
  // sideways at the top of the head still starts its arc at the top).
  float theta0 = std::max(std::atan2(e.b * d.y, e.a * std::max(horiz, 1e-6f)), min_theta);
  const float A = e.a + c, B = e.b + c;  // the clearance-offset ellipse
  auto on = [&](float th, float sa, float sb) {
    return Vec2(sa * std::cos(th), e.yc + sb * std::sin(th));
  };
  std::array<Vec2, 7> p;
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
  float fall = 0;
  if (length <= s1) {
    // Short hair ends on the arc: keep [0, t], then split it in two (the halves
    // of a de Casteljau split join C1 under the chain's uniform parametrization).
    CubicBezier kept = first.sub(0, param_at_length(first, length));
    if (arc_pieces == 2) {
      auto [l, r] = kept.split(0.5f);
      chain.points = {l.p[0], l.p[1], l.p[2], l.p[3], r.p[1], r.p[2], r.p[3]};
    } else {  // uniform de Casteljau pieces join C1 the same way
      chain.points = {kept.p[0]};
      for (int i = 0; i < arc_pieces; ++i) {
        const CubicBezier piece = kept.sub(float(i) / arc_pieces, float(i + 1) / arc_pieces);
        chain.points.insert(chain.points.end(), {piece.p[1], piece.p[2], piece.p[3]});
      }
    }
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
    fall = l2;
  }
  // Revolve into 3D about the vertical axis at the direction's azimuth.
  float phi = horiz > 1e-6f ? std::atan2(d.x, d.z) : 0.0f;
  Vec3 hdir = horizontal(phi);
  for (Vec3& q : chain.points) q = Vec3(e.axis.x, q.y, e.axis.z) + hdir * q.x;
  return {chain, fall};
}

BezierChain model_curve(const Ellipse& e, const Vec3& dir, float length, float c, float min_theta) {
  return model_curve_parts(e, dir, length, c, min_theta, 2).chain;
}

float signed_distance(const accel::MeshQuery& head, const Vec3& x, Vec3* normal) {
  Vec3 cp = head.closest_point(x, nullptr, normal);
  float d = glm::length(x - cp);
  return glm::dot(x - cp, *normal) < 0 ? -d : d;
}

Probe probe_distance(const accel::MeshQuery& head, const Vec3& x, float cap, float lower,
                     Vec3* normal) {
  if (lower > -cap) {
    auto cp = head.closest_point_within(x, cap, nullptr, normal);
    if (!cp) return {cap, false};
    float d = glm::length(x - *cp);
    return {glm::dot(x - *cp, *normal) < 0 ? -d : d, true};
  }
  return {signed_distance(head, x, normal), true};
}

float required_clearance(float clearance, const Vec3& x, const Vec3& root) {
  return clearance * smoothstep01(glm::length(x - root) / kRootRamp);
}

float moved_fraction(int segments, float t) {
  const auto [s, u] = chain_locate(segments, t);
  if (s > 0) return 1.0f;
  const float r = 1 - u;
  return 1 - r * r * r;
}

float deficit_growth(float clearance) {
  return 1.0f + 1.5f * clearance / kRootRamp;
}

namespace {

/// keep_edge_clearance's loop. With `body`, fall samples under the head with a
/// deficit are noted in it; with `skip` they do not push (and are not measured
/// again), otherwise they push as any other, and the loop gives up (returning
/// false) after a round in which the fall was found to rest on the body.
bool push_out(const accel::MeshQuery& head, float clearance, BezierChain& c, BodyContact* body,
              float below, bool skip) {
  // Push every non-root control point out along the head normal at the sample
  // with the largest deficit, until no sample has one. Only a sample that can
  // have a deficit is measured (the result is the same as measuring all):
  // - a push of length s moves the sample at t by exactly moved_fraction(t) * s
  //   (the root stays), so its deficit from the previous round grows by at most
  //   deficit_growth times that;
  // - distance is 1-Lipschitz, so the last sample measured in this round, at
  //   signed distance d, bounds this one's from below by d - |x - x_last|.
  constexpr int kSamples = 32;
  std::array<float, kSamples + 1> bound;
  bound.fill(INFINITY);
  const float growth = deficit_growth(clearance);
  for (int iter = 0; iter < 16; ++iter) {
    float worst = 0, t_worst = 1;
    Vec3 push(0), last(0);
    float last_sd = -INFINITY;
    for (int k = 1; k <= kSamples; ++k) {
      float t = float(k) / kSamples;
      const Vec3 x = c.eval(t);
      const float req = required_clearance(clearance, x, c.points[0]);
      const float from_last = req - (last_sd - glm::length(x - last));
      if (std::min(bound[k], from_last) < -kBoundSlack) {
        bound[k] = std::min(bound[k], from_last);
        continue;
      }
      // The root lies on the scalp (distance 0, up to float error) and bounds the
      // distance from below as the last sample does.
      const float lower =
          std::max(last_sd - glm::length(x - last), -glm::length(x - c.points[0]) - 1e-4f);
      Vec3 n;
      const float sd = probe_distance(head, x, req + kEdgeProbeReach, lower, &n).sd;
      const float deficit = req - sd;
      bound[k] = deficit, last = x, last_sd = sd;
      if (body && deficit > 0 && t > 0.5f && x.y < below) {  // shoulders, back, chest
        body->touches = true;
        if (n.y > kBodyFacingUp)
          body->rests |=
              deficit > clearance + kDrapeDepth || glm::length(c.points.back() - x) > kDrapeLength;
        if (skip) {  // left to the drape, never measured again
          bound[k] = -INFINITY;
          continue;
        }
      }
      if (deficit > worst) worst = deficit, push = n, t_worst = t;
    }
    if (body && !skip && body->rests) return false;
    if (worst <= 0) break;
    // The root stays on the scalp, so a sample on the first segment moves by only
    // moved_fraction of the step: the step is sized so that the worst sample itself
    // moves by 1.2 times its deficit (with a step of the deficit alone, a deficit
    // near the root, where the ramp puts most of them, shrinks only geometrically).
    const Vec3 step = push * (1.2f * worst / moved_fraction(c.segments(), t_worst) + 1e-5f);
    for (size_t i = 1; i < c.points.size(); ++i) c.points[i] += step;
    // Sample k moves by moved_fraction of the step exactly (the root stays), and its
    // deficit by at most deficit_growth times that.
    const float moved = glm::length(step);
    for (int k = 1; k <= kSamples; ++k)
      bound[k] += growth * moved * moved_fraction(c.segments(), float(k) / kSamples);
  }
  return true;
}

}  // namespace

void keep_edge_clearance(const accel::MeshQuery& head, float clearance, BezierChain& c,
                         BodyContact* body, float below, bool for_drape) {
  // As the model pushes; a fall found resting on the body is pushed again from
  // the start with its samples under the head left out, for the drape.
  const BezierChain start = body ? c : BezierChain{};
  if (!(body && for_drape) && push_out(head, clearance, c, body, below, false)) return;
  c = start;
  *body = {};
  push_out(head, clearance, c, body, below, true);
  body->skipped = true;
  body->rests |= !for_drape;
}

PlacedCurve place_model_curve(const accel::MeshQuery& head, const Ellipse& e, float clearance,
                              const Vec3& P, const Vec3& dir, float length, int arc_pieces) {
  const float root_theta = std::asin(std::clamp((P.y - e.yc) / e.b, -1.0f, 1.0f));
  ModelCurve m = model_curve_parts(e, dir, length, clearance, root_theta, arc_pieces);
  BezierChain& c = m.chain;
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
  return {std::move(c), m.fall, h};
}

BezierChain edge_curve(const accel::MeshQuery& head, const Ellipse& e, float clearance,
                       const Vec3& P, const Vec3& dir, float length, BodyContact* body) {
  PlacedCurve m = place_model_curve(head, e, clearance, P, dir, length, 2);
  keep_edge_clearance(head, clearance, m.chain, m.fall > 0 ? body : nullptr, body_height(e));
  return m.chain;
}

CurvePool edge_curves(const scalp::Scalp& scalp, const accel::MeshQuery& head, const Ellipse& e,
                      const StyleParams& params, const GroupPlan& plan,
                      const std::vector<std::vector<Vec3>>& directions,
                      const std::vector<float>& azimuth, uint64_t seed) {
  const auto& groups = scalp.groups;
  const size_t G = groups.size();
  struct Job {
    size_t g;
    int r, c;
  };
  std::vector<Job> jobs;
  CurvePool pool;
  pool.first.assign(G + 1, 0);
  for (size_t g = 0; g < G; ++g) {
    pool.first[g] = jobs.size();
    for (int r = 0; r <= groups[g].rows; ++r)
      for (int c = 0; c <= groups[g].cols; ++c) jobs.push_back({g, r, c});
  }
  pool.first[G] = jobs.size();
  pool.curves.resize(jobs.size());
  pool.group.resize(jobs.size());
  pool.rest.assign(jobs.size(), Vec3(0));
  pool.draped.assign(jobs.size(), 0);
  for (size_t k = 0; k < jobs.size(); ++k) pool.group[k] = jobs[k].g;
  std::vector<DrapeJob> drapes(jobs.size());
  std::vector<BodyContact> body(jobs.size());
  tbb::parallel_for(size_t(0), jobs.size(), [&](size_t k) {
    const Job& j = jobs[k];
    const auto& a = groups[j.g];
    uint32_t v = a.vertex(j.r, j.c);
    const GroupStyle& gs = plan.style[j.g];
    float length = gs.length;
    if (gs.length_variation > 0) {
      Rng rng(seed, 0x6c656e677468ull /* "length" */, j.g, v);
      length *= 1.0f + gs.length_variation * (2 * rng.uniform() - 1);
    }
    if (plan.sideburn_of[j.g] >= 0) {
      const Sideburns& sb = params.sideburns[plan.sideburn_of[j.g]];
      pool.curves[k] =
          sideburn_curve(head, scalp.positions[v], scalp.normals[v], sb.length, sb.clearance);
    } else {
      // Where the direction is (nearly) vertical its azimuth says nothing: comb
      // it the way its group combs (the mean azimuth of the group's corners).
      Vec3 dir = directions[j.g][size_t(j.r) * (a.cols + 1) + j.c];
      if (dir.x * dir.x + dir.z * dir.z < 0.05f * 0.05f)
        dir = glm::normalize(Vec3(0, dir.y, 0) + 0.05f * horizontal(azimuth[j.g]));
      pool.curves[k] =
          edge_curve(head, e, params.clearance, scalp.positions[v], dir, length, &body[k]);
      drapes[k] = {k, scalp.positions[v], dir, length, 0, body[k].skipped || !body[k].touches};
    }
  });
  drape_where_resting(head, e, params.clearance, plan, body, drapes, pool);
  return pool;
}

}  // namespace tressel::style
