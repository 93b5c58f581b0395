// The pipeline on a real head scan (data/heads/lee_perry_smith.obj, CC-BY 3.0 Lee
// Perry-Smith, shipped with the repository).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>

#include "head/head.h"
#include "scene/model.h"

using namespace tressel;
namespace fs = std::filesystem;

TEST(ScannedHead, ScalpVerticesLieOnTheScannedSurface) {
  fs::path scene_file = fs::path(TRESSEL_SOURCE_DIR) / "scenes" / "scanned_head.json";
  scene::Scene sc = scene::load_scene(scene_file.string());
  ASSERT_TRUE(fs::exists(scene::resolve_path(sc, sc.head.path)))
      << "the shipped scanned head is missing: " << scene::resolve_path(sc, sc.head.path);
  sc.hair.count = 8000;
  accel::Device device;
  scene::Model m = scene::build_model(sc, device);
  EXPECT_GT(m.head.triangles.size(), 17000u);  // 8842 faces, quads among them triangulated
  accel::MeshQuery query(device, m.head);
  const float size = glm::length(m.head.bounds().extent());
  for (uint32_t q : m.scalp.hair_quads)
    for (uint32_t v : m.scalp.sphere.quads[q]) {
      Vec3 cp = query.closest_point(m.scalp.positions[v]);
      ASSERT_LT(glm::length(cp - m.scalp.positions[v]), 1e-4f * size) << "vertex " << v;
    }
  // No hair quad folds over: both triangles face away from the projection centre.
  for (uint32_t q : m.scalp.hair_quads) {
    const auto& v = m.scalp.sphere.quads[q];
    const auto& P = m.scalp.positions;
    Vec3 out = 0.25f * (P[v[0]] + P[v[1]] + P[v[2]] + P[v[3]]) - m.scalp.center;
    EXPECT_GT(glm::dot(glm::cross(P[v[1]] - P[v[0]], P[v[2]] - P[v[0]]), out), 0.0f)
        << m.scalp.describe_quad(q);
    EXPECT_GT(glm::dot(glm::cross(P[v[2]] - P[v[0]], P[v[3]] - P[v[0]]), out), 0.0f)
        << m.scalp.describe_quad(q);
  }
  EXPECT_GT(m.strands.size(), 0u);
  // Hair clearance over the scan's ears is the styling issue's to guarantee
  // (a few samples of 96,000 dip up to 0.02 into the ear folds today).
}

// head.source "scan" is the shipped file built into the binary: the same bytes, and
// the same mesh as the file placed as scenes/short_hair_scanned.json places it; a
// transform moves it after that placement.
TEST(ScannedHead, BuiltInScanIsTheShippedFilePlacedAsTheScannedScenes) {
  const fs::path file = fs::path(TRESSEL_SOURCE_DIR) / "data" / "heads" / "lee_perry_smith.obj";
  std::ifstream in(file, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_FALSE(bytes.empty());
  EXPECT_EQ(head::scan_obj_text(), bytes);
  const TriMesh built_in = head::load_scan();
  const TriMesh placed = head::load_obj(file.string(), {7.0f, Vec3(0), Vec3(0, 0, 0.55f)});
  ASSERT_EQ(built_in.positions.size(), placed.positions.size());
  ASSERT_EQ(built_in.triangles, placed.triangles);
  for (size_t i = 0; i < placed.positions.size(); ++i)
    ASSERT_EQ(built_in.positions[i], placed.positions[i]) << "vertex " << i;
  const TriMesh moved = head::load_scan({1.0f, Vec3(0), Vec3(0, 1, 0)});
  EXPECT_EQ(moved.positions[0], placed.positions[0] + Vec3(0, 1, 0));
  // The default scene's head is the scan.
  EXPECT_EQ(scene::default_scene().head.source, scene::HeadSource::scan);
}
