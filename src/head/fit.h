// Fitting any head mesh into Tressel's frame (`head.fit`): orient it, bring it
// to scene units, fit a least-squares sphere to its cranium and place that
// sphere where the scalp expects it. The result is a MeshTransform the scene
// can freeze (`tressel info` prints it).
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "core/mesh.h"
#include "head/head.h"

namespace tressel::head {

/// A signed coordinate axis of a mesh file.
enum class Axis { px, nx, py, ny, pz, nz };
/// "+X", "-X", "+Y", "-Y", "+Z", "-Z" in Axis order: the scene reader's table.
const std::vector<std::string>& axis_names();
/// The unit vector along `a`.
Vec3 axis_vector(Axis a);

/// What `head.fit` says about a mesh file; an empty member is inferred ("auto").
struct FitParams {
  std::optional<Axis> up;       ///< the mesh's up; it becomes +Y
  std::optional<Axis> forward;  ///< where the face looks; it becomes +Z (perpendicular to up)
  /// Mesh units in one scene unit (10 cm): 10 for centimetres, 100 for millimetres.
  std::optional<float> units_per_scene_unit;
};

struct Sphere {
  Vec3 center{0};
  float radius = 0;
};

/// The cranium's sphere (mesh units and frame of the mesh it was fitted to).
/// The cranium is the part of the mesh at or above the sphere's own equator
/// (height = dot(p, up)): starting from the bounding box's mid-height, the cut
/// moves to the centre of the sphere fitted above it until the set of vertices
/// above it no longer changes. The fit is the linear (Kåsa) least-squares
/// sphere, each vertex weighted by a third of its triangles' area, so that it
/// fits the surface and not the mesh's sampling of it.
struct CraniumFit {
  Sphere sphere;
  float cut = 0;               ///< the cut's height along up (the sphere centre's)
  size_t vertices = 0;         ///< vertices at or above the cut
  float residual = 0;          ///< area-weighted RMS of |p - c| - r over them, over r
  int iterations = 0;          ///< moves of the cut
  bool settled = false;        ///< the vertex set stopped changing (or the cut by < 1e-3 r)
  float top_gap = 0;           ///< (highest vertex - sphere top) / r: ~0 for a cranium
  bool centre_inside = false;  ///< the centre lies inside the mesh's bounding box
};

/// Fits the cranium sphere of `mesh` seen with `up` (unit) as up. Throws
/// InputError "head fit: /head/fit: reason" when no sphere can be fitted: too
/// few vertices or no area above the cut, all of them on one plane or line,
/// or a cap so flat that its sphere is far larger than the mesh.
/// `name` (the mesh's file) is quoted in the messages.
CraniumFit fit_cranium(const TriMesh& mesh, const Vec3& up, const std::string& name = "the mesh");

/// Where the fit puts the cranium sphere's centre: kCraniumHeight radii above
/// the scalp's default projection centre (the origin) and kCraniumBehind radii
/// behind it (-Z), on the midplane X = 0. Measured on the shipped scan as the
/// hand-fitted scenes place it (scenes/scanned_head.json: the sphere of radius
/// 0.699 at (0.012, 0.132, -0.007)); in radii so that a larger or smaller head
/// sits around the scalp centre the same way.
constexpr float kCraniumHeight = 0.188f;
constexpr float kCraniumBehind = 0.010f;

/// Plausible cranium radii in scene units, for inferring a mesh's units: a
/// head's cranium sphere is 5-12.5 cm (the scan's is 7.0 cm, the procedural
/// head's 8.6 cm). The range is narrower than the ratio of centimetres to
/// inches (2.54), so at most one unit fits any radius.
constexpr float kMinCraniumRadius = 0.5f, kMaxCraniumRadius = 1.25f;

/// What fit_head found.
struct HeadFit {
  Axis up = Axis::py, forward = Axis::pz;
  float units_per_scene_unit = 1;
  bool up_inferred = false, forward_inferred = false, units_inferred = false;
  std::string units_name;  ///< "centimetres", ... when inferred; else empty
  /// mesh file -> Tressel: p = translation + rotation(p * scale)
  MeshTransform transform;
  /// The cranium in Tressel's frame, after `transform` (scene units).
  CraniumFit cranium;
  std::vector<std::string> warnings;  ///< e.g. a cranium of implausible size for the units given
};

/// Finds the transform of a mesh (in its file's units and frame): rotates up
/// to +Y and forward to +Z, scales by 1 / units_per_scene_unit (the head keeps
/// its true size), and translates the cranium sphere's centre to (0,
/// kCraniumHeight r, -kCraniumBehind r). What `params` leaves empty is
/// inferred: up as the axis whose cap is most nearly a sphere meeting the
/// mesh's top, forward from the front-back asymmetry (the face's skew and the
/// nose's reach), units from the cranium radius. Given units that make the
/// cranium's radius more than 10 times too small or large (under 5 mm, over
/// 1.25 m) are an error; outside 5-12.5 cm, a warning. Throws InputError, each line
/// "head fit: /head/fit[/key]: reason" (`name` is the mesh's file), when the
/// mesh cannot be fitted or a value cannot be inferred.
HeadFit fit_head(const TriMesh& mesh, const FitParams& params, const std::string& name);

/// Euler angles (multiples of 90 degrees, the fewest degrees turned) that
/// rotation_xyz_degrees turns into `rotation`, a signed permutation with
/// determinant 1 (a rotation between coordinate axes).
Vec3 axis_rotation_degrees(const Mat3& rotation);

}  // namespace tressel::head
