#include "core/mesh.h"

namespace tressel {

Bounds3 TriMesh::bounds() const {
  Bounds3 b;
  for (const Vec3& p : positions) b.extend(p);
  return b;
}

void TriMesh::compute_normals() {
  normals.assign(positions.size(), Vec3(0));
  for (const auto& t : triangles) {
    Vec3 n = glm::cross(positions[t[1]] - positions[t[0]], positions[t[2]] - positions[t[0]]);
    for (uint32_t i : t) normals[i] += n;
  }
  for (Vec3& n : normals) {
    float l = glm::length(n);
    n = l > 0 ? n / l : Vec3(0, 1, 0);
  }
}

}  // namespace tressel
