// Each phase of style::build (src/style/phases.h) on its own, on the default
// scene's head and scalp; each test can fail.
#include <gtest/gtest.h>

#include <cmath>

#include "core/error.h"
#include "core/rng.h"
#include "core/volume.h"
#include "scene/model.h"
#include "scene/validate.h"
#include "style/phases.h"

using namespace tressel;
using namespace tressel::style;

namespace {

/// The default scene's head and scalp, modeled once for all tests here.
struct Fixture {
  accel::Device device;
  scene::Scene sc = scene::default_scene();
  scene::Model m;
  std::unique_ptr<accel::MeshQuery> head;
  Fixture() {
    m = scene::build_model(sc, device, scene::Stage::scalp);
    head = std::make_unique<accel::MeshQuery>(device, m.head);
  }
  const scalp::Scalp& scalp() const { return m.scalp; }
  size_t group(const std::string& name) const {
    for (size_t g = 0; g < m.scalp.groups.size(); ++g)
      if (m.scalp.groups[g].name == name) return g;
    ADD_FAILURE() << "no group " << name;
    return 0;
  }
};

Fixture& fixture() {
  static Fixture f;
  return f;
}

/// The corner directions after every operation of the scene's style.
CornerDirections styled_corners(const Fixture& f, const GroupPlan& plan) {
  CornerDirections c = corner_directions(f.scalp(), plan);
  apply_whorls(f.sc.style.whorls, plan, c);
  apply_partings(f.scalp(), f.sc.style, plan, c);
  perturb_directions(f.sc.style.perturb, f.sc.seed, c);
  return c;
}

float angle_deg(const Vec3& a, const Vec3& b) {
  float c = glm::dot(glm::normalize(a), glm::normalize(b));
  return degrees(std::acos(std::clamp(c, -1.0f, 1.0f)));
}

}  // namespace

TEST(StylePhases, NamesResolveAndUnknownOnesListTheGroups) {
  Fixture& f = fixture();
  StyleParams p = f.sc.style;
  GroupPlan plan = resolve_groups(f.scalp(), p);
  ASSERT_EQ(plan.style.size(), f.scalp().groups.size());
  size_t fl = f.group("forehead_left");
  EXPECT_EQ(plan.style[fl].length, p.groups.at("forehead_left").length);
  for (size_t k = 0; k < p.cuts.size(); ++k)
    for (const auto& name : p.cuts[k].groups) EXPECT_EQ(plan.in_cut[k][f.group(name)], 1);
  p.whorls.push_back({{"no_such_group"}, 1.0f});
  try {
    resolve_groups(f.scalp(), p);
    FAIL() << "an unknown group must fail the check";
  } catch (const std::logic_error& e) {
    std::string msg = e.what();
    EXPECT_NE(msg.find("'no_such_group'"), std::string::npos) << msg;
    EXPECT_NE(msg.find("crown_left"), std::string::npos) << "lists the groups: " << msg;
  }
  // Users get the same finding located, from scene::validate_style_names.
  scene::Scene sc = f.sc;
  sc.style = p;
  std::vector<std::string> names;
  for (const auto& g : f.scalp().groups) names.push_back(g.name);
  try {
    scene::validate_style_names(sc, names);
    FAIL() << "an unknown group must be an error";
  } catch (const InputError& e) {
    std::string msg = e.what();
    EXPECT_NE(msg.find("/style/whorls/" + std::to_string(p.whorls.size() - 1) + "/groups/0"),
              std::string::npos)
        << msg;
  }
}

TEST(StylePhases, CornerDirectionsAreTheNormalsTurnedByTheGroupRotation) {
  Fixture& f = fixture();
  StyleParams p = f.sc.style;
  p.groups.clear();
  GroupPlan plan = resolve_groups(f.scalp(), p);
  CornerDirections d = corner_directions(f.scalp(), plan);
  for (size_t g = 0; g < d.size(); ++g)
    for (int k = 0; k < 4; ++k)
      EXPECT_LT(angle_deg(d[g][k], f.scalp().normals[corner_vertex(f.scalp().groups[g], k)]),
                0.05f);
  // 30 degrees about the vertical turns the horizontal part by 30 degrees.
  size_t g = f.group("back_upper_left");
  plan.style[g].corner_rotation_deg[0] = Vec2(30, 0);
  CornerDirections r = corner_directions(f.scalp(), plan);
  Vec3 a = d[g][0], b = r[g][0];
  EXPECT_NEAR(angle_deg(Vec3(a.x, 0, a.z), Vec3(b.x, 0, b.z)), 30.0f, 0.05f);
  EXPECT_NEAR(a.y, b.y, 1e-5f);
}

TEST(StylePhases, WhorlOfAmountOneMakesTheCornerAzimuthsEqual) {
  Fixture& f = fixture();
  StyleParams p = f.sc.style;
  GroupPlan plan = resolve_groups(f.scalp(), p);
  CornerDirections d = corner_directions(f.scalp(), plan);
  size_t g = f.group("crown_left");
  apply_whorls({{{"crown_left"}, 1.0f}}, plan, d);
  float az0 = std::atan2(d[g][0].x, d[g][0].z);
  for (int k = 1; k < 4; ++k)
    EXPECT_NEAR(std::remainder(std::atan2(d[g][k].x, d[g][k].z) - az0, 2 * kPi), 0.0f, 1e-4f);
}

TEST(StylePhases, PartingTurnsTheFrontCornersOnTheLineOnly) {
  Fixture& f = fixture();
  StyleParams p = f.sc.style;
  p.partings = {{"top_front_left", "top_front_right", 90.0f, 0.0f}};
  p.lifts.clear();
  GroupPlan plan = resolve_groups(f.scalp(), p);
  CornerDirections before = corner_directions(f.scalp(), plan), after = before;
  apply_partings(f.scalp(), p, plan, after);
  for (size_t g : {f.group("top_front_left"), f.group("top_front_right")}) {
    int turned90 = 0, kept = 0;
    for (int k = 0; k < 4; ++k) {
      float a = angle_deg(before[g][k], after[g][k]);
      turned90 += a > 60.0f && a < 90.1f;  // 90 about the line, which is not quite normal to it
      kept += a < 0.1f;
    }
    EXPECT_EQ(turned90, 1) << f.scalp().groups[g].name;
    EXPECT_EQ(kept, 3) << f.scalp().groups[g].name;
  }
  p.partings = {{"top_front_left", "back_lower_right", 90.0f, 0.0f}};
  EXPECT_THROW(apply_partings(f.scalp(), p, plan, after), InputError)
      << "groups that share no line";
}

TEST(StylePhases, PerturbationIsSeededAndBounded) {
  Fixture& f = fixture();
  GroupPlan plan = resolve_groups(f.scalp(), f.sc.style);
  CornerDirections d0 = corner_directions(f.scalp(), plan), a = d0, b = d0, c = d0;
  perturb_directions({5.0f, 0.0f}, 7, a);
  perturb_directions({5.0f, 0.0f}, 7, b);
  perturb_directions({5.0f, 0.0f}, 8, c);
  bool differs = false;
  for (size_t g = 0; g < d0.size(); ++g)
    for (int k = 0; k < 4; ++k) {
      EXPECT_EQ(a[g][k], b[g][k]);
      EXPECT_LE(angle_deg(d0[g][k], a[g][k]), 5.0f + 1e-3f);
      differs |= a[g][k] != c[g][k];
    }
  EXPECT_TRUE(differs) << "another seed, other directions";
}

TEST(StylePhases, InterpolationKeepsCornersAndGivesUnitDirections) {
  Fixture& f = fixture();
  GroupPlan plan = resolve_groups(f.scalp(), f.sc.style);
  CornerDirections c = corner_directions(f.scalp(), plan);
  auto dirs = interpolate(f.scalp(), c);
  for (size_t g = 0; g < dirs.size(); ++g) {
    const auto& a = f.scalp().groups[g];
    ASSERT_EQ(dirs[g].size(), size_t(a.rows + 1) * (a.cols + 1));
    EXPECT_EQ(dirs[g].front(), c[g][0]);
    EXPECT_EQ(dirs[g].back(), c[g][3]);
    for (const Vec3& d : dirs[g]) EXPECT_NEAR(glm::length(d), 1.0f, 1e-5f);
  }
}

TEST(StylePhases, EdgeCurvesStartAtTheirVertexAndKeepTheClearance) {
  Fixture& f = fixture();
  const StyleParams& p = f.sc.style;
  GroupPlan plan = resolve_groups(f.scalp(), p);
  CornerDirections c = styled_corners(f, plan);
  auto dirs = interpolate(f.scalp(), c);
  Ellipse e = fit_ellipse(*f.head, f.scalp().center);
  CurvePool pool =
      edge_curves(f.scalp(), *f.head, e, p, plan, dirs, fallback_azimuths(f.scalp(), c, e), 1);
  size_t bad = 0, n = 0;
  float worst = 0;
  for (size_t g = 0; g < f.scalp().groups.size(); ++g) {
    const auto& a = f.scalp().groups[g];
    for (int r = 0; r <= a.rows; ++r)
      for (int col = 0; col <= a.cols; ++col) {
        const BezierChain& curve = pool.curves[pool.at(g, a, r, col)];
        EXPECT_LT(glm::length(curve.points[0] - f.scalp().positions[a.vertex(r, col)]), 1e-5f);
        if (plan.sideburn_of[g] >= 0) continue;
        for (int k = 1; k <= 32; ++k) {
          Vec3 x = curve.eval(k / 32.0f), normal;
          float deficit = required_clearance(p.clearance, x, curve.points[0]) -
                          signed_distance(*f.head, x, &normal);
          bad += deficit > 1e-5f;  // float slack only: the push loop converges
          worst = std::max(worst, deficit);
          ++n;
        }
      }
  }
  // Before the pushes were sized for the sample they are for (moved_fraction), 531
  // of the 1,370 curves ran out of rounds with deficits up to 1e-3 left.
  EXPECT_EQ(bad, 0u) << "of " << n << " samples, worst deficit " << worst;
}

TEST(StylePhases, MovedFractionIsHowFarAPointMovesWithTheRootFixed) {
  // Moving every control point but the root by v moves the point at t by
  // moved_fraction(t) v: on the first segment the root's Bernstein weight stays.
  BezierChain c;
  for (int i = 0; i < 7; ++i) c.points.push_back(Vec3(0.1f * i, std::sin(float(i)), 0.3f * i * i));
  BezierChain moved = c;
  const Vec3 v(0.02f, -0.05f, 0.01f);
  for (size_t i = 1; i < moved.points.size(); ++i) moved.points[i] += v;
  for (float t : {1 / 32.0f, 0.1f, 0.3f, 0.5f, 0.75f, 1.0f}) {
    const Vec3 d = moved.eval(t) - c.eval(t);
    EXPECT_NEAR(glm::length(d - moved_fraction(c.segments(), t) * v), 0.0f, 1e-6f) << t;
  }
  EXPECT_FLOAT_EQ(moved_fraction(2, 0.25f), 1 - 0.125f);
  EXPECT_FLOAT_EQ(moved_fraction(2, 0.75f), 1.0f);
}

TEST(StylePhases, CappedQueriesAgreeWithTheFullOneWhereTheHeadIsNear) {
  // closest_point_within gives closest_point's answer when the head is within
  // the cap and nothing beyond it; probe_distance is exact there, a bound of
  // `cap` outside, and falls back to the full query where `lower` cannot rule
  // out the inside.
  Fixture& f = fixture();
  const accel::MeshQuery& head = *f.head;
  Rng rng(7, 1);
  const float cap = 0.08f;
  int near = 0, far = 0, inside = 0;
  for (int i = 0; i < 2000; ++i) {
    Vec3 dir =
        glm::normalize(Vec3(rng.uniform() - 0.5f, rng.uniform() - 0.5f, rng.uniform() - 0.5f));
    Vec3 x = dir * (0.6f + 0.8f * rng.uniform());
    uint32_t tri_full = 0, tri_cap = 0;
    Vec3 n_full, n_cap, n_probe;
    Vec3 cp = head.closest_point(x, &tri_full, &n_full);
    float sd = signed_distance(head, x, &n_full);
    auto within = head.closest_point_within(x, cap, &tri_cap, &n_cap);
    if (glm::length(x - cp) <= cap * 0.999f) {
      ASSERT_TRUE(within.has_value()) << "at distance " << glm::length(x - cp);
      EXPECT_EQ(*within, cp);
      EXPECT_EQ(tri_cap, tri_full);
      EXPECT_EQ(n_cap, n_full);
    } else if (glm::length(x - cp) > cap * 1.001f) {
      EXPECT_FALSE(within.has_value());
    }
    // A lower bound that rules out the inside only where the point is outside.
    Probe p = probe_distance(head, x, cap, sd > 0 ? sd - 0.01f : -INFINITY, &n_probe);
    if (std::abs(sd) < cap * 0.999f || sd < 0) {
      EXPECT_TRUE(p.exact);
      EXPECT_EQ(p.sd, sd);
      EXPECT_EQ(n_probe, n_full);
      ++(sd < 0 ? inside : near);
    } else if (sd > cap * 1.001f) {
      EXPECT_FALSE(p.exact);
      EXPECT_EQ(p.sd, cap);
      EXPECT_LE(p.sd, sd);
      ++far;
    }
  }
  EXPECT_GT(near, 50);
  EXPECT_GT(far, 50);
  EXPECT_GT(inside, 50);
}

TEST(StylePhases, VolumesOnePerHairQuadOverTheGroupsCurves) {
  Fixture& f = fixture();
  const StyleParams& p = f.sc.style;
  GroupPlan plan = resolve_groups(f.scalp(), p);
  CornerDirections c = styled_corners(f, plan);
  auto dirs = interpolate(f.scalp(), c);
  Ellipse e = fit_ellipse(*f.head, f.scalp().center);
  auto az = fallback_azimuths(f.scalp(), c, e);
  CurvePool pool = edge_curves(f.scalp(), *f.head, e, p, plan, dirs, az, 1);
  Styled out;
  VolumeCorners corners = assemble_volumes(f.scalp(), *f.head, e, p, plan, dirs, az, pool, out);
  ASSERT_EQ(corners.size(), f.scalp().hair_quads.size());
  ASSERT_EQ(out.volume_quad.size(), corners.size());
  for (size_t q = 0; q < corners.size(); ++q) {
    size_t g = out.volume_group[q];
    auto [r, col] = out.volume_cell[q];
    const auto& a = f.scalp().groups[g];
    EXPECT_EQ(corners[q][0], pool.at(g, a, r, col));
    EXPECT_EQ(corners[q][3], pool.at(g, a, r + 1, col + 1));
    for (int i = 0; i < 4; ++i)
      EXPECT_LT(glm::length(pool.curves[corners[q][i]].points[0] -
                            f.scalp().positions[out.volume_corners[q][i]]),
                1e-5f);
  }
}

TEST(StylePhases, ClearancePassesLeaveNoVolumeToPush) {
  // Two corner curves pass the head's side close, two far: the blend between
  // them dips inside until the passes push the pair out.
  Fixture& f = fixture();
  const accel::MeshQuery& head = *f.head;
  Vec3 side = head.outermost_hit(Vec3(0), Vec3(1, 0, 0)).value();
  auto straight = [](Vec3 a, Vec3 b) {
    BezierChain c;
    c.points = {a, glm::mix(a, b, 1 / 3.0f), glm::mix(a, b, 2 / 3.0f), b};
    return c;
  };
  // Roots well above and below the side point, curves crossing through the head there.
  const Vec3 up_front = side + Vec3(0.05f, 0.4f, 0.1f), up_back = side + Vec3(0.05f, 0.4f, -0.1f);
  std::vector<BezierChain> pool{straight(up_front, side + Vec3(0.05f, -0.4f, 0.1f)),
                                straight(up_back, side + Vec3(0.05f, -0.4f, -0.1f)),
                                straight(up_front, side + Vec3(-0.2f, 0.0f, 0.1f)),
                                straight(up_back, side + Vec3(-0.2f, 0.0f, -0.1f))};
  VolumeCorners corners{{0, 1, 2, 3}};
  ClearanceCheck check{head, corners, {0.015f}};
  std::vector<uint8_t> all(1, 1);
  ASSERT_NE(measure_pushes(check, pool, all)[0], Vec3(0)) << "the test volume must need a push";
  keep_interior_clearance(check, pool, all);
  EXPECT_EQ(measure_pushes(check, pool, all)[0], Vec3(0));
}

TEST(StylePhases, ApplyPushesTakesTheLargestPushOfASharedCurve) {
  BezierChain c;
  c.points = {Vec3(0), Vec3(0, -1, 0), Vec3(0, -2, 0), Vec3(0, -3, 0)};
  std::vector<BezierChain> pool(5, c);
  VolumeCorners corners{{0, 1, 2, 3}, {1, 2, 3, 4}};
  auto again = apply_pushes(corners, {Vec3(0.1f, 0, 0), Vec3(0, 0, 0.3f)}, pool);
  EXPECT_EQ(pool[0].points[1], c.points[1] + Vec3(0.1f, 0, 0));
  EXPECT_EQ(pool[2].points[1], c.points[1] + Vec3(0, 0, 0.3f));
  EXPECT_EQ(pool[2].points[0], c.points[0]) << "roots stay on the scalp";
  EXPECT_EQ(again, (std::vector<uint8_t>{1, 1}));
  EXPECT_TRUE(apply_pushes(corners, {Vec3(0), Vec3(0)}, pool).empty());
}

TEST(StylePhases, TrimCutsAtThePlaneAndCurlsC1) {
  Fixture& f = fixture();
  StyleParams p;
  p.cuts.push_back({{"crown_left"}, CutKind::plane, Vec3(0, -0.5f, 0), Vec3(0, 1, 0)});
  p.tip_curls.push_back({{"crown_right"}, 0.5f, 0.3f});
  GroupPlan plan = resolve_groups(f.scalp(), p);
  size_t gl = f.group("crown_left"), gr = f.group("crown_right");
  BezierChain c;
  c.points = {Vec3(0.5f, 0.5f, 0), Vec3(0.6f, 0.0f, 0), Vec3(0.6f, -0.5f, 0), Vec3(0.6f, -1.0f, 0)};
  Trim trim{p, plan, fit_ellipse(*f.head, f.scalp().center), {gl, gr, f.group("nape_left")}};
  std::vector<size_t> reached(1, 0);
  auto out = trim.apply({c, c, c}, &reached);
  EXPECT_EQ(reached[0], 1u);
  EXPECT_NEAR(out[0].points.back().y, -0.5f, 1e-4f);
  EXPECT_EQ(out[0].segments(), c.segments());
  ASSERT_EQ(out[1].segments(), c.segments() + 1);
  Vec3 in = out[1].points[3] - out[1].points[2], outh = out[1].points[4] - out[1].points[3];
  EXPECT_LT(glm::length(in - outh), 1e-5f) << "the curl joins C1";
  EXPECT_EQ(out[2].points, c.points) << "other groups are untouched";
}

TEST(StylePhases, BuildTimesEveryPhase) {
  Fixture& f = fixture();
  Styled s = build(f.scalp(), *f.head, f.sc.style, f.sc.seed);
  std::vector<std::string> names;
  for (const auto& p : s.phases) {
    names.push_back(p.name);
    EXPECT_GE(p.seconds, 0.0);
  }
  EXPECT_EQ(names,
            (std::vector<std::string>{"ellipse", "names", "directions", "interpolation",
                                      "edge curves", "volumes", "clearance", "cuts and curls"}));
}

TEST(StylePhases, ModelTimesHeadScalpEveryStylePhaseAndHair) {
  accel::Device device;
  scene::Scene sc = scene::default_scene();
  sc.hair.count = 1000;
  scene::Model m = scene::build_model(sc, device);
  std::vector<std::string> names;
  double sum = 0;
  for (const auto& p : m.phases) {
    names.push_back(p.name);
    sum += p.seconds;
  }
  ASSERT_EQ(names.size(), 2 + m.styled.phases.size() + 1);
  EXPECT_EQ(names.front(), "head");
  EXPECT_EQ(names[1], "scalp");
  EXPECT_EQ(names[2], "style: ellipse");
  EXPECT_EQ(names.back(), "hair");
  EXPECT_NEAR(sum, m.total_seconds(), 1e-3 + 0.05 * m.total_seconds());
}
