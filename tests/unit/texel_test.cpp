// Straight texels: the inverse map, the exact clip, density maps, and the texel
// integrator's march (transmittance against exp(-sigma d), independence of the step).
#include "hair/texel.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <map>

#include "core/rng.h"
#include "render/texels.h"
#include "scene/model.h"
#include "style/style.h"

using namespace tressel;

namespace {

/// A texel whose corners are `c` (METHOD order), with its volume's four edges
/// the straight lines between them, uniform density `n` hairs per unit (u,v) area
/// on an m x m map, and radius r everywhere.
hair::TexelSet single_texel(const std::array<Vec3, 8>& c, float n, float r, int m = 4) {
  hair::TexelSet ts;
  hair::StraightTexel tx{0, 0.0f, 1.0f, c};
  ts.texels = {tx};
  CurlyVolume vol;
  for (int e = 0; e < 4; ++e)
    for (int k = 0; k < 4; ++k) vol.edge[e].points.push_back(glm::mix(c[e], c[4 + e], k / 3.0f));
  ts.volumes = {vol};
  hair::DensityMap d;
  d.size = m;
  for (int s = m; s >= 1; s /= 2) d.levels.emplace_back(size_t(s) * s, n);
  ts.density = {d};
  ts.ends = {hair::HairEnds::fit({Vec3(0.5f, 0.5f, 1.0f)})};  // every hair reaches t = 1
  ts.color = {Vec3(-1)};
  ts.root_radius = ts.tip_radius = r;
  Bounds3 b;
  for (const Vec3& p : c) b.extend(p);
  ts.bounds = {b};
  float w = INFINITY;
  for (int e = 0; e < 2; ++e) {
    const Vec3* q = &c[size_t(4 * e)];
    w = std::min({w, glm::length(q[1] - q[0]), glm::length(q[2] - q[0])});
  }
  ts.width = {w};
  return ts;
}

std::array<Vec3, 8> box_corners(const Vec3& size) {
  std::array<Vec3, 8> c;
  for (int k = 0; k < 8; ++k)
    c[size_t(k)] = Vec3(k & 1 ? size.x : 0, k & 2 ? size.y : 0, k & 4 ? size.z : 0);
  return c;
}

/// A curved-looking straight texel: the far end turned 35 degrees and shifted, every
/// corner jittered by up to 15% of the width.
std::array<Vec3, 8> twisted_corners(uint64_t seed) {
  Rng rng(seed);
  std::array<Vec3, 8> c = box_corners(Vec3(0.1f, 0.08f, 0.3f));
  const float a = radians(35.0f);
  for (int k = 4; k < 8; ++k) {
    Vec3 p = c[size_t(k)] - Vec3(0.05f, 0.04f, 0);
    c[size_t(k)] =
        Vec3(std::cos(a) * p.x - std::sin(a) * p.y, std::sin(a) * p.x + std::cos(a) * p.y, p.z) +
        Vec3(0.05f + 0.03f, 0.04f + 0.02f, 0);
  }
  for (Vec3& p : c) p += 0.015f * Vec3(rng.uniform(), rng.uniform(), rng.uniform()) - 0.0075f;
  return c;
}

struct Bench {
  scene::Scene sc;
  accel::Device device{1};
  hair::TexelSet ts;
  accel::RenderScene head{device, nullptr, nullptr, {}};
  std::unique_ptr<accel::TexelScene> tscene;
  std::unique_ptr<render::TexelIntegrator> integrator;
  explicit Bench(hair::TexelSet set, float opacity = 0.5f) : ts(std::move(set)) {
    sc.lights.clear();
    sc.material.hair.opacity = opacity;
    tscene = std::make_unique<accel::TexelScene>(device, ts.bounds);
    integrator = std::make_unique<render::TexelIntegrator>(
        render::TexelInput{&sc, nullptr, &ts, &head, tscene.get()}, false);
  }
};

}  // namespace

TEST(Texel, InverseMapRoundTripsInsideATexel) {
  for (uint64_t seed = 1; seed <= 4; ++seed) {
    hair::StraightTexel tx{0, 0, 1, twisted_corners(seed)};
    const float size = 0.08f;  // the texel's smallest width
    Rng rng(seed, 9);
    for (int i = 0; i < 500; ++i) {
      Vec3 uvs(rng.uniform(), rng.uniform(), rng.uniform());
      Vec3 p = hair::texel_point(tx, uvs);
      Vec3 back(0.5f);
      ASSERT_TRUE(hair::texel_inverse(tx, p, &back)) << "seed " << seed << " uvs " << uvs.x;
      EXPECT_LT(glm::length(hair::texel_point(tx, back) - p), 1e-5f * size);
      EXPECT_LT(glm::length(back - uvs), 1e-4f);
    }
  }
}

TEST(Texel, ClipFindsTheExactIntervalOfABox) {
  hair::StraightTexel tx{0, 0, 1, box_corners(Vec3(0.2f, 0.1f, 1.0f))};
  float t0, t1;
  ASSERT_TRUE(hair::clip_texel(tx, Vec3(-1, 0.05f, 0.5f), Vec3(1, 0, 0), 0, INFINITY, &t0, &t1));
  EXPECT_NEAR(t0, 1.0f, 1e-5f);
  EXPECT_NEAR(t1, 1.2f, 1e-5f);
  // Origin inside: the interval starts at tnear.
  ASSERT_TRUE(hair::clip_texel(tx, Vec3(0.1f, 0.05f, 0.5f), Vec3(0, 0, 1), 0, INFINITY, &t0, &t1));
  EXPECT_EQ(t0, 0.0f);
  EXPECT_NEAR(t1, 0.5f, 1e-5f);
  EXPECT_FALSE(hair::clip_texel(tx, Vec3(-1, 0.5f, 0.5f), Vec3(1, 0, 0), 0, INFINITY, &t0, &t1));
  EXPECT_FALSE(hair::clip_texel(tx, Vec3(-1, 0.05f, 0.5f), Vec3(1, 0, 0), 0, 0.9f, &t0, &t1));
}

TEST(Texel, ClipEndsAreOnTheBoundaryOfATwistedTexel) {
  hair::StraightTexel tx{0, 0, 1, twisted_corners(7)};
  Rng rng(11);
  int hits = 0;
  for (int i = 0; i < 300; ++i) {
    Vec3 target = hair::texel_point(tx, Vec3(rng.uniform(), rng.uniform(), rng.uniform()));
    Vec3 org = target + 2.0f * glm::normalize(Vec3(rng.uniform() - 0.5f, rng.uniform() - 0.5f,
                                                   rng.uniform() - 0.5f));
    Vec3 dir = glm::normalize(target - org);
    float t0, t1;
    ASSERT_TRUE(hair::clip_texel(tx, org, dir, 0, INFINITY, &t0, &t1));
    ++hits;
    auto inside = [&](float t) {
      Vec3 uvs(0.5f);
      if (!hair::texel_inverse(tx, org + t * dir, &uvs)) return false;
      return glm::all(glm::greaterThanEqual(uvs, Vec3(-1e-5f))) &&
             glm::all(glm::lessThanEqual(uvs, Vec3(1 + 1e-5f)));
    };
    const float eps = 1e-3f;
    EXPECT_TRUE(inside(t0 + eps) && inside(t1 - eps));
    EXPECT_FALSE(inside(t0 - eps));
    EXPECT_FALSE(inside(t1 + eps));
  }
  EXPECT_EQ(hits, 300);
}

TEST(Texel, ClipGivesTheTexelCoordinatesOfItsEnds) {
  // The march starts each span from the clip's (u, v, s): they must map back to the
  // ray's points at t0 and t1 (to a small fraction of the width), and lie on a face.
  for (uint64_t seed = 1; seed <= 4; ++seed) {
    hair::StraightTexel tx{0, 0, 1, twisted_corners(seed)};
    Rng rng(seed, 21);
    for (int i = 0; i < 200; ++i) {
      Vec3 target = hair::texel_point(tx, Vec3(rng.uniform(), rng.uniform(), rng.uniform()));
      Vec3 org = target + 2.0f * glm::normalize(Vec3(rng.uniform() - 0.5f, rng.uniform() - 0.5f,
                                                     rng.uniform() - 0.5f));
      Vec3 dir = glm::normalize(target - org);
      hair::TexelClip c;
      ASSERT_TRUE(hair::clip_texel(tx, org, dir, 0, INFINITY, &c));
      ASSERT_TRUE(c.exact0 && c.exact1);
      EXPECT_LT(glm::length(hair::texel_point(tx, c.uvs0) - (org + c.t0 * dir)), 1e-3f * 0.08f);
      EXPECT_LT(glm::length(hair::texel_point(tx, c.uvs1) - (org + c.t1 * dir)), 1e-3f * 0.08f);
      auto on_face = [](const Vec3& p) {
        return glm::any(glm::lessThanEqual(p, Vec3(1e-6f))) ||
               glm::any(glm::greaterThanEqual(p, Vec3(1 - 1e-6f)));
      };
      EXPECT_TRUE(on_face(c.uvs0) && on_face(c.uvs1));
    }
    // From inside, the near end is cut at tnear and has no coordinates from a face.
    hair::TexelClip c;
    Vec3 inside = hair::texel_point(tx, Vec3(0.5f));
    ASSERT_TRUE(hair::clip_texel(tx, inside, Vec3(0, 0, 1), 0, INFINITY, &c));
    EXPECT_FALSE(c.exact0);
    EXPECT_TRUE(c.exact1);
  }
}

TEST(Texel, HomogeneousTransmittanceIsExpOfSigmaD) {
  // 100 hairs per unit (u,v) over a 0.2 x 0.2 cross-section: 2500 per unit area,
  // each 0.002 wide, so sigma = 5 per unit length across the fibres.
  const float n = 100, r = 0.001f, sigma = n / (0.2f * 0.2f) * 2 * r;
  Bench b(single_texel(box_corners(Vec3(0.2f, 0.2f, 1.0f)), n, r), 0.5f);
  // The shadow extinction per expected fibre crossing is the opacity: the expected
  // transmittance of a Poisson number of crossings (render::shadow_extinction_per_fibre).
  const double per_fibre = 0.5;
  EXPECT_EQ(render::shadow_extinction_per_fibre(0.5f), per_fibre);
  for (float d : {0.03f, 0.1f, 0.17f}) {
    // Starting inside, across the fibres (x), for a known length d.
    float T = b.integrator->transmittance(Vec3(0.01f, 0.1f, 0.5f), Vec3(1, 0, 0), 0, d,
                                          *std::make_unique<render::TexelIntegrator::Scratch>());
    EXPECT_NEAR(T, std::exp(-per_fibre * sigma * d), 1e-5) << "d = " << d;
  }
  // From outside, through the whole width and out: d = 0.2.
  render::TexelIntegrator::Scratch s;
  EXPECT_NEAR(b.integrator->transmittance(Vec3(-1, 0.1f, 0.5f), Vec3(1, 0, 0), 0, INFINITY, s),
              std::exp(-per_fibre * sigma * 0.2), 1e-5);
  // At 30 degrees to the fibres, only sin(30) = 1/2 of the cross-section shows.
  Vec3 dir = glm::normalize(Vec3(std::sin(radians(30.0f)), 0, std::cos(radians(30.0f))));
  float len = 0.2f / dir.x;  // from x = 0 to x = 0.2
  b.tscene->gather(Vec3(0, 0.1f, 0.2f) - 0.5f * dir, dir, 0, INFINITY, &s.intervals);
  ASSERT_EQ(s.intervals.size(), 1u);
  EXPECT_NEAR(s.intervals[0].t1 - s.intervals[0].t0, len, 1e-5);
  double tau =
      b.integrator->optical_depth(s.intervals, Vec3(0, 0.1f, 0.2f) - 0.5f * dir, dir, 4, 0, s);
  EXPECT_NEAR(tau, sigma * 0.5 * len, 1e-4 * sigma * len);
  // Opacity 0 fibres block nothing in shadows.
  Bench clear(single_texel(box_corners(Vec3(0.2f, 0.2f, 1.0f)), n, r), 0.0f);
  EXPECT_FLOAT_EQ(
      clear.integrator->transmittance(Vec3(-1, 0.1f, 0.5f), Vec3(1, 0, 0), 0, INFINITY, s), 1.0f);
}

TEST(Texel, MarchIsIndependentOfTheStepAsStepsShrink) {
  // A twisted texel with a density map that jumps by up to +-80% from cell to cell
  // (cells smaller than a default step): the march integrates a varying sigma, so
  // coarse steps err. The error must fall as the steps shrink: measured 22% at 0.5
  // steps per width, 1.2% at the default 4, 0.025% at 32; asserted 2% and 0.1%.
  hair::TexelSet ts = single_texel(twisted_corners(3), 60, 0.001f, 8);
  Rng rng(5);
  for (auto& l : ts.density[0].levels)
    for (float& v : l) v = 60.0f * (0.2f + 1.6f * rng.uniform());
  Bench b(std::move(ts));
  render::TexelIntegrator::Scratch s;
  double err_coarse = 0, err_default = 0, err_fine = 0, total = 0;
  for (int i = 0; i < 40; ++i) {
    Vec3 target =
        hair::texel_point(b.ts.texels[0], Vec3(rng.uniform(), rng.uniform(), rng.uniform()));
    Vec3 org = target + glm::normalize(Vec3(rng.uniform() - 0.5f, rng.uniform() - 0.5f, 0.3f));
    Vec3 dir = glm::normalize(target - org);
    b.tscene->gather(org, dir, 0, INFINITY, &s.intervals);
    ASSERT_EQ(s.intervals.size(), 1u);
    auto iv = s.intervals;
    double ref = b.integrator->optical_depth(iv, org, dir, 256, 0, s);
    ASSERT_GT(ref, 0);
    err_coarse += std::fabs(b.integrator->optical_depth(iv, org, dir, 0.5f, 0, s) - ref);
    err_default += std::fabs(b.integrator->optical_depth(iv, org, dir, 4, 0, s) - ref);
    err_fine += std::fabs(b.integrator->optical_depth(iv, org, dir, 32, 0, s) - ref);
    total += ref;
  }
  std::printf("march relative error: 0.5 steps %.5f, 4 steps %.5f, 32 steps %.5f\n",
              err_coarse / total, err_default / total, err_fine / total);
  EXPECT_LT(err_default, 0.02 * total);
  EXPECT_LT(err_fine, 0.001 * total);
  EXPECT_LT(err_fine, err_default);
  EXPECT_LT(err_default, err_coarse);
}

TEST(Texel, RadianceMarchConvergesAndMatchesAnalyticSlab) {
  // A homogeneous slab seen across its fibres, lit by one unshadowed light and no
  // ambient: brightness = (1 - exp(-sigma d)) * Psi, independent of the step.
  const float n = 100, r = 0.001f, sigma = n / (0.2f * 0.2f) * 2 * r;
  Bench b(single_texel(box_corners(Vec3(0.2f, 0.2f, 1.0f)), n, r));
  scene::Light l;
  l.direction = glm::normalize(Vec3(0, 1, 1));
  l.shadows = false;
  b.sc.lights = {l};
  b.sc.render.ambient = Vec3(0);
  render::TexelIntegrator integ({&b.sc, nullptr, &b.ts, &b.head, b.tscene.get()}, false);
  render::TexelIntegrator::Scratch s;
  Vec3 org(-1, 0.1f, 0.5f), dir(1, 0, 0);
  Vec3 psi = render::kajiya_kay(b.sc.material.hair, Vec3(0, 0, 1), l.direction, dir) * l.intensity *
             l.color;
  for (float steps : {1.0f, 4.0f, 64.0f}) {
    auto rad = integ.march(org, dir, INFINITY, 0, steps, s);
    EXPECT_NEAR(rad.transmittance, std::exp(-sigma * 0.2f), 1e-5);
    EXPECT_NEAR(rad.L.x, (1 - std::exp(-sigma * 0.2f)) * psi.x, 1e-4 * psi.x) << steps;
    EXPECT_GT(rad.depth, 1.0f);
  }
  // The renderer's camera rays: the extinction times kCameraCoverage.
  const float k = render::TexelIntegrator::kCameraCoverage;
  auto rad = integ.march(org, dir, INFINITY, 0, 4, s, false, k);
  EXPECT_NEAR(rad.transmittance, std::exp(-k * sigma * 0.2f), 1e-5);
  EXPECT_NEAR(rad.L.x, (1 - std::exp(-k * sigma * 0.2f)) * psi.x, 1e-4 * psi.x);
}

/// An axis-aligned box as a closed mesh, its triangles wound outward.
TriMesh box_mesh(const Vec3& lo, const Vec3& hi) {
  TriMesh m;
  for (int k = 0; k < 8; ++k)
    m.positions.push_back(Vec3(k & 1 ? hi.x : lo.x, k & 2 ? hi.y : lo.y, k & 4 ? hi.z : lo.z));
  // Each face's corners counter-clockwise seen from outside.
  const uint32_t f[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                            {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : f)
    m.triangles.push_back({q[0], q[1], q[2]}), m.triangles.push_back({q[0], q[2], q[3]});
  return m;
}

TEST(Texel, LightCachePointsInsideTheHeadAreNotShadowedByIt) {
  // A texel whose root end (s = 0) lies inside a box "head", lit from the side: the
  // light cache's points at s = 0 are inside the head and their rays leave it. No
  // visible point of the texel is in the head's shadow, so the head must not darken
  // the texel: before the cache gave such points what the point where their ray leaves
  // the head sees, they counted as shadowed, and the march (which interpolates the
  // cache's head visibility) drew the texel at s = 0.3 at 0.6 of its brightness.
  const float n = 20, r = 0.001f;  // sigma = 1 per unit length: the hair shadows little
  const TriMesh box = box_mesh(Vec3(-0.5f, -0.5f, -1.0f), Vec3(0.5f, 0.5f, 0.05f));
  scene::Light l;
  l.direction = Vec3(1, 0, 0);
  l.shadows = true;
  auto brightness = [&](const TriMesh* head_mesh) {
    Bench b(single_texel(box_corners(Vec3(0.2f, 0.2f, 1.0f)), n, r));
    b.sc.lights = {l};
    b.sc.render.ambient = Vec3(0);
    b.sc.render.shadows = true;
    accel::RenderScene head(b.device, head_mesh, nullptr, {});
    render::TexelIntegrator integ({&b.sc, head_mesh, &b.ts, &head, b.tscene.get()}, false);
    render::TexelIntegrator::Scratch s;
    return integ.march(Vec3(-1, 0.1f, 0.3f), Vec3(1, 0, 0), INFINITY, 0, 4, s).L.x;
  };
  const float open = brightness(nullptr), with_head = brightness(&box);
  ASSERT_GT(open, 0);
  EXPECT_GT(with_head, 0.95f * open);
  EXPECT_LT(with_head, 1.05f * open);
}

TEST(Texel, DensityMapsKeepEveryHairAndLevelsKeepTheMean) {
  scene::Scene sc = scene::default_scene();
  accel::Device device;
  scene::Model m = scene::build_model(sc, device);
  hair::TexelSet ts = hair::make_texel_set(m.styled, m.strands, sc.hair, scene::texel_params(sc));
  EXPECT_EQ(ts.size(), hair::straight_texels(m.styled, m.strands, scene::texel_params(sc)).size());
  EXPECT_EQ(ts.density.size(), m.styled.volumes.size());
  std::vector<size_t> per_volume(m.styled.volumes.size(), 0);
  for (uint32_t v : m.strands.volume) ++per_volume[v];
  double total = 0;
  for (size_t v = 0; v < ts.density.size(); ++v) {
    const hair::DensityMap& d = ts.density[v];
    ASSERT_EQ(d.size, 8);
    ASSERT_EQ(d.levels.size(), 4u);  // 8, 4, 2, 1
    for (const auto& level : d.levels) {
      double mean = 0;
      for (float x : level) mean += x;
      mean /= double(level.size());  // hairs per unit (u,v) area = hairs in the volume
      EXPECT_NEAR(mean, double(per_volume[v]), 1e-3 * (1 + per_volume[v]));
    }
    total += d.levels.back()[0];
    if (per_volume[v]) {
      EXPECT_FLOAT_EQ(ts.ends[v].survival[0], 1.0f);
      EXPECT_LE(ts.ends[v].survival[16], ts.ends[v].survival[0]);
    }
  }
  EXPECT_NEAR(total, double(m.strands.size()), 1.0);
  // Every texel lies inside its box and has a positive width.
  for (size_t k = 0; k < ts.size(); ++k) {
    EXPECT_GT(ts.width[k], 0);
    Vec3 c = hair::texel_point(ts.texels[k], Vec3(0.5f));
    EXPECT_TRUE(ts.bounds[k].contains(c, 1e-6f));
  }
}

/// 500 rays from one eye aimed at and around twisted texel `seed` (random stream
/// `stream`): f(tx, faces prepared for the eye, eye, unit direction) for each.
template <class F>
void rays_at_twisted_texel(uint64_t seed, uint64_t stream, F&& f) {
  hair::StraightTexel tx{0, 0, 1, twisted_corners(seed)};
  const Vec3 eye(0.4f, -0.3f, 1.7f);
  const hair::TexelFaces faces = hair::texel_faces(tx, eye);
  Rng rng(seed, stream);
  for (int i = 0; i < 500; ++i) {
    Vec3 target =
        hair::texel_point(tx, Vec3(rng.uniform(), rng.uniform(), rng.uniform()) * 1.4f - 0.2f);
    f(tx, faces, eye, glm::normalize(target - eye));
  }
}

// Where a volume's hairs end (from its shortest hair's end to its longest's) the
// texels are straight within tip_tolerance, the piece leaving the scalp within
// root_tolerance (the finer where both hold), elsewhere within tolerance, measured as
// the cut measures it (the edges' largest distance from their chords, over the
// cross-section size); the cut refines the uniform one.
TEST(Texel, HairEndsAndRootsAreCutFinerThanTheRest) {
  scene::Scene sc = scene::default_scene();
  accel::Device device;
  scene::Model m = scene::build_model(sc, device);
  const hair::TexelParams p = scene::texel_params(sc);
  ASSERT_LT(p.tip_tolerance, p.tolerance);
  ASSERT_LT(p.root_tolerance, p.tip_tolerance);
  hair::TexelParams uniform = p;
  uniform.tip_tolerance = uniform.root_tolerance = p.tolerance;
  const auto fine = hair::straight_texels(m.styled, m.strands, p);
  const auto coarse = hair::straight_texels(m.styled, m.strands, uniform);
  EXPECT_EQ(coarse.size(), hair::straight_texels(m.styled, p.tolerance).size());
  EXPECT_GT(fine.size(), coarse.size());
  std::vector<float> lo(m.styled.volumes.size(), 1.0f), hi(m.styled.volumes.size(), 0.0f);
  for (size_t h = 0; h < m.strands.size(); ++h) {
    const uint32_t v = m.strands.volume[h];
    lo[v] = std::min(lo[v], m.strands.t_end[h]), hi[v] = std::max(hi[v], m.strands.t_end[h]);
  }
  auto straightness = [&](const hair::StraightTexel& tx) {  // of a whole piece
    const CurlyVolume& vol = m.styled.volumes[tx.volume];
    float dev = 0;
    for (int e = 0; e < 4; ++e)
      for (int k = 1; k < 8; ++k) {
        const float s = k / 8.0f;
        const Vec3 chord = glm::mix(tx.corners[size_t(e)], tx.corners[size_t(4 + e)], s);
        dev =
            std::max(dev, glm::length(vol.edge[size_t(e)].eval(glm::mix(tx.t0, tx.t1, s)) - chord));
      }
    const auto& c = tx.corners;
    const float size = 0.25f * (glm::length(c[3] - c[0]) + glm::length(c[2] - c[1]) +
                                glm::length(c[7] - c[4]) + glm::length(c[6] - c[5]));
    return dev / std::max(size, 1e-6f);
  };
  // The fine cut refines the uniform one: each texel lies inside one of its texels.
  std::map<uint32_t, std::vector<std::pair<float, float>>> uniform_cut;
  for (const auto& tx : coarse) uniform_cut[tx.volume].push_back({tx.t0, tx.t1});
  size_t at_ends = 0, roots = 0;
  for (const auto& tx : fine) {
    // The parts of a fold (cut across, Texel.AFoldedVolumeIsCutAtItsFold) are checked
    // through their piece: its part at (u, v) = (0, 0) has the piece's corner 0.
    if (tx.lo != Vec2(0.0f)) continue;
    hair::StraightTexel piece = tx;
    for (size_t e = 0; e < 4; ++e)
      piece.corners[e] = m.styled.volumes[tx.volume].edge[e].eval(tx.t0),
      piece.corners[4 + e] = m.styled.volumes[tx.volume].edge[e].eval(tx.t1);
    // Where hairs end, and the piece that leaves the scalp.
    const bool ends = tx.t1 > lo[tx.volume] && tx.t0 < hi[tx.volume];
    at_ends += ends;
    roots += tx.t0 == 0;
    const float tol = tx.t0 == 0 ? p.root_tolerance
                      : ends     ? p.tip_tolerance
                                 : p.tolerance;  // root finest
    bool inside = false;
    for (auto [a, b] : uniform_cut[tx.volume]) inside = inside || (a <= tx.t0 && tx.t1 <= b);
    EXPECT_TRUE(inside) << "volume " << tx.volume << " t " << tx.t0 << ".." << tx.t1;
    if (tx.t1 - tx.t0 < 1.0f / 2048) continue;  // the cut's floor on a piece's length
    EXPECT_LE(straightness(piece), tol * 1.0001f)
        << "volume " << tx.volume << " t " << tx.t0 << ".." << tx.t1;
  }
  EXPECT_EQ(roots, m.styled.volumes.size());    // one root piece a volume
  EXPECT_GT(at_ends, m.styled.volumes.size());  // pieces holding hair ends, not roots
}

TEST(Texel, ClipFromPreparedFacesMatchesTheClipFromCorners) {
  // The camera's clips use faces prepared once for the eye; they must give the same
  // interval and end coordinates as the clip from the corners, for any direction.
  for (uint64_t seed = 1; seed <= 4; ++seed) {
    int hits = 0;
    rays_at_twisted_texel(seed, 5,
                          [&](const hair::StraightTexel& tx, const hair::TexelFaces& faces,
                              const Vec3& eye, const Vec3& dir) {
                            hair::TexelClip a, b;
                            const bool ha = hair::clip_texel(tx, eye, dir, 0, INFINITY, &a);
                            const bool hb = hair::clip_texel(faces, dir, 0, INFINITY, &b);
                            ASSERT_EQ(ha, hb);
                            if (!ha) return;
                            ++hits;
                            EXPECT_NEAR(a.t0, b.t0, 1e-5f);
                            EXPECT_NEAR(a.t1, b.t1, 1e-5f);
                            EXPECT_LT(glm::length(a.uvs0 - b.uvs0), 1e-4f);
                            EXPECT_LT(glm::length(a.uvs1 - b.uvs1), 1e-4f);
                          });
    EXPECT_GT(hits, 200);  // the rays aim at and around the texel: most cross it
  }
}

TEST(Texel, ClipWithAFaceHintIsTheFullClip) {
  // The camera's samples pass the faces a pixel's previous sample crossed as a hint;
  // the clip then solves only those faces. For a ray that crosses the boundary twice,
  // whatever the hint (right, stale from a neighbouring ray, or wrong), the result
  // must be the full clip's, and the faces it hands back must be the hint for a ray
  // through the same faces.
  for (uint64_t seed = 1; seed <= 4; ++seed) {
    int hinted = 0, wrong = 0;
    uint8_t previous = hair::kNoFaces;
    rays_at_twisted_texel(seed, 9,
                          [&](const hair::StraightTexel&, const hair::TexelFaces& faces,
                              const Vec3&, const Vec3& dir) {
                            hair::TexelClip full;
                            const bool hit = hair::clip_texel(faces, dir, 0, INFINITY, &full);
                            uint8_t own = hair::kNoFaces;
                            hair::TexelClip first;
                            ASSERT_EQ(hair::clip_texel(faces, dir, 0, INFINITY, &first, &own), hit);
                            if (!hit) {
                              EXPECT_EQ(own, hair::kNoFaces);
                              return;
                            }
                            // More than two crossings (a root near an edge counts on both faces):
                            // no hint is left, and a hint from elsewhere may take a pair of them
                            // (see clip_texel).
                            if (own == hair::kNoFaces) return;
                            // Its own faces, the previous ray's, and a wrong pair (the faces just
                            // after).
                            const uint8_t off =
                                uint8_t(((own & 7) + 1) % 6 | ((own >> 3 & 7) + 1) % 6 << 3);
                            for (uint8_t hint : {own, previous, off}) {
                              uint8_t f = hint;
                              hair::TexelClip c;
                              ASSERT_TRUE(hair::clip_texel(faces, dir, 0, INFINITY, &c, &f));
                              EXPECT_NEAR(c.t0, full.t0, 1e-5f);
                              EXPECT_NEAR(c.t1, full.t1, 1e-5f);
                              EXPECT_LT(glm::length(c.uvs0 - full.uvs0), 1e-4f);
                              EXPECT_LT(glm::length(c.uvs1 - full.uvs1), 1e-4f);
                              EXPECT_EQ(f, own);
                            }
                            ++hinted;
                            wrong += off != own;
                            previous = own;
                          });
    EXPECT_GT(hinted, 200);
    EXPECT_GT(wrong, 200);
  }
}

TEST(Texel, WindowedGatherIsTheFirstEntryAndTheGatherAfterIt) {
  // gather_window finds the first entry and the window after it in one traversal, by
  // cutting the ray as nearer entries turn up; it must equal the whole ray's gather
  // cut to the window after its first entry.
  scene::Scene sc = scene::default_scene();
  sc.hair.count = 2000;
  accel::Device device(1);
  scene::Model m = scene::build_model(sc, device);
  hair::TexelSet ts = hair::make_texel_set(m.styled, m.strands, sc.hair, {0.1f, 8});
  accel::TexelScene scene(device, ts.bounds, &ts.hulls, 0.01f);
  Rng rng(7);
  const Bounds3 all = [&] {
    Bounds3 b;
    for (const Bounds3& x : ts.bounds) b.extend(x.lo), b.extend(x.hi);
    return b;
  }();
  int entered = 0;
  std::vector<accel::TexelInterval> a, b;
  for (int i = 0; i < 300; ++i) {
    const Vec3 target = glm::mix(all.lo, all.hi, Vec3(rng.uniform(), rng.uniform(), rng.uniform()));
    const Vec3 org = target + 3.0f * glm::normalize(Vec3(rng.uniform() - 0.5f, rng.uniform() - 0.5f,
                                                         rng.uniform() - 0.5f));
    const Vec3 dir = glm::normalize(target - org);
    const float cone = i % 2 ? 0.002f : 0.0f, window = 0.05f + 0.2f * rng.uniform();
    scene.gather(org, dir, 0.0f, INFINITY, &a, cone);
    const float v0 = scene.gather_window(org, dir, 0.0f, INFINITY, window, &b, cone);
    if (a.empty()) {
      EXPECT_EQ(v0, INFINITY);
      EXPECT_TRUE(b.empty());
      continue;
    }
    ++entered;
    const float w0 = a.front().t0;  // sorted by entry
    ASSERT_EQ(w0, v0);
    a.erase(std::remove_if(a.begin(), a.end(),
                           [&](const accel::TexelInterval& iv) { return !(iv.t0 < w0 + window); }),
            a.end());
    for (accel::TexelInterval& iv : a) iv.t1 = std::min(iv.t1, w0 + window);
    ASSERT_EQ(a.size(), b.size());
    for (size_t k = 0; k < a.size(); ++k) {
      EXPECT_EQ(a[k].texel, b[k].texel);
      EXPECT_FLOAT_EQ(a[k].t0, b[k].t0);
      EXPECT_FLOAT_EQ(a[k].t1, b[k].t1);
    }
  }
  EXPECT_GT(entered, 100);
}

TEST(Texel, LightCacheIsFilledWhenReadAndTheSameInAnyOrder) {
  // The light cache's points are filled texel by texel when a ray first reads them
  // (on the default scene at 1024^2 a quarter of the texels are ever read). Each value
  // is a function of its world point alone, and a texel that shares a face with a
  // neighbour already filled takes that face's values from it: so reading the strands'
  // shadows in one order or the opposite one, on two fresh integrators, must give the
  // same values, bit for bit, and only the texels read may be filled.
  scene::Scene sc = scene::default_scene();
  sc.hair.count = 4000;
  accel::Device device(1);
  scene::Model m = scene::build_model(sc, device);
  const hair::TexelSet ts =
      hair::make_texel_set(m.styled, m.strands, sc.hair, scene::texel_params(sc));
  accel::RenderScene head(device, &m.head, nullptr, {});
  accel::TexelScene tscene(device, ts.bounds, &ts.hulls);
  const render::TexelInput in{&sc, &m.head, &ts, &head, &tscene, nullptr, false};
  render::TexelIntegrator forward(in, false), backward(in, false);
  ASSERT_TRUE(forward.cached(0));
  EXPECT_EQ(forward.cache_filled(), 0u) << "nothing is read before the render";
  // Points along the hairs of the first 60 volumes, at the root, the middle and the end.
  struct Query {
    uint32_t volume;
    Vec2 uv;
    float t;
    Vec3 x;
  };
  std::vector<Query> q;
  for (size_t h = 0; h < m.strands.size(); ++h) {
    if (m.strands.volume[h] >= 60) continue;
    const BezierChain c = m.strands.chain(h);
    const float n = float(c.segments());
    for (float f : {0.0f, 0.5f, 1.0f})
      q.push_back({m.strands.volume[h], m.strands.uv_at(h, f * n), m.strands.volume_t(h, f * n),
                   c.eval(f)});
  }
  ASSERT_GT(q.size(), 300u);
  const Vec3 L = glm::normalize(sc.lights[0].direction);  // toward the light
  std::vector<float> a(q.size()), b(q.size());
  for (size_t i = 0; i < q.size(); ++i)
    a[i] = forward.strand_visibility(0, q[i].volume, q[i].uv, q[i].t, q[i].x, L, INFINITY);
  for (size_t i = q.size(); i-- > 0;)
    b[i] = backward.strand_visibility(0, q[i].volume, q[i].uv, q[i].t, q[i].x, L, INFINITY);
  size_t in_60 = 0, shadowed = 0;
  for (const hair::StraightTexel& tx : ts.texels) in_60 += tx.volume < 60;
  for (size_t i = 0; i < q.size(); ++i) {
    ASSERT_EQ(std::memcmp(&a[i], &b[i], sizeof(float)), 0) << "query " << i;
    shadowed += a[i] < 0.9f;
  }
  EXPECT_GT(shadowed, q.size() / 10) << "the hair must shadow some of its own points";
  EXPECT_GT(forward.cache_filled(), 60u);
  EXPECT_LE(forward.cache_filled(), in_60) << "only the texels read are filled";
  EXPECT_EQ(forward.cache_filled(), backward.cache_filled());
}

TEST(Texel, AFoldedVolumeIsCutAtItsFold) {
  // A volume whose u = 1 side is turned over (its two edges there swapped in v): its
  // cross-section folds over itself at u = 1 / 1.2, where d/dv vanishes, and space
  // between y = 0.4 and 0.6 holds two layers of its hair. A straight texel of it
  // would turn both ways inside, and its inverse map find one of the two layers: the
  // texels must be cut there into two that each turn one way, whose corners lie on
  // the volume. (Before, the long style's skin under its side hair took 15 to 20%
  // too little of the hair's shadow where its volumes fold; docs/TEXELS.md.)
  auto line = [](Vec3 a, Vec3 b) {
    BezierChain c;
    for (int k = 0; k < 4; ++k) c.points.push_back(glm::mix(a, b, k / 3.0f));
    return c;
  };
  auto texels_of = [&](float y1, float y3) {
    CurlyVolume vol;
    vol.edge[0] = line(Vec3(0, 0, 0), Vec3(0, 0, 1));
    vol.edge[1] = line(Vec3(1, y1, 0), Vec3(1, y1, 1));
    vol.edge[2] = line(Vec3(0, 1, 0), Vec3(0, 1, 1));
    vol.edge[3] = line(Vec3(1, y3, 0), Vec3(1, y3, 1));
    style::Styled st;
    st.volumes = {vol};
    return std::make_pair(vol, hair::straight_texels(st, 0.1f));
  };
  const auto [flat, whole] = texels_of(0.0f, 1.0f);
  ASSERT_EQ(whole.size(), 1u) << "a volume that does not fold stays whole";
  EXPECT_EQ(whole[0].lo, Vec2(0.0f));
  EXPECT_EQ(whole[0].hi, Vec2(1.0f));
  const auto [vol, parts] = texels_of(0.6f, 0.4f);
  ASSERT_EQ(parts.size(), 2u);
  EXPECT_EQ(parts[0].lo, Vec2(0.0f));
  EXPECT_NEAR(parts[0].hi.x, 1 / 1.2f, 1e-3f);
  EXPECT_EQ(parts[0].hi.y, 1.0f);
  EXPECT_EQ(parts[1].lo.x, parts[0].hi.x);
  EXPECT_EQ(parts[1].hi, Vec2(1.0f));
  for (const hair::StraightTexel& tx : parts) {
    int pos = 0, neg = 0;
    for (int k = 0; k < 125; ++k) {
      const Vec3 p(0.1f + 0.2f * float(k % 5), 0.1f + 0.2f * float(k / 5 % 5),
                   0.25f * float(k / 25));
      const auto J = hair::texel_jacobian(tx, p);
      const float det = glm::dot(glm::cross(J[0], J[1]), J[2]);
      pos += det > 0, neg += det < 0;
    }
    EXPECT_TRUE(pos == 0 || neg == 0) << pos << " turn one way, " << neg << " the other";
    for (int c = 0; c < 8; ++c) {
      const Vec2 uv = tx.volume_uv(float(c & 1), float(c >> 1 & 1));
      EXPECT_LT(glm::length(tx.corners[size_t(c)] - vol.eval(uv.x, uv.y, c < 4 ? 0.0f : 1.0f)),
                1e-6f);
    }
    // A point of the part's own (u, v) is the volume's point at the part's share of it.
    const Vec2 uv = tx.volume_uv(0.3f, 0.7f);
    EXPECT_LT(
        glm::length(hair::texel_point(tx, Vec3(0.3f, 0.7f, 0.5f)) - vol.eval(uv.x, uv.y, 0.5f)),
        1e-5f);
  }
}
