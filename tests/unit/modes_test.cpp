// The three renderers against each other: texels against strands (the coarse look
// after a blur), the OpenGL raster reference against the ray tracer (shadows off),
// the raster prisms' geometry, and determinism across thread counts.
#include <gtest/gtest.h>

#include <cmath>

#include "image/image_io.h"
#include "raster/raster.h"
#include "scene/model.h"
#include "still/still.h"

using namespace tressel;

namespace {

struct Rendered {
  scene::Scene sc;
  Image image;
};

Image render_mode(scene::Scene sc, scene::RenderMode mode) {
  sc.render.mode = mode;
  accel::Device device;
  scene::Model m = scene::build_model(sc, device);
  return still::render(sc, m, device, false).image;
}

scene::Scene small_default(int size, int spp) {
  scene::Scene sc = scene::default_scene();
  sc.render.width = sc.render.height = size;
  sc.render.spp = spp;
  sc.render.texel.light_samples = 2;
  sc.render.texel.light_samples_along = 2;
  return sc;
}

double channel_mean(const Image& img, const std::string& name) {
  int c = img.channel(name);
  EXPECT_GE(c, 0) << name;
  double s = 0;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) s += img.pixel(x, y)[c];
  return s / (double(img.width) * img.height);
}

/// Largest difference of per-tile means of channel `name` over T x T tiles.
double worst_tile(const Image& a, const Image& b, const std::string& name, int T) {
  int ca = a.channel(name), cb = b.channel(name);
  double worst = 0;
  for (int ty = 0; ty < a.height / T; ++ty)
    for (int tx = 0; tx < a.width / T; ++tx) {
      double sa = 0, sb = 0;
      for (int y = ty * T; y < (ty + 1) * T; ++y)
        for (int x = tx * T; x < (tx + 1) * T; ++x)
          sa += a.pixel(x, y)[ca], sb += b.pixel(x, y)[cb];
      worst = std::max(worst, std::fabs(sa - sb) / (T * T));
    }
  return worst;
}

}  // namespace

// The texel renderer draws the same style as the strands, so once individual fibres
// are blurred away (Gaussian, radius 3 px at 160 x 160: about one curly volume's
// width), the images must agree. Measured: RMSE 0.0084 (0.0097 before the skin's
// shadow was marched where the hair's shadow edge crosses a triangle), hair coverage
// 0.085 vs 0.086 (the density model assumes randomly placed fibres; the
// strands sit on a low-discrepancy lattice, which covers a little more). Asserted:
// RMSE 0.02, colour 5%, coverage 10%. Checked by hand: twice the fibre radius (twice
// the density) fails (RMSE 0.024 and the mean colour); a hair colour 0.03 brighter
// does not (the renderers differ by about that much in places), so this test guards
// the coarse look, and the golden images guard the colour.
TEST(Modes, CurveShapeFromTheSceneFileReachesTheStrandRenderer) {
  // render.curve_shape: "round" unless the scene says "flat" or "linear"; the stats say
  // which ran.
  auto shape_stat = [](const scene::Scene& sc) {
    accel::Device device;
    scene::Model m = scene::build_model(sc, device);
    for (const auto& [k, v] : still::render(sc, m, device, false).stats)
      if (k == "curve shape") return v;
    return std::string("(none)");
  };
  scene::Scene round = scene::parse_scene(R"({ "render": { "width": 16, "height": 16, "spp": 1 },
                                               "hair": { "count": 2000 } })",
                                          "round.json");
  scene::Scene flat = scene::parse_scene(
      R"({ "render": { "width": 16, "height": 16, "spp": 1, "curve_shape": "flat" },
           "hair": { "count": 2000 } })",
      "flat.json");
  scene::Scene linear = scene::parse_scene(
      R"({ "render": { "width": 16, "height": 16, "spp": 1, "curve_shape": "linear",
                       "curve_tolerance": 0.5 },
           "hair": { "count": 2000 } })",
      "linear.json");
  EXPECT_EQ(round.render.curve_shape, scene::CurveShape::round);
  EXPECT_EQ(flat.render.curve_shape, scene::CurveShape::flat);
  EXPECT_EQ(linear.render.curve_shape, scene::CurveShape::linear);
  EXPECT_EQ(linear.render.curve_tolerance, 0.5f);
  EXPECT_EQ(shape_stat(round).rfind("round", 0), 0u) << shape_stat(round);
  EXPECT_EQ(shape_stat(flat).rfind("flat", 0), 0u) << shape_stat(flat);
  EXPECT_EQ(shape_stat(linear).rfind("linear", 0), 0u) << shape_stat(linear);
}

TEST(Modes, TexelsMatchStrandsAfterBlur) {
  scene::Scene sc = small_default(160, 4);
  Image strands = render_mode(sc, scene::RenderMode::strands);
  Image texels = render_mode(sc, scene::RenderMode::texels);
  double cov_s = channel_mean(strands, "coverage"), cov_t = channel_mean(texels, "coverage");
  ASSERT_GT(cov_s, 0.05) << "the strand render shows almost no hair";
  EXPECT_NEAR(cov_t, cov_s, 0.10 * cov_s);
  for (const char* c : {"R", "G", "B"})
    EXPECT_NEAR(channel_mean(texels, c), channel_mean(strands, c), 0.05 * channel_mean(strands, c))
        << c;
  image::Comparison cmp = image::compare(strands, texels, 3, 0.02f, 3.0f);
  std::printf("texels vs strands, blur 3 px: RMSE %.4f, PSNR %.1f dB, coverage %.3f vs %.3f\n",
              cmp.rmse, cmp.psnr, cov_t, cov_s);
  EXPECT_LT(cmp.rmse, 0.02);
}

TEST(Modes, TexelImageIsTheSameOnAnyThreadCount) {
  scene::Scene sc = small_default(64, 2);
  sc.render.threads = 1;
  Image a = render_mode(sc, scene::RenderMode::texels);
  sc.render.threads = 2;
  Image b = render_mode(sc, scene::RenderMode::texels);
  ASSERT_EQ(a.data.size(), b.data.size());
  EXPECT_TRUE(a.data == b.data);
  EXPECT_GT(channel_mean(a, "coverage"), 0.05);
}

// The project's evidence that both paths place and shade hair alike: the same
// strands, camera, lights and material, shadows off, 16 samples each. The raster
// draws square prisms of the round fibre's mean width and box-filters each pass's
// 4 samples; the ray tracer hits round tubes with a tent filter. So single pixels
// on hair silhouettes differ (sampling noise on sub-pixel fibres), areas do not.
// Measured: RMSE 0.0060 after a 2 px blur; over 16 x 16 px tiles the worst mean
// differences are 0.013 in hair coverage, 0.009 in A, 0.009 in red; mean coverage
// 0.1178 vs 0.1181. Asserted: RMSE 0.01, tiles 0.02. Checked by hand: the camera
// moved 3 px fails (tile coverage and A 0.025), hair colour 0.03 brighter fails
// (tile red 0.050, RMSE 0.017); a 1 px move does not.
TEST(Modes, RasterMatchesRayTracerWithoutShadows) {
  scene::Scene sc = small_default(160, 16);
  sc.render.shadows = false;
  Image rt = render_mode(sc, scene::RenderMode::strands);
  Image gl = render_mode(sc, scene::RenderMode::raster);
  ASSERT_EQ(gl.width, rt.width);
  double cov_rt = channel_mean(rt, "coverage"), cov_gl = channel_mean(gl, "coverage");
  ASSERT_GT(cov_rt, 0.05);
  image::Comparison cmp = image::compare(rt, gl, 3, 0.02f, 2.0f);
  double tile_cov = worst_tile(rt, gl, "coverage", 16), tile_r = worst_tile(rt, gl, "R", 16),
         tile_a = worst_tile(rt, gl, "A", 16);
  std::printf(
      "raster vs ray tracer: RMSE %.4f (blur 2 px), PSNR %.1f dB, coverage %.4f vs %.4f, worst "
      "tile: coverage %.4f, A %.4f, R %.4f\n",
      cmp.rmse, cmp.psnr, cov_gl, cov_rt, tile_cov, tile_a, tile_r);
  EXPECT_LT(cmp.rmse, 0.01);
  EXPECT_LT(tile_cov, 0.02);
  EXPECT_LT(tile_a, 0.02);
  EXPECT_LT(tile_r, 0.02);
}

TEST(Raster, PrismsFollowTheCurveWithARotationMinimizingSquare) {
  hair::Strands s;
  // One curly hair: two segments of a helix-like chain.
  std::vector<Vec3> pts{{0, 0, 0},           {0.1f, 0.05f, 0},      {0.15f, 0.15f, 0.05f},
                        {0.1f, 0.25f, 0.1f}, {0.05f, 0.35f, 0.15f}, {-0.05f, 0.4f, 0.1f},
                        {-0.1f, 0.5f, 0}};
  for (size_t i = 0; i < pts.size(); ++i) {
    s.points.push_back(pts[i]);
    s.radius.push_back(0.01f - 0.005f * float(i) / 6.0f);
  }
  s.offset.push_back(uint32_t(pts.size()));
  s.volume.push_back(0);
  s.uv.push_back(Vec2(0));
  const float tol = 1e-3f;
  raster::Prism p = raster::tessellate(s, 0, tol);
  const size_t rings = p.tangents.size();
  ASSERT_GE(rings, 6u);
  ASSERT_EQ(p.corners.size(), 4 * rings);
  BezierChain c = s.chain(0);
  for (size_t k = 0; k < rings; ++k) {
    Vec3 center(0);
    for (int j = 0; j < 4; ++j) center += 0.25f * p.corners[4 * k + j];
    EXPECT_LT(glm::length(center - c.eval(p.params[k])), 1e-5f);  // rings sit on the curve
    float r = 0.01f - 0.005f * p.params[k];
    for (int j = 0; j < 4; ++j) {
      Vec3 d = p.corners[4 * k + j] - center;
      EXPECT_NEAR(glm::length(d), 0.78539816f * r * std::sqrt(2.0f), 1e-5f);  // half side pi/4 r
      EXPECT_NEAR(glm::dot(d, p.tangents[k]), 0, 1e-5f);  // square across the tangent
    }
    if (k) {
      // Chord error: the curve midway between rings stays within the tolerance of the chord.
      float tm = 0.5f * (p.params[k - 1] + p.params[k]);
      Vec3 chord_mid = 0.5f * (c.eval(p.params[k - 1]) + c.eval(p.params[k]));
      EXPECT_LT(glm::length(c.eval(tm) - chord_mid), tol * 1.01f);
      // Rotation-minimizing: the frame turns about the tangent only as much as the curve
      // forces; between close rings the corner direction changes little.
      Vec3 a = glm::normalize(p.corners[4 * (k - 1)] - c.eval(p.params[k - 1]));
      Vec3 b = glm::normalize(p.corners[4 * k] - c.eval(p.params[k]));
      float turn = std::acos(std::clamp(glm::dot(p.tangents[k - 1], p.tangents[k]), -1.0f, 1.0f));
      EXPECT_LT(std::acos(std::clamp(glm::dot(a, b), -1.0f, 1.0f)), turn + 0.02f);
    }
  }
  // Finer tolerance, more rings.
  EXPECT_GT(raster::tessellate(s, 0, tol / 16).tangents.size(), rings);
}
