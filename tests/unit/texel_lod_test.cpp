// Texels as a level of detail: texel shadows on strands (render.shadows "texels")
// against fibre shadows, texels against fibre-shadowed strands tile by tile, and
// render.mode "auto" choosing between them from the fibres' size on screen.
#include <gtest/gtest.h>

#include <cmath>

#include "image/image_io.h"
#include "scene/model.h"
#include "still/still.h"

using namespace tressel;

namespace {

Image render(scene::Scene sc, scene::RenderMode mode, scene::ShadowMethod shadows) {
  sc.render.mode = mode;
  sc.render.shadow_method = shadows;
  accel::Device device;
  scene::Model m = scene::build_model(sc, device);
  return still::render(sc, m, device, false).image;
}

scene::Scene sized(scene::Scene sc, int size, int spp) {
  sc.render.width = sc.render.height = size;
  sc.render.spp = spp;
  return sc;
}

double mean(const Image& img, int c) {
  double s = 0;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) s += img.pixel(x, y)[c];
  return s / (double(img.width) * img.height);
}

/// The issue's criterion, scaled to the test's size: Gaussian blur of 6 px and 32 px
/// tiles at 1024 x 1024 are 1.5 px and 8 px at 256 x 256; a tile's mean absolute RGB
/// must stay within `limit`.
image::TileComparison tiles(const Image& a, const Image& b) {
  return image::compare_tiles(a, b, 1.5f, 8, 0.03);
}

}  // namespace

// The tile criterion itself: tiles from the top left, those at the right and bottom
// edges clipped to the image and counted, each tile's mean over its own pixels.
TEST(ImageTiles, EdgeTilesAreClippedAndCounted) {
  Image a(20, 12, {"R", "G", "B"}), b(20, 12, {"R", "G", "B"});
  for (int y = 8; y < 12; ++y)  // the bottom right tile: 4 x 4 pixels of an 8 px grid
    for (int x = 16; x < 20; ++x)
      for (int c = 0; c < 3; ++c) a.pixel(x, y)[c] = 0.5f;
  b.pixel(0, 0)[1] = 0.3f;  // a full tile: 0.3 over 64 pixels x 3 channels
  image::TileComparison t = image::compare_tiles(a, b, 0.0f, 8, 0.03);
  EXPECT_EQ(t.tiles, 6);  // 3 x 2
  EXPECT_EQ(t.over, 1);
  EXPECT_NEAR(t.worst, 0.5, 1e-6);  // a mean over the clipped tile's 16 pixels, not 64
  EXPECT_NEAR(t.worst_signed, 0.5, 1e-6);
  EXPECT_EQ(t.worst_x, 16);
  EXPECT_EQ(t.worst_y, 8);
  ASSERT_EQ(t.over_tiles.size(), 1u);
  EXPECT_EQ(t.over_tiles[0].x, 16);
  EXPECT_EQ(t.over_tiles[0].y, 8);
  image::TileComparison u = image::compare_tiles(b, a, 0.0f, 8, 0.001);
  EXPECT_EQ(u.over, 2);  // and the first tile's 0.3 / 192
  EXPECT_NEAR(u.worst_signed, -0.5, 1e-6);
  // Every tile over, the largest first: the clipped corner, then the top left.
  ASSERT_EQ(u.over_tiles.size(), 2u);
  EXPECT_EQ(u.over_tiles[0].x, 16);
  EXPECT_NEAR(u.over_tiles[0].mean_signed, -0.5, 1e-6);
  EXPECT_EQ(u.over_tiles[1].x, 0);
  EXPECT_EQ(u.over_tiles[1].y, 0);
  EXPECT_NEAR(u.over_tiles[1].mean, 0.3 / 192, 1e-6);
  EXPECT_NEAR(u.over_tiles[1].mean_signed, 0.3 / 192, 1e-6);
}

// The target is 0.03 for every 32 x 32 tile at 1024 x 1024 after a 6 px blur; here it
// is scaled to 256 x 256 (1.5 px blur, 8 px tiles). A tile then holds 64 pixels, not
// 1,024, and the strands' own variation shows: the same style with another seed has 6
// of 1,024 tiles over 0.03 (worst 0.057). Measured at 256 x 256, 16 spp, on the
// default scene (the scan): texel-lit strands 0 tiles over 0.03, worst 0.0295, since
// the light cache's points lie on the curly volume (where the strands are) rather than
// on the straight texels' chords (before: 2 tiles, worst 0.047, the crown too dark;
// before the extinction was taken from the curly volume's own cross-section and the
// strand's own volume counted: 22, worst 0.117); without any hair shadow 159 tiles,
// worst 0.84. Asserted: worst tile under 0.04 (the measured worst and a third more, for
// Embree's curve hits on another instruction set; the chord-point cache fails it), at
// most 2 tiles over 0.03, the mean colour within 3%, and the hair shadow present
// (shadows off must differ far more).
TEST(TexelShadows, StrandsLitByTexelsMatchFibreShadows) {
  scene::Scene sc = sized(scene::default_scene(), 256, 16);
  Image fibres = render(sc, scene::RenderMode::strands, scene::ShadowMethod::fibres);
  Image texels = render(sc, scene::RenderMode::strands, scene::ShadowMethod::texels);
  scene::Scene other = sc;
  other.seed = 7;
  Image reseeded = render(other, scene::RenderMode::strands, scene::ShadowMethod::fibres);
  scene::Scene unlit = sc;
  unlit.render.shadows = false;
  Image no_shadows = render(unlit, scene::RenderMode::strands, scene::ShadowMethod::fibres);
  image::TileComparison t = tiles(texels, fibres), noise = tiles(reseeded, fibres),
                        off = tiles(no_shadows, fibres);
  std::printf(
      "texel-lit vs fibre-lit strands: %d of %d tiles over 0.03, worst %.4f; another "
      "seed: %d, worst %.4f; no shadows: %d, worst %.4f\n",
      t.over, t.tiles, t.worst, noise.over, noise.worst, off.over, off.worst);
  EXPECT_LT(t.worst, 0.04);
  EXPECT_LE(t.over, 2);
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(mean(texels, c), mean(fibres, c), 0.03 * mean(fibres, c));
  // The shadows are there: without them the image is clearly brighter.
  EXPECT_GT(off.over, 4 * std::max(1, t.over));
  EXPECT_GT(mean(no_shadows, 0), 1.05 * mean(texels, 0));
}

// The same criterion for both texel modes on the default scene (the short style on the
// scan) and the long style (procedural head). Measured (256 x 256, 16 spp): default,
// texel-lit strands 0 tiles over 0.03 (worst 0.027), texels 7 (worst 0.040); long hair,
// texel-lit strands 0 (worst 0.025), texels 8 (worst 0.038). Before the piece leaving the
// scalp had its own, finer straightness (render.texel.root_tolerance 0.01 instead of the
// tips' 0.03), texels were 8 (worst 0.040) and 12 (worst 0.042). Before the light cache's
// points inside the head took the view from where their ray leaves it, the pieces
// leaving the scalp were cut finer and the camera's coverage was scaled
// (kCameraCoverage), texels were 8 (worst 0.047) and 11 (worst 0.059, the long style's
// parting). Before the texels were cut
// finer where hairs end (render.texel.tip_tolerance), texels were 14 (worst 0.061) and 15
// (worst 0.069; with the skin's shadow
// marched from each pixel's first sample rather than its centre, 16 and 18 tiles, worst
// 0.046 and 0.059, but a pixel's value then depended on the spp). Before the light cache's
// points moved onto the curly volumes, texel-lit strands were 2 (worst 0.047) and 0
// (0.025); before the skin cache marched the triangles that the hair's shadow edge
// crosses, texels were 23 (worst 0.079, lighter: the fringe's shadow on the forehead
// was missing) and 21 (worst 0.094, where the neck shows between the hair curtains);
// earlier still, while the extinction came from the straight texel's cross-section, the
// neck's worst was 0.242. Asserted per case, from those figures with a margin, so that
// a regression in either texel mode fails: worst tile under 0.04 for texel-lit strands
// (see above) and 0.055 for texels (the measured worst and a third more; the previous
// texels' 0.059 fails it); at most 2 tiles over 0.03 for texel-lit strands and 2% for
// texels.
TEST(TexelShadows, TilesAgreeWithFibreShadowedStrands) {
  const std::string long_hair = std::string(TRESSEL_SOURCE_DIR) + "/scenes/long_hair.json";
  for (const scene::Scene& base : {scene::default_scene(), scene::load_scene(long_hair)}) {
    scene::Scene sc = sized(base, 256, 16);
    Image fibres = render(sc, scene::RenderMode::strands, scene::ShadowMethod::fibres);
    for (auto [mode, shadows] :
         {std::pair{scene::RenderMode::strands, scene::ShadowMethod::texels},
          std::pair{scene::RenderMode::texels, scene::ShadowMethod::fibres}}) {
      Image img = render(sc, mode, shadows);
      image::TileComparison t = tiles(img, fibres);
      const bool texels = mode == scene::RenderMode::texels;
      std::printf("%s, %s: %d of %d tiles over 0.03, worst %.4f (%+.4f) at (%d, %d)\n",
                  sc.source.c_str(), texels ? "texels" : "texel-lit strands", t.over, t.tiles,
                  t.worst, t.worst_signed, t.worst_x, t.worst_y);
      EXPECT_LT(t.worst, texels ? 0.055 : 0.04) << sc.source;
      EXPECT_LE(t.over, texels ? 2 * t.tiles / 100 : 2) << sc.source;
    }
  }
}

TEST(Auto, StrandsOnTheDefaultCameraTexelsTenTimesFarther) {
  scene::Scene sc = scene::default_scene();  // its own camera and image size
  sc.render.mode = scene::RenderMode::automatic;
  accel::Device device;
  scene::Model m = scene::build_model(sc, device);
  still::ModeChoice near = still::choose_mode(sc, m);
  EXPECT_EQ(near.mode, scene::RenderMode::strands) << near.reason;
  scene::Scene far = sc;
  far.camera.position = sc.camera.look_at + 10.0f * (sc.camera.position - sc.camera.look_at);
  still::ModeChoice chosen = still::choose_mode(far, m);
  EXPECT_EQ(chosen.mode, scene::RenderMode::texels) << chosen.reason;
  // A fibre's size on screen falls with distance.
  EXPECT_NEAR(chosen.fibre_pixels, near.fibre_pixels / 10, 0.02 * near.fibre_pixels);
  EXPECT_NE(chosen.reason.find("texels"), std::string::npos);
  // The render says which mode ran (at a small size with the same fibre size: the
  // camera's field of view narrowed with the image).
  far.render.width = far.render.height = 64;
  far.camera.fov_y =
      2.0f *
      degrees(std::atan(std::tan(radians(sc.camera.fov_y) / 2) * 64.0f / float(sc.render.height)));
  EXPECT_NEAR(still::choose_mode(far, m).fibre_pixels, chosen.fibre_pixels,
              0.02 * chosen.fibre_pixels);
  still::Result r = still::render(far, m, device, false);
  EXPECT_EQ(r.mode, scene::RenderMode::texels);
  bool stated = false;
  for (const auto& [label, value] : r.stats) stated = stated || label == "auto mode";
  EXPECT_TRUE(stated);
}

TEST(Scene, ShadowsTakeABooleanOrAMethod) {
  auto parse = [](const char* v) {
    return scene::parse_scene(std::string(R"({ "render": { "shadows": )") + v + " } }", "t.json");
  };
  EXPECT_FALSE(parse("false").render.shadows);
  EXPECT_TRUE(parse("true").render.shadows);
  EXPECT_EQ(parse("true").render.shadow_method, scene::ShadowMethod::fibres);
  EXPECT_EQ(parse(R"("fibres")").render.shadow_method, scene::ShadowMethod::fibres);
  scene::Scene t = parse(R"("texels")");
  EXPECT_TRUE(t.render.shadows);
  EXPECT_EQ(t.render.shadow_method, scene::ShadowMethod::texels);
  EXPECT_EQ(scene::parse_scene(R"({ "render": { "mode": "auto" } })", "t.json").render.mode,
            scene::RenderMode::automatic);
}
