// The phases of style::build (METHOD §3-§4), each a free function over plain
// data so that it can be tested and timed on its own. Internal to the style
// module and its tests; style.h is the public interface.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "accel/accel.h"
#include "core/bezier.h"
#include "scalp/scalp.h"
#include "style/style.h"

namespace tressel::style {

/// Distance from the root within which hair rises to its clearance (1 cm).
constexpr float kRootRamp = 0.1f;

// --- names (names.cpp) -------------------------------------------------------

/// The operations' group names resolved to group indices, and each group's settings.
struct GroupPlan {
  std::map<std::string, size_t> index;       ///< group name -> index into scalp.groups
  std::vector<GroupStyle> style;             ///< per group: its own settings, or the base
  std::vector<int> sideburn_of;              ///< per group: index into params.sideburns, or -1
  std::vector<int> curl_of;                  ///< per group: index into params.tip_curls, or -1
  std::vector<std::vector<uint8_t>> in_cut;  ///< per cut, per group: 1 if the cut applies
};

/// Resolves every group name the operations use. An unknown name is a
/// programmer's error (TRESSEL_CHECK): scene::validate_style_names reports them
/// to the user first.
GroupPlan resolve_groups(const scalp::Scalp& scalp, const StyleParams& params);

// --- directions (directions.cpp): METHOD §3 Fig. 3 and the §4 operations on them

/// Per group: the four corner start directions, corners (0,0), (0,cols), (rows,0), (rows,cols).
using CornerDirections = std::vector<std::array<Vec3, 4>>;

/// The scalp vertex at corner k of a group's array (order as CornerDirections).
uint32_t corner_vertex(const scalp::GroupArray& a, int k);

/// The scalp normals at the corners, turned by each group's corner_rotation_deg.
CornerDirections corner_directions(const scalp::Scalp& scalp, const GroupPlan& plan);

/// Whorl: brings each whorl group's corner azimuths together about the vertical.
void apply_whorls(const std::vector<Whorl>& whorls, const GroupPlan& plan, CornerDirections& dirs);

/// Partings and lifts: rotates the corners on each pair's shared line outward.
/// Throws InputError for a pair that shares no whole edge of their arrays.
void apply_partings(const scalp::Scalp& scalp, const StyleParams& params, const GroupPlan& plan,
                    CornerDirections& dirs);

/// Seeded rotation of every corner direction by up to perturb.direction_deg.
void perturb_directions(const Perturb& perturb, uint64_t seed, CornerDirections& dirs);

// --- interpolation (interpolate.cpp) -----------------------------------------

/// Per group, (rows+1) x (cols+1) start directions: the normalized bilinear blend
/// of the corners (corners exact; the scalp normal where the blend vanishes).
std::vector<std::vector<Vec3>> interpolate(const scalp::Scalp& scalp,
                                           const CornerDirections& corners);

/// Per group, the azimuth (radians, atan2(x, z)) a vertical start direction is
/// combed toward: the mean of the corners', or the group's side of the head.
std::vector<float> fallback_azimuths(const scalp::Scalp& scalp, const CornerDirections& corners,
                                     const Ellipse& e);

// --- edge curves (combed.cpp, sideburns.cpp) ---------------------------------

/// Signed distance from x to the head (negative inside) and the head normal there.
float signed_distance(const accel::MeshQuery& head, const Vec3& x, Vec3* normal);

/// How far beyond a sample's clearance its distance is measured exactly
/// (probe_distance's cap is the clearance plus this): farther samples get a bound.
constexpr float kProbeReach = 0.05f;
/// The same for the edge curves' push loop, which re-measures only samples whose
/// bound is not clear: a short reach makes most of its queries find nothing early
/// (sub256: edge curves 8.2 s -> 5.2 s; the interior checks do better with the
/// longer reach, whose bounds let later passes skip more).
constexpr float kEdgeProbeReach = 0.003f;

/// The signed distance at x where the head is near, else a lower bound on it.
/// Exact (and `normal` set) when |sd| < cap. Otherwise, when `lower` (a known
/// lower bound on sd(x): a measured sample's distance less how far it is, since
/// distance is 1-Lipschitz) rules out the inside (sd <= -cap), it returns `cap`
/// with exact false; where it does not, the full query. A sample whose clearance
/// is below `cap` cannot have a deficit when the bound is returned, so callers
/// get the same pushes as from signed_distance for a fraction of the cost.
struct Probe {
  float sd;
  bool exact;
};
Probe probe_distance(const accel::MeshQuery& head, const Vec3& x, float cap, float lower,
                     Vec3* normal);

/// The clearance a hair point x must keep: 0 at its root, which sits on the
/// scalp, ramping to `clearance` once x is kRootRamp from the root.
float required_clearance(float clearance, const Vec3& x, const Vec3& root);

/// How far the point at parameter t of a chain of `segments` segments moves when
/// every control point but the root moves by one unit: 1 - (1 - u)^3 on the first
/// segment (u its local parameter), 1 beyond.
float moved_fraction(int segments, float t);

/// How fast a sample's clearance deficit can grow as the sample moves: 1 for
/// the distance, plus the root ramp's steepest slope (smoothstep' = 1.5).
float deficit_growth(float clearance);

/// Float slack on deficit bounds: a sample is skipped only below -kBoundSlack.
constexpr float kBoundSlack = 1e-5f;

/// Pushes the curve's non-root control points out along the head normal until
/// none of 32 samples is closer than the (ramped) clearance, at most 16 times.
void keep_edge_clearance(const accel::MeshQuery& head, float clearance, BezierChain& c);

/// The edge curve of a hair falling in direction `dir` from scalp vertex P
/// (METHOD §3): the model curve, conformed to the head in XZ, placed at P, and
/// pushed out wherever one of 32 samples comes closer than the clearance.
BezierChain edge_curve(const accel::MeshQuery& head, const Ellipse& e, float clearance,
                       const Vec3& P, const Vec3& dir, float length);

/// The hair of a sideburn: down along the skin from P (normal N), `length` long, at `clearance`.
BezierChain sideburn_curve(const accel::MeshQuery& head, const Vec3& P, const Vec3& N, float length,
                           float clearance);

/// Edge curves: one per array vertex of each group (shared by the group's
/// quads), then any a quad needed of its own.
struct CurvePool {
  std::vector<BezierChain> curves;
  std::vector<size_t> group;  ///< per curve: its group
  std::vector<size_t> first;  ///< per group: the curve at array vertex (0,0); G + 1 entries
  /// The curve at array vertex (r, c) of group g.
  size_t at(size_t g, const scalp::GroupArray& a, int r, int c) const {
    return first[g] + size_t(r) * (a.cols + 1) + c;
  }
};

/// Every group's edge curves at its array vertices (in parallel; each is independent).
CurvePool edge_curves(const scalp::Scalp& scalp, const accel::MeshQuery& head, const Ellipse& e,
                      const StyleParams& params, const GroupPlan& plan,
                      const std::vector<std::vector<Vec3>>& directions,
                      const std::vector<float>& azimuth, uint64_t seed);

// --- volumes (volumes.cpp) ---------------------------------------------------

/// Per volume: its four corner curves in the pool, edge[0..3] order.
using VolumeCorners = std::vector<std::array<size_t, 4>>;

/// One volume per hair quad of each group, filling out's per-volume fields;
/// quads whose corners comb more than 45 degrees apart get curves of their own
/// (appended to the pool, counted in out.own_curve_quads).
VolumeCorners assemble_volumes(const scalp::Scalp& scalp, const accel::MeshQuery& head,
                               const Ellipse& e, const StyleParams& params, const GroupPlan& plan,
                               const std::vector<std::vector<Vec3>>& directions,
                               const std::vector<float>& azimuth, CurvePool& pool, Styled& out);

// --- clearance (clearance.cpp) -----------------------------------------------

/// The interior clearance check of a set of volumes over shared corner curves.
struct ClearanceCheck {
  const accel::MeshQuery& head;
  const VolumeCorners& corners;
  std::vector<float> need;  ///< per volume: the clearance its interior keeps
};

/// Per volume: half the clearance (sideburns: half their own).
std::vector<float> interior_clearance(const StyleParams& params, const GroupPlan& plan,
                                      const Styled& out);

/// How a volume's push is sized from its worst sample's deficit d.
enum class PushSize {
  /// 1.2 d along the head normal there. The cut passes: they measure trimmed curves
  /// but move their sources, which the cuts then trim again elsewhere.
  deficit,
  /// Enough to move that sample by 1.2 d, although the curves' roots stay on the
  /// scalp (see moved_fraction): a push of 1.2 d shrinks a deficit near the root
  /// only geometrically, and leaves one after every pass.
  sample,
};

/// For each active volume, the push its corner curves in P need (zero if none),
/// from a 5x5 (u,v) grid and 16 samples in t; `margin`, if given, receives each
/// measured volume's smallest (distance - required clearance).
std::vector<Vec3> measure_pushes(const ClearanceCheck& check, const std::vector<BezierChain>& P,
                                 const std::vector<uint8_t>& active,
                                 std::vector<float>* margin = nullptr,
                                 PushSize size = PushSize::sample);

/// Moves every non-root control point of each pushed curve; a curve shared by
/// several volumes takes the largest push asked of it, in volume order. Returns
/// the volumes touching a moved curve, empty if nothing moved; `moved_by`, if
/// given, receives how far each curve moved.
std::vector<uint8_t> apply_pushes(const VolumeCorners& corners, const std::vector<Vec3>& push,
                                  std::vector<BezierChain>& pool,
                                  std::vector<float>* moved_by = nullptr);

/// Up to 8 passes of measure and apply over the volumes marked active.
void keep_interior_clearance(const ClearanceCheck& check, std::vector<BezierChain>& pool,
                             std::vector<uint8_t> active);

// --- cuts and tip curls (cut.cpp) --------------------------------------------

/// Appends a cubic to `c`, C1 with its last segment, `length` long, bending by `bend`.
void append_curl(BezierChain& c, float length, const Vec3& bend);

/// The cuts and tip curls of a style, applied to a whole pool of curves.
struct Trim {
  const StyleParams& params;
  const GroupPlan& plan;
  Ellipse ellipse;
  std::vector<size_t> curve_group;  ///< per curve of the pool: its group
  /// Per volume: 1 if its group is cut or curled.
  std::vector<uint8_t> changed_volumes(const Styled& out) const;
  /// The cut and curled copy of `pool`; reached[k] counts the curves cut k reaches.
  /// With `only`, the curves it marks 0 are copied as they are.
  std::vector<BezierChain> apply(const std::vector<BezierChain>& pool, std::vector<size_t>* reached,
                                 const std::vector<uint8_t>* only = nullptr) const;
};

/// Cuts and curls (METHOD §4) with the interior check redone on the result:
/// pushes the uncut curves in `pool` until the trimmed volumes keep their
/// clearance, and returns the trimmed curves. Throws InputError for a cut that
/// no edge curve reaches.
std::vector<BezierChain> cut_and_curl(const Trim& trim, const ClearanceCheck& check,
                                      const Styled& out, std::vector<BezierChain>& pool);

// --- shared helpers ----------------------------------------------------------

/// The horizontal unit vector at azimuth (radians, from +Z toward +X).
inline Vec3 horizontal(float azimuth) {
  return Vec3(std::sin(azimuth), 0.0f, std::cos(azimuth));
}

/// v rotated about `axis` by `deg` degrees (v itself for a zero angle or axis).
Vec3 rotate(const Vec3& v, const Vec3& axis, float deg);

}  // namespace tressel::style
