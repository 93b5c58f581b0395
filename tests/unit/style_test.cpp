// Properties of the hairstyling operations (METHOD §3-§4); each can fail.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <fstream>
#include <map>

#include "core/error.h"
#include "core/rng.h"
#include "scene/model.h"

using namespace tressel;

namespace {

scene::Model model_of(const scene::Scene& sc) {
  accel::Device device;
  return scene::build_model(sc, device);
}

/// The default scene with no style operations: plain group interpolation.
// The procedural head: these tests measure regions of its known geometry (the face box).
scene::Scene plain() {
  scene::Scene sc = scene::default_scene();
  sc.head.source = scene::HeadSource::procedural;
  sc.scalp.no_hair.spheres = {{Vec3(0.99f, 0.02f, -0.11f), 0.22f},
                              {Vec3(-0.99f, 0.02f, -0.11f), 0.22f}};
  sc.style.whorls.clear();
  sc.style.partings.clear();
  sc.style.lifts.clear();
  sc.style.cuts.clear();
  sc.style.sideburns.clear();
  sc.style.tip_curls.clear();
  sc.style.perturb = {0.0f, 0.0f};
  sc.hair.count = 8000;
  return sc;
}

size_t group_index(const scene::Model& m, const std::string& name) {
  for (size_t g = 0; g < m.scalp.groups.size(); ++g)
    if (m.scalp.groups[g].name == name) return g;
  ADD_FAILURE() << "no group " << name;
  return 0;
}

/// Hair points more than 0.1 from their root (past the root ramp) must keep
/// half the clearance of their group; 0.3 of it is asserted, the rest is the
/// margin for hairs between the samples the style checks (a sharp ear).
void expect_outside(const scene::Model& m, const scene::Scene& sc, const char* what) {
  accel::Device device;
  accel::MeshQuery q(device, m.head);
  size_t bad = 0, n = 0;
  float worst = INFINITY;
  for (size_t h = 0; h < m.strands.size(); h += 2) {
    size_t g = m.styled.volume_group[m.strands.volume[h]];
    float need = 0.3f * sc.style.clearance;
    for (const auto& sb : sc.style.sideburns)
      for (const auto& name : sb.groups)
        if (name == m.scalp.groups[g].name) need = 0.3f * sb.clearance;
    BezierChain c = m.strands.chain(h);
    for (int k = 0; k <= 32; ++k) {
      Vec3 x = c.eval(k / 32.0f);
      if (glm::length(x - c.points[0]) < 0.1f) continue;
      float d = q.signed_distance(x);
      worst = std::min(worst, d);
      bad += d < need;
      ++n;
    }
  }
  EXPECT_EQ(bad, 0u) << what << ": " << bad << " of " << n << " samples too close; closest "
                     << worst;
}

}  // namespace

TEST(Style, InterpolationReproducesCornersAndQuadsShareEdgeCurves) {
  scene::Scene sc = scene::default_scene();
  scene::Model m = model_of(sc);
  const auto& st = m.styled;
  EXPECT_EQ(st.own_curve_quads, 0u) << "the default style needs no fallback curves";
  for (size_t g = 0; g < m.scalp.groups.size(); ++g) {
    const auto& a = m.scalp.groups[g];
    const auto& d = st.directions[g];
    EXPECT_EQ(d[0], st.corner_directions[g][0]);
    EXPECT_EQ(d[a.cols], st.corner_directions[g][1]);
    EXPECT_EQ(d[size_t(a.rows) * (a.cols + 1)], st.corner_directions[g][2]);
    EXPECT_EQ(d[size_t(a.rows) * (a.cols + 1) + a.cols], st.corner_directions[g][3]);
  }
  // Without operations the corner directions are the scalp normals.
  scene::Model p = model_of(plain());
  for (size_t g = 0; g < p.scalp.groups.size(); ++g)
    for (int k = 0; k < 4; ++k) {
      const auto& a = p.scalp.groups[g];
      uint32_t v = a.vertex(k < 2 ? 0 : a.rows, (k & 1) ? a.cols : 0);
      EXPECT_LT(glm::length(p.styled.corner_directions[g][k] - p.scalp.normals[v]), 1e-6f);
    }
  // Neighbouring volumes of one group share their edge curves bit for bit.
  std::map<std::tuple<uint32_t, int, int>, size_t> at;
  for (size_t v = 0; v < st.volumes.size(); ++v)
    at[{st.volume_group[v], st.volume_cell[v][0], st.volume_cell[v][1]}] = v;
  size_t shared = 0;
  for (const auto& [key, v] : at) {
    auto [g, r, c] = key;
    if (auto it = at.find({g, r, c + 1}); it != at.end()) {
      EXPECT_EQ(st.volumes[v].edge[1].points, st.volumes[it->second].edge[0].points);
      EXPECT_EQ(st.volumes[v].edge[3].points, st.volumes[it->second].edge[2].points);
      ++shared;
    }
    if (auto it = at.find({g, r + 1, c}); it != at.end()) {
      EXPECT_EQ(st.volumes[v].edge[2].points, st.volumes[it->second].edge[0].points);
      EXPECT_EQ(st.volumes[v].edge[3].points, st.volumes[it->second].edge[1].points);
      ++shared;
    }
  }
  EXPECT_GT(shared, 1500u);
}

TEST(Style, HairKeepsItsClearanceOnTheProceduralHead) {
  scene::Scene sc = scene::default_scene();
  sc.hair.count = 16000;
  expect_outside(model_of(sc), sc, "default style");
  scene::Scene curls = sc;
  curls.style.tip_curls = {{{"back_lower_left", "back_lower_right", "side_left_back"}, 0.6f, 0.4f}};
  expect_outside(model_of(curls), curls, "tip curls inward");
}

TEST(Style, HairKeepsItsClearanceOnTheScannedHead) {
  scene::Scene sc =
      scene::load_scene(std::string(TRESSEL_SOURCE_DIR) + "/scenes/scanned_head.json");
  ASSERT_TRUE(std::ifstream(scene::resolve_path(sc, sc.head.path)).good())
      << "the shipped scanned head is missing: " << scene::resolve_path(sc, sc.head.path);
  sc.hair.count = 12000;
  expect_outside(model_of(sc), sc, "scanned head");
}

TEST(Style, TipCurlJoinsC1) {
  scene::Scene sc = plain();
  sc.style.tip_curls = {{{"back_lower_left", "back_lower_right"}, 0.5f, 0.4f},
                        {{"side_left_back"}, -0.4f, 0.3f}};
  scene::Model m = model_of(sc);
  size_t curled = 0;
  for (size_t h = 0; h < m.strands.size(); ++h) {
    BezierChain c = m.strands.chain(h);
    const std::string& g = m.scalp.groups[m.styled.volume_group[m.strands.volume[h]]].name;
    bool expect_curl = g == "back_lower_left" || g == "back_lower_right" || g == "side_left_back";
    ASSERT_EQ(c.segments(), expect_curl ? 3 : 2) << g;
    if (!expect_curl) continue;
    ++curled;
    CubicBezier a = c.segment(1), b = c.segment(2);
    EXPECT_LT(glm::length(a.eval(1) - b.eval(0)), 1e-6f);
    Vec3 ta = glm::normalize(a.derivative(1)), tb = glm::normalize(b.derivative(0));
    EXPECT_LT(degrees(std::acos(std::min(1.0f, glm::dot(ta, tb)))), 0.5f) << "hair " << h;
  }
  EXPECT_GT(curled, 500u);
}

TEST(Style, CutChainKeepsTheCurveOnItsRange) {
  Rng rng(5);
  for (int k = 0; k < 200; ++k) {
    BezierChain c;
    for (int i = 0; i < 7; ++i)
      c.points.push_back(Vec3(rng.uniform(), rng.uniform(), rng.uniform()) * 2.0f);
    float t = 0.02f + 0.96f * rng.uniform();
    std::vector<std::pair<float, float>> ranges;
    BezierChain kept = style::cut_chain(c, t, &ranges);
    ASSERT_EQ(kept.segments(), 2);
    EXPECT_LT(glm::length(kept.points.back() - c.eval(t)), 1e-6f);
    for (int s = 0; s < 2; ++s)
      for (int i = 0; i <= 10; ++i) {
        float tau = i / 10.0f;
        float orig = ranges[s].first + tau * (ranges[s].second - ranges[s].first);
        EXPECT_LT(glm::length(kept.segment(s).eval(tau) - c.eval(orig)), 1e-6f);
      }
  }
}

TEST(Style, CutsEndOnThePlaneAngleOrLength) {
  scene::Scene base = plain();
  base.hair.count = 4000;
  const std::vector<std::string> fringe{"top_front_left", "top_front_right", "forehead_left",
                                        "forehead_right"};

  scene::Scene plane = base;
  style::Cut cp;
  cp.groups = fringe;
  cp.kind = style::CutKind::plane;
  cp.point = Vec3(0, 0.35f, 0);
  cp.normal = Vec3(0, 1, 0);
  plane.style.cuts = {cp};
  scene::Model m = model_of(plane);
  size_t on_plane = 0;
  for (size_t h = 0; h < m.strands.size(); ++h) {
    const std::string& g = m.scalp.groups[m.styled.volume_group[m.strands.volume[h]]].name;
    if (std::find(fringe.begin(), fringe.end(), g) == fringe.end()) continue;
    Vec3 tip = m.strands.points[m.strands.offset[h + 1] - 1];
    // Where all four edge curves of a volume were cut, every hair of it ends on
    // the plane: the bilinear blend of points on a plane lies on it.
    uint32_t v = m.strands.volume[h];
    bool all_cut = true;
    for (int e = 0; e < 4; ++e)
      all_cut &= m.styled.volumes[v].edge[e].points != m.styled.uncut_volumes[v].edge[e].points;
    if (!all_cut) continue;
    EXPECT_NEAR(tip.y, 0.35f, 1e-5f);
    on_plane += std::fabs(tip.y - 0.35f) < 1e-5f;
  }
  EXPECT_GT(on_plane, 500u);
  // Every edge curve that was cut coincides with its uncut curve on the kept range
  // (the uncut curves are the ones the style cut, after its clearance pushes).
  size_t compared = 0;
  for (size_t v = 0; v < m.styled.volumes.size(); ++v)
    for (int e = 0; e < 4; ++e) {
      const BezierChain& cut = m.styled.volumes[v].edge[e];
      const BezierChain& orig = m.styled.uncut_volumes[v].edge[e];
      if (cut.points == orig.points) continue;
      float t = style::first_crossing(orig, [](const Vec3& x) { return x.y - 0.35f; });
      ASSERT_GT(t, 0.0f);
      std::vector<std::pair<float, float>> ranges;
      BezierChain again = style::cut_chain(orig, t, &ranges);
      ASSERT_EQ(again.points, cut.points);
      for (int s = 0; s < 2; ++s)
        for (int i = 0; i <= 8; ++i) {
          float tau = i / 8.0f, o = ranges[s].first + tau * (ranges[s].second - ranges[s].first);
          EXPECT_LT(glm::length(cut.segment(s).eval(tau) - orig.eval(o)), 1e-6f);
        }
      EXPECT_NEAR(cut.points.back().y, 0.35f, 1e-5f);
      ++compared;
    }
  EXPECT_GT(compared, 100u);

  scene::Scene angle = base;
  style::Cut ca;
  ca.groups = fringe;
  ca.kind = style::CutKind::angle;
  ca.angle_deg = 25;
  angle.style.cuts = {ca};
  scene::Model ma = model_of(angle);
  const style::Ellipse& e = ma.styled.ellipse;
  for (size_t v = 0; v < ma.styled.volumes.size(); ++v)
    for (int k = 0; k < 4; ++k) {
      const BezierChain& c = ma.styled.volumes[v].edge[k];
      if (c.points == ma.styled.uncut_volumes[v].edge[k].points) continue;
      Vec3 rel = c.points.back() - Vec3(e.axis.x, e.yc, e.axis.z);
      EXPECT_NEAR(degrees(std::atan2(rel.y, std::sqrt(rel.x * rel.x + rel.z * rel.z))), 25.0f,
                  1e-2f);
    }

  scene::Scene length = base;
  style::Cut cl;
  cl.groups = {"back_lower_left"};
  cl.kind = style::CutKind::length;
  cl.length = 0.8f;
  length.style.cuts = {cl};
  scene::Model ml = model_of(length);
  for (size_t v = 0; v < ml.styled.volumes.size(); ++v)
    if (ml.scalp.groups[ml.styled.volume_group[v]].name == "back_lower_left") {
      for (int k = 0; k < 4; ++k) EXPECT_NEAR(ml.styled.volumes[v].edge[k].length(), 0.8f, 2e-3f);
    }
}

TEST(Style, TopPartingKeepsEachSideOnItsSide) {
  scene::Scene sc = plain();
  sc.style.partings = {{"top_front_left", "top_front_right", 90.0f, 0.0f}};
  scene::Model m = model_of(sc);
  size_t gl = group_index(m, "top_front_left"), gr = group_index(m, "top_front_right");
  size_t checked = 0;
  for (size_t h = 0; h < m.strands.size(); ++h) {
    size_t g = m.styled.volume_group[m.strands.volume[h]];
    if (g != gl && g != gr) continue;
    BezierChain c = m.strands.chain(h);
    float side = g == gl ? 1.0f : -1.0f;  // top_front_left lies at +X
    for (int k = 0; k <= 8; ++k) {
      float t = 0.6f + 0.4f * k / 8;
      EXPECT_GT(side * c.eval(t).x, 0.0f)
          << m.scalp.groups[g].name << " hair " << h << " crosses the parting";
    }
    ++checked;
  }
  EXPECT_GT(checked, 300u);
}

TEST(Style, LiftClearsTheFace) {
  // Long forehead hair falls over the face; lifting opens it.
  scene::Scene sc = plain();
  sc.style.base.length = 1.6f;
  sc.style.groups.clear();
  auto hair_in_box = [](const scene::Model& m) {
    size_t n = 0;
    for (size_t h = 0; h < m.strands.size(); ++h) {
      BezierChain c = m.strands.chain(h);
      for (int k = 0; k <= 32; ++k) {
        Vec3 x = c.eval(k / 32.0f);
        n += std::fabs(x.x) < 0.18f && x.y > -0.45f && x.y < 0.15f && x.z > 0.5f;
      }
    }
    return n;
  };
  EXPECT_GT(hair_in_box(model_of(sc)), 100u) << "the test box must be covered before the lift";
  sc.style.lifts = {{"forehead_left", "forehead_right", 70.0f, 70.0f}};
  sc.style.partings = {{"top_front_left", "top_front_right", 70.0f, 70.0f}};
  EXPECT_EQ(hair_in_box(model_of(sc)), 0u);
}

TEST(Style, SameSeedSameHairOnAnyThreadCountOtherSeedOtherHair) {
  scene::Scene sc = scene::default_scene();
  sc.hair.count = 6000;
  std::vector<Vec3> one, two;
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
    one = model_of(sc).strands.points;
  }
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 2);
    two = model_of(sc).strands.points;
  }
  EXPECT_EQ(one, two);
  sc.seed += 1;
  EXPECT_NE(model_of(sc).strands.points, one);
}

TEST(Style, PerGroupColourAndDensity) {
  scene::Scene sc = plain();
  style::GroupStyle red = sc.style.base;
  red.color = Vec3(0.6f, 0.1f, 0.05f);
  red.density = 3.0f;
  sc.style.groups["crown_left"] = red;
  scene::Model m = model_of(sc);
  size_t gl = group_index(m, "crown_left"), gr = group_index(m, "crown_right");
  size_t nl = 0, nr = 0;
  for (size_t h = 0; h < m.strands.size(); ++h) {
    size_t g = m.styled.volume_group[m.strands.volume[h]];
    if (g == gl) {
      ++nl;
      EXPECT_EQ(m.strands.color[h], red.color);
    } else {
      EXPECT_LT(m.strands.color[h].x, 0.0f);
      nr += g == gr;
    }
  }
  EXPECT_NEAR(double(nl) / nr, 3.0, 0.1);  // the mirror group has the same area
}
