// Indexed triangle mesh: the head surface (METHOD §2.2: the head mesh is triangles).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "core/math.h"

namespace tressel {

/// Triangle mesh in world units; triangles are counter-clockwise seen from outside.
struct TriMesh {
  std::vector<Vec3> positions;
  std::vector<Vec3> normals;  ///< per vertex, unit; empty means flat shading
  std::vector<std::array<uint32_t, 3>> triangles;
  std::vector<Vec3> face_colors;  ///< per triangle albedo; empty means the material's colour

  Bounds3 bounds() const;
  /// Recomputes area-weighted vertex normals.
  void compute_normals();
};

}  // namespace tressel
