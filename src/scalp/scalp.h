// The scalp (METHOD §2): a quadrilateralized cube-sphere fitted to the head and
// projected centrally onto it, organized into named rectangular groups (or
// read back from an edited OBJ), with a NoHair vertex set.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "accel/accel.h"
#include "core/atomic_file.h"
#include "core/math.h"
#include "scalp/groups.h"

namespace tressel::scalp {

/// Grid coordinates of a cube-sphere quad: cube face (0..5 = +X,-X,+Y,-Y,+Z,-Z)
/// and cell (i, j) on that face, 0 <= i, j < n. face = -1 for a scalp read from OBJ.
struct QuadCoord {
  int face = 0, i = 0, j = 0;
};

/// The names of the cube faces, in index order: "+X", "-X", "+Y", "-Y", "+Z", "-Z".
const std::vector<std::string>& cube_face_names();

/// A cube-sphere: 6 n^2 quads, 6 n^2 + 2 welded vertices, quads counter-clockwise
/// seen from outside. On face f, cell (i, j) has corners (i,j), (i+1,j), (i+1,j+1),
/// (i,j+1) along the face axes: +X: i along Y, j along Z; -X: i along Z, j along Y;
/// +Y: i along Z, j along X; -Y: i along X, j along Z; +Z: i along X, j along Y;
/// -Z: i along Y, j along X (each from -45 to +45 degrees).
struct CubeSphere {
  int n = 0;
  std::vector<Vec3> positions;  ///< on the sphere of the given radius
  std::vector<std::array<uint32_t, 4>> quads;
  std::vector<QuadCoord> coords;  ///< per quad
};

/// METHOD §2.1 with the corrected formula: equal-angle subdivision, central projection.
CubeSphere make_cube_sphere(int n, float radius = 1.0f);

/// A rectangle of cells on one cube face, inclusive index ranges.
struct LayoutRect {
  int face = 2;
  int i0 = 0, i1 = 0, j0 = 0, j1 = 0;
};

/// A group given on the cube-sphere grid: the union of its rectangles, which
/// together must form one rectangular array (it may run across a cube edge).
struct LayoutGroup {
  std::string name;
  std::vector<LayoutRect> rects;
};

/// The built-in layout for subdivision n (designed at n = 20, scaled for others):
/// 20 groups, as in the paper's examples - top front left/right, crown
/// left/right, temples and forehead left/right, upper sides front/back on each
/// side, sideburns, the nape behind each ear, back upper/lower left/right.
std::vector<LayoutGroup> default_layout(int n);

struct NoHairSphere {
  Vec3 center{0};
  float radius = 0;
};

/// METHOD §2.4: vertices that grow no hair. A quad grows hair only if none of its
/// vertices is in the set.
struct NoHair {
  std::vector<int64_t> vertices;      ///< scalp vertex indices
  std::vector<NoHairSphere> spheres;  ///< every scalp vertex inside one of these (world units)
  std::vector<std::string> groups;    ///< every vertex of these groups
};

/// How the scalp is made (METHOD §2.2-§2.4).
struct ScalpParams {
  int subdivisions = 20;            ///< n: quads per cube-face edge
  Vec3 center{0, 0, 0};             ///< projection centre, inside the head
  Vec3 rotation_deg{0};             ///< sphere orientation relative to the head
  Vec3 scale{1};                    ///< anisotropic sphere scale (changes projection directions)
  bool default_groups = true;       ///< use default_layout(subdivisions)
  std::vector<LayoutGroup> groups;  ///< when default_groups is false
  std::string obj;  ///< a scalp OBJ (from `tressel scalp`): replaces projection and groups
  NoHair no_hair;
  float max_aspect = 8.0f;  ///< hair quads more elongated than this are reported
};

/// The scalp. Vertex i has position, normal and direction; quads are the
/// cube-sphere's (or the OBJ's).
struct Scalp {
  CubeSphere sphere;
  Vec3 center{0};
  std::vector<Vec3> directions;      ///< unit, from the centre (sphere frame for a projected scalp)
  std::vector<Vec3> positions;       ///< on the head surface
  std::vector<Vec3> normals;         ///< head surface normal at each vertex (unit)
  std::vector<uint8_t> projected;    ///< 1 if the vertex's ray hit the head
  std::vector<GroupArray> groups;    ///< oriented arrays, in the order given
  std::vector<int> quad_group;       ///< per quad: its group, or -1
  std::vector<uint8_t> no_hair;      ///< per vertex
  std::vector<uint32_t> hair_quads;  ///< quads that grow hair, ascending
  std::vector<std::string> warnings;  ///< badly shaped hair quads, and the like

  /// Area of quad q (two triangles).
  float quad_area(uint32_t q) const;
  /// Longest over shortest side of quad q.
  float quad_aspect(uint32_t q) const;
  /// "quad 123 (group top, row 2, column 5; face +Y, cell 10,4)".
  std::string describe_quad(uint32_t q) const;
};

/// Fits and projects the sphere (or reads the OBJ), builds and checks the groups
/// and NoHair. Throws InputError naming group and index for a hair quad whose
/// vertex misses the head or that folds over, and for every bad group.
Scalp build_scalp(const ScalpParams& params, const accel::MeshQuery& head);

/// Writes the scalp as an OBJ quad mesh: every vertex, then the faces in quad
/// order under `g` lines naming their group: a hair group; NoHair for a quad
/// outside the groups whose vertices are all NoHair; else ungrouped. The other
/// NoHair vertices follow as `p` points under `g NoHair`. Quad indices and
/// vertex positions survive a write/read round trip exactly. Written to a
/// temporary name and renamed (with `outputs`, when it commits).
void write_scalp_obj(const std::string& path, const Scalp& scalp,
                     AtomicOutputs* outputs = nullptr);

}  // namespace tressel::scalp
