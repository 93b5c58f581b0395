// style::build: the hairstyle as a sequence of phases (METHOD §3-§4); each
// phase lives in its own file (see phases.h) and is timed here.
#include "style/style.h"

#include <algorithm>
#include <chrono>

#include "style/phases.h"

namespace tressel::style {

namespace {

/// Times consecutive phases into a list of PhaseTime.
class PhaseClock {
 public:
  explicit PhaseClock(std::vector<PhaseTime>& out) : out_(out) {}
  /// Records the time since the previous call (or construction) under `name`.
  void lap(const char* name) {
    auto now = std::chrono::steady_clock::now();
    out_.push_back({name, std::chrono::duration<double>(now - t0_).count()});
    t0_ = now;
  }

 private:
  std::vector<PhaseTime>& out_;
  std::chrono::steady_clock::time_point t0_ = std::chrono::steady_clock::now();
};

}  // namespace

Styled build(const scalp::Scalp& scalp, const accel::MeshQuery& head, const StyleParams& params,
             uint64_t seed) {
  Styled out;
  PhaseClock clock(out.phases);
  // The head's cross-section, and the group names the operations use.
  out.ellipse = fit_ellipse(head, scalp.center);
  const Ellipse& e = out.ellipse;
  clock.lap("ellipse");
  const GroupPlan plan = resolve_groups(scalp, params);
  clock.lap("names");

  // Corner start directions (METHOD §3, Fig. 3), turned by the operations (§4).
  CornerDirections corners = corner_directions(scalp, plan);
  apply_whorls(params.whorls, plan, corners);
  apply_partings(scalp, params, plan, corners);
  perturb_directions(params.perturb, seed, corners);
  out.corner_directions = corners;
  clock.lap("directions");

  // Interpolation inside each group (METHOD §3).
  out.directions = interpolate(scalp, corners);
  const std::vector<float> azimuth = fallback_azimuths(scalp, corners, e);
  clock.lap("interpolation");

  // Edge curves, one per array vertex (combed down, conformed to the head, pushed out).
  CurvePool pool = edge_curves(scalp, head, e, params, plan, out.directions, azimuth, seed);
  clock.lap("edge curves");

  // Curly volumes, one per hair quad.
  const VolumeCorners corners_of =
      assemble_volumes(scalp, head, e, params, plan, out.directions, azimuth, pool, out);
  clock.lap("volumes");

  // The interior of every volume keeps half the clearance: draped volumes by
  // the drape's pass (local pushes under the head, with their tip curls), the
  // others by whole-curve pushes.
  const ClearanceCheck check{head, corners_of, interior_clearance(params, plan, out)};
  const Trim trim{params, plan, e, pool.group, pool.rest};
  const std::vector<uint8_t> draped = draped_volumes(corners_of, pool);
  if (std::find(draped.begin(), draped.end(), 1) != draped.end())
    keep_draped_clearance(check, trim, draped, pool.curves);
  std::vector<uint8_t> plain(corners_of.size());
  for (size_t q = 0; q < plain.size(); ++q) plain[q] = !draped[q];
  keep_interior_clearance(check, pool.curves, plain);
  clock.lap("clearance");

  // Cuts and tip curls, with the trimmed volumes checked again.
  std::vector<uint8_t> changed = trim.changed_volumes(out);
  std::vector<BezierChain> trimmed;
  if (std::find(changed.begin(), changed.end(), 1) != changed.end())
    trimmed = cut_and_curl(trim, check, out, pool.curves);
  const std::vector<BezierChain>& result = trimmed.empty() ? pool.curves : trimmed;
  out.volumes.reserve(corners_of.size());
  out.uncut_volumes.reserve(corners_of.size());
  for (const auto& c : corners_of) {
    CurlyVolume vol, before;
    for (int i = 0; i < 4; ++i) vol.edge[i] = result[c[i]], before.edge[i] = pool.curves[c[i]];
    out.volumes.push_back(std::move(vol));
    out.uncut_volumes.push_back(std::move(before));
  }
  clock.lap("cuts and curls");
  return out;
}

}  // namespace tressel::style
