// Every file in tests/bad_input must fail with the message(s) its "expect:" lines give.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>

#include "core/error.h"
#include "hair/export.h"
#include "head/head.h"
#include "scene/model.h"
#include "scene/scene.h"

using namespace tressel;
namespace fs = std::filesystem;

namespace {
/// The "expect:" lines of a text file, or of its sidecar "<file>.expect" (binary inputs).
std::vector<std::string> expectations(fs::path p) {
  if (fs::exists(p.string() + ".expect")) p += ".expect";
  std::ifstream in(p);
  std::vector<std::string> out;
  std::string line;
  while (std::getline(in, line)) {
    auto k = line.find("expect: ");
    if (k != std::string::npos) out.push_back(line.substr(k + 8));
  }
  return out;
}
}  // namespace

TEST(BadInput, EveryFileFailsWithItsMessage) {
  fs::path dir = fs::path(TRESSEL_SOURCE_DIR) / "tests" / "bad_input";
  int files = 0;
  for (const auto& entry : fs::directory_iterator(dir)) {
    const fs::path& p = entry.path();
    if (entry.is_directory() || p.extension() == ".expect") continue;  // files/: helpers
    auto expected = expectations(p);
    ASSERT_FALSE(expected.empty()) << p << " has no expect: line";
    std::string message;
    try {
      if (p.extension() == ".json") {
        // Problems found while building (groups, NoHair) count too.
        scene::Scene sc = scene::load_scene(p.string());
        accel::Device device;
        scene::build_model(sc, device);
      } else if (p.extension() == ".hair") {
        hair::read_cyhair(p.string());
      } else if (p.filename().string().rfind("scalp_", 0) == 0) {
        // A scalp OBJ, read back over the default scene's head as scalp.obj does.
        scene::Scene sc = scene::default_scene();
        sc.scalp.obj = p.string();
        accel::Device device;
        scene::build_model(sc, device, scene::Stage::scalp);
      } else {
        head::load_obj(p.string());
      }
      ADD_FAILURE() << p << " was accepted";
    } catch (const InputError& e) {
      message = e.what();
    }
    for (const auto& e : expected)
      EXPECT_NE(message.find(e), std::string::npos)
          << p << "\nexpected: " << e << "\ngot: " << message;
    ++files;
  }
  EXPECT_GE(files, 10);
}

// The crash the nesting limit prevents: 100,000 levels, as arrays, as objects,
// and inside a key the reader knows.
TEST(BadInput, DeepNestingIsAnErrorNotAStackOverflow) {
  const int depth = 100000;
  const std::string arrays = std::string(depth, '[') + std::string(depth, ']');
  std::string objects;
  for (int i = 0; i < depth; ++i) objects += "{\"a\":";
  objects += "1" + std::string(depth, '}');
  for (const std::string& text : {arrays, objects, "{ \"camera\": { \"position\": " + arrays + " } }"}) {
    try {
      scene::parse_scene(text, "deep.json");
      ADD_FAILURE() << "accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("nesting deeper than 64 levels"), std::string::npos)
          << e.what();
      EXPECT_EQ(std::string(e.what()).rfind("deep.json:1:", 0), 0u) << e.what();
    }
  }
  // 64 levels are fine as JSON (the reader then says what it expected there).
  try {
    scene::parse_scene("{ \"seed\": " + std::string(63, '[') + std::string(63, ']') + " }", "ok.json");
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/seed: must be a non-negative integer"), std::string::npos)
        << e.what();
  }
}

// A head far from the scalp sphere misses with thousands of vertices: a few are
// listed, the rest counted, with a hint.
TEST(BadInput, ScalpMissesAreCountedNotFlooded) {
  fs::path p = fs::path(TRESSEL_SOURCE_DIR) / "tests" / "bad_input" / "scalp_far_head.json";
  scene::Scene sc = scene::load_scene(p.string());
  accel::Device device;
  try {
    scene::build_model(sc, device, scene::Stage::scalp);
    FAIL() << "accepted";
  } catch (const InputError& e) {
    std::string m = e.what();
    EXPECT_LE(std::count(m.begin(), m.end(), '\n'), 8) << m;
    EXPECT_NE(m.find("move /scalp/center inside the head"), std::string::npos) << m;
  }
}

TEST(BadInput, MissingFilesAreReported) {
  try {
    scene::load_scene("/nonexistent/scene.json");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "/nonexistent/scene.json: cannot open scene file");
  }
  EXPECT_THROW(head::load_obj("/nonexistent/head.obj"), InputError);
}

TEST(Scene, DefaultSceneParsesAndPartialFilesKeepDefaults) {
  scene::Scene d = scene::default_scene();
  EXPECT_EQ(d.hair.count, 40600);
  EXPECT_EQ(d.lights.size(), 3u);
  scene::Scene s =
      scene::parse_scene(R"({ "hair": { "count": 12 }, "render": { "spp": 3 } })", "t.json");
  EXPECT_EQ(s.hair.count, 12);
  EXPECT_EQ(s.render.spp, 3);
  EXPECT_EQ(s.render.width, d.render.width);
  EXPECT_EQ(s.lights.size(), d.lights.size());
}

TEST(Head, LoadsQuadsAndNgonsTriangulated) {
  fs::path p = fs::path(TRESSEL_BUILD_DIR) / "quad_test.obj";
  {
    std::ofstream out(p);
    out << "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0.5 1.5 0\nf 1 2 3 4\nf 4 3 5\n";
  }
  TriMesh m = head::load_obj(p.string(), {2.0f, Vec3(0), Vec3(1, 0, 0)});
  EXPECT_EQ(m.positions.size(), 5u);
  EXPECT_EQ(m.triangles.size(), 3u);
  EXPECT_EQ(m.positions[2], Vec3(3, 2, 0));
}

// NULs that only pad the end of a file (the scanned head has one) are not an
// error; a NUL inside a line is (tests/bad_input/obj_nul_byte.obj).
TEST(Head, TrailingNulPaddingIsAccepted) {
  fs::path p = fs::path(TRESSEL_BUILD_DIR) / "nul_padded.obj";
  {
    std::ofstream out(p, std::ios::binary);
    out << "v 0 0 0\r\nv 1 0 0\r\nv 0 1 0\r\nf 1 2 3\r\n\r\n" << '\0' << '\0';
  }
  EXPECT_EQ(head::load_obj(p.string()).triangles.size(), 1u);
}

TEST(Head, ProceduralHeadIsStarShapedWithAFace) {
  TriMesh h = head::make_procedural_head({64});
  EXPECT_EQ(h.positions.size(), size_t(2 + 63 * 128));
  // Outward orientation: every triangle's normal points away from the centre.
  int inward = 0;
  for (const auto& t : h.triangles) {
    Vec3 a = h.positions[t[0]], b = h.positions[t[1]], c = h.positions[t[2]];
    inward += glm::dot(glm::cross(b - a, c - a), a + b + c) <= 0;
  }
  EXPECT_EQ(inward, 0);
  // The nose tip reaches further forward than the forehead and the chin; the face is toward +Z.
  float nose = head::procedural_head_radius(glm::normalize(Vec3(0, -0.21f, 1)));
  float brow = head::procedural_head_radius(glm::normalize(Vec3(0, 0.6f, 1)));
  float back = head::procedural_head_radius(Vec3(0, 0, -1));
  EXPECT_GT(nose, brow);
  EXPECT_GT(nose, 1.0f);
  EXPECT_GT(back, 0.9f);
  Bounds3 b = h.bounds();
  EXPECT_LT(b.lo.y, -1.8f);  // a neck
}
