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
/// grid order. The corners' distances come measured (each corner curve once,
/// for all its volumes); the centre is measured next; a sample whose deficit
/// their distances already bound below zero (distance is 1-Lipschitz, and the
/// required clearance never exceeds `need`) cannot be the largest and is not
/// measured. Unmeasured samples get their (negative) bound.
struct Slice {
  std::array<Vec3, kGrid * kGrid> x, normal;
  std::array<float, kGrid * kGrid> deficit;
};

/// A corner curve's signed distance and head normal at t = k / kSteps, k = 1..kSteps.
struct CurveSamples {
  std::array<float, kSteps> sd;
  std::array<Vec3, kSteps> normal;
};

void measure_slice(const accel::MeshQuery& head, float need, const std::array<Vec3, 4>& corner,
                   const std::array<Vec3, 4>& root, const std::array<const CurveSamples*, 4>& cs,
                   int k, Slice& s) {
  std::array<Vec3, kGrid * kGrid> roots;
  for (int a = 0; a < kGrid; ++a)
    for (int b = 0; b < kGrid; ++b) {
      auto w = bilinear_weights(a / float(kGrid - 1), b / float(kGrid - 1));
      Vec3 x(0), r(0);
      for (int i = 0; i < 4; ++i) x += w[i] * corner[i], r += w[i] * root[i];
      s.x[a * kGrid + b] = x;
      roots[a * kGrid + b] = r;
    }
  // Anchors: the grid's corners (u,v) = (0,0), (1,0), (0,1), (1,1), where the
  // sample is exactly the corner curve's, then the centre.
  constexpr int kCentre = (kGrid / 2) * kGrid + kGrid / 2;
  const int anchor[5] = {0, (kGrid - 1) * kGrid, kGrid - 1, kGrid * kGrid - 1, kCentre};
  float anchor_sd[5];  // signed distance, or a lower bound on it (the centre, if not measured)
  for (int c = 0; c < 4; ++c) {
    const int i = anchor[c];
    anchor_sd[c] = cs[c]->sd[k];
    s.normal[i] = cs[c]->normal[k];
    s.deficit[i] = required_clearance(need, s.x[i], roots[i]) - anchor_sd[c];
  }
  auto lower_bound = [&](int i, int anchors) {
    float lower = -INFINITY;
    for (int c = 0; c < anchors; ++c)
      lower = std::max(lower, anchor_sd[c] - glm::length(s.x[i] - s.x[anchor[c]]));
    return lower;
  };
  auto settle = [&](int i, float lower) {  // the bound if it suffices, else the measurement
    if (need - lower < -kBoundSlack) {
      s.deficit[i] = need - lower;
      return lower;
    }
    float sd = probe_distance(head, s.x[i], need + kProbeReach, lower, &s.normal[i]).sd;
    s.deficit[i] = required_clearance(need, s.x[i], roots[i]) - sd;
    return sd;
  };
  anchor_sd[4] = settle(kCentre, lower_bound(kCentre, 4));
  for (int i = 0; i < kGrid * kGrid; ++i)
    if (i != anchor[0] && i != anchor[1] && i != anchor[2] && i != anchor[3] && i != kCentre)
      settle(i, lower_bound(i, 5));
}

}  // namespace

std::vector<Vec3> measure_pushes(const ClearanceCheck& check, const std::vector<BezierChain>& P,
                                 const std::vector<uint8_t>& active, std::vector<float>* margin,
                                 PushSize size) {
  const VolumeCorners& corners = check.corners;
  // The corner curves' own samples, once per curve for all the volumes sharing it.
  std::vector<uint32_t> slot(P.size(), UINT32_MAX);
  std::vector<size_t> curves;
  for (size_t q = 0; q < corners.size(); ++q)
    if (active[q])
      for (size_t idx : corners[q])
        if (slot[idx] == UINT32_MAX) slot[idx] = uint32_t(curves.size()), curves.push_back(idx);
  // Each curve's samples are exact within the largest clearance of its volumes plus
  // kProbeReach, and lower bounds beyond, which no deficit can come from.
  std::vector<float> cap(curves.size(), 0.0f);
  for (size_t q = 0; q < corners.size(); ++q)
    if (active[q])
      for (size_t idx : corners[q])
        cap[slot[idx]] = std::max(cap[slot[idx]], check.need[q] + kProbeReach);
  std::vector<CurveSamples> samples(curves.size());
  tbb::parallel_for(size_t(0), curves.size(), [&](size_t j) {
    const BezierChain& c = P[curves[j]];
    Vec3 last = c.points[0];
    float last_sd = -1e-4f;  // the root lies on the scalp, up to float error
    for (int k = 1; k <= kSteps; ++k) {
      const Vec3 x = c.eval(float(k) / kSteps);
      last_sd = samples[j].sd[k - 1] =
          probe_distance(check.head, x, cap[j], last_sd - glm::length(x - last),
                         &samples[j].normal[k - 1])
              .sd;
      last = x;
    }
  });
  std::vector<Vec3> push(corners.size(), Vec3(0));
  tbb::parallel_for(size_t(0), corners.size(), [&](size_t q) {
    if (!active[q]) return;
    const auto& c = corners[q];
    std::array<Vec3, 4> root;
    std::array<const CurveSamples*, 4> cs;
    for (int i = 0; i < 4; ++i) root[i] = P[c[i]].points[0], cs[i] = &samples[slot[c[i]]];
    std::array<Slice, kSteps> slices;
    for (int k = 1; k <= kSteps; ++k) {
      float t = float(k) / kSteps;
      std::array<Vec3, 4> at;
      for (int i = 0; i < 4; ++i) at[i] = P[c[i]].eval(t);
      measure_slice(check.head, check.need[q], at, root, cs, k - 1, slices[k - 1]);
    }
    // The largest deficit, first in (u, v, t) order.
    float worst = 0, largest = -INFINITY;
    int worst_i = 0, worst_k = 0;
    for (int i = 0; i < kGrid * kGrid; ++i)
      for (int k = 0; k < kSteps; ++k) {
        float deficit = slices[k].deficit[i];
        if (deficit > worst) worst = deficit, worst_i = i, worst_k = k;
        largest = std::max(largest, deficit);
      }
    if (worst > 0) {
      // Each corner curve moves by the push, all but its root, so the worst sample
      // moves by the blend of the corners' moved fractions there.
      float fraction = 1;
      if (size == PushSize::sample) {
        const auto w = bilinear_weights((worst_i / kGrid) / float(kGrid - 1),
                                        (worst_i % kGrid) / float(kGrid - 1));
        const float t = float(worst_k + 1) / kSteps;
        fraction = 0;
        for (int i = 0; i < 4; ++i) fraction += w[i] * moved_fraction(P[c[i]].segments(), t);
      }
      push[q] = slices[worst_k].normal[worst_i] * (1.2f * worst / fraction + 1e-5f);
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
    again[q] =
        moved[corners[q][0]] | moved[corners[q][1]] | moved[corners[q][2]] | moved[corners[q][3]];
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
