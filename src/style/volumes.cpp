// Curly volumes (METHOD §1): one per hair quad, over the group's shared edge curves.
#include <algorithm>
#include <cmath>

#include "style/phases.h"

namespace tressel::style {

namespace {

/// How far apart the four corners of cell (r, c) comb: the smallest dot product
/// of their start directions' horizontal parts (a vertical direction combs the
/// way its group does).
float corner_agreement(const scalp::GroupArray& a, const std::vector<Vec3>& dirs, float azimuth,
                       int r, int c) {
  float min_dot = 1;
  std::array<Vec2, 4> h;
  const int cell[4][2] = {{r, c}, {r, c + 1}, {r + 1, c}, {r + 1, c + 1}};
  for (int i = 0; i < 4; ++i) {
    Vec3 d = dirs[size_t(cell[i][0]) * (a.cols + 1) + cell[i][1]];
    h[i] = Vec2(d.x, d.z);
    if (glm::length(h[i]) < 0.05f) h[i] = Vec2(std::sin(azimuth), std::cos(azimuth));
    h[i] = glm::normalize(h[i]);
  }
  for (int i = 0; i < 4; ++i)
    for (int j = i + 1; j < 4; ++j) min_dot = std::min(min_dot, glm::dot(h[i], h[j]));
  return min_dot;
}

}  // namespace

VolumeCorners assemble_volumes(const scalp::Scalp& scalp, const accel::MeshQuery& head,
                               const Ellipse& e, const StyleParams& params, const GroupPlan& plan,
                               const std::vector<std::vector<Vec3>>& directions,
                               const std::vector<float>& azimuth, CurvePool& pool, Styled& out) {
  std::vector<uint8_t> grows(scalp.sphere.quads.size(), 0);
  for (uint32_t q : scalp.hair_quads) grows[q] = 1;
  VolumeCorners corners_of;
  const float max_divergence = std::cos(radians(45.0f));
  for (size_t g = 0; g < scalp.groups.size(); ++g) {
    const auto& a = scalp.groups[g];
    for (int r = 0; r < a.rows; ++r)
      for (int c = 0; c < a.cols; ++c) {
        uint32_t q = a.quad(r, c);
        if (!grows[q]) continue;
        std::array<size_t, 4> idx{pool.at(g, a, r, c), pool.at(g, a, r, c + 1),
                                  pool.at(g, a, r + 1, c), pool.at(g, a, r + 1, c + 1)};
        std::array<uint32_t, 4> verts{a.vertex(r, c), a.vertex(r, c + 1), a.vertex(r + 1, c),
                                      a.vertex(r + 1, c + 1)};
        if (plan.sideburn_of[g] < 0 &&
            corner_agreement(a, directions[g], azimuth[g], r, c) < max_divergence) {
          // Curves of its own, combed along the quad's mean normal.
          Vec3 dir(0);
          for (int i = 0; i < 4; ++i) dir += scalp.normals[verts[i]];
          dir = glm::normalize(dir);
          bool rests = false;
          std::array<BodyContact, 4> body;
          std::vector<DrapeJob> drapes;
          for (int i = 0; i < 4; ++i) {
            const Vec3& P = scalp.positions[verts[i]];
            const float length = plan.style[g].length;
            pool.curves.push_back(edge_curve(head, e, params.clearance, P, dir, length, &body[i]));
            pool.group.push_back(g);
            pool.rest.push_back(Vec3(0));
            pool.draped.push_back(0);
            idx[i] = pool.curves.size() - 1;
            rests |= body[i].rests;
            drapes.push_back({idx[i], P, dir, length, 0, body[i].skipped || !body[i].touches});
          }
          if (rests) {  // the four are draped together, with one number of pieces
            int pieces = 0;
            for (const DrapeJob& d : drapes)
              pieces = std::max(pieces, fall_pieces(e, params.clearance, d.root, d.dir, d.length));
            for (DrapeJob& d : drapes) d.pieces = pieces;
            drape(head, e, params.clearance, drapes, pool);
          }
          ++out.own_curve_quads;
        }
        corners_of.push_back(idx);
        out.volume_quad.push_back(q);
        out.volume_group.push_back(uint32_t(g));
        out.volume_cell.push_back({r, c});
        out.volume_corners.push_back(verts);
        out.volume_area.push_back(scalp.quad_area(q));
        out.volume_density.push_back(plan.style[g].density);
        out.volume_color.push_back(plan.style[g].color);
        out.volume_curl.push_back(plan.style[g].curl);
        out.volume_frizz.push_back(plan.style[g].frizz);
      }
  }
  return corners_of;
}

}  // namespace tressel::style
