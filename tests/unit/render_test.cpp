#include "render/render.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "core/rng.h"
#include "scene/model.h"

using namespace tressel;

namespace {

/// Straight fibres as strands: hair i runs from a_i to b_i (one cubic segment, points at thirds).
hair::Strands straight_fibres(const std::vector<std::pair<Vec3, Vec3>>& ends, float radius) {
  hair::Strands s;
  for (size_t i = 0; i < ends.size(); ++i) {
    auto [a, b] = ends[i];
    for (int k = 0; k < 4; ++k) {
      s.points.push_back(a + (b - a) * (k / 3.0f));
      s.radius.push_back(radius);
    }
    s.offset.push_back(uint32_t(s.points.size()));
    s.volume.push_back(0);
    s.uv.push_back(Vec2(0));
  }
  return s;
}

}  // namespace

TEST(KajiyaKay, NonNegativeSymmetricAndTangentSignInvariant) {
  scene::KajiyaKay m;
  scene::KajiyaKay spec_only = m;
  spec_only.kd = 0;  // the diffuse term sin(T,L) depends on L alone; the specular lobe is symmetric
  Rng rng(3);
  auto rand_dir = [&] {
    Vec3 v(rng.uniform() * 2 - 1, rng.uniform() * 2 - 1, rng.uniform() * 2 - 1);
    return glm::normalize(v + Vec3(1e-3f));
  };
  for (int k = 0; k < 1000; ++k) {
    Vec3 T = rand_dir(), L = rand_dir(), E = rand_dir();
    Vec3 f = render::kajiya_kay(m, T, L, E);
    EXPECT_GE(std::min({f.x, f.y, f.z}), 0.0f);
    Vec3 s1 = render::kajiya_kay(spec_only, T, L, E), s2 = render::kajiya_kay(spec_only, T, E, L);
    EXPECT_LT(glm::length(s1 - s2), 1e-5f);
    Vec3 h = render::kajiya_kay(m, -T, L, E);
    EXPECT_LT(glm::length(f - h), 1e-5f);
  }
}

TEST(Render, SingleFibreUnderOneLightMatchesTheClosedForm) {
  scene::Scene sc = scene::default_scene();
  // Nearly orthographic: a distant camera with a tiny field of view, so every
  // eye ray has the same direction E = -Z to within 1e-6 rad.
  sc.camera.position = Vec3(0, 0, 100);
  sc.camera.look_at = Vec3(0);
  sc.camera.fov_y = 0.06f;
  sc.render.width = sc.render.height = 32;
  sc.render.spp = 4;
  sc.render.ambient = Vec3(0);
  sc.render.shadows = false;
  scene::Light light;
  light.direction = glm::normalize(Vec3(0.3f, 0.8f, 0.5f));
  light.color = Vec3(1.0f, 0.9f, 0.7f);
  light.intensity = 1.7f;
  sc.lights = {light};
  sc.material.hair.kd = 0.7f;
  sc.material.hair.ks = 0.4f;
  sc.material.hair.exponent = 12.0f;
  const Vec3 T = glm::normalize(Vec3(1, 0.35f, 0));
  hair::Strands strands = straight_fibres({{-2.0f * T, 2.0f * T}}, 0.02f);
  accel::CurveSet cs = render::make_curve_set(strands, 0.5f, 1);
  accel::Device device(1);
  // Kajiya & Kay 1989, written out independently of the renderer.
  const Vec3 L = light.direction, E(0, 0, -1);
  const double tl = glm::dot(T, L), te = glm::dot(T, E);
  const double sl = std::sqrt(1 - tl * tl), se = std::sqrt(1 - te * te);
  const double spec = std::pow(std::max(0.0, tl * te + sl * se), 12.0);
  for (bool flat : {false, true}) {  // the model reads the tangent alone: both shapes agree
    SCOPED_TRACE(flat ? "flat ribbons" : "round tubes");
    accel::RenderScene::Options opt;
    opt.flat_curves = flat;
    accel::RenderScene rs(device, nullptr, &cs, opt);
    Image img = render::render({&sc, nullptr, &cs, &rs}, nullptr, false);
    const float* p = img.pixel(16, 16);
    ASSERT_EQ(p[5], 1.0f) << "the centre pixel must be covered by the fibre";
    for (int c = 0; c < 3; ++c) {
      double expected =
          light.intensity * light.color[c] *
          (0.7 * sl * sc.material.hair.color[c] + 0.4 * spec * sc.material.hair.specular_color[c]);
      EXPECT_NEAR(p[c], expected, 1e-4 * expected + 1e-6) << "channel " << c;
    }
    // Background pixels stay background.
    EXPECT_EQ(img.pixel(0, 0)[3], 0.0f);
  }
}

/// (curve splits, flat ribbons): a shadow ray counts each fibre it crosses once,
/// whichever primitive draws the fibres.
class Transmittance : public ::testing::TestWithParam<std::tuple<int, bool>> {};

TEST_P(Transmittance, NCrossingFibresTransmitOneMinusAToTheN) {
  const auto [splits, flat] = GetParam();
  const float a = 0.3f;
  for (int n = 0; n <= 12; ++n) {
    std::vector<std::pair<Vec3, Vec3>> ends;
    // Fibres along X, stacked along -Z, centred on x = 0 so the ray crosses
    // every split point's neighbourhood when splits is even.
    for (int i = 0; i < n; ++i)
      ends.push_back({Vec3(-1, 0, -0.5f - 0.1f * i), Vec3(1, 0, -0.5f - 0.1f * i)});
    hair::Strands s = straight_fibres(ends, 0.01f);
    accel::CurveSet cs = render::make_curve_set(s, a, splits);
    accel::Device device(1);
    accel::RenderScene::Options opt;
    opt.min_transmittance = 1e-6f;
    opt.flat_curves = flat;
    accel::RenderScene rs(device, nullptr, &cs, opt);
    float t = rs.transmittance(Vec3(0, 0, 0), Vec3(0, 0, -1), 0.0f, INFINITY, UINT32_MAX);
    EXPECT_NEAR(t, std::pow(1 - a, n), 1e-6)
        << n << " fibres, " << splits << " splits" << (flat ? ", flat" : ", round");
    if (n > 0) {
      // A ray that starts on fibre 0 does not count it.
      float t1 = rs.transmittance(Vec3(0, 0, 0), Vec3(0, 0, -1), 0.0f, INFINITY, 0);
      EXPECT_NEAR(t1, std::pow(1 - a, n - 1), 1e-6);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Splits, Transmittance,
                         ::testing::Combine(::testing::Values(1, 2, 3), ::testing::Bool()));

TEST(Transmittance, MoreFibresThanTheInlineSetHolds) {
  // The filter keeps 48 hair ids inline and spills the rest; 60 faint fibres cross
  // both, each counted once, the ray's own hair left out.
  const float a = 0.05f;
  std::vector<std::pair<Vec3, Vec3>> ends;
  for (int i = 0; i < 60; ++i)
    ends.push_back({Vec3(-1, 0, -0.5f - 0.02f * i), Vec3(1, 0, -0.5f - 0.02f * i)});
  hair::Strands s = straight_fibres(ends, 0.005f);
  accel::CurveSet cs = render::make_curve_set(s, a, 1);
  accel::Device device(1);
  accel::RenderScene rs(device, nullptr, &cs, {});
  EXPECT_NEAR(rs.transmittance(Vec3(0), Vec3(0, 0, -1), 0.0f, INFINITY, UINT32_MAX),
              std::pow(1 - a, 60), 1e-5);
  EXPECT_NEAR(rs.transmittance(Vec3(0), Vec3(0, 0, -1), 0.0f, INFINITY, 0), std::pow(1 - a, 59),
              1e-5);
}

TEST(Transmittance, HeadBlocksAndDenseHairCutsOff) {
  TriMesh wall;
  wall.positions = {Vec3(-1, -1, -3), Vec3(1, -1, -3), Vec3(0, 1, -3)};
  wall.triangles = {{0, 1, 2}};
  std::vector<std::pair<Vec3, Vec3>> ends;
  for (int i = 0; i < 30; ++i)
    ends.push_back({Vec3(-1, 0, -0.5f - 0.05f * i), Vec3(1, 0, -0.5f - 0.05f * i)});
  hair::Strands s = straight_fibres(ends, 0.01f);
  accel::CurveSet cs = render::make_curve_set(s, 0.5f, 1);
  accel::Device device(1);
  accel::RenderScene rs(device, &wall, &cs, {});
  // 0.5^30 is below the default cut-off: the ray counts as blocked.
  EXPECT_EQ(rs.transmittance(Vec3(0), Vec3(0, 0, -1), 0.0f, 0.45f, UINT32_MAX), 1.0f);
  EXPECT_EQ(rs.transmittance(Vec3(0), Vec3(0, 0, -1), 0.0f, 2.5f, UINT32_MAX), 0.0f);
  accel::RenderScene head_only(device, &wall, nullptr, {});
  EXPECT_EQ(head_only.transmittance(Vec3(0), Vec3(0, 0, -1), 0.0f, INFINITY, UINT32_MAX), 0.0f);
  EXPECT_EQ(head_only.transmittance(Vec3(0), Vec3(0, 0, 1), 0.0f, INFINITY, UINT32_MAX), 1.0f);
}

TEST(Packets, SixteenCameraRaysHitWhatEachRayHitsAlone) {
  // A pixel's camera samples go to Embree as one packet (RenderScene::intersect_packet):
  // every lane, in a full packet and in a partial one, hits what the single ray hits.
  scene::Scene sc = scene::default_scene();
  sc.hair.count = 4000;
  accel::Device device(1);
  scene::Model m = scene::build_model(sc, device);
  accel::CurveSet cs = render::make_curve_set(m.strands, 0.5f, sc.render.curve_splits);
  accel::RenderScene rs(device, &m.head, &cs, {});
  const Vec3 eye = sc.camera.position;
  Rng rng(7);
  int hair = 0, head = 0, miss = 0;
  for (int count : {16, 16, 16, 16, 16, 16, 16, 16, 5, 1}) {
    // A pixel's worth of spread (2 mm at the head) about a random point of the head's
    // upper half, where the hair is.
    const Vec3 at(2.4f * (rng.uniform() - 0.5f), 1.6f * rng.uniform() - 0.2f, 0.0f);
    Vec3 dirs[16];
    for (int i = 0; i < count; ++i)
      dirs[i] = glm::normalize(at + 0.002f * Vec3(rng.uniform(), rng.uniform(), 0) - eye);
    std::optional<accel::Hit> hits[16];
    rs.intersect_packet(eye, dirs, count, hits);
    for (int i = 0; i < count; ++i) {
      const std::optional<accel::Hit> one = rs.intersect(eye, dirs[i], 0.0f, INFINITY);
      ASSERT_EQ(one.has_value(), hits[i].has_value()) << "lane " << i;
      if (!one) {
        ++miss;
        continue;
      }
      (one->geom == 1 ? hair : head) += 1;
      EXPECT_EQ(one->geom, hits[i]->geom);
      EXPECT_EQ(one->prim, hits[i]->prim);
      EXPECT_NEAR(one->t, hits[i]->t, 1e-5f * one->t);
    }
  }
  // Not all of one kind: the test saw hair, skin and background (23, 25 and 86 lanes).
  EXPECT_GT(hair, 10);
  EXPECT_GT(head, 10);
  EXPECT_GT(miss, 10);
}

TEST(Render, AutoCurveSplitsFollowTheSegmentCount) {
  // render.curve_splits "auto" (the default): 4 pieces a segment below a million
  // segments, 3 from there on, and for flat ribbons 1 a straight one; an explicit count
  // is kept for all.
  EXPECT_EQ(render::auto_curve_splits(81200), 4);
  EXPECT_EQ(render::auto_curve_splits(999999), 4);
  EXPECT_EQ(render::auto_curve_splits(1000000), 3);
  EXPECT_EQ(render::auto_curve_splits(2000000), 3);
  EXPECT_EQ(scene::default_scene().render.curve_splits, 0);
  // Straight: its control points on the chord. Bent by a radius: its middle control
  // points 4/3 of a radius off the chord (the curve strays 3/4 of that).
  const float r = 0.01f;
  const Vec3 straight[4] = {Vec3(0), Vec3(1, 0, 0), Vec3(2, 0, 0), Vec3(3, 0, 0)};
  const Vec3 bent[4] = {Vec3(0), Vec3(1, 4 * r / 3, 0), Vec3(2, 4 * r / 3, 0), Vec3(3, 0, 0)};
  const Vec3 barely[4] = {Vec3(0), Vec3(1, r / 6, 0), Vec3(2, 0, 0), Vec3(3, 0, 0)};
  EXPECT_EQ(render::auto_segment_splits(straight, r, 4), 1);
  EXPECT_EQ(render::auto_segment_splits(barely, r, 4), 1);  // strays r / 8
  EXPECT_EQ(render::auto_segment_splits(bent, r, 4), 4);
  EXPECT_EQ(render::auto_segment_splits(bent, r, 3), 3);
  hair::Strands s = straight_fibres({{Vec3(0), Vec3(1, 0, 0)}, {Vec3(0, 1, 0), Vec3(1, 1, 0)}}, r);
  s.points[1].y += 4 * r / 3, s.points[2].y += 4 * r / 3;  // the first hair bent
  const accel::CurveSet a = render::make_curve_set(s, 0.5f, 0),
                        flat = render::make_curve_set(s, 0.5f, 0, true),
                        b = render::make_curve_set(s, 0.5f, 2, true);
  EXPECT_EQ(a.splits, 4);
  EXPECT_EQ(a.segment_first.size(), 8u);     // round tubes: 4 pieces each
  EXPECT_EQ(flat.segment_first.size(), 5u);  // flat ribbons: 4 pieces bent, 1 straight
  EXPECT_EQ(b.splits, 2);
  EXPECT_EQ(b.segment_first.size(), 4u);
  EXPECT_NO_THROW(render::make_curve_set(s, 0.5f, 16));
  EXPECT_THROW(render::make_curve_set(s, 0.5f, 17), std::invalid_argument);  // 4 bits a count
}

TEST(Render, CurveSetPiecesFollowEachHairsChain) {
  // make_curve_set fills each hair's slots in parallel from offsets computed up front:
  // every BVH piece must still be its part of its own hair's chain, in order, with the
  // hair's radius linear along it, whatever the hairs' segment counts (uneven tips and
  // a style cut give chains of different lengths).
  scene::Scene sc = scene::default_scene();
  sc.hair.count = 3000;
  accel::Device device(1);
  scene::Model m = scene::build_model(sc, device);
  const hair::Strands& s = m.strands;
  // With "auto" (0) for flat ribbons the segments' piece counts differ (1 where
  // straight), and CurveSet::along must place every piece's points on the chain.
  for (int splits : {0, 1, 3}) {
    SCOPED_TRACE(splits);
    const accel::CurveSet cs = render::make_curve_set(s, 0.5f, splits, true);
    if (splits > 0) {
      ASSERT_EQ(cs.segment_first.size(), s.segments() * size_t(splits));
    }
    ASSERT_EQ(cs.control.size(), s.size() + 3 * cs.segment_first.size());
    ASSERT_EQ(cs.piece_where.size(), cs.segment_first.size());
    size_t piece = 0, singles = 0;
    for (size_t h = 0; h < s.size(); ++h) {
      const BezierChain c = s.chain(h);
      const float r0 = s.radius[s.offset[h]], r1 = s.radius[s.offset[h + 1] - 1];
      const float n = float(c.segments());
      ASSERT_EQ(cs.along(uint32_t(piece), 0.0f), 0.0f);  // a hair's first piece starts it
      for (bool first = true; piece < cs.segment_first.size() && cs.segment_hair[piece] == h;
           ++piece, first = false) {
        const uint32_t f = cs.segment_first[piece];
        if (!first) {
          ASSERT_EQ(f, cs.segment_first[piece - 1] + 3);  // a hair's pieces chain
          ASSERT_EQ(cs.along(uint32_t(piece), 0.0f), cs.along(uint32_t(piece - 1), 1.0f));
        }
        singles += (cs.piece_where[piece] & 15u) == 0;
        for (float x : {0.0f, 0.3f, 1.0f}) {
          const CubicBezier b{{Vec3(cs.control[f]), Vec3(cs.control[f + 1]),
                               Vec3(cs.control[f + 2]), Vec3(cs.control[f + 3])}};
          const float along = cs.along(uint32_t(piece), x) / n;  // chain parameter
          EXPECT_LT(glm::length(b.eval(x) - c.eval(along)), 1e-5f) << h << " " << piece;
        }
        const float end = cs.along(uint32_t(piece), 1.0f) / n;
        EXPECT_NEAR(cs.control[f + 3].w, r0 + (r1 - r0) * end, 1e-7f);
      }
      ASSERT_NEAR(cs.along(uint32_t(piece - 1), 1.0f), n, 1e-5f);  // the last piece ends it
    }
    ASSERT_EQ(piece, cs.segment_first.size());
    if (splits == 0) {  // both kinds: single pieces where straight, 4 elsewhere
      EXPECT_GT(singles, 0u);
      EXPECT_LT(singles, cs.segment_first.size() / 2);
    }
  }
}

/// The default style with `count` hairs, framed at size x size and spp, modeled and
/// turned into curves.
struct DefaultCurves {
  scene::Scene sc = scene::default_scene();
  accel::Device device;
  scene::Model m;
  accel::CurveSet cs;
  DefaultCurves(int count, int size, int spp) {
    sc.hair.count = count;
    sc.render.width = sc.render.height = size;
    sc.render.spp = spp;
    m = scene::build_model(sc, device);
    cs = render::make_curve_set(m.strands, sc.material.hair.opacity, sc.render.curve_splits);
  }
};

TEST(Render, CompactCurveBvhDrawsTheSameImage) {
  // Past a million BVH pieces the curves get Embree's compact BVH (leaves index the
  // control points instead of copying them); here both are forced on a small scene.
  // Different leaves and intersectors, the same curves: measured identical here; on the
  // million-hair default at 1024 x 1024 the mean difference was 3e-8 and the largest
  // 0.023 (a few pixels). Asserted: at most 0.5% of the pixels apart by more than 1e-4
  // and RMSE under 1e-3.
  DefaultCurves d(12000, 64, 4);
  const scene::Scene& sc = d.sc;
  const scene::Model& m = d.m;
  const accel::CurveSet& cs = d.cs;
  accel::Device& device = d.device;
  accel::RenderScene::Options compact;
  compact.compact_pieces = 0;
  accel::RenderScene a(device, &m.head, &cs, {}), b(device, &m.head, &cs, compact);
  EXPECT_FALSE(a.compact());
  EXPECT_TRUE(b.compact());
  const Image ia = render::render({&sc, &m.head, &cs, &a}, nullptr, false),
              ib = render::render({&sc, &m.head, &cs, &b}, nullptr, false);
  double sq = 0, coverage = 0;
  int apart = 0;
  for (int y = 0; y < ia.height; ++y)
    for (int x = 0; x < ia.width; ++x) {
      coverage += ia.pixel(x, y)[5];
      float d = 0;
      for (int c = 0; c < 3; ++c) {
        const float e = ia.pixel(x, y)[c] - ib.pixel(x, y)[c];
        sq += double(e) * e, d = std::max(d, std::fabs(e));
      }
      apart += d > 1e-4f;
    }
  std::printf("compact BVH: %d of %d pixels apart by more than 1e-4, RMSE %.2g\n", apart,
              ia.width * ia.height, std::sqrt(sq / (3.0 * ia.width * ia.height)));
  EXPECT_GT(coverage, 0.05 * ia.width * ia.height);  // the hair is there
  EXPECT_LE(apart, ia.width * ia.height / 200);
  EXPECT_LT(std::sqrt(sq / (3.0 * ia.width * ia.height)), 1e-3);
}

/// Two renders of one frame (a the reference): b's coverage and mean RGB over a's, and
/// the largest mean |RGB| difference over 16 x 16 tiles; a's coverage in pixels.
struct TileAgreement {
  double coverage = 0, rgb = 0, worst_tile = 0, covered_pixels = 0;
};
TileAgreement tile_agreement(const Image& ia, const Image& ib) {
  double cov_a = 0, cov_b = 0, rgb_a = 0, rgb_b = 0, worst_tile = 0;
  for (int ty = 0; ty + 16 <= ia.height; ty += 16)
    for (int tx = 0; tx + 16 <= ia.width; tx += 16) {
      double ta = 0, tb = 0;
      for (int y = ty; y < ty + 16; ++y)
        for (int x = tx; x < tx + 16; ++x) {
          cov_a += ia.pixel(x, y)[5], cov_b += ib.pixel(x, y)[5];
          for (int c = 0; c < 3; ++c) ta += ia.pixel(x, y)[c], tb += ib.pixel(x, y)[c];
        }
      rgb_a += ta, rgb_b += tb;
      worst_tile = std::max(worst_tile, std::fabs(ta - tb) / (3 * 16 * 16));
    }
  return {cov_b / cov_a, rgb_b / rgb_a, worst_tile, cov_a};
}

TEST(Render, FlatRibbonsDrawTheRoundTubesPicture) {
  // render.curve_shape "flat": ray-facing ribbons of the tubes' width have the tubes'
  // silhouettes, and a shadow ray crosses the same fibres. Single samples still differ
  // (a ribbon is drawn as linear pieces; a fibre seen end-on is a tube's disc but a
  // ribbon's edge). On the default style at 96 x 96, 16 spp, measured: coverage 0.9993
  // and mean RGB 1.0004 of the tubes', the worst 16 x 16 tile's mean RGB 0.0016 apart
  // (tile means are 0.05-0.5). Asserted: the coverage and mean RGB within 0.5%, every
  // tile within 0.01; ribbons of half the width (coverage about 0.5) would fail.
  DefaultCurves d(scene::default_scene().hair.count, 96, 16);
  const scene::Scene& sc = d.sc;
  const scene::Model& m = d.m;
  const accel::CurveSet& cs = d.cs;
  accel::Device& device = d.device;
  // The ribbons as "flat" and "auto" give them: a straight segment in one piece.
  const accel::CurveSet cs_flat =
      render::make_curve_set(m.strands, sc.material.hair.opacity, sc.render.curve_splits, true);
  EXPECT_LT(cs_flat.segment_first.size(), cs.segment_first.size());
  accel::RenderScene::Options flat;
  flat.flat_curves = true;
  accel::RenderScene a(device, &m.head, &cs, {}), b(device, &m.head, &cs_flat, flat);
  EXPECT_FALSE(a.flat_curves());
  EXPECT_TRUE(b.flat_curves());
  const Image ia = render::render({&sc, &m.head, &cs, &a}, nullptr, false),
              ib = render::render({&sc, &m.head, &cs_flat, &b}, nullptr, false);
  const TileAgreement t = tile_agreement(ia, ib);
  std::printf("flat / round: coverage %.5f, mean RGB %.5f, worst 16 x 16 tile %.5f apart\n",
              t.coverage, t.rgb, t.worst_tile);
  EXPECT_GT(t.covered_pixels, 0.05 * 96 * 96);  // the hair is there
  EXPECT_NEAR(t.coverage, 1.0, 0.005);
  EXPECT_NEAR(t.rgb, 1.0, 0.005);
  EXPECT_LT(t.worst_tile, 0.01);
}

TEST(Render, LinearCurvesDrawTheRoundTubesPicture) {
  // render.curve_shape "linear": cones through points of the exact curves, as many a
  // segment as keep their axes within render.curve_tolerance pixels (0.25) of the curve.
  // The same fibres to within a quarter of a pixel, so the same picture; single samples
  // differ (a fibre moves by up to that much). On the default style at 96 x 96, 16 spp,
  // measured: 2.80 cones a segment, within 0.25 pixels; coverage 1.0009 and mean RGB
  // 0.9994 of the tubes', the worst 16 x 16 tile's mean RGB 0.0032 apart. Asserted as
  // for flat ribbons: the coverage and mean RGB within 0.5%, every tile within 0.01.
  // Cones through points of the curve without the outward shift that makes them
  // straddle it fail (coverage 0.9926: chords lie inside their arcs).
  DefaultCurves d(scene::default_scene().hair.count, 96, 16);
  scene::Scene sc = d.sc;
  const scene::Model& m = d.m;
  accel::Device& device = d.device;
  sc.render.curve_shape = scene::CurveShape::linear;
  const accel::CurveSet cs_lin =
      render::make_curve_set(m.strands, sc.material.hair.opacity, sc.render);
  EXPECT_EQ(cs_lin.segment_first.size(), m.strands.segments());  // one exact piece a segment
  accel::RenderScene a(device, &m.head, &d.cs, {}),
      b(device, &m.head, &cs_lin, render::render_scene_options(sc));
  EXPECT_EQ(a.linear_pieces(), 0u);
  EXPECT_GT(b.linear_pieces(), cs_lin.segment_first.size());
  EXPECT_LE(b.linear_error_pixels(), 0.25f * 1.0001f);
  const Image ia = render::render({&d.sc, &m.head, &d.cs, &a}, nullptr, false),
              ib = render::render({&sc, &m.head, &cs_lin, &b}, nullptr, false);
  const TileAgreement t = tile_agreement(ia, ib);
  std::printf(
      "linear / round: %.2f cones a segment, within %.3f pixels; coverage %.5f, mean RGB %.5f, "
      "worst 16 x 16 tile %.5f apart\n",
      double(b.linear_pieces()) / double(cs_lin.segment_first.size()),
      double(b.linear_error_pixels()), t.coverage, t.rgb, t.worst_tile);
  EXPECT_GT(t.covered_pixels, 0.05 * 96 * 96);  // the hair is there
  EXPECT_NEAR(t.coverage, 1.0, 0.005);
  EXPECT_NEAR(t.rgb, 1.0, 0.005);
  EXPECT_LT(t.worst_tile, 0.01);
}

TEST(Render, LinearCurvesCutABentPieceWithinTheBoundOrIntoEqualCones) {
  // One hair of one segment, a half loop of width 2 (second differences of length 2),
  // radius 0.01, seen from 10 away with pixels of 0.001 at unit distance (0.01 there).
  accel::CurveSet cs;
  cs.control = {{-1, 0, 0, 0.01f}, {-1, 1.3f, 0, 0.01f}, {1, 1.3f, 0, 0.01f}, {1, 0, 0, 0.01f}};
  cs.segment_first = {0};
  cs.segment_hair = {0};
  cs.piece_where = {0};
  cs.hair_opacity = {1.0f};
  cs.hair_color = {Vec3(-1)};
  accel::Device device;
  accel::RenderScene::Options o;
  o.linear_curves = true;
  o.eye = Vec3(0, 0.5f, 10);
  o.pixel_slope = 1e-3f;
  o.linear_tolerance = 0.25f;
  accel::RenderScene a(device, nullptr, &cs, o);
  // The bound holds; the greedy cut needs fewer cones than equal ones to that bound
  // (sqrt(0.75 * 2.6 / tolerance) at the pixel nearest the hull: 30 or more).
  EXPECT_LE(a.linear_error_pixels(), 0.25f * 1.0001f);
  EXPECT_GT(a.linear_pieces(), 8u);
  EXPECT_LT(a.linear_pieces(), 64u);
  // A ray at the top of the loop hits the hair's piece near its middle, from the front.
  const auto hit = a.intersect(Vec3(0, 0.975f, 10), Vec3(0, 0, -1), 0, 100);
  ASSERT_TRUE(hit);
  EXPECT_EQ(hit->prim, 0u);
  EXPECT_NEAR(hit->u, 0.5f, 0.02f);
  EXPECT_NEAR(hit->t, 10 - 0.01f, 0.005f);
  // A tolerance more than 64 cones would need: 64 equal ones, and the bound says so.
  o.linear_tolerance = 1e-4f;
  accel::RenderScene b(device, nullptr, &cs, o);
  EXPECT_EQ(b.linear_pieces(), 64u);
  EXPECT_GT(b.linear_error_pixels(), 1e-4f);
  EXPECT_LT(b.linear_error_pixels(), 0.75f * 2.6f / (64 * 64) / (9.0f * 1e-3f));
  // A repeated control point (no tangent at the root) leaves every cone finite.
  cs.control[1] = cs.control[0];
  accel::RenderScene c(device, nullptr, &cs, o);
  EXPECT_TRUE(std::isfinite(c.linear_error()));
  EXPECT_TRUE(c.intersect(Vec3(0, 0.4875f, 10), Vec3(0, 0, -1), 0, 100).has_value());
}

TEST(Render, LinearCurvesAreTheSameOnAnyThreadCount) {
  // The cones are cut in parallel into slots fixed by each piece's count.
  scene::Scene sc = scene::default_scene();
  sc.hair.count = 12000;
  sc.render.width = sc.render.height = 64;
  sc.render.spp = 4;
  sc.render.curve_shape = scene::CurveShape::linear;
  std::vector<Image> images;
  for (int threads : {1, 2}) {
    sc.render.threads = threads;
    accel::Device device(threads);
    scene::Model m = scene::build_model(sc, device);
    accel::CurveSet cs = render::make_curve_set(m.strands, sc.material.hair.opacity, sc.render);
    accel::RenderScene rs(device, &m.head, &cs, render::render_scene_options(sc));
    ASSERT_GT(rs.linear_pieces(), cs.segment_first.size());
    images.push_back(render::render({&sc, &m.head, &cs, &rs}, nullptr, false));
  }
  ASSERT_EQ(images[0].data.size(), images[1].data.size());
  EXPECT_EQ(std::memcmp(images[0].data.data(), images[1].data.data(),
                        images[0].data.size() * sizeof(float)),
            0);
}

TEST(Render, IdenticalPixelsOnAnyThreadCount) {
  scene::Scene sc = scene::default_scene();
  sc.hair.count = 12000;
  sc.render.width = sc.render.height = 64;
  sc.render.spp = 4;
  std::vector<Image> images;
  accel::Device device;
  for (int threads : {1, 2, 4}) {
    sc.render.threads = threads;
    scene::Model m = scene::build_model(sc, device);
    accel::CurveSet cs =
        render::make_curve_set(m.strands, sc.material.hair.opacity, sc.render.curve_splits);
    accel::RenderScene rs(device, &m.head, &cs, {});
    images.push_back(render::render({&sc, &m.head, &cs, &rs}, nullptr, false));
  }
  // Not a blank image: some hair, some head, some background.
  const Image& a = images[0];
  double coverage = 0, alpha = 0;
  for (int y = 0; y < a.height; ++y)
    for (int x = 0; x < a.width; ++x) coverage += a.pixel(x, y)[5], alpha += a.pixel(x, y)[3];
  EXPECT_GT(coverage, 0.05 * a.width * a.height);
  EXPECT_GT(alpha, coverage + 10);
  EXPECT_LT(alpha, 0.9 * a.width * a.height);
  for (size_t i = 1; i < images.size(); ++i) {
    ASSERT_EQ(images[i].data.size(), a.data.size());
    EXPECT_EQ(std::memcmp(images[i].data.data(), a.data.data(), a.data.size() * sizeof(float)), 0)
        << "thread count changed the image";
  }
}
