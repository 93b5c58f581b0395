// Keeping the hair between edge curves outside the head: the blend of corner
// curves that each keep the clearance may still dip toward the head between
// them (over the ears, in concave places). Each pass measures every active
// volume's interior in parallel, then applies the pushes in a fixed order, so
// the result is independent of thread count; later passes check only volumes
// with a curve that moved. Sideburns keep their own, smaller clearance.
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>

#include "core/volume.h"
#include "style/phases.h"

namespace tressel::style {

std::vector<float> interior_clearance(const StyleParams& params, const GroupPlan& plan,
                                      const Styled& out) {
  std::vector<float> need(out.volume_group.size());
  for (size_t q = 0; q < need.size(); ++q) {
    int sb = plan.sideburn_of[out.volume_group[q]];
    need[q] = sb >= 0 ? 0.5f * params.sideburns[sb].clearance : 0.5f * params.clearance;
  }
  return need;
}

namespace {

constexpr int kGrid = 5, kSteps = 16;  // (u,v) grid and t samples of the interior check

/// One volume's clearance check at one t: the 5x5 (u,v) samples' deficits in
/// grid order. The centre and the four corners are measured first; a sample
/// whose deficit their distances already bound below zero (distance is
/// 1-Lipschitz, and the required clearance never exceeds `need`) cannot be the
/// largest and is not measured. Unmeasured samples get their (negative) bound.
struct Slice {
  std::array<Vec3, kGrid * kGrid> x, normal;
  std::array<float, kGrid * kGrid> deficit;
};

void measure_slice(const accel::MeshQuery& head, float need, const std::array<Vec3, 4>& corner,
                   const std::array<Vec3, 4>& root, Slice& s) {
  std::array<Vec3, kGrid * kGrid> roots;
  for (int a = 0; a < kGrid; ++a)
    for (int b = 0; b < kGrid; ++b) {
      auto w = bilinear_weights(a / float(kGrid - 1), b / float(kGrid - 1));
      Vec3 x(0), r(0);
      for (int i = 0; i < 4; ++i) x += w[i] * corner[i], r += w[i] * root[i];
      s.x[a * kGrid + b] = x;
      roots[a * kGrid + b] = r;
    }
  auto exact = [&](int i) {  // returns the signed distance
    float sd = signed_distance(head, s.x[i], &s.normal[i]);
    s.deficit[i] = required_clearance(need, s.x[i], roots[i]) - sd;
    return sd;
  };
  const int anchors[5] = {(kGrid / 2) * kGrid + kGrid / 2, 0, kGrid - 1, (kGrid - 1) * kGrid,
                          kGrid * kGrid - 1};
  float anchor_sd[5];
  for (int k = 0; k < 5; ++k) anchor_sd[k] = exact(anchors[k]);
  for (int i = 0; i < kGrid * kGrid; ++i) {
    if (i == anchors[0] || i == anchors[1] || i == anchors[2] || i == anchors[3] ||
        i == anchors[4])
      continue;
    float lower = -INFINITY;  // a lower bound on the signed distance at sample i
    for (int k = 0; k < 5; ++k)
      lower = std::max(lower, anchor_sd[k] - glm::length(s.x[i] - s.x[anchors[k]]));
    if (need - lower < -kBoundSlack)
      s.deficit[i] = need - lower;
    else
      exact(i);
  }
}

}  // namespace

std::vector<Vec3> measure_pushes(const ClearanceCheck& check, const std::vector<BezierChain>& P,
                                 const std::vector<uint8_t>& active, std::vector<float>* margin) {
  const VolumeCorners& corners = check.corners;
  std::vector<Vec3> push(corners.size(), Vec3(0));
  tbb::parallel_for(size_t(0), corners.size(), [&](size_t q) {
    if (!active[q]) return;
    const auto& c = corners[q];
    std::array<Vec3, 4> root;
    for (int i = 0; i < 4; ++i) root[i] = P[c[i]].points[0];
    std::array<Slice, kSteps> slices;
    for (int k = 1; k <= kSteps; ++k) {
      float t = float(k) / kSteps;
      std::array<Vec3, 4> at;
      for (int i = 0; i < 4; ++i) at[i] = P[c[i]].eval(t);
      measure_slice(check.head, check.need[q], at, root, slices[k - 1]);
    }
    // The largest deficit, first in (u, v, t) order.
    float worst = 0, largest = -INFINITY;
    for (int i = 0; i < kGrid * kGrid; ++i)
      for (int k = 0; k < kSteps; ++k) {
        float deficit = slices[k].deficit[i];
        if (deficit > worst)
          worst = deficit, push[q] = slices[k].normal[i] * (1.2f * deficit + 1e-5f);
        largest = std::max(largest, deficit);
      }
    if (margin) (*margin)[q] = -largest;
  });
  return push;
}

std::vector<uint8_t> apply_pushes(const VolumeCorners& corners, const std::vector<Vec3>& push,
                                  std::vector<BezierChain>& pool, std::vector<float>* moved_by) {
  std::vector<Vec3> curve_push(pool.size(), Vec3(0));
  std::vector<uint8_t> moved(pool.size(), 0);
  bool any = false;
  for (size_t q = 0; q < corners.size(); ++q) {
    if (push[q] == Vec3(0)) continue;
    any = true;
    for (size_t idx : corners[q]) {
      if (glm::dot(push[q], push[q]) > glm::dot(curve_push[idx], curve_push[idx]))
        curve_push[idx] = push[q];
      moved[idx] = 1;
    }
  }
  for (size_t idx = 0; idx < pool.size(); ++idx)
    if (moved[idx])
      for (size_t i = 1; i < pool[idx].points.size(); ++i) pool[idx].points[i] += curve_push[idx];
  if (moved_by) {
    moved_by->assign(pool.size(), 0.0f);
    for (size_t idx = 0; idx < pool.size(); ++idx) (*moved_by)[idx] = glm::length(curve_push[idx]);
  }
  std::vector<uint8_t> again;
  if (!any) return again;
  again.resize(corners.size());
  for (size_t q = 0; q < corners.size(); ++q)
    again[q] = moved[corners[q][0]] | moved[corners[q][1]] | moved[corners[q][2]] |
               moved[corners[q][3]];
  return again;
}

void keep_interior_clearance(const ClearanceCheck& check, std::vector<BezierChain>& pool,
                             std::vector<uint8_t> active) {
  // margin[q]: a lower bound on (distance - required clearance) over volume q's
  // samples, exact where it was last measured. Its samples move by at most the
  // longest push of its corner curves, so a volume whose bound stays positive
  // would measure no push: it is not measured again (same result, fewer queries).
  std::vector<float> margin(check.corners.size(), -INFINITY), moved_by;
  for (int pass = 0; pass < 8 && !active.empty(); ++pass) {
    std::vector<Vec3> push = measure_pushes(check, pool, active, &margin);
    active = apply_pushes(check.corners, push, pool, &moved_by);
    for (size_t q = 0; q < active.size(); ++q) {
      if (!active[q]) continue;
      float moved = 0;
      for (size_t idx : check.corners[q]) moved = std::max(moved, moved_by[idx]);
      margin[q] -= deficit_growth(check.need[q]) * moved;
      if (margin[q] > kBoundSlack) active[q] = 0;
    }
  }
}

}  // namespace tressel::style
