// The scalp (METHOD §2): a quadrilateralized cube-sphere fitted to the head and
// projected centrally onto it; the hair region marks the quads that grow hair.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "accel/accel.h"
#include "core/math.h"

namespace tressel::scalp {

/// Grid coordinates of a cube-sphere quad: cube face (0..5 = +X,-X,+Y,-Y,+Z,-Z)
/// and cell (i, j) on that face, 0 <= i, j < n.
struct QuadCoord {
  int face = 0, i = 0, j = 0;
};

/// A cube-sphere: 6 n^2 quads, 6 n^2 + 2 welded vertices, quads counter-clockwise seen from
/// outside.
struct CubeSphere {
  int n = 0;
  std::vector<Vec3> positions;  ///< on the sphere of the given radius
  std::vector<std::array<uint32_t, 4>> quads;
  std::vector<QuadCoord> coords;  ///< per quad
};

/// METHOD §2.1 with the corrected formula: equal-angle subdivision, central projection.
CubeSphere make_cube_sphere(int n, float radius = 1.0f);

/// Interim hair region (until scalp groups land): a quad grows hair when its
/// centre direction (in the sphere's frame) lies above a boundary height that
/// runs from the front hairline over the sides to the nape. Heights are the Y
/// component of the unit direction from the scalp centre, in [-1, 1].
struct HairRegion {
  float hairline = 0.42f;  ///< at the middle of the forehead
  float side = 0.12f;      ///< above the ears
  float nape = -0.40f;     ///< at the back of the neck
};

/// How the cube-sphere is fitted to the head (METHOD §2.2).
struct ScalpParams {
  int subdivisions = 20;  ///< n: quads per cube-face edge
  Vec3 center{0, 0, 0};   ///< projection centre, inside the head
  Vec3 rotation_deg{0};   ///< sphere orientation relative to the head
  Vec3 scale{1};          ///< anisotropic sphere scale (changes projection directions)
  HairRegion region;
};

/// The projected scalp. Vertex i of the cube-sphere maps to positions[i] on the head.
struct Scalp {
  CubeSphere sphere;
  Vec3 center{0};
  std::vector<Vec3> directions;    ///< unit, sphere frame (before rotation): region tests use these
  std::vector<Vec3> positions;     ///< on the head surface
  std::vector<Vec3> normals;       ///< head surface normal at each vertex (unit)
  std::vector<uint8_t> projected;  ///< 1 if the vertex's ray hit the head
  std::vector<uint32_t> hair_quads;  ///< indices of quads that grow hair, ascending

  /// Area of quad q (two triangles).
  float quad_area(uint32_t q) const;
};

/// Fits and projects the sphere; throws InputError naming the quad if a hair quad's vertex misses
/// the head.
Scalp build_scalp(const ScalpParams& params, const accel::MeshQuery& head);

/// Whether direction d (unit, sphere frame) lies in the hair region.
bool in_hair_region(const HairRegion& region, const Vec3& d);

}  // namespace tressel::scalp
