// Interpolation inside a group (METHOD §3, paper Fig. 3).
#include <cmath>

#include "style/phases.h"

namespace tressel::style {

std::vector<std::vector<Vec3>> interpolate(const scalp::Scalp& scalp,
                                           const CornerDirections& corner) {
  const auto& groups = scalp.groups;
  std::vector<std::vector<Vec3>> out(groups.size());
  for (size_t g = 0; g < groups.size(); ++g) {
    const auto& a = groups[g];
    auto& dirs = out[g];
    dirs.resize(size_t(a.rows + 1) * (a.cols + 1));
    for (int r = 0; r <= a.rows; ++r)
      for (int c = 0; c <= a.cols; ++c) {
        float u = a.cols ? float(c) / a.cols : 0, v = a.rows ? float(r) / a.rows : 0;
        bool at_corner = (r == 0 || r == a.rows) && (c == 0 || c == a.cols);
        Vec3 d = (1 - u) * (1 - v) * corner[g][0] + u * (1 - v) * corner[g][1] +
                 (1 - u) * v * corner[g][2] + u * v * corner[g][3];
        if (at_corner)
          d = corner[g][(r ? 2 : 0) + (c ? 1 : 0)];
        else
          d = glm::length(d) > 1e-6f ? glm::normalize(d) : scalp.normals[a.vertex(r, c)];
        dirs[size_t(r) * (a.cols + 1) + c] = d;
      }
  }
  return out;
}

std::vector<float> fallback_azimuths(const scalp::Scalp& scalp, const CornerDirections& corner,
                                     const Ellipse& e) {
  std::vector<float> out(corner.size(), 0.0f);
  for (size_t g = 0; g < corner.size(); ++g) {
    Vec2 mean(0);
    for (const Vec3& d : corner[g]) mean += Vec2(d.x, d.z);
    Vec3 centre(0);
    for (int k = 0; k < 4; ++k)
      centre += 0.25f * scalp.positions[corner_vertex(scalp.groups[g], k)];
    if (glm::length(mean) < 1e-4f) mean = Vec2(centre.x - e.axis.x, centre.z - e.axis.z);
    out[g] = std::atan2(mean.x, mean.y);
  }
  return out;
}

}  // namespace tressel::style
