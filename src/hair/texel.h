// Straight texels as volumetric textures (METHOD §5; Kajiya & Kay 1989, Neyret
// 1998): each straight texel is a prism with bilinear ends, mapped trilinearly
// from (u, v, s) in [0,1]^3, and carries what the texel integrator needs: the
// density of the hairs that cross it (a per-volume (u,v) map with prefiltered
// levels), their radius, the fibre tangent field dT/dt and their colour.
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <vector>

#include "hair/hair.h"
#include "style/style.h"

namespace tressel::hair {

/// A straight texel (METHOD §5): the piece [t0, t1] of a curly volume, a prism
/// whose ends are the bilinear quads at t0 and t1.
struct StraightTexel {
  uint32_t volume;
  float t0, t1;
  std::array<Vec3, 8> corners;  ///< corners (u,v) = (0,0),(1,0),(0,1),(1,1) at t0, then at t1
  /// The texel's part of its volume's cross-section, in the volume's (texel) (u, v):
  /// all of it, unless the volume folds over itself there (straight_texels). The
  /// texel's own (u, v) in [0, 1]^2 map onto [lo, hi] (volume_uv).
  Vec2 lo{0.0f, 0.0f}, hi{1.0f, 1.0f};
  /// The volume's (u, v) of the texel's own (u, v).
  Vec2 volume_uv(float u, float v) const { return lo + (hi - lo) * Vec2(u, v); }
  /// The texel's own (u, v) of the volume's.
  Vec2 local_uv(const Vec2& uv) const { return (uv - lo) / (hi - lo); }
  bool contains_uv(const Vec2& uv) const {
    return uv.x >= lo.x && uv.x <= hi.x && uv.y >= lo.y && uv.y <= hi.y;
  }
};

/// Per volume, how much its texels widen it for curled hair (style::Curl, Frizz): 1
/// for a straight volume; for a curled one 1 + 2 w (amplitude + frizz amount) / its
/// mean cross-section, w its root cross-section (hair::curl_width), so the texels
/// hold the strands' offset where the volume keeps its root's width (w / mean is
/// clamped to [0.25, 3], so a volume narrowing to a sliver does not balloon).
std::vector<float> texel_inflation(const style::Styled& styled);
/// The volumes the texels are cut from: each curled one widened about its centre by
/// its inflation k, exactly: corners T(1/2 -+ k/2, 1/2 -+ k/2, t) (linear in the
/// control points), so the widened volume at (u', v') is the volume at
/// 1/2 + k (u' - 1/2), 1/2 + k (v' - 1/2).
std::vector<CurlyVolume> texel_volumes(const style::Styled& styled);
/// Cuts every volume (texel_volumes) along t, adaptively, until each piece's four
/// edges are straight within `tolerance` times its cross-section size (one tolerance
/// everywhere: the cutting criterion alone). A piece whose trilinear map folds (its
/// Jacobian changes sign inside: the volume's cross-section folds over itself, as
/// where its edges cross) is cut across, at the fold, into pieces that do not: the
/// texel's inverse map is then one-to-one, and where the fold covers space twice two
/// texels hold its two layers of hair.
std::vector<StraightTexel> straight_texels(const style::Styled& styled, float tolerance = 0.1f);
struct TexelParams;
/// The texels the renderers draw (make_texel_set's): each volume cut as above at
/// params.tolerance, at params.tip_tolerance where its hairs end (the t range
/// from its shortest hair's end to its longest's), so that the thin tips lie where
/// the strands' do, and at params.root_tolerance over its piece leaving the scalp (t0 =
/// 0), where the hairs rise and bend over the partings: a piece is cut at the finest
/// of the tolerances that apply to it (so neither makes a piece coarser than
/// params.tolerance); the volumes are the strands' (widened where they curl).
std::vector<StraightTexel> straight_texels(const style::Styled& styled, const Strands& strands,
                                           const TexelParams& params);
/// The trilinear map of a straight texel: (u, v, s) -> world, with s = 0 at t0 and 1 at t1.
Vec3 texel_point(const StraightTexel& tx, const Vec3& uvs);
/// Columns d/du, d/dv, d/ds of the trilinear map at uvs.
std::array<Vec3, 3> texel_jacobian(const StraightTexel& tx, const Vec3& uvs);
/// The inverse map (METHOD §1): Newton's method from `*uvs` (the start guess; the
/// centre if unsure). Returns false if it did not converge; *uvs may then lie
/// outside [0,1]^3 (the point is outside the texel) and is still the last iterate.
bool texel_inverse(const StraightTexel& tx, const Vec3& p, Vec3* uvs);
/// The ray's interval inside the texel, clipped to [tnear, tfar]: the smallest and
/// largest ray parameters where the line crosses the six bilinear faces. False if it
/// misses.
bool clip_texel(const StraightTexel& tx, const Vec3& org, const Vec3& dir, float tnear, float tfar,
                float* t0, float* t1);
/// The clip with the texel coordinates of its ends: where an end lies on a face
/// (exact0/exact1), uvs0/uvs1 are its (u, v, s) there, from the face's own patch
/// parameters; an end cut to tnear or tfar has no uvs (exact false).
struct TexelClip {
  float t0, t1;
  Vec3 uvs0, uvs1;
  bool exact0, exact1;
};
bool clip_texel(const StraightTexel& tx, const Vec3& org, const Vec3& dir, float tnear, float tfar,
                TexelClip* out);
/// A texel's six faces prepared for rays from one origin (the camera's eye): the
/// corners relative to it, and per face the vectors whose dot products with a ray's
/// direction are the coefficients of the face's quadratic in Reshetov's solution (a
/// clip then costs 18 multiply-adds for them instead of 18 cross products).
struct TexelFaces {
  std::array<Vec3, 8> rel;                      ///< corners minus the origin
  std::array<std::array<float, 6>, 3> a, b, c;  ///< [component][face]
};
TexelFaces texel_faces(const StraightTexel& tx, const Vec3& org);
/// clip_texel for a ray from the origin `tf` was made for; the same result.
bool clip_texel(const TexelFaces& tf, const Vec3& dir, float tnear, float tfar, TexelClip* out);
/// The faces a clip's ends lie on, as a hint for the next clip of the same texel by a
/// nearby ray (the samples of one pixel): entry face | exit face << 3; kNoFaces: none.
constexpr uint8_t kNoFaces = 0xFF;
/// clip_texel with a face hint. With a hint, only those one or two faces are solved,
/// and their roots are taken if there are exactly two: a line meets the boundary of a
/// convex texel twice, so they are the clip's ends. Otherwise (no hint, the ray left a
/// face, or more crossings) it is the full clip. *faces becomes this clip's faces
/// (kNoFaces on a miss, or where the full clip found more than two crossings). A texel
/// whose faces bend can be crossed four times by a ray that the hint's faces cross
/// twice; the clip is then that pair's stretch, where the full clip spans all four
/// crossings (gap included): 1 in 400 of the camera's hinted clips on the default
/// scene, which changes 0.01% of its pixels by more than 0.01.
bool clip_texel(const TexelFaces& tf, const Vec3& dir, float tnear, float tfar, TexelClip* out,
                uint8_t* faces);

/// Hairs per unit (u, v) area in one curly volume, splatted bilinearly on an M x M
/// cell-centred grid, with levels prefiltered by 2x2 averaging down to 1 x 1.
struct DensityMap {
  int size = 0;                            ///< M, a power of two
  std::vector<std::vector<float>> levels;  ///< level l is (M >> l)^2 values, row-major in v
  /// The map at one fractional level: bilinear within levels, linear between them;
  /// level 0 is the finest. A ray's span keeps one (its level is fixed), so the texel
  /// march's per-step lookups (inline) skip the level choice.
  struct Level {
    const float* g0 = nullptr;  ///< level l0's values; none: the map is empty
    const float* g1 = nullptr;  ///< level l0 + 1's, where the blend needs them
    int m0 = 0, m1 = 0;
    float f = 0;  ///< the blend toward level l0 + 1
    inline float operator()(float u, float v) const;
  };
  inline Level at(float level) const;
  int max_level() const { return int(levels.size()) - 1; }
};

inline DensityMap::Level DensityMap::at(float level) const {
  Level L;
  if (levels.empty()) return L;
  level = std::clamp(level, 0.0f, float(max_level()));
  const int l0 = int(level);
  L.f = level - float(l0);
  L.g0 = levels[size_t(l0)].data(), L.m0 = size >> l0;
  if (L.f > 0 && l0 < max_level()) L.g1 = levels[size_t(l0) + 1].data(), L.m1 = size >> (l0 + 1);
  return L;
}

inline float DensityMap::Level::operator()(float u, float v) const {
  if (!g0) return 0;
  auto at = [&](const float* g, int m) {
    float x = std::clamp(u * m - 0.5f, 0.0f, float(m - 1)),
          y = std::clamp(v * m - 0.5f, 0.0f, float(m - 1));
    int x0 = std::min(int(x), m - 1), y0 = std::min(int(y), m - 1);
    int x1 = std::min(x0 + 1, m - 1), y1 = std::min(y0 + 1, m - 1);
    float fx = x - x0, fy = y - y0;
    return (1 - fy) * ((1 - fx) * g[size_t(y0 * m + x0)] + fx * g[size_t(y0 * m + x1)]) +
           fy * ((1 - fx) * g[size_t(y1 * m + x0)] + fx * g[size_t(y1 * m + x1)]);
  };
  const float a = at(g0, m0);
  return g1 ? a + f * (at(g1, m1) - a) : a;
}

/// Where a curly volume's hairs end: t_end ~ a + b u + c v, the least-squares plane
/// through the hairs' ends (a cut is slanted across a volume: the fringe's angle cut
/// ends the hairs of one side earlier), and the survival of the residuals t_end - b u -
/// c v (the uneven tips), tabulated over their range [r0, r1].
struct HairEnds {
  float b = 0, c = 0;
  float r0 = 1, r1 = 1;
  std::array<float, 17> survival{};  ///< fraction of the residuals >= r0 + i (r1 - r0) / 16
  /// The fraction of the hairs at (u, v) that reach t.
  float alive(float u, float v, float t) const;
  /// Fits the plane and the residuals' survival to the hairs' (u, v) and ends.
  static HairEnds fit(const std::vector<Vec3>& uv_end);
};

struct TexelParams {
  float tolerance = 0.1f;      ///< straightness, relative to the cross-section (METHOD §5)
  int density_resolution = 8;  ///< M of the density maps (rounded up to a power of two)
  /// straightness where a volume's hairs end (straight_texels)
  float tip_tolerance = 0.03f;
  /// straightness of a volume's piece leaving the scalp (straight_texels)
  float root_tolerance = 0.01f;
};

/// Every straight texel of a style with its density and lighting inputs.
struct TexelSet {
  std::vector<StraightTexel> texels;
  std::vector<Bounds3> bounds;  ///< per texel: the box of its 8 corners (holds the whole texel)
  std::vector<float> width;     ///< per texel: smallest cross-section edge (the march scale)
  /// per texel: six planes (n, d), n . x <= d inside, one per face, each pushed out to
  /// hold all eight corners, so their intersection holds the texel (a tighter hull
  /// than the box for the gather)
  std::vector<std::array<Vec4, 6>> hulls;
  std::vector<CurlyVolume> volumes;
  std::vector<DensityMap> density;  ///< per volume
  std::vector<HairEnds> ends;       ///< per volume: which hairs reach t where
  std::vector<Vec3> color;          ///< per volume albedo; negative: the material's
  /// Curled hair (style::Curl, style::Frizz), per volume at t = i/16; empty when no
  /// hair curls. stretch: the fibres' length per unit length of the volume's own
  /// fibre direction (1 straight), the mean of |dP/dt| / |dT/dt| over the hairs alive
  /// there; spread: the mean sine of the angle between them (0 straight).
  std::vector<std::array<float, 17>> stretch, spread;
  /// Per volume, texel_inflation; empty when no hair curls.
  std::vector<float> inflation;
  /// A strand's (u, v) in its volume as the texels' (u, v) (of the widened volume).
  Vec2 texel_uv(uint32_t volume, const Vec2& uv) const {
    if (volume >= inflation.size()) return uv;
    return Vec2(0.5f) + (uv - Vec2(0.5f)) / inflation[volume];
  }
  float root_radius = 0, tip_radius = 0;
  size_t hairs = 0;

  size_t size() const { return texels.size(); }
  /// Bytes held (for the benchmark's memory figures).
  size_t bytes() const;
  /// The two factors of what multiplies the (u, v) density into the extinction at uvs of
  /// a texel: the fibre width 2 r(t) alive(t) stretch(t) (curled fibres are longer than
  /// their volume) over the curly volume's own cross-section element |(Pu x Pv) . T|
  /// (the world area per unit (u, v) across the fibres, where the strands really lie).
  /// The area is floored where the volume pinches: a cross-section cannot hold its
  /// hairs closer than side by side. The unit tangent goes to *tangent.
  struct FibreTerms {
    float width = 0;  ///< 2 r(t) alive(t) stretch(t)
    float area = 0;   ///< |(Pu x Pv) . T|, at least hairs x (2 r)^2
  };
  FibreTerms fibre_terms(uint32_t texel, const Vec3& uvs, Vec3* tangent) const;
  /// Per volume: its number of hairs (for the area's floor).
  std::vector<uint32_t> volume_hairs;
  /// The curled fibres' spread about the tangent at uvs of the texel (0 straight).
  float spread_at(uint32_t texel, const Vec3& uvs) const;
};

/// The six-plane hull of a texel (see TexelSet::hulls).
std::array<Vec4, 6> texel_hull(const StraightTexel& tx);

/// Discretizes the style into straight texels and gathers, per volume, the density of
/// the strands that grew in it (their (u, v), radii and ends). A curled hair is
/// splatted along its path (its (u, v) at every knot, weighted by the t it spans), so
/// the map is its occupancy averaged along the volume, and its stretch and spread
/// are measured from its chain.
TexelSet make_texel_set(const style::Styled& styled, const Strands& strands, const HairParams& hair,
                        const TexelParams& params);

}  // namespace tressel::hair
