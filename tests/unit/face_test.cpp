// The long style leaves the face bare (issue 15; paper Fig. 6: the lift and the side
// partings open the forehead and the face): seen from the scene's own front camera,
// hair covers under 2% of a face region defined from the head's geometry.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "accel/accel.h"
#include "head/head.h"
#include "render/render.h"
#include "scene/model.h"
#include "scene/scene.h"

using namespace tressel;

namespace {

/// The face region as points on the head's surface, on a regular grid:
/// - procedural head, from its construction (head/procedural.cpp): the eye sockets
///   at azimuth +-0.33 rad with half-width 0.10, so the outer corners at +-0.43; from
///   the top of the eyes (elevation 0.14: the sockets' centre 0.10 plus the eyeballs'
///   0.04) down to the chin (elevation -0.72); each point at the head's radius;
/// - the scan (head.source "scan", as placed by default), from landmarks measured on
///   the mesh in scene units (ray casts through a front view): outer eye corners at
///   x = -0.33 and +0.33 (y -0.06, z 0.59), the top of the eyes at y -0.03, the chin at
///   y -0.77 (z 0.80); each point the frontmost surface point at (x, y).
std::vector<Vec3> face_region(const scene::Scene& sc, const accel::MeshQuery& head, int n) {
  std::vector<Vec3> pts;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const float a = (i + 0.5f) / float(n), b = (j + 0.5f) / float(n);
      if (sc.head.source == scene::HeadSource::procedural) {
        const float az = -0.43f + 0.86f * a, el = -0.72f + 0.86f * b;
        const Vec3 d(std::sin(az) * std::cos(el), std::sin(el), std::cos(az) * std::cos(el));
        pts.push_back(d * head::procedural_head_radius(d));
      } else {
        const float x = -0.33f + 0.66f * a, y = -0.77f + 0.74f * b;
        if (auto h = head.intersect(Vec3(x, y, 10), Vec3(0, 0, -1)))
          pts.push_back(Vec3(x, y, 10 - h->t));
      }
    }
  return pts;
}

/// The share of face points whose camera ray meets a hair before the face.
double face_coverage(const scene::Scene& sc) {
  const std::string& scene_path = sc.source;
  accel::Device device;
  scene::Model m = scene::build_model(sc, device);
  accel::CurveSet curves = render::make_curve_set(m.strands, 1.0f, sc.render.curve_splits);
  accel::RenderScene scene(device, &m.head, &curves, {});
  accel::MeshQuery head(device, m.head);
  const Vec3 eye = sc.camera.position;
  const std::vector<Vec3> face = face_region(sc, head, 40);
  EXPECT_GT(face.size(), 1500u) << scene_path;
  size_t covered = 0, seen = 0;
  for (const Vec3& p : face) {
    const Vec3 d = glm::normalize(p - eye);
    const float dist = glm::length(p - eye);
    auto h = scene.intersect(eye, d, 0.0f, dist + 1e-3f);
    if (!h) continue;                                   // (the point's own surface is hit at dist)
    if (h->geom == 0 && h->t < dist - 1e-2f) continue;  // the head hides it (a nose)
    ++seen;
    covered += h->geom == 1;
  }
  EXPECT_GT(seen, face.size() * 9 / 10) << scene_path << ": the camera sees the face";
  return double(covered) / double(std::max<size_t>(seen, 1));
}

}  // namespace

// Measured: long_hair.json 0.0% (6.4% before the top-front lift), long_hair_scanned
// 0.75% at full length, draped over the shoulders (0.06% shortened to end above
// them; 9.7% before the lift): hairs at the jaw, at the region's outer edges;
// the short styles 0%.
TEST(Face, LongStyleLeavesTheFaceBare) {
  for (const char* name : {"long_hair.json", "long_hair_scanned.json"}) {
    const std::string path = std::string(TRESSEL_SOURCE_DIR) + "/scenes/" + name;
    const double c = face_coverage(scene::load_scene(path));
    std::printf("%s: hair covers %.2f%% of the face region\n", name, 100 * c);
    EXPECT_LT(c, 0.02) << name;
  }
}

// The measure can fail: without the top-front lift the long style's front hair falls
// over the face (measured 6.4%).
TEST(Face, CoverageSeesHairInFrontOfTheFace) {
  scene::Scene sc = scene::load_scene(std::string(TRESSEL_SOURCE_DIR) + "/scenes/long_hair.json");
  ASSERT_EQ(sc.style.lifts.size(), 2u);
  sc.style.lifts.pop_back();
  EXPECT_GT(face_coverage(sc), 0.04);
}
