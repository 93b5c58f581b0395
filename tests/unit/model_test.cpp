// Properties of the modeled hair on the built-in default scene.
#include "scene/model.h"

#include <gtest/gtest.h>

#include "style/style.h"

using namespace tressel;

namespace {
struct Built {
  scene::Scene scene = scene::default_scene();
  accel::Device device;
  scene::Model model = scene::build_model(scene, device);
};
const Built& built() {
  static Built b;
  return b;
}
}  // namespace

TEST(Model, DefaultHas40600HairsInAbout1000Volumes) {
  const auto& m = built().model;
  EXPECT_EQ(m.strands.size(), 40600u);
  EXPECT_GT(m.styled.volumes.size(), 800u);
  EXPECT_LT(m.styled.volumes.size(), 1500u);
  EXPECT_GE(m.strands.segments(), 2 * m.strands.size());
}

TEST(Model, AllocationIsProportionalToAreaAndExact) {
  std::vector<float> area{1, 2, 3, 0, 4};
  auto n = hair::allocate_by_area(area, 1001);
  EXPECT_EQ(n[0] + n[1] + n[2] + n[3] + n[4], 1001u);
  EXPECT_EQ(n[3], 0u);
  EXPECT_NEAR(double(n[4]) / n[0], 4.0, 0.05);
}

TEST(Model, RootsLieOnTheirScalpQuad) {
  const auto& m = built().model;
  const auto& P = m.scalp.positions;
  for (size_t h = 0; h < m.strands.size(); h += 7) {
    uint32_t vol = m.strands.volume[h];
    const auto& c = m.styled.volume_corners[vol];  // edge[0..3]: (u,v) = (0,0), (1,0), (0,1), (1,1)
    Vec2 uv = m.strands.uv[h];
    Vec3 expected = (1 - uv.x) * (1 - uv.y) * P[c[0]] + uv.x * (1 - uv.y) * P[c[1]] +
                    (1 - uv.x) * uv.y * P[c[2]] + uv.x * uv.y * P[c[3]];
    EXPECT_LT(glm::length(m.strands.points[m.strands.offset[h]] - expected), 1e-5f) << "hair " << h;
  }
}

TEST(Model, EdgeCurvesOfTheModelAreC1AtTheJoin) {
  style::Ellipse e;
  e.a = 0.8f, e.b = 1.0f, e.yc = 0.0f;
  for (float elev : {-0.5f, 0.0f, 0.3f, 0.7f, 0.95f})
    for (float len : {0.2f, 0.8f, 2.5f}) {
      Vec3 dir = glm::normalize(
          Vec3(0.6f * std::sqrt(1 - elev * elev), elev, 0.8f * std::sqrt(1 - elev * elev)));
      BezierChain c = style::model_curve(e, dir, len, 0.03f);
      ASSERT_EQ(c.segments(), 2);
      Vec3 d0 = c.segment(0).derivative(1), d1 = c.segment(1).derivative(0);
      EXPECT_LT(glm::length(d0 - d1), 1e-4f * (1 + glm::length(d0)))
          << "elev " << elev << " len " << len;
      EXPECT_NEAR(c.length(), len, 0.02f * len) << "elev " << elev;
    }
}

TEST(Model, SameSeedSameHairOtherSeedOtherHair) {
  const auto& b = built();
  hair::Strands again =
      hair::make_strands(b.model.styled, b.scene.hair, b.scene.seed, b.scene.style.perturb.tip);
  EXPECT_EQ(again.points, b.model.strands.points);
  hair::Strands other =
      hair::make_strands(b.model.styled, b.scene.hair, b.scene.seed + 1, b.scene.style.perturb.tip);
  EXPECT_NE(other.points, b.model.strands.points);
}
