#include "scalp/scalp.h"

#include <gtest/gtest.h>

#include <set>

#include "accel/accel.h"
#include "head/head.h"

using namespace tressel;

TEST(CubeSphere, CountsRadiusAndOrientation) {
  for (int n : {1, 2, 5, 20}) {
    scalp::CubeSphere cs = scalp::make_cube_sphere(n, 2.5f);
    EXPECT_EQ(cs.quads.size(), size_t(6 * n * n));
    EXPECT_EQ(cs.positions.size(), size_t(6 * n * n + 2));
    for (const Vec3& p : cs.positions) EXPECT_NEAR(glm::length(p), 2.5f, 1e-5f);
    for (const auto& q : cs.quads) {
      std::set<uint32_t> distinct(q.begin(), q.end());
      EXPECT_EQ(distinct.size(), 4u);
      Vec3 a = cs.positions[q[0]], b = cs.positions[q[1]], c = cs.positions[q[2]],
           d = cs.positions[q[3]];
      Vec3 normal = glm::cross(c - a, d - b);  // counter-clockwise from outside -> points outward
      EXPECT_GT(glm::dot(normal, a + b + c + d), 0.0f);
    }
  }
}

TEST(CubeSphere, EveryEdgeIsSharedByExactlyTwoQuads) {
  scalp::CubeSphere cs = scalp::make_cube_sphere(6);
  std::map<std::pair<uint32_t, uint32_t>, int> edges;
  for (const auto& q : cs.quads)
    for (int k = 0; k < 4; ++k) {
      uint32_t a = q[k], b = q[(k + 1) % 4];
      edges[{std::min(a, b), std::max(a, b)}]++;
    }
  for (const auto& [e, count] : edges) EXPECT_EQ(count, 2);
}

TEST(CubeSphere, EqualAngleGridOnTheTopFace) {
  // METHOD 2.1: p_ij = R (tan a_i, 1, tan b_j) / k on the top face; the centre vertex of an even
  // grid is the pole.
  scalp::CubeSphere cs = scalp::make_cube_sphere(4, 1.0f);
  bool found_pole = false;
  for (const Vec3& p : cs.positions) found_pole |= glm::length(p - Vec3(0, 1, 0)) < 1e-6f;
  EXPECT_TRUE(found_pole);
}

TEST(Scalp, ProjectedVerticesLieOnTheHead) {
  TriMesh head = head::make_procedural_head({96});
  accel::Device device;
  accel::MeshQuery query(device, head);
  scalp::ScalpParams params;
  params.subdivisions = 12;
  params.no_hair.spheres.clear();
  scalp::Scalp s = scalp::build_scalp(params, query);
  const float size = glm::length(head.bounds().extent());
  ASSERT_FALSE(s.hair_quads.empty());
  for (size_t v = 0; v < s.positions.size(); ++v) {
    ASSERT_TRUE(s.projected[v]);
    Vec3 cp = query.closest_point(s.positions[v]);
    EXPECT_LT(glm::length(cp - s.positions[v]), 1e-4f * size);
    // Central projection keeps the direction of the sphere vertex.
    Vec3 d = glm::normalize(s.positions[v] - s.center);
    EXPECT_GT(glm::dot(d, s.directions[v]), 0.99999f);
  }
}
