// Compositing layers (issue 16): diffuse + specular + ambient + background sum
// to the beauty; the shadow, tangent and group id layers hold what they say,
// and the group table travels in the EXR header.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <set>

#include "accel/accel.h"
#include "core/hash.h"
#include "image/image_io.h"
#include "render/render.h"
#include "scene/model.h"
#include "scene/scene.h"
#include "still/still.h"

using namespace tressel;

namespace {

Image render_layers(scene::Scene& sc, accel::Device& device, scene::Model& m) {
  for (size_t k = 0; k < scene::layer_names().size(); ++k)
    sc.output.layers.push_back(scene::Layer(k));
  return still::render(sc, m, device, false).image;
}

void check_layers(const Image& img, const scene::Scene& sc, size_t groups) {
  auto at = [&](const std::string& name) {
    int c = img.channel(name);
    EXPECT_GE(c, 0) << name;
    return c;
  };
  const int R = at("R"), cov = at("coverage"), gid = at("group_id"), tx = at("tangent.X");
  const char* parts[] = {"diffuse", "specular", "ambient", "background"};
  double worst = 0;
  size_t diffuse_lit = 0, specular_lit = 0, shadowed = 0, lit = 0, hair_pixels = 0;
  std::set<int> ids;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) {
      const float* p = img.pixel(x, y);
      for (int c = 0; c < 3; ++c) {
        double sum = 0;
        for (const char* part : parts) sum += p[at(std::string(part) + "." + "RGB"[c])];
        worst = std::max(worst, std::fabs(sum - p[R + c]));
      }
      diffuse_lit += p[at("diffuse.G")] > 0.05f;
      specular_lit += p[at("specular.G")] > 0.05f;
      for (size_t l = 0; l < sc.lights.size(); ++l) {
        const float v = p[at("shadow.light" + std::to_string(l))];
        EXPECT_GE(v, 0.0f);
        EXPECT_LE(v, 1.0f);
        if (sc.lights[l].shadows) shadowed += v<0.5f, lit += v> 0.99f;
      }
      const float id = p[gid];
      EXPECT_EQ(id, std::floor(id));
      EXPECT_LE(id, float(groups));
      if (p[cov] == 0) {
        EXPECT_EQ(id, 0.0f);
        EXPECT_EQ(p[tx], 0.0f);
      } else {
        ids.insert(int(id));
      }
      if (p[cov] == 1) {
        ++hair_pixels;
        const float t = std::sqrt(p[tx] * p[tx] + p[tx + 1] * p[tx + 1] + p[tx + 2] * p[tx + 2]);
        EXPECT_LE(t, 1.0001f);
      }
    }
  EXPECT_LT(worst, 1e-5) << "the layers must sum to R G B";
  const size_t n = size_t(img.width) * img.height;
  EXPECT_GT(diffuse_lit, n / 20);
  EXPECT_GT(specular_lit, n / 200);
  EXPECT_GT(shadowed, n / 50) << "the key light casts shadows";
  EXPECT_GT(lit, n / 10);
  EXPECT_GT(hair_pixels, n / 40) << "pixels covered by hair in every sample";
  EXPECT_GE(ids.size(), 6u) << "several groups face the camera";
  // Cryptomatte ranks: coverage most first, summing to the fraction of samples that
  // hit hair or head (A) wherever the ranks hold every id of the pixel.
  const int c0 = at("CryptoHair00.R"), A = at("A");
  size_t checked = 0;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) {
      const float* p = img.pixel(x, y);
      float sum = 0;
      for (int k = 0; k < 6; ++k) {
        const float cov = p[c0 + 2 * k + 1];
        if (k > 0) {
          EXPECT_LE(cov, p[c0 + 2 * k - 1]);
        }
        if (cov == 0) {
          EXPECT_EQ(p[c0 + 2 * k], 0.0f);
        }
        sum += cov;
      }
      EXPECT_LE(sum, p[A] + 1e-5f);
      if (p[c0 + 11] == 0) {
        EXPECT_NEAR(sum, p[A], 1e-5f);
        ++checked;
      }
    }
  EXPECT_GT(checked, n / 2);
}

}  // namespace

TEST(Layers, SumToTheBeautyAndHoldShadowTangentAndGroup) {
  scene::Scene sc = scene::default_scene();
  sc.hair.count = 8000;
  sc.render.width = 96, sc.render.height = 96, sc.render.spp = 4;
  accel::Device device;
  scene::Model m = scene::build_model(sc, device);
  Image img = render_layers(sc, device, m);
  check_layers(img, sc, m.scalp.groups.size());
  // Without layers the beauty is the same, bit for bit.
  scene::Scene plain = sc;
  plain.output.layers.clear();
  Image beauty = still::render(plain, m, device, false).image;
  ASSERT_EQ(beauty.nchannels(), 6);
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x)
      for (int c = 0; c < 6; ++c) ASSERT_EQ(img.pixel(x, y)[c], beauty.pixel(x, y)[c]);
  // The group table: every id named, in the EXR header through a write and a read.
  const std::string path = std::string(TRESSEL_BUILD_DIR) + "/layers_test.exr";
  image::write_exr(path, img);
  Image back = image::read_image(path);
  std::remove(path.c_str());
  std::string table;
  for (const auto& [k, v] : back.attributes)
    if (k == "tressel/group_ids") table = v;
  for (size_t g = 0; g < m.scalp.groups.size(); ++g)
    EXPECT_NE(table.find("\"" + std::to_string(g + 1) + "\": \"" + m.scalp.groups[g].name + "\""),
              std::string::npos)
        << table;
  EXPECT_GE(back.channel("shadow.light0"), 0);
  // Cryptomatte's metadata: the layer's name, hash, conversion and a manifest of the
  // head and every group, under cryptomatte/<first 7 hex digits of the name's hash>/.
  char key[16];
  std::snprintf(key, sizeof key, "%08x", murmur3_32("CryptoHair"));
  const std::string prefix = "cryptomatte/" + std::string(key, 7) + "/";
  std::map<std::string, std::string> meta(back.attributes.begin(), back.attributes.end());
  EXPECT_EQ(meta[prefix + "name"], "CryptoHair");
  EXPECT_EQ(meta[prefix + "hash"], "MurmurHash3_32");
  EXPECT_EQ(meta[prefix + "conversion"], "uint32_to_float32");
  EXPECT_NE(meta[prefix + "manifest"].find("\"tressel:head\": \""), std::string::npos);
  for (const auto& g : m.scalp.groups)
    EXPECT_NE(meta[prefix + "manifest"].find("\"" + g.name + "\": \""), std::string::npos);
}

TEST(Layers, CryptomatteIdsAreMurmurHash3OfTheName) {
  // Published MurmurHash3_x86_32 values (seed 0).
  EXPECT_EQ(murmur3_32(""), 0u);
  EXPECT_EQ(murmur3_32("hello"), 0x248bfa47u);
  EXPECT_EQ(murmur3_32("The quick brown fox jumps over the lazy dog"), 0x2e4ff723u);
  // As floats: never a denormal, an infinity or a NaN.
  for (const char* name : {"head", "top_front_left", "a", "bb", "ccc"}) {
    const float id = cryptomatte_id(name);
    EXPECT_TRUE(std::isnormal(id)) << name;
  }
}

TEST(Layers, TexelShadowedStrandsWriteThemToo) {
  scene::Scene sc = scene::default_scene();
  sc.hair.count = 8000;
  sc.render.width = 80, sc.render.height = 80, sc.render.spp = 4;
  sc.render.shadow_method = scene::ShadowMethod::texels;
  accel::Device device;
  scene::Model m = scene::build_model(sc, device);
  check_layers(render_layers(sc, device, m), sc, m.scalp.groups.size());
}
