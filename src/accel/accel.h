// The one Embree wrapper (only this module includes Embree): a device that turns
// Embree errors into exceptions, mesh queries for modeling, and the render scene.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/mesh.h"

namespace tressel::accel {

/// Owns an RTCDevice. Embree reports errors through a callback, which may run on
/// any worker thread inside Embree; throwing there would unwind through Embree's
/// TBB tasks, so the callback records the first error and every wrapper call
/// that can fail rethrows it as ExternalError on the calling thread.
class Device {
 public:
  /// threads = 0 lets Embree use all cores.
  explicit Device(int threads = 0);
  ~Device();
  Device(const Device&) = delete;
  Device& operator=(const Device&) = delete;
  void* handle() const { return device_; }
  /// Throws ExternalError naming `what` if Embree reported an error since the last check.
  void check(const char* what);
  /// Bytes Embree holds now and at most since the device was made (its memory monitor).
  int64_t memory_bytes() const;
  int64_t peak_memory_bytes() const;

  struct State;

 private:
  void* device_ = nullptr;
  std::unique_ptr<State> state_;
};

/// A ray hit. geom is 0 for the head mesh and 1 for hair curves in a RenderScene.
struct Hit {
  float t = 0;
  uint32_t geom = 0, prim = 0;
  float u = 0, v = 0;          ///< triangle barycentrics, or the curve parameter in u
  Vec3 ng{0};                  ///< geometric normal (unnormalized)
  uint32_t cone = UINT32_MAX;  ///< linear curves: the cone hit (prim is its curve piece)
};

/// Ray casts and closest-point queries against a triangle mesh, for modeling.
class MeshQuery {
 public:
  MeshQuery(Device& device, const TriMesh& mesh);
  ~MeshQuery();
  MeshQuery(const MeshQuery&) = delete;
  MeshQuery& operator=(const MeshQuery&) = delete;

  std::optional<Hit> intersect(const Vec3& org, const Vec3& dir, float tnear = 0,
                               float tfar = INFINITY) const;
  /// The outermost point of the mesh on the ray from `center` along `dir` (METHOD
  /// §2.2 central projection): one ray cast inward from beyond the mesh's bounds.
  std::optional<Vec3> outermost_hit(const Vec3& center, const Vec3& dir) const;
  /// Closest point on the mesh to p; also its triangle and interpolated unit normal.
  Vec3 closest_point(const Vec3& p, uint32_t* triangle = nullptr, Vec3* normal = nullptr) const;
  /// The closest point if one lies within `radius` of p (then exactly closest_point's
  /// answer), else nothing. Cheap where the mesh is farther: the search starts at
  /// `radius`, so Embree culls every node beyond it.
  std::optional<Vec3> closest_point_within(const Vec3& p, float radius,
                                           uint32_t* triangle = nullptr,
                                           Vec3* normal = nullptr) const;
  /// Distance to the surface, negative inside (sign from the interpolated normal at the closest
  /// point).
  float signed_distance(const Vec3& p) const;
  const TriMesh& mesh() const { return mesh_; }
  struct Closest;  ///< a closest-point search's state (accel.cpp)
  /// Per triangle: its corners and unit plane, packed for the closest-point callback,
  /// which rejects a triangle whose plane lies beyond the search radius before the
  /// exact point-triangle test.
  struct Triangle {
    Vec3 a, b, c;
    Vec3 n;     ///< unit normal (zero for a sliver, which is never rejected)
    float tol;  ///< a bound on n's float error (relative), widening the rejection's slack
  };

 private:
  Device& device_;
  const TriMesh& mesh_;
  std::vector<Triangle> tris_;
  void* scene_ = nullptr;
  float far_ = 1;
  /// Searches within `radius` (the hint caps it); false if nothing lies within.
  bool search(const Vec3& p, float radius, Closest& q) const;
  Vec3 finish(const Closest& q, uint32_t* triangle, Vec3* normal) const;
};

/// Hair curves for rendering: a chain of cubic Bézier segments per hair,
/// control points (x, y, z, radius), consecutive segments sharing end points.
struct CurveSet {
  std::vector<Vec4> control;            ///< x y z radius
  std::vector<uint32_t> segment_first;  ///< per segment: index of its first control point
  std::vector<uint32_t> segment_hair;   ///< per segment: the hair it belongs to
  std::vector<float> hair_opacity;      ///< per hair, in [0,1]: fraction of light a crossing blocks
  std::vector<Vec3> hair_color;  ///< per hair albedo for the integrators (negative: the material's)
  /// Per piece: where it lies in its hair, segment << 8 | its index in the segment << 4 |
  /// the segment's pieces - 1 (a hair's pieces follow one another, 1 to 16 a segment).
  std::vector<uint32_t> piece_where;
  int splits = 1;  ///< BVH pieces per curved Bezier segment (a straight one may have 1)
  size_t hairs() const { return hair_opacity.size(); }
  /// The position along its hair, in segments ([0, n]), of parameter u on piece `piece`.
  float along(uint32_t piece, float u) const {
    const uint32_t w = piece_where[piece];
    return float(w >> 8) + (float((w >> 4) & 15u) + u) / float((w & 15u) + 1);
  }
};

/// The render scene: the head (geom 0) and the hair as Bézier curves (geom 1), round
/// tubes or ray-facing flat ribbons (Options::flat_curves).
class RenderScene {
 public:
  struct Options {
    /// Install the transmittance filter on the curves. Off only for the bench's bare-Embree
    /// baseline.
    bool transmittance_filter = true;
    /// Shadow rays stop once transmittance falls below this (the result is then 0).
    float min_transmittance = 1e-3f;
    /// Build Embree's compact curve BVH (RTC_SCENE_FLAG_COMPACT: leaves that index the
    /// shared control points instead of copying them) once the curves have at least
    /// this many BVH pieces. Past about a million pieces it builds in about half the
    /// time with about a third less memory (the copies' page faults cost more than the
    /// indirection saves) and traces about 8% slower; below, the copying leaves are
    /// faster overall (tools/bench, docs/PERFORMANCE.md). 0: always compact.
    size_t compact_pieces = size_t(1) << 20;
    /// The curves as Embree's flat ribbons that face each ray
    /// (RTC_GEOMETRY_TYPE_FLAT_BEZIER_CURVE) instead of round tubes: the same centre
    /// line and width across the ray, so the same silhouettes and the same fibres
    /// crossed by a shadow ray; a hit lies in the ribbon (Hit::v in [-1, 1] across it,
    /// Hit::ng along the tangent) where a tube's lies on its surface. Faster to
    /// intersect (render.curve_shape "flat"; docs/PERFORMANCE.md).
    bool flat_curves = false;
    /// The curves as Embree's cone linear curves (render.curve_shape "linear"): each
    /// curve piece (render::make_curve_set cuts one a segment for them) drawn as round
    /// cones through points of the exact Bézier, `linear_pieces` of them, or 0: as many
    /// as keep every cone's axis within `linear_tolerance` pixels of the curve, 1 to 64;
    /// a pixel at distance d from `eye` is d times `pixel_slope` wide. Hits are reported
    /// on the curve piece (Hit::prim) at its parameter (Hit::u), so shading reads the
    /// exact curve's tangent.
    bool linear_curves = false;
    int linear_pieces = 0;
    float linear_tolerance = 0.25f;
    Vec3 eye{0};
    float pixel_slope = 1e-3f;
  };
  RenderScene(Device& device, const TriMesh* head, const CurveSet* hair, const Options& options);
  ~RenderScene();
  RenderScene(const RenderScene&) = delete;
  RenderScene& operator=(const RenderScene&) = delete;

  std::optional<Hit> intersect(const Vec3& org, const Vec3& dir, float tnear, float tfar) const;
  /// The closest hits of `count` rays (at most 16) from one origin over (0, inf), as one
  /// coherent packet (a pixel's camera samples): hit[i] is intersect(org, dir[i], 0, inf).
  void intersect_packet(const Vec3& org, const Vec3* dir, int count, std::optional<Hit>* hit) const;
  /// Fraction of light passing from org along dir over (tnear, tfar): 0 if the head
  /// blocks, else the product of (1 - opacity) over every distinct hair crossed,
  /// each counted once however many times Embree reports it. `skip_hair` (or
  /// UINT32_MAX) is the hair the ray starts on.
  float transmittance(const Vec3& org, const Vec3& dir, float tnear, float tfar,
                      uint32_t skip_hair) const;
  /// Plain any-hit occlusion (no filter semantics beyond what is installed).
  bool occluded(const Vec3& org, const Vec3& dir, float tnear, float tfar) const;
  /// Whether the curves are flat ribbons (Options::flat_curves).
  bool flat_curves() const { return options_.flat_curves; }
  /// Linear curves (Options::linear_curves): how many cones, and the farthest any
  /// cone's axis strays from its curve (a bound: a cone's parameter stretch squared
  /// times 3/4 of the curve's second difference at its larger end), in fibre radii and
  /// in pixels. 0 otherwise.
  size_t linear_pieces() const { return line_first_.size(); }
  float linear_error() const { return linear_error_; }
  float linear_error_pixels() const { return linear_error_px_; }
  /// The cones' own arrays (vertices, indices, pieces, starts), besides Embree's BVH.
  size_t linear_bytes() const {
    return line_vertices_.size() * sizeof(Vec4) +
           line_first_.size() * (2 * sizeof(uint32_t) + sizeof(float));
  }
  /// A linear curve's hit (Hit::cone set): the point of the cone's axis across from it,
  /// and the radius there (x y z r), where the fibre drawn is centred.
  Vec4 cone_centre(const Hit& h) const;

  double build_seconds() const { return build_seconds_; }
  /// Whether the curves were built as Embree's compact BVH (Options::compact_pieces).
  bool compact() const { return compact_; }
  const CurveSet* hair() const { return hair_; }

 private:
  Device& device_;
  const CurveSet* hair_;
  Options options_;
  void* scene_ = nullptr;
  double build_seconds_ = 0;
  bool compact_ = false;
  // Linear curves: per cone, its first vertex, its piece and where on the piece it
  // starts (it ends where the next cone of its piece starts, or at 1).
  std::vector<Vec4> line_vertices_;
  std::vector<uint32_t> line_first_, line_piece_;
  std::vector<float> line_t0_;
  float linear_error_ = 0, linear_error_px_ = 0;
  void make_lines(const CurveSet& hair);
  /// A cone's hit made its curve piece's (prim and u).
  void to_piece(Hit& h) const {
    if (line_piece_.empty() || h.geom != 1) return;
    const uint32_t l = h.prim, p = line_piece_[l];
    const float t0 = line_t0_[l];
    const float t1 = l + 1 < line_piece_.size() && line_piece_[l + 1] == p ? line_t0_[l + 1] : 1;
    h.cone = l;
    h.prim = p;
    h.u = t0 + h.u * (t1 - t0);
  }
};

/// A ray's stretch [t0, t1] through one texel's bounding box.
struct TexelInterval {
  uint32_t texel;
  float t0, t1;
};

/// Straight texels as Embree user geometry, one primitive per texel bounded by
/// its box. A query gathers every texel whose box the ray crosses, with the
/// stretch inside the box; the integrator clips exactly (hair::clip_texel) only
/// the texels its march reaches, in depth order, so texels behind an opaque
/// layer cost no clip.
class TexelScene {
 public:
  /// `hulls` (optional, one per texel): six planes (n, d) with n . x <= d inside, a
  /// convex hull tighter than the box; a ray's stretch is clipped to it as well.
  /// `margin` (world units) grows every box in the BVH, so that a gather with a cone
  /// (below) whose radius stays under it finds every texel the cone touches.
  TexelScene(Device& device, const std::vector<Bounds3>& bounds,
             const std::vector<std::array<Vec4, 6>>* hulls = nullptr, float margin = 0);
  ~TexelScene();
  TexelScene(const TexelScene&) = delete;
  TexelScene& operator=(const TexelScene&) = delete;

  /// Replaces *out with the box stretches of the texels crossed over (tnear, tfar),
  /// sorted by t0 (then texel id, so the order never depends on traversal).
  /// With `cone` > 0 (dir of unit length), every box and hull is grown by cone times
  /// its greatest distance from org: the stretches of a cone of rays around the ray (the
  /// samples of one pixel), found in one traversal. The radius must stay within the
  /// scene's margin.
  void gather(const Vec3& org, const Vec3& dir, float tnear, float tfar,
              std::vector<TexelInterval>* out, float cone = 0) const;
  /// The ray parameter w0 where it (or the cone) first enters a texel's box (and hull)
  /// over (tnear, tfar), or infinity; and into *out the stretches over [w0, min(w0 +
  /// window, tfar)] (window > 0 in ray parameter), sorted as gather's. One traversal: it
  /// cuts the ray a window past the nearest entry met so far.
  float gather_window(const Vec3& org, const Vec3& dir, float tnear, float tfar, float window,
                      std::vector<TexelInterval>* out, float cone = 0) const;
  double build_seconds() const { return build_seconds_; }

  struct Geometry;

 private:
  Device& device_;
  std::unique_ptr<Geometry> geometry_;
  void* scene_ = nullptr;
  double build_seconds_ = 0;
};

}  // namespace tressel::accel
