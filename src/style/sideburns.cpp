// Sideburns (METHOD §4): hair lying flat against the face, combed straight down.
#include "style/phases.h"

namespace tressel::style {

BezierChain sideburn_curve(const accel::MeshQuery& head, const Vec3& P, const Vec3& N, float length,
                           float clearance) {
  Vec3 down = Vec3(0, -1, 0) - N * glm::dot(Vec3(0, -1, 0), N);
  down = glm::length(down) > 1e-4f ? glm::normalize(down) : Vec3(0, -1, 0);
  BezierChain c;
  c.points.push_back(P);
  Vec3 x = P;
  for (int k = 1; k <= 6; ++k) {
    // March along the surface: step down, project back onto the head, lift by the clearance.
    Vec3 n;
    Vec3 cp = head.closest_point(x + down * (length / 6), nullptr, &n);
    x = cp + n * clearance;
    Vec3 d2 = Vec3(0, -1, 0) - n * glm::dot(Vec3(0, -1, 0), n);
    if (glm::length(d2) > 1e-4f) down = glm::normalize(d2);
    c.points.push_back(x);
  }
  // Make it C1 at the join: the two handles around point 3 must be collinear and equal.
  Vec3 j = c.points[3];
  Vec3 h = 0.5f * (c.points[4] - c.points[2]);
  c.points[2] = j - 0.5f * h;
  c.points[4] = j + 0.5f * h;
  return c;
}

}  // namespace tressel::style
