#include "core/bezier.h"

#include <gtest/gtest.h>

#include "core/rng.h"
#include "core/volume.h"

using namespace tressel;

namespace {
CubicBezier random_curve(Rng& rng) {
  CubicBezier c;
  for (auto& p : c.p) p = Vec3(rng.uniform(), rng.uniform(), rng.uniform()) * 4.0f - 2.0f;
  return c;
}
float dist(const Vec3& a, const Vec3& b) {
  return glm::length(a - b);
}
}  // namespace

TEST(Bezier, BernsteinMatchesDeCasteljau) {
  Rng rng(7);
  for (int k = 0; k < 200; ++k) {
    CubicBezier c = random_curve(rng);
    for (int i = 0; i <= 20; ++i) {
      float t = i / 20.0f;
      EXPECT_LT(dist(c.eval(t), de_casteljau(c, t)), 1e-5f);
    }
  }
}

TEST(Bezier, EndpointsInterpolateAndDerivativeMatchesFiniteDifference) {
  Rng rng(8);
  for (int k = 0; k < 100; ++k) {
    CubicBezier c = random_curve(rng);
    EXPECT_EQ(c.eval(0), c.p[0]);
    EXPECT_LT(dist(c.eval(1), c.p[3]), 1e-6f);
    EXPECT_LT(dist(c.derivative(0), 3.0f * (c.p[1] - c.p[0])), 1e-5f);
    for (float t : {0.1f, 0.37f, 0.8f}) {
      const float h = 1e-3f;
      Vec3 fd = (c.eval(t + h) - c.eval(t - h)) / (2 * h);
      EXPECT_LT(dist(fd, c.derivative(t)), 2e-3f * (1 + glm::length(fd)));
    }
  }
}

TEST(Bezier, SplitHalvesReproduceTheCurve) {
  Rng rng(9);
  for (int k = 0; k < 100; ++k) {
    CubicBezier c = random_curve(rng);
    float s = 0.05f + 0.9f * rng.uniform();
    auto [l, r] = c.split(s);
    EXPECT_LT(dist(l.p[3], r.p[0]), 1e-7f);
    for (int i = 0; i <= 16; ++i) {
      float t = i / 16.0f;
      EXPECT_LT(dist(l.eval(t), c.eval(s * t)), 1e-5f);
      EXPECT_LT(dist(r.eval(t), c.eval(s + (1 - s) * t)), 1e-5f);
    }
    // The halves meet with matching scaled tangents: the split is C1 in the original parameter.
    EXPECT_LT(dist(l.derivative(1) / s, r.derivative(0) / (1 - s)),
              1e-3f * (1 + glm::length(c.derivative(s))));
  }
}

TEST(Bezier, SubRangeReproducesTheCurve) {
  Rng rng(10);
  CubicBezier c = random_curve(rng);
  CubicBezier piece = c.sub(0.2f, 0.7f);
  for (int i = 0; i <= 10; ++i) {
    float t = i / 10.0f;
    EXPECT_LT(dist(piece.eval(t), c.eval(0.2f + 0.5f * t)), 1e-5f);
  }
}

TEST(Bezier, HullBoundsContainTheCurve) {
  Rng rng(11);
  for (int k = 0; k < 100; ++k) {
    CubicBezier c = random_curve(rng);
    Bounds3 b = c.bounds();
    for (int i = 0; i <= 50; ++i) EXPECT_TRUE(b.contains(c.eval(i / 50.0f), 1e-6f));
  }
}

TEST(Bezier, LengthOfAStraightCubicIsExact) {
  CubicBezier c{{Vec3(0), Vec3(1, 0, 0), Vec3(2, 0, 0), Vec3(3, 0, 0)}};
  EXPECT_NEAR(c.length(), 3.0f, 1e-5f);
}

TEST(Volume, HairChainIsTheBilinearBlendOfTheEdgeCurves) {
  Rng rng(12);
  CurlyVolume vol;
  for (auto& e : vol.edge) {
    e.points.resize(7);
    for (auto& p : e.points) p = Vec3(rng.uniform(), rng.uniform(), rng.uniform());
  }
  for (int k = 0; k < 20; ++k) {
    float u = rng.uniform(), v = rng.uniform();
    BezierChain h = vol.hair(u, v);
    ASSERT_EQ(h.segments(), 2);
    for (int i = 0; i <= 20; ++i) {
      float t = i / 20.0f;
      EXPECT_LT(dist(h.eval(t), vol.eval(u, v, t)), 1e-5f);
      EXPECT_LT(dist(h.derivative(t), vol.tangent(u, v, t)), 1e-4f);
    }
  }
  // Corners reproduce the edge curves exactly.
  EXPECT_EQ(vol.hair(0, 0).points, vol.edge[0].points);
  EXPECT_EQ(vol.hair(1, 1).points, vol.edge[3].points);
}
