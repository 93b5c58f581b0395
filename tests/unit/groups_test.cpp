#include "scalp/groups.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <random>

#include "core/error.h"
#include "scene/model.h"

using namespace tressel;
namespace fs = std::filesystem;

namespace {

/// A flat grid of (R+1) x (C+1) vertices in the plane z = 1 (outward +Z from the
/// origin), quads counter-clockwise seen from +Z. cell(r, c) is quad r*C + c.
struct Grid {
  int R, C;
  std::vector<Vec3> positions;
  std::vector<std::array<uint32_t, 4>> quads;
  Grid(int r, int c) : R(r), C(c) {
    for (int i = 0; i <= R; ++i)
      for (int j = 0; j <= C; ++j)
        positions.push_back(Vec3(j, -i, 1));  // rows run down, columns right
    for (int i = 0; i < R; ++i)
      for (int j = 0; j < C; ++j) {
        uint32_t a = i * (C + 1) + j;
        quads.push_back({a + uint32_t(C + 1), a + uint32_t(C + 2), a + 1, a});  // CCW from +Z
      }
  }
  std::vector<std::array<uint32_t, 4>> pick(const std::vector<std::pair<int, int>>& cells,
                                            std::vector<uint32_t>* ids) const {
    std::vector<std::array<uint32_t, 4>> out;
    ids->clear();
    for (auto [r, c] : cells) {
      out.push_back(quads[r * C + c]);
      ids->push_back(uint32_t(r * C + c));
    }
    return out;
  }
};

std::vector<std::pair<int, int>> rect(int r0, int r1, int c0, int c1) {
  std::vector<std::pair<int, int>> cells;
  for (int r = r0; r <= r1; ++r)
    for (int c = c0; c <= c1; ++c) cells.push_back({r, c});
  return cells;
}

std::string failure(const Grid& g, const std::vector<std::pair<int, int>>& cells) {
  std::vector<uint32_t> ids;
  auto quads = g.pick(cells, &ids);
  try {
    scalp::reorganize("g", quads, ids);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(Groups, RectangleIsRecoveredInTheDocumentedOrientation) {
  Grid g(6, 8);
  std::vector<uint32_t> ids;
  auto quads = g.pick(rect(1, 3, 2, 6), &ids);
  scalp::GroupArray a = scalp::reorganize("g", quads, ids);
  scalp::orient(a, g.positions, Vec3(4.5f, -2.5f, 0));  // the group seen from straight outside (+Z)
  ASSERT_EQ(a.rows, 3);
  ASSERT_EQ(a.cols, 5);
  // Seen from outside (+Z) with down = -Y: (0,0) is the upper-left cell.
  EXPECT_EQ(a.quad(0, 0), uint32_t(1 * 8 + 2));
  EXPECT_EQ(a.quad(2, 4), uint32_t(3 * 8 + 6));
  EXPECT_EQ(a.vertex(0, 0), uint32_t(1 * 9 + 2));
  EXPECT_EQ(a.vertex(3, 5), uint32_t(4 * 9 + 7));
}

TEST(Groups, DegenerateShapesWork) {
  Grid g(4, 4);
  std::vector<uint32_t> ids;
  for (auto cells : {rect(1, 1, 1, 1), rect(0, 0, 0, 3), rect(0, 3, 2, 2)}) {
    auto quads = g.pick(cells, &ids);
    scalp::GroupArray a = scalp::reorganize("g", quads, ids);
    scalp::orient(a, g.positions, Vec3(0));
    EXPECT_EQ(size_t(a.rows) * a.cols, cells.size());
    EXPECT_EQ(a.vertices.size(), size_t(a.rows + 1) * (a.cols + 1));
  }
}

TEST(Groups, ShuffledQuadsAndRotatedVerticesGiveTheSameArray) {
  // Property test over the default layout on the built-in head.
  scene::Scene sc = scene::default_scene();
  accel::Device device;
  scene::Model m = scene::build_model(sc, device, scene::Stage::scalp);
  std::mt19937 rng(1234);
  int trials = 0;
  for (const scalp::GroupArray& g : m.scalp.groups) {
    for (int t = 0; t < 12; ++t) {
      std::vector<uint32_t> ids = g.quads;
      std::shuffle(ids.begin(), ids.end(), rng);
      std::vector<std::array<uint32_t, 4>> quads;
      for (uint32_t q : ids) {
        auto v = m.scalp.sphere.quads[q];
        std::rotate(v.begin(), v.begin() + rng() % 4, v.end());
        if (rng() % 2) std::reverse(v.begin(), v.end());  // either winding
        quads.push_back(v);
      }
      scalp::GroupArray b = scalp::reorganize(g.name, quads, ids);
      scalp::orient(b, m.scalp.positions, m.scalp.center);
      ASSERT_EQ(b.rows, g.rows) << g.name;
      ASSERT_EQ(b.cols, g.cols) << g.name;
      ASSERT_EQ(b.quads, g.quads) << g.name;
      ASSERT_EQ(b.vertices, g.vertices) << g.name;
      ++trials;
    }
  }
  EXPECT_EQ(trials, 20 * 12);
}

TEST(Groups, MalformedShapesFailWithTheirMessage) {
  Grid g(6, 6);
  auto L = rect(0, 2, 0, 0);
  for (auto c : rect(2, 2, 1, 2)) L.push_back(c);
  EXPECT_NE(failure(g, L).find("vertex 15 has 3 of its quads in the group"), std::string::npos)
      << failure(g, L);

  auto holed = rect(0, 2, 0, 2);
  holed.erase(std::find(holed.begin(), holed.end(), std::pair<int, int>{1, 1}));
  EXPECT_NE(failure(g, holed).find("has a hole"), std::string::npos) << failure(g, holed);

  auto two = rect(0, 1, 0, 1);
  for (auto c : rect(4, 5, 4, 5)) two.push_back(c);
  EXPECT_NE(failure(g, two).find("more than one piece"), std::string::npos) << failure(g, two);

  auto notch = rect(0, 1, 0, 3);  // a 2x4 block with one corner cell missing: an L again
  notch.erase(std::find(notch.begin(), notch.end(), std::pair<int, int>{1, 3}));
  EXPECT_NE(failure(g, notch).find("has 3 of its quads"), std::string::npos) << failure(g, notch);

  // A slit: the bottom row's quads do not share their middle edge (the vertex is
  // duplicated), which leaves six corners.
  std::vector<uint32_t> ids;
  auto quads = g.pick(rect(0, 1, 0, 1), &ids);
  uint32_t dup = uint32_t(g.positions.size());
  for (auto& v : quads[3])
    if (v == 2 * 7 + 1) v = dup;  // quad (1,1) gets its own copy of vertex (2,1)
  try {
    scalp::reorganize("slit", quads, ids);
    ADD_FAILURE() << "slit accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("it has 6 corners"), std::string::npos) << e.what();
  }

  // A band closed into a ring has no corners at all.
  std::vector<std::array<uint32_t, 4>> ring;
  std::vector<uint32_t> ring_ids;
  for (uint32_t k = 0; k < 6; ++k) {
    uint32_t a = k, b = (k + 1) % 6;
    ring.push_back({a, b, b + 6, a + 6});
    ring_ids.push_back(k);
  }
  try {
    scalp::reorganize("ring", ring, ring_ids);
    ADD_FAILURE() << "ring accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("group 'ring'"), std::string::npos) << e.what();
  }
}

TEST(Groups, LayoutAndObjGiveTheSameArraysAndTheObjRoundTripIsExact) {
  scene::Scene sc = scene::default_scene();
  accel::Device device;
  scene::Model m = scene::build_model(sc, device, scene::Stage::scalp);
  fs::path obj = fs::path(TRESSEL_BUILD_DIR) / "roundtrip_scalp.obj";
  scalp::write_scalp_obj(obj.string(), m.scalp);
  scene::Scene sc2 = sc;
  sc2.scalp.obj = obj.string();
  sc2.scalp.no_hair = {};  // everything must come from the file
  scene::Model m2 = scene::build_model(sc2, device, scene::Stage::scalp);
  ASSERT_EQ(m2.scalp.positions.size(), m.scalp.positions.size());
  EXPECT_EQ(m2.scalp.positions, m.scalp.positions);  // bit for bit
  EXPECT_EQ(m2.scalp.sphere.quads, m.scalp.sphere.quads);
  EXPECT_EQ(m2.scalp.no_hair, m.scalp.no_hair);
  EXPECT_EQ(m2.scalp.hair_quads, m.scalp.hair_quads);
  ASSERT_EQ(m2.scalp.groups.size(), m.scalp.groups.size());
  for (size_t g = 0; g < m.scalp.groups.size(); ++g) {
    EXPECT_EQ(m2.scalp.groups[g].name, m.scalp.groups[g].name);
    EXPECT_EQ(m2.scalp.groups[g].quads, m.scalp.groups[g].quads) << m.scalp.groups[g].name;
    EXPECT_EQ(m2.scalp.groups[g].vertices, m.scalp.groups[g].vertices) << m.scalp.groups[g].name;
  }
  // Writing the read scalp again gives the same file.
  fs::path again = fs::path(TRESSEL_BUILD_DIR) / "roundtrip_scalp2.obj";
  scalp::write_scalp_obj(again.string(), m2.scalp);
  std::ifstream a(obj), b(again);
  std::string ta((std::istreambuf_iterator<char>(a)), {}),
      tb((std::istreambuf_iterator<char>(b)), {});
  EXPECT_EQ(ta, tb);
}

TEST(Groups, EditedObjRegroupingIsRead) {
  // Merge two groups in the OBJ, as a user would in Blender: the union of
  // top_front_left and top_front_right is a 10 x 20 array.
  scene::Scene sc = scene::default_scene();
  accel::Device device;
  scene::Model m = scene::build_model(sc, device, scene::Stage::scalp);
  fs::path obj = fs::path(TRESSEL_BUILD_DIR) / "edited_scalp.obj";
  scalp::write_scalp_obj(obj.string(), m.scalp);
  std::ifstream in(obj);
  std::string text((std::istreambuf_iterator<char>(in)), {});
  size_t renamed = 0;
  for (size_t pos; (pos = text.find("g top_front_right\n")) != std::string::npos; ++renamed)
    text.replace(pos, std::string("g top_front_right\n").size(), "g top_front_left\n");
  ASSERT_GT(renamed, 0u);
  std::ofstream(obj) << text;
  scene::Scene sc2 = sc;
  sc2.scalp.obj = obj.string();
  scene::Model m2 = scene::build_model(sc2, device, scene::Stage::scalp);
  ASSERT_EQ(m2.scalp.groups.size(), 19u);
  EXPECT_EQ(m2.scalp.groups[0].name, "top_front_left");
  EXPECT_EQ(size_t(m2.scalp.groups[0].rows) * m2.scalp.groups[0].cols, 200u);
}

TEST(Groups, NoHairQuadsGrowNoHair) {
  scene::Scene sc = scene::default_scene();
  sc.scalp.no_hair = {};
  sc.scalp.no_hair.groups = {"sideburn_left"};
  sc.scalp.no_hair.vertices = {0};
  accel::Device device;
  scene::Model m = scene::build_model(sc, device, scene::Stage::scalp);
  for (uint32_t q : m.scalp.hair_quads) {
    EXPECT_NE(m.scalp.groups[m.scalp.quad_group[q]].name, "sideburn_left");
    for (uint32_t v : m.scalp.sphere.quads[q]) EXPECT_FALSE(m.scalp.no_hair[v]);
  }
  EXPECT_TRUE(m.scalp.no_hair[0]);
}

TEST(Groups, AGroupMayRunAcrossACubeEdge) {
  // The front rows of the top face and the top rows of the front face meet
  // along the cube edge z = +1, y = +1; together they are one 10 x 10 array.
  scene::Scene sc = scene::default_scene();
  scalp::LayoutGroup g{"brow_band", {{2, 15, 19, 5, 14}, {4, 5, 14, 15, 19}}};
  sc.scalp.default_groups = false;
  sc.scalp.groups = {g};
  sc.scalp.no_hair = {};
  accel::Device device;
  scene::Model m = scene::build_model(sc, device, scene::Stage::scalp);
  ASSERT_EQ(m.scalp.groups.size(), 1u);
  const scalp::GroupArray& a = m.scalp.groups[0];
  EXPECT_EQ(a.rows * a.cols, 100);
  EXPECT_EQ(a.rows, 10);
  // Rows run down the head: the top row is on the top face, the bottom row on the front face.
  EXPECT_EQ(m.scalp.sphere.coords[a.quad(0, 0)].face, 2);
  EXPECT_EQ(m.scalp.sphere.coords[a.quad(a.rows - 1, 0)].face, 4);
  // Columns run to the viewer's right seen from the front: toward +X.
  EXPECT_LT(m.scalp.positions[a.vertex(0, 0)].x, m.scalp.positions[a.vertex(0, a.cols)].x);
}
