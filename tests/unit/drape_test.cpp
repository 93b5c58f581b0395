// Long hair that rests on the shoulders (issue 15): on the bust scan the long
// style keeps its full length, its falls drape over the shoulders, back and
// chest (style/drape.cpp), and no point of any strand lies inside the
// head-and-body mesh; hair that never comes near the body is not draped.
#include <gtest/gtest.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <mutex>

#include "accel/accel.h"
#include "scene/model.h"
#include "scene/scene.h"
#include "style/phases.h"

using namespace tressel;

namespace {

const std::string kScanned = std::string(TRESSEL_SOURCE_DIR) + "/scenes/long_hair_scanned.json";

struct Modeled {
  scene::Scene sc;
  accel::Device device;
  scene::Model m;
  explicit Modeled(const std::string& path) : sc(scene::load_scene(path)) {
    m = scene::build_model(sc, device);
  }
};

Modeled& scanned() {
  static Modeled s(kScanned);
  return s;
}

/// The height of the shoulders: the highest point of the mesh more than 0.95
/// (9.5 cm) to the side of the axis, beyond the neck and the head (the head's
/// half-width with the ears is under 0.8; the scan's shoulders reach 1.6).
float shoulder_height(const TriMesh& mesh) {
  float top = -INFINITY;
  for (const Vec3& p : mesh.positions)
    if (std::abs(p.x) > 0.95f) top = std::max(top, p.y);
  return top;
}

}  // namespace

// Every strand of the full style sampled at 16 points per segment (1 to 3 mm
// apart on the draped parts). Past the root ramp (the first 1 cm from the root,
// kRootRamp) no point may lie inside (tolerance 0: a point counts as inside at
// any negative signed distance) and every point keeps 0.3 of the clearance, the
// guarantee the style tests give on the head (style_test.cpp: half the
// clearance at the samples the style checks, 0.3 between them). Within the
// ramp the root sits on the scalp and the model asks no clearance of it; there
// a hair may graze the scalp, by at most 1 mm (tolerance): measured 0.7% of the
// samples, at most 0.63 mm deep at the back of the head, as deep and at the
// same place as in the shortened style before and in the short style: none is
// near the body.
TEST(Drape, LongScannedStyleHasNoPointInsideTheBody) {
  Modeled& s = scanned();
  const scene::Model& m = s.m;
  accel::MeshQuery body(s.device, m.head);
  ASSERT_EQ(m.strands.size(), 40600u);
  const float clearance = s.sc.style.clearance;
  std::atomic<size_t> inside{0}, grazing{0}, samples{0};
  std::mutex mu;
  float closest = INFINITY, ramp_deepest = INFINITY;
  Vec3 where(0);
  tbb::parallel_for(size_t(0), m.strands.size(), [&](size_t h) {
    const BezierChain c = m.strands.chain(h);
    const int n = 16 * c.segments();
    size_t in = 0, graze = 0;
    float near = INFINITY, ramp = INFINITY;
    Vec3 at(0);
    for (int k = 0; k <= n; ++k) {
      const Vec3 x = c.eval(float(k) / float(n));
      const float d = body.signed_distance(x);
      if (glm::length(x - c.points[0]) < style::kRootRamp) {
        ramp = std::min(ramp, d);
        graze += d < 0;
        continue;
      }
      if (d < near) near = d, at = x;
      in += d < 0;
    }
    inside += in, grazing += graze, samples += size_t(n + 1);
    std::lock_guard<std::mutex> lock(mu);
    if (near < closest) closest = near, where = at;
    ramp_deepest = std::min(ramp_deepest, ramp);
  });
  std::printf(
      "%zu samples: %zu inside past the root ramp, the closest %.4f (%.2f of the clearance) at "
      "(%.3f, %.3f, %.3f); within the ramp %zu grazing the scalp, at most %.5f deep\n",
      samples.load(), inside.load(), closest, closest / clearance, where.x, where.y, where.z,
      grazing.load(), -ramp_deepest);
  EXPECT_EQ(inside.load(), 0u);
  EXPECT_GE(closest, 0.3f * clearance) << "at " << where.x << "," << where.y << "," << where.z;
  EXPECT_GT(ramp_deepest, -0.01f);
}

// The hair keeps its full length and rests on the body: most tips end below the
// shoulders' top, the lowest well below it (measured: 81% of the tips, the
// lowest at y -3.0, below the bust). The shortened style this replaces (lengths
// 0.55 of these) fails both: 11% of its tips below, the lowest at y -1.73.
TEST(Drape, LongScannedStyleReachesBelowTheShoulders) {
  Modeled& s = scanned();
  const scene::Model& m = s.m;
  const float shoulders = shoulder_height(m.head);
  size_t below = 0;
  float lowest = INFINITY;
  for (size_t h = 0; h < m.strands.size(); ++h) {
    const float y = m.strands.points[m.strands.offset[h + 1] - 1].y;
    lowest = std::min(lowest, y);
    below += y < shoulders;
  }
  const double share = double(below) / double(m.strands.size());
  std::printf("shoulders at y %.3f; %.1f%% of the tips below, the lowest at y %.3f\n", shoulders,
              100 * share, lowest);
  EXPECT_GT(share, 0.4);
  EXPECT_LT(lowest, shoulders - 0.5f);
}

// Draped curves: every volume's four corners have one segment count, the
// chains are C1 at every knot (handles equal and opposite, relative 1e-4), and
// the style of a scene whose hair never reaches the body is not draped (its
// volumes keep the two-segment model, three with a tip curl).
TEST(Drape, VolumesShareSegmentCountsAndStayC1) {
  Modeled& s = scanned();
  size_t draped = 0;
  float kink = 0;
  for (const CurlyVolume& v : s.m.styled.uncut_volumes) {
    for (int i = 1; i < 4; ++i) ASSERT_EQ(v.edge[i].segments(), v.edge[0].segments());
    if (v.segments() <= 2) continue;  // the model's two segments (XZ-corrected: not exactly C1)
    ++draped;
    for (const BezierChain& c : v.edge)
      for (int k = 1; k < c.segments(); ++k) {
        const Vec3 in = c.points[size_t(3 * k)] - c.points[size_t(3 * k - 1)];
        const Vec3 out = c.points[size_t(3 * k + 1)] - c.points[size_t(3 * k)];
        const float kk = glm::length(in - out) / std::max(glm::length(in), 1e-9f);
        kink = std::max(kink, kk);
      }
  }
  std::printf("%zu of %zu volumes draped\n", draped, s.m.styled.uncut_volumes.size());
  EXPECT_GT(draped, s.m.styled.uncut_volumes.size() / 3);
  EXPECT_LT(kink, 1e-4f);
}

TEST(Drape, HairAwayFromTheBodyIsNotDraped) {
  for (const char* name : {"long_hair.json", "short_hair.json", "short_hair_scanned.json"}) {
    Modeled s(std::string(TRESSEL_SOURCE_DIR) + "/scenes/" + name);
    for (const CurlyVolume& v : s.m.styled.uncut_volumes) ASSERT_EQ(v.segments(), 2) << name;
  }
}

// The drape, its clearance passes and the curls on it give the same hair on any
// thread count (each curve is draped on its own; pushes apply in volume order).
TEST(Drape, SameHairOnAnyThreadCount) {
  scene::Scene sc = scene::load_scene(kScanned);
  sc.hair.count = 4000;
  accel::Device device;
  std::vector<Vec3> one, two;
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
    one = scene::build_model(sc, device).strands.points;
  }
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 2);
    two = scene::build_model(sc, device).strands.points;
  }
  EXPECT_EQ(one, two);
}

// One draped curve on its own (as a quad with curves of its own gets it): from
// the scalp at the side of the head, combed down, 25 cm long, it rests on the
// shoulder. It has the arc and `pieces` fall cubics, starts at its root, is C1,
// keeps the clearance (0.9 of it, 64 samples a segment past the root ramp),
// keeps the model's length within 5%, and reaches below the shoulders' top.
TEST(Drape, ADrapedCurveRestsOnTheShoulderC1AndOutside) {
  Modeled& s = scanned();
  const scene::Model& m = s.m;
  accel::MeshQuery body(s.device, m.head);
  const float clearance = s.sc.style.clearance;
  const style::Ellipse e = style::fit_ellipse(body, m.scalp.center);
  // The scalp vertex nearest (0.45, 0.45, -0.2): above and behind the left ear.
  size_t v = 0;
  for (size_t i = 0; i < m.scalp.positions.size(); ++i)
    if (glm::length(m.scalp.positions[i] - Vec3(0.45f, 0.45f, -0.2f)) <
        glm::length(m.scalp.positions[v] - Vec3(0.45f, 0.45f, -0.2f)))
      v = i;
  const Vec3 P = m.scalp.positions[v], dir = m.scalp.normals[v];
  const float length = 2.5f;
  style::BodyContact contact;
  const BezierChain model = style::edge_curve(body, e, clearance, P, dir, length, &contact);
  ASSERT_TRUE(contact.rests) << "the test curve must rest on the shoulder";
  const int pieces = style::fall_pieces(e, clearance, P, dir, length);
  const style::DrapedCurve d = style::draped_curve(body, e, clearance, P, dir, length, pieces);
  const BezierChain& c = d.curve;
  ASSERT_EQ(c.segments(), 1 + pieces);
  EXPECT_EQ(c.points[0], P);
  for (int k = 1; k < c.segments(); ++k) {
    const Vec3 in = c.points[size_t(3 * k)] - c.points[size_t(3 * k - 1)];
    const Vec3 out = c.points[size_t(3 * k + 1)] - c.points[size_t(3 * k)];
    EXPECT_LT(glm::length(in - out), 1e-5f * glm::length(in)) << "knot " << k;
  }
  float closest = INFINITY;
  const int n = 64 * c.segments();
  for (int k = 0; k <= n; ++k) {
    const Vec3 x = c.eval(float(k) / float(n));
    if (glm::length(x - P) > style::kRootRamp) closest = std::min(closest, body.signed_distance(x));
  }
  std::printf("%d segments, closest %.4f, length %.3f (model %.3f), tip at y %.3f\n",
              c.segments(), closest, c.length(), model.length(), c.points.back().y);
  EXPECT_GE(closest, 0.9f * clearance);
  EXPECT_NEAR(c.length(), model.length(), 0.05f * model.length());
  EXPECT_LT(c.points.back().y, shoulder_height(m.head));
  EXPECT_NE(d.rest, Vec3(0)) << "its tip lies on the body";
}
