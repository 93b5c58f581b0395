// The chiang model in the strand renderer: a single fibre against the model
// integrated across its width, the layers summing to the beauty, determinism of
// the bounces, Kajiya-Kay untouched by the chiang keys, and the texel and raster
// modes saying that they shade with Kajiya-Kay.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "render/chiang.h"
#include "render/render.h"
#include "scene/model.h"
#include "still/still.h"

using namespace tressel;

namespace {

scene::Scene small_scene() {
  scene::Scene sc = scene::default_scene();
  sc.hair.count = 8000;
  sc.render.width = sc.render.height = 64;
  sc.render.spp = 4;
  return sc;
}

std::string stat(const still::Result& r, const std::string& key) {
  for (const auto& [k, v] : r.stats)
    if (k == key) return v;
  return "";
}

bool same_pixels(const Image& a, const Image& b) {
  return a.data.size() == b.data.size() &&
         std::memcmp(a.data.data(), b.data.data(), a.data.size() * sizeof(float)) == 0;
}

}  // namespace

TEST(ChiangRender, SingleFibreMatchesTheModelIntegratedAcrossIt) {
  // A fibre along x seen nearly orthographically along -z: a column of pixels
  // summed is the radiance integrated across the fibre's width (the tent filter
  // keeps integrals), r / pixel times the integral of E S(h) over h in [-1, 1].
  // Round tubes and flat ribbons alike: a ribbon's h comes from its hit's offset
  // across the centre line, a tube's from its normal; both must cover [-1, 1] evenly.
  scene::Scene sc = scene::default_scene();
  sc.camera.position = Vec3(0, 0, 100);
  sc.camera.look_at = Vec3(0);
  sc.camera.fov_y = 0.06f;
  sc.render.width = sc.render.height = 32;
  sc.render.spp = 64;
  sc.render.ambient = sc.render.background = Vec3(0);
  sc.render.shadows = false;
  scene::Light light;
  light.direction = glm::normalize(Vec3(0.3f, 0.6f, 0.7f));
  light.color = Vec3(1.0f, 0.9f, 0.7f);
  light.intensity = 1.7f;
  sc.lights = {light};
  sc.material.hair_model = scene::HairModel::chiang;
  sc.material.chiang.absorption = scene::Absorption::sigma_a;
  sc.material.chiang.sigma_a = Vec3(0.2f, 0.5f, 1.0f);
  const float r = 0.02f;
  hair::Strands strands;
  for (int k = 0; k < 4; ++k)
    strands.points.push_back(Vec3(-2 + 4 * k / 3.0f, 0, 0)), strands.radius.push_back(r);
  strands.offset = {0, 4};
  strands.volume = {0};
  strands.uv = {Vec2(0)};
  accel::CurveSet cs = render::make_curve_set(strands, 0.5f, 1);
  accel::Device device(1);
  const render::Chiang m = render::chiang_material(sc.material.chiang);
  const Vec3 T(1, 0, 0), wo(0, 0, 1);
  Vec3 integral(0);
  const int n = 4000;
  for (int i = 0; i < n; ++i) {
    const float y = -1 + 2 * (i + 0.5f) / n;  // offset across the fibre, in radii
    const Vec3 normal(0, y, std::sqrt(1 - y * y));
    const render::FibreFrame fr = render::fibre_frame(T, wo, normal);
    integral +=
        render::chiang_f(m, fr.h, fr.to_local(wo), fr.to_local(light.direction)) * (2.0f / n);
  }
  const float pixel = 2 * 100 * std::tan(radians(sc.camera.fov_y) / 2) / sc.render.height;
  for (bool flat : {false, true}) {
    SCOPED_TRACE(flat ? "flat ribbons" : "round tubes");
    accel::RenderScene::Options opt;
    opt.flat_curves = flat;
    accel::RenderScene rs(device, nullptr, &cs, opt);
    Image img = render::render({&sc, nullptr, &cs, &rs}, nullptr, false);
    for (int x : {8, 16, 24}) {
      Vec3 column(0);
      for (int y = 0; y < img.height; ++y)
        column += Vec3(img.pixel(x, y)[0], img.pixel(x, y)[1], img.pixel(x, y)[2]);
      for (int c = 0; c < 3; ++c) {
        const double expected = light.intensity * light.color[c] * integral[c] * r / pixel;
        EXPECT_NEAR(column[c], expected, 0.01 * expected) << "column " << x << " channel " << c;
      }
    }
  }
}

TEST(ChiangRender, LayersSumToTheBeautyWithBounces) {
  scene::Scene sc = small_scene();
  sc.material.hair_model = scene::HairModel::chiang;
  sc.render.bounces = 2;
  for (size_t k = 0; k < scene::layer_names().size(); ++k)
    sc.output.layers.push_back(scene::Layer(k));
  accel::Device device;
  scene::Model m = scene::build_model(sc, device);
  const still::Result r = still::render(sc, m, device, false);
  const Image& img = r.image;
  const int R = img.channel("R"), d = img.channel("diffuse.R"), s = img.channel("specular.R"),
            a = img.channel("ambient.R"), b = img.channel("background.R");
  double worst = 0, specular = 0, diffuse = 0;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) {
      const float* p = img.pixel(x, y);
      for (int c = 0; c < 3; ++c)
        worst = std::max(worst,
                         double(std::fabs(p[d + c] + p[s + c] + p[a + c] + p[b + c] - p[R + c])));
      specular += p[s + 1], diffuse += p[d + 1];
    }
  EXPECT_LT(worst, 1e-5);
  EXPECT_GT(specular, 0.1);
  EXPECT_GT(diffuse, 0.1);
  EXPECT_NE(stat(r, "hair model").find("chiang"), std::string::npos);
  EXPECT_NE(stat(r, "rays").find("bounce"), std::string::npos);
}

TEST(ChiangRender, BouncesAreTheSameOnAnyThreadCountAndAddLight) {
  scene::Scene sc = small_scene();
  sc.material.hair_model = scene::HairModel::chiang;
  sc.material.chiang.eumelanin = 0.3f;  // blond: the bounces matter
  accel::Device device;
  scene::Model m = scene::build_model(sc, device);
  sc.render.bounces = 3;
  std::vector<Image> images;
  for (int threads : {1, 2, 3}) {
    sc.render.threads = threads;
    images.push_back(still::render(sc, m, device, false).image);
  }
  for (size_t i = 1; i < images.size(); ++i)
    EXPECT_TRUE(same_pixels(images[0], images[i])) << "thread count changed the image";
  sc.render.bounces = 0;
  const Image direct = still::render(sc, m, device, false).image;
  double with = 0, without = 0;
  for (int y = 0; y < direct.height; ++y)
    for (int x = 0; x < direct.width; ++x)
      if (direct.pixel(x, y)[5] == 1.0f)
        with += images[0].pixel(x, y)[1], without += direct.pixel(x, y)[1];
  EXPECT_GT(with, 1.1 * without) << "multiple scattering brightens blond hair";
}

TEST(ChiangRender, KajiyaKayIgnoresTheChiangKeys) {
  scene::Scene sc = small_scene();
  accel::Device device;
  scene::Model m = scene::build_model(sc, device);
  const Image a = still::render(sc, m, device, false).image;
  sc.material.chiang.eta = 1.3f, sc.material.chiang.beta_m = 0.7f, sc.render.bounces = 4;
  const still::Result r = still::render(sc, m, device, false);
  EXPECT_TRUE(same_pixels(a, r.image));
  EXPECT_EQ(stat(r, "hair model"), "kajiya_kay");
  sc.material.hair_model = scene::HairModel::chiang;
  EXPECT_FALSE(same_pixels(a, still::render(sc, m, device, false).image));
}

TEST(ChiangRender, TexelAndRasterModesSayTheyShadeWithKajiyaKay) {
  scene::Scene sc = small_scene();
  sc.material.hair_model = scene::HairModel::chiang;
  accel::Device device;
  scene::Model m = scene::build_model(sc, device);
  for (scene::RenderMode mode : {scene::RenderMode::texels, scene::RenderMode::raster}) {
    sc.render.mode = mode;
    still::Result r;
    try {
      r = still::render(sc, m, device, false);
    } catch (const std::exception& e) {
      if (mode == scene::RenderMode::raster) GTEST_SKIP() << "no GL context here: " << e.what();
      throw;
    }
    bool warned = false;
    for (const std::string& w : r.warnings)
      warned = warned || w.find("shades the hair with Kajiya-Kay") != std::string::npos;
    EXPECT_TRUE(warned) << scene::render_mode_names()[size_t(mode)];
    EXPECT_EQ(stat(r, "hair model").rfind("kajiya_kay (chiang was asked for", 0), 0u);
  }
}

TEST(ChiangRender, TexelShadowsLightItToo) {
  // render.shadows "texels": the chiang hair reads its shadows from the light cache;
  // the picture is close to the fibre-shadowed one on average, not the same.
  scene::Scene sc = small_scene();
  sc.material.hair_model = scene::HairModel::chiang;
  accel::Device device;
  scene::Model m = scene::build_model(sc, device);
  const Image fibres = still::render(sc, m, device, false).image;
  sc.render.shadow_method = scene::ShadowMethod::texels;
  const still::Result r = still::render(sc, m, device, false);
  double a = 0, b = 0;
  for (int y = 0; y < fibres.height; ++y)
    for (int x = 0; x < fibres.width; ++x)
      if (fibres.pixel(x, y)[5] == 1.0f) a += fibres.pixel(x, y)[1], b += r.image.pixel(x, y)[1];
  EXPECT_FALSE(same_pixels(fibres, r.image));
  EXPECT_GT(a, 0);
  EXPECT_NEAR(b / a, 1.0, 0.3);
  EXPECT_NE(stat(r, "shadows").find("texels"), std::string::npos);
}
