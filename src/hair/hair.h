// Hair strands sampled in curly volumes (METHOD §5): exact cubic Bézier chains
// with a radius tapering from root to tip.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <utility>
#include <vector>

#include "core/bezier.h"
#include "style/style.h"

namespace tressel::hair {

/// Strand sampling. Radii in world units (1 = 10 cm, so 0.0008 = 80 µm).
struct HairParams {
  int count = 40600;  ///< total hairs, shared among volumes by scalp area (the paper's count)
  float root_radius = 0.0009f;
  float tip_radius = 0.0003f;
};

/// All strands, flat. Hair h has control points [offset[h], offset[h+1]) (3n+1 of
/// them for n segments) and one radius per control point.
struct Strands {
  std::vector<Vec3> points;
  std::vector<float> radius;
  std::vector<uint32_t> offset{0};  ///< size hairs()+1
  std::vector<uint32_t> volume;     ///< per hair: the curly volume it grew in
  std::vector<Vec2> uv;             ///< per hair: its (u, v) in that volume
  std::vector<Vec3> color;          ///< per hair; negative: the material's colour
  std::vector<float> t_end;         ///< per hair: the volume parameter t where it ends (1 uncut)
  /// Empty unless some hair curls or frizzes (style::Curl, style::Frizz). Then, per
  /// hair, 1 if it does: its segments are uniform in t over [0, t_end] (otherwise
  /// segment s of n covers [s/n, (s+1)/n], the last one ending at t_end).
  std::vector<uint8_t> curled;
  /// Empty unless some hair curls or frizzes. Then per hair its (u, v) in the volume
  /// at each knot of its chain (segments() + 1 of them, from knot_first(h)).
  std::vector<Vec2> knot_uv;

  size_t size() const { return volume.size(); }
  size_t segments() const;
  BezierChain chain(size_t h) const;
  bool is_curled(size_t h) const { return h < curled.size() && curled[h]; }
  size_t knot_first(size_t h) const { return (offset[h] + 2 * h) / 3; }
  /// The volume parameter t at chain position c of hair h, c in segments ([0, n]).
  float volume_t(size_t h, float c) const;
  /// The hair's (u, v) in its volume at chain position c (in segments): uv[h] for a
  /// straight hair, the curled position (linear between knots) for a curled one.
  Vec2 uv_at(size_t h, float c) const;
};

/// Bézier pieces a curled hair gets per turn of its curl (each fit by Hermite
/// interpolation of the exact offset curve's positions and derivatives).
constexpr int kCurlPiecesPerTurn = 8;
/// The most segments one curled hair gets; beyond it the pieces per turn drop.
constexpr int kMaxCurlSegments = 1024;

/// The size of a volume's cross-section at its root (the mean of the scalp quad's
/// four sides): the unit of a curl's amplitude and a frizz's amount.
float curl_width(const CurlyVolume& vol);

/// The offset of a curled hair at arc length `length` from its root, in units of
/// curl_width, in the frame across the fibre (n1 along the volume's u direction made
/// perpendicular to the fibre, n2 = tangent x n1), and its derivative with respect
/// to that length. `total` is the un-curled hair's length;
/// `phase` the hair's phase (radians); `frizz` the hair's frizz control values (unit
/// disc; empty without frizz).
struct CurlOffset {
  Vec2 d{0}, dd{0};
};
CurlOffset curl_offset(const style::Curl& curl, const style::Frizz& frizz, float phase,
                       const std::vector<Vec2>& frizz_knots, float length, float total);

/// Number of hairs per volume: proportional to area, summing to `count` exactly
/// (largest remainder, ties broken by volume index).
std::vector<uint32_t> allocate_by_area(const std::vector<float>& area, int count);

/// Samples `params.count` hairs, shared among volumes by scalp area times their
/// group's density: (u, v) from an R2 low-discrepancy sequence with a
/// per-volume random shift keyed by (seed, volume), so the result is the same
/// on any thread count. `tip` (METHOD §4 perturbation) ends each hair up to
/// `tip` of its last segment early (seeded), so tips are uneven.
///
/// A volume whose styled.volume_curl / volume_frizz is active gets curled hairs
/// (an extension beyond METHOD): the hair's (u, v) is offset along its length by a
/// helix and a seeded smooth frizz, and its chain is refit as exact cubic Béziers,
/// C1 at every knot, at least kCurlPiecesPerTurn pieces a turn and at most
/// kMaxCurlSegments a hair. Inactive volumes take the straight path unchanged.
Strands make_strands(const style::Styled& styled, const HairParams& params, uint64_t seed,
                     float tip = 0);

/// The head seen from a point: its signed distance (negative inside) and the outward
/// unit normal at the closest point, or nothing if the head is farther than `radius`.
using HeadDistance =
    std::function<std::optional<std::pair<float, Vec3>>(const Vec3& p, float radius)>;

/// The curl moves strands off their volumes after the style's clearance passes, so a
/// curled hair near the head can dip into it. Pushes each curled hair's knots (with
/// their two handles, so the chain stays C1 and exact) out along the head normal until
/// the knot and the midpoints of its two pieces keep `clearance` (ramping in from 0
/// over the first 0.1 from the root, as the style's clearance does); two passes.
/// Straight hairs are not touched. Returns the number of knots moved.
size_t keep_curls_outside(Strands& s, const style::Styled& styled, const HeadDistance& head,
                          float clearance);

}  // namespace tressel::hair
