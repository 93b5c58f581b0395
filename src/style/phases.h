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

/// Below this height a fall meets the body, not the head: lower below the
/// ellipse's centre than the head reaches above it (under the chin).
inline float body_height(const Ellipse& e) {
  return e.yc - e.b;
}

/// A fall meets the body where, below body_height, it needs a push along a
/// normal whose y exceeds this: a surface facing up (a shoulder, the upper back
/// or chest), on which a draped fall slides; steeper ones only push it out.
constexpr float kBodyFacingUp = 0.3f;

/// A fall rests on the body, and is draped, where more than kDrapeLength
/// (4 cm) of it, up to its tip, needs a push off a surface facing up, or one
/// such sample lacks more than clearance + kDrapeDepth (12 mm beyond it); a
/// fall whose end only touches the body keeps the model's whole-curve push.
/// The short style's nape hair on the scan touches the upper back over at most
/// 2.5 cm, 1.1 cm deep (so the default scene is as before); the long style's
/// falls meet it over 3 to 120 cm.
constexpr float kDrapeDepth = 0.12f;
constexpr float kDrapeLength = 0.4f;

/// What keep_edge_clearance found under the head (see kBodyFacingUp).
struct BodyContact {
  bool touches = false;  ///< a fall sample below body_height needed a push
  bool rests = false;    ///< the fall rests on the body (see kDrapeLength)
  bool skipped = false;  ///< ... and the curve was pushed without those samples
};

/// Pushes the curve's non-root control points out along the head normal until
/// none of 32 samples is closer than the (ramped) clearance, at most 16 times.
/// With `body` (for a curve with a fall), notes whether fall samples (t > 1/2)
/// below `below` needed a push and whether the fall rests on the body; a fall
/// that rests is pushed again from the start with those samples left out (for
/// drape_fall; `body->skipped`), or with `for_drape` at once. A curve whose
/// fall does not rest comes out as without `body`.
void keep_edge_clearance(const accel::MeshQuery& head, float clearance, BezierChain& c,
                         BodyContact* body = nullptr, float below = 0, bool for_drape = false);

/// The model curve (see model_curve) and the length of its fall (0 if the hair
/// ends on the arc, which is then cut into `arc_pieces` de Casteljau pieces).
struct ModelCurve {
  BezierChain chain;
  float fall = 0;
};
ModelCurve model_curve_parts(const Ellipse& e, const Vec3& dir, float length, float clearance,
                             float min_theta, int arc_pieces);

/// The model curve conformed to the head in XZ and placed at P, not yet pushed.
struct PlacedCurve {
  BezierChain chain;
  float fall = 0;
  Vec3 lateral{0};  ///< the horizontal unit vector of the direction's azimuth
};
PlacedCurve place_model_curve(const accel::MeshQuery& head, const Ellipse& e, float clearance,
                              const Vec3& P, const Vec3& dir, float length, int arc_pieces);

/// The edge curve of a hair falling in direction `dir` from scalp vertex P
/// (METHOD §3): the model curve, conformed to the head in XZ, placed at P, and
/// pushed out wherever one of 32 samples comes closer than the clearance. With
/// `body`, notes the body under the head (see keep_edge_clearance); where
/// `body->skipped` the curve is for draping (drape_fall).
BezierChain edge_curve(const accel::MeshQuery& head, const Ellipse& e, float clearance,
                       const Vec3& P, const Vec3& dir, float length, BodyContact* body = nullptr);

/// The hair of a sideburn: down along the skin from P (normal N), `length` long, at `clearance`.
BezierChain sideburn_curve(const accel::MeshQuery& head, const Vec3& P, const Vec3& N, float length,
                           float clearance);

/// Edge curves: one per array vertex of each group (shared by the group's
/// quads), then any a quad needed of its own.
struct CurvePool {
  std::vector<BezierChain> curves;
  std::vector<size_t> group;  ///< per curve: its group
  std::vector<size_t> first;  ///< per group: the curve at array vertex (0,0); G + 1 entries
  /// Per curve: the body's normal where a draped curve's tip rests on it, else 0.
  std::vector<Vec3> rest;
  std::vector<uint8_t> draped;  ///< per curve: 1 if draped over the body
  /// The curve at array vertex (r, c) of group g.
  size_t at(size_t g, const scalp::GroupArray& a, int r, int c) const {
    return first[g] + size_t(r) * (a.cols + 1) + c;
  }
};

/// Every group's edge curves at its array vertices (in parallel; each is
/// independent), the curves of a group with one meeting the body all draped.
CurvePool edge_curves(const scalp::Scalp& scalp, const accel::MeshQuery& head, const Ellipse& e,
                      const StyleParams& params, const GroupPlan& plan,
                      const std::vector<std::vector<Vec3>>& directions,
                      const std::vector<float>& azimuth, uint64_t seed);

// --- draping over the body (drape.cpp): the edge-line model extended ----------

/// The number of fall pieces a draped curve from P needs (from 2 to 8, about 3 cm each).
int fall_pieces(const Ellipse& e, float clearance, const Vec3& P, const Vec3& dir, float length);

/// A draped edge curve: the arc over the head (segment 0, pushed out as
/// edge_curve does) and `pieces` cubics that follow the fall over the body at
/// the clearance, C1 throughout; a curve ending on the arc gets 1 + pieces arc
/// pieces instead. `rest` is the body normal where the tip lies on the body, or 0.
struct DrapedCurve {
  BezierChain curve;
  Vec3 rest{0};
};
DrapedCurve draped_curve(const accel::MeshQuery& head, const Ellipse& e, float clearance,
                         const Vec3& P, const Vec3& dir, float length, int pieces);

/// One curve to drape: where it goes in the pool, and how.
struct DrapeJob {
  size_t curve;
  Vec3 root, dir;
  float length;
  int pieces;   ///< the same for every curve of a group (its volumes blend them)
  bool pushed;  ///< the pool holds it as drape_fall takes it (skipped, or no body touched)
};

/// Replaces each job's curve (and rest normal) in the pool by its draped curve, in parallel.
void drape(const accel::MeshQuery& head, const Ellipse& e, float clearance,
           const std::vector<DrapeJob>& jobs, CurvePool& pool);

/// After edge curves made with a BodyContact each (`body`, `jobs` per curve of
/// the pool): drapes every group with a curve resting on the body, and then
/// every group reaching under the head; the other curves stay as the model made
/// them.
void drape_where_resting(const accel::MeshQuery& head, const Ellipse& e, float clearance,
                         const GroupPlan& plan, const std::vector<BodyContact>& body,
                         std::vector<DrapeJob>& jobs, CurvePool& pool);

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
  /// Per curve (or empty): the body normal under a draped tip (CurvePool::rest);
  /// an uncut curve's tip curl does not bend into the body there.
  std::vector<Vec3> rest = {};
  /// Per volume: 1 if its group is cut or curled.
  std::vector<uint8_t> changed_volumes(const Styled& out) const;
  /// The cut and curled copy of `pool`; reached[k] counts the curves cut k reaches.
  /// With `only`, the curves it marks 0 are copied as they are.
  std::vector<BezierChain> apply(const std::vector<BezierChain>& pool, std::vector<size_t>* reached,
                                 const std::vector<uint8_t>* only = nullptr) const;
};

// --- draped volumes' clearance (drape.cpp) -------------------------------------

/// Per volume: 1 if its corner curves are draped.
std::vector<uint8_t> draped_volumes(const VolumeCorners& corners, const CurvePool& pool);

/// The interior check of draped volumes: each segment of a volume's chains is
/// sampled on the 5x5 (u,v) grid (at least 4 samples a segment, at most 6 mm
/// apart on the group's longest), and where a sample comes closer than 1.1
/// times its clearance: under the head, both knots of that segment (with their
/// handles) move out on all four corners, along the body normal; beside and
/// over the head, the whole curves move, as in the model's pass (horizontally
/// outward beside the head under its widest point, past an ear). Curled (uncut)
/// groups are checked with their tip curls, which hang from the tip. Up to 8
/// passes; later ones check only volumes with a moved curve. The whole-curve
/// pass alone would lift a hair lying on a shoulder, arc and all, off the scalp.
void keep_draped_clearance(const ClearanceCheck& check, const Trim& trim,
                           const std::vector<uint8_t>& draped, std::vector<BezierChain>& pool);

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
