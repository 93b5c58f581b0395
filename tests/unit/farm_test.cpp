// Tiles and frames (issue 16): a region render is the full render's region,
// bit for bit, in every ray-traced mode; an orbit frame turns the camera about
// the axis; per-frame sample seeds come from (seed, frame).
#include <gtest/gtest.h>

#include <cstring>

#include "accel/accel.h"
#include "scene/model.h"
#include "scene/scene.h"
#include "still/still.h"

using namespace tressel;

TEST(Farm, OrbitFrameTurnsTheCameraAboutTheAxis) {
  scene::Camera c;
  c.position = {0, 1, 5};
  c.look_at = {0, 1, 0};
  c.orbit = {Vec3(0, 1, 0), 360.0f, 8, Vec3(0)};
  scene::Camera f0 = scene::orbit_camera(c, 0);
  EXPECT_EQ(f0.position, c.position);
  EXPECT_EQ(f0.look_at, c.look_at);
  scene::Camera f2 = scene::orbit_camera(c, 2);  // a quarter turn about +Y: +Z goes to +X
  EXPECT_NEAR(f2.position.x, 5, 1e-5f);
  EXPECT_NEAR(f2.position.y, 1, 1e-5f);
  EXPECT_NEAR(f2.position.z, 0, 1e-5f);
  EXPECT_NEAR(glm::length(f2.look_at - c.look_at), 0, 1e-5f);  // on the axis: stays
  scene::Camera f4 = scene::orbit_camera(c, 4);
  EXPECT_NEAR(f4.position.z, -5, 1e-5f);
  // About an off-origin centre, the distance to the centre is kept.
  c.orbit.center = {1, 0, 0};
  for (int k = 0; k < 8; ++k)
    EXPECT_NEAR(glm::length(scene::orbit_camera(c, k).position - c.orbit.center),
                glm::length(c.position - c.orbit.center), 1e-4f);
}

TEST(Farm, FrameSeedsDifferAndFrameZeroKeepsTheSceneSeed) {
  EXPECT_EQ(scene::sample_seed(7, 0), 7u);
  EXPECT_NE(scene::sample_seed(7, 1), scene::sample_seed(7, 2));
  EXPECT_NE(scene::sample_seed(7, 1), scene::sample_seed(8, 1));
  EXPECT_EQ(scene::sample_seed(7, 3), scene::sample_seed(7, 3));
}

TEST(Farm, PixelBoundsProblems) {
  EXPECT_EQ(scene::pixel_bounds_problem({}, 10, 10), "");
  EXPECT_EQ(scene::pixel_bounds_problem({0, 10, 0, 10}, 10, 10), "");
  EXPECT_NE(scene::pixel_bounds_problem({0, 11, 0, 10}, 10, 10), "");
  EXPECT_NE(scene::pixel_bounds_problem({3, 3, 0, 10}, 10, 10), "");
  EXPECT_NE(scene::pixel_bounds_problem({-1, 3, 0, 10}, 10, 10), "");
}

TEST(Farm, RegionRenderIsTheFullRendersRegionBitForBit) {
  scene::Scene sc = scene::default_scene();
  sc.hair.count = 3000;
  sc.render.width = 40, sc.render.height = 36, sc.render.spp = 4;
  accel::Device device;
  scene::Model m = scene::build_model(sc, device);
  for (scene::RenderMode mode : {scene::RenderMode::strands, scene::RenderMode::texels}) {
    sc.render.mode = mode;
    sc.render.pixel_bounds = {};
    const Image full = still::render(sc, m, device, false).image;
    sc.render.pixel_bounds = {7, 29, 5, 30};  // not on the 16-pixel tile grid
    const Image tile = still::render(sc, m, device, false).image;
    ASSERT_EQ(tile.width, 22);
    ASSERT_EQ(tile.height, 25);
    EXPECT_EQ(tile.x, 7);
    EXPECT_EQ(tile.y, 5);
    EXPECT_EQ(tile.frame_width(), 40);
    EXPECT_EQ(tile.frame_height(), 36);
    ASSERT_EQ(tile.channels, full.channels);
    size_t differ = 0, lit = 0;
    for (int y = 0; y < tile.height; ++y)
      for (int x = 0; x < tile.width; ++x) {
        const float* a = tile.pixel(x, y);
        const float* b = full.pixel(x + 7, y + 5);
        differ += std::memcmp(a, b, sizeof(float) * tile.channels.size()) != 0;
        lit += a[0] + a[1] + a[2] > 0.2f;
      }
    EXPECT_EQ(differ, 0u) << scene::render_mode_names()[size_t(mode)];
    EXPECT_GT(lit, 20u) << "the region must show hair or skin, not only background";
  }
}
