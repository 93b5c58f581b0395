// Abandoning a render (tressel render --watch): a set CancelFlag stops the tile
// loop, every renderer and the modeling with Cancelled; an unset one changes nothing.
#include "core/cancel.h"

#include <gtest/gtest.h>

#include <atomic>

#include "render/internal.h"
#include "scene/model.h"
#include "still/still.h"

using namespace tressel;

namespace {

scene::Scene tiny_scene() {
  scene::Scene sc = scene::default_scene();
  sc.hair.count = 2000;
  sc.render.width = 40;
  sc.render.height = 32;
  sc.render.spp = 1;
  sc.render.texel.light_samples = 2;
  sc.render.texel.light_samples_along = 2;
  return sc;
}

}  // namespace

TEST(Cancel, TileLoopSkipsTheRestAndThrows) {
  const scene::PixelBounds frame{0, 64, 0, 64};
  CancelFlag cancel{false};
  std::atomic<int> tiles{0};
  // One thread: the tile that sets the flag is the last one to run.
  EXPECT_THROW(render::detail::for_each_tile(frame, 1, nullptr, &cancel,
                                             [&](int, int, int, int) {
                                               ++tiles;
                                               cancel.store(true);
                                             }),
               Cancelled);
  EXPECT_EQ(tiles.load(), 1);

  CancelFlag unset{false};
  tiles = 0;
  render::detail::for_each_tile(frame, 2, nullptr, &unset, [&](int, int, int, int) { ++tiles; });
  EXPECT_EQ(tiles.load(), 16);
  tiles = 0;
  render::detail::for_each_tile(frame, 2, nullptr, [&](int, int, int, int) { ++tiles; });
  EXPECT_EQ(tiles.load(), 16);
}

TEST(Cancel, SetFlagAbandonsEveryRenderer) {
  scene::Scene sc = tiny_scene();
  accel::Device device;
  const scene::Model model = scene::build_model(sc, device);
  CancelFlag cancel{true};
  for (scene::RenderMode mode :
       {scene::RenderMode::strands, scene::RenderMode::texels, scene::RenderMode::raster}) {
    sc.render.mode = mode;
    EXPECT_THROW(still::render(sc, model, device, false, &cancel), Cancelled)
        << scene::render_mode_names()[size_t(mode)];
  }
  sc.render.mode = scene::RenderMode::strands;
  sc.render.shadow_method = scene::ShadowMethod::texels;
  EXPECT_THROW(still::render(sc, model, device, false, &cancel), Cancelled) << "texel shadows";
}

TEST(Cancel, SetFlagAbandonsTheModeling) {
  const scene::Scene sc = tiny_scene();
  accel::Device device;
  CancelFlag cancel{true};
  EXPECT_THROW(scene::build_model(sc, device, scene::Stage::hair, &cancel), Cancelled);
}

TEST(Cancel, UnsetFlagChangesNothing) {
  const scene::Scene sc = tiny_scene();
  accel::Device device;
  CancelFlag cancel{false};
  const scene::Model model = scene::build_model(sc, device, scene::Stage::hair, &cancel);
  const Image with = still::render(sc, model, device, false, &cancel).image;
  const Image without = still::render(sc, model, device, false).image;
  ASSERT_EQ(with.data.size(), without.data.size());
  EXPECT_TRUE(with.data == without.data);
}
