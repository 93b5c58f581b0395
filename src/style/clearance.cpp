// Keeping the hair between edge curves outside the head: the blend of corner
// curves that each keep the clearance may still dip toward the head between
// them (over the ears, in concave places). Each pass measures every active
// volume's interior in parallel, then applies the pushes in a fixed order, so
// the result is independent of thread count; later passes check only volumes
// with a curve that moved. Sideburns keep their own, smaller clearance.
#include <tbb/parallel_for.h>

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

std::vector<Vec3> measure_pushes(const ClearanceCheck& check, const std::vector<BezierChain>& P,
                                 const std::vector<uint8_t>& active) {
  const VolumeCorners& corners = check.corners;
  std::vector<Vec3> push(corners.size(), Vec3(0));
  tbb::parallel_for(size_t(0), corners.size(), [&](size_t q) {
    if (!active[q]) return;
    const auto& c = corners[q];
    float worst = 0;
    for (float u : {0.0f, 0.25f, 0.5f, 0.75f, 1.0f})
      for (float v : {0.0f, 0.25f, 0.5f, 0.75f, 1.0f}) {
        auto w = bilinear_weights(u, v);
        for (int k = 1; k <= 16; ++k) {
          float t = float(k) / 16;
          Vec3 x(0), root(0);
          for (int i = 0; i < 4; ++i) x += w[i] * P[c[i]].eval(t), root += w[i] * P[c[i]].points[0];
          Vec3 n;
          float deficit =
              required_clearance(check.need[q], x, root) - signed_distance(check.head, x, &n);
          if (deficit > worst) worst = deficit, push[q] = n * (1.2f * deficit + 1e-5f);
        }
      }
  });
  return push;
}

std::vector<uint8_t> apply_pushes(const VolumeCorners& corners, const std::vector<Vec3>& push,
                                  std::vector<BezierChain>& pool) {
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
  for (int pass = 0; pass < 8 && !active.empty(); ++pass)
    active = apply_pushes(check.corners, measure_pushes(check, pool, active), pool);
}

}  // namespace tressel::style
