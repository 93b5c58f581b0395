// Hairstyling (METHOD §3-§4): the combed-down edge-line model, group
// interpolation of start directions, and the barber's operations - whorl,
// partings, lift, cut, sideburns, tip curl, perturbation - producing one curly
// volume per hair quad.
#pragma once

#include <array>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "accel/accel.h"
#include "core/volume.h"
#include "scalp/scalp.h"

namespace tressel::style {

/// The head's vertical cross-section as an ellipse revolved about the vertical
/// axis through `axis` (x, z used): centre height yc, horizontal semi-axis a,
/// vertical semi-axis b (METHOD §3, paper Fig. 2). World units.
struct Ellipse {
  Vec3 axis{0};
  float yc = 0, a = 1, b = 1;
};

/// Fits the ellipse to the head as seen from the projection centre: yc at the
/// centre, a the mean horizontal reach at that height, b the reach straight up.
Ellipse fit_ellipse(const accel::MeshQuery& head, const Vec3& center);

/// The combed-down model curve for start direction `dir` (METHOD §3): two cubic
/// segments, C1 at the join, in the frame of the ellipse (root on the ellipse),
/// in the vertical plane of the direction's azimuth. The arc starts at the
/// ellipse point whose normal has the direction's elevation, or at elevation
/// `min_theta` (radians; the root's own height) if that is higher.
BezierChain model_curve(const Ellipse& e, const Vec3& dir, float length, float clearance,
                        float min_theta = -kPi / 2);

/// Curl of each strand inside its curly volume (an extension beyond METHOD, applied
/// by hair::make_strands): the hair moves on a circle of radius amplitude(s) times
/// the volume's root cross-section about its un-curled path, in the plane across
/// the fibre, at angle 2 pi frequency L(s) + phase, where L(s) is the arc length from
/// the root along the un-curled strand and s = L / its length.
struct Curl {
  float amplitude = 0.0f;  ///< helix radius: a fraction of the volume's root cross-section
  float frequency = 0.0f;  ///< turns per unit length (1 = 10 cm) along the un-curled strand
  /// root-to-tip ramp: the radius grows from 0 at the root to `amplitude` at s = ramp
  /// (smoothstep); 0 is full from the root
  float ramp = 0.2f;
  /// 0: every hair of a volume has the volume's phase (one ringlet per volume);
  /// 1: each hair's phase is uniform in [0, 2 pi) (seeded per hair)
  float phase_spread = 0.15f;
  bool active() const { return amplitude > 0 && frequency > 0; }
};

/// Frizz: a seeded per-hair random offset across the fibre (the curl's frame), a
/// uniform cubic B-spline (C2) over random knots every 1/frequency of length,
/// growing linearly from 0 at the root to at most `amount` at the tip.
struct Frizz {
  float amount = 0.0f;     ///< largest offset at the tip, a fraction of the root cross-section
  float frequency = 2.0f;  ///< random knots per unit length (1 = 10 cm)
  bool active() const { return amount > 0; }
};

/// Per-group settings. Lengths are arc lengths in world units (1 = 10 cm).
struct GroupStyle {
  float length = 1.15f;            ///< hair length
  float length_variation = 0.06f;  ///< each edge curve's length varies by up to this fraction
  float density = 1.0f;            ///< hairs per scalp area, relative to the other groups
  Vec3 color{-1.0f};               ///< hair colour; negative: the material's
  /// Extra rotation of the four corner start directions, corners (0,0), (0,cols),
  /// (rows,0), (rows,cols): x = about the vertical (degrees, counter-clockwise
  /// seen from above), y = tilt toward "down" on the head (degrees).
  std::array<Vec2, 4> corner_rotation_deg{};
  Curl curl;    ///< the strands' curl inside their volumes (none by default)
  Frizz frizz;  ///< the strands' seeded frizz (none by default)
};

/// Whorl (crown): rotate the groups' corner directions about the vertical
/// toward their group's mean azimuth; amount 1 makes them parallel.
struct Whorl {
  std::vector<std::string> groups;
  float amount = 1.0f;
};

/// Parting (and lift): the corner directions of two adjacent groups on their
/// shared line are rotated outward, away from the line: the front end (nearer
/// the face) by front_deg, the rear end by rear_deg. A parting rotates about
/// the line (top parting: 90 / 0; side parting: an angle / 90). A lift turns
/// the directions up and outward (toward the vertical plus the group's side),
/// by the same angle at both ends, so the hair sweeps aside and shows the face.
struct Parting {
  std::string left, right;
  float front_deg = 90.0f, rear_deg = 0.0f;
};

enum class CutKind { plane, angle, length };
const std::vector<std::string>& cut_kind_names();

/// Cut (METHOD §4): every edge curve of the groups is subdivided by de Casteljau
/// where it first reaches the cut and keeps its root side. plane: through
/// `point` with `normal` (the kept side is the roots'); angle: the elevation
/// seen from the head ellipse's centre, degrees (hair ends where it falls below
/// it); length: arc length from the root.
struct Cut {
  std::vector<std::string> groups;
  CutKind kind = CutKind::plane;
  Vec3 point{0}, normal{0, 1, 0};
  float angle_deg = 0, length = 1;
};

/// Sideburns: the groups' hair lies flat against the face, combed straight down
/// along the skin at `clearance`, `length` long.
struct Sideburns {
  std::vector<std::string> groups;
  float length = 0.35f;
  float clearance = 0.008f;
};

/// Tip curl: a cubic appended to every edge curve of the groups, C1 with it,
/// bending toward the head (amount > 0, inward) or away (amount < 0) by
/// |amount| times its length.
struct TipCurl {
  std::vector<std::string> groups;
  float amount = 0.5f;
  float length = 0.4f;
};

/// Seeded perturbation: corner directions rotated by up to direction_deg; each
/// hair's tip slid back along its curve by up to `tip` of its last segment, so
/// tips are uneven (moving tips back keeps the volumes from intersecting and
/// the hair outside the head).
struct Perturb {
  float direction_deg = 2.0f;
  float tip = 0.25f;
};

struct StyleParams {
  /// Every edge curve keeps this distance from the head, hairs between edge
  /// curves half of it; both ramp in from 0 over the first 0.1 (1 cm) from the root.
  float clearance = 0.03f;
  GroupStyle base;                           ///< for groups without their own entry
  std::map<std::string, GroupStyle> groups;  ///< complete settings of named groups
  std::vector<Whorl> whorls;
  std::vector<Parting> partings;
  std::vector<Parting> lifts;
  std::vector<Cut> cuts;
  std::vector<Sideburns> sideburns;
  std::vector<TipCurl> tip_curls;
  Perturb perturb;
};

/// The time one modeling phase took, for stats and benchmarks.
struct PhaseTime {
  std::string name;
  double seconds = 0;
};

/// One curly volume per hair quad, with where it came from.
struct Styled {
  Ellipse ellipse;
  std::vector<CurlyVolume> volumes;
  /// The same volumes before cuts and tip curls: each cut edge curve is the
  /// de Casteljau cut of its counterpart here.
  std::vector<CurlyVolume> uncut_volumes;
  std::vector<uint32_t> volume_quad;            ///< scalp quad
  std::vector<uint32_t> volume_group;           ///< index into scalp.groups
  std::vector<std::array<int, 2>> volume_cell;  ///< (row, column) in the group's array
  std::vector<std::array<uint32_t, 4>>
      volume_corners;  ///< scalp vertices of edge[0..3]: (r,c), (r,c+1), (r+1,c), (r+1,c+1)
  std::vector<float> volume_area;     ///< scalp area of the quad
  std::vector<float> volume_density;  ///< relative density of its group
  std::vector<Vec3> volume_color;     ///< negative: the material's
  std::vector<Curl> volume_curl;      ///< its group's curl (hair::make_strands applies it)
  std::vector<Frizz> volume_frizz;    ///< its group's frizz
  /// Per group: the four corner start directions after every operation,
  /// corners (0,0), (0,cols), (rows,0), (rows,cols).
  std::vector<std::array<Vec3, 4>> corner_directions;
  /// Per group: the start direction at each array vertex, (rows+1) x (cols+1).
  std::vector<std::vector<Vec3>> directions;
  /// Quads whose corners diverged so far (> 45 degrees) that they were given
  /// curves of their own, combed along their centre (a whorl was needed there).
  size_t own_curve_quads = 0;
  /// The phases of build, in order, with the time each took.
  std::vector<PhaseTime> phases;
};

/// Styles every group (METHOD §3-§4). Throws InputError for groups that share
/// no line and cuts no hair reaches (problems only the geometry shows); the
/// group names must exist (scene::validate_style_names checks them first).
Styled build(const scalp::Scalp& scalp, const accel::MeshQuery& head, const StyleParams& params,
             uint64_t seed);

/// Cuts a chain at chain parameter t (de Casteljau) keeping [0, t], with as
/// many segments as before (the last kept piece is halved as often as needed).
/// `ranges`, if given, receives the original chain parameters each segment covers.
BezierChain cut_chain(const BezierChain& c, float t,
                      std::vector<std::pair<float, float>>* ranges = nullptr);

/// The first chain parameter where f(point) changes sign from its value at the
/// root (bisection after a scan of `steps`), or -1 if it never does.
float first_crossing(const BezierChain& c, const std::function<float(const Vec3&)>& f,
                     int steps = 64);

}  // namespace tressel::style
