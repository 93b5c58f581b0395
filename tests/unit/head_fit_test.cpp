// head.fit (issue 16): any head mesh oriented, brought to scene units and
// placed by its cranium's least-squares sphere. The shipped scan, exported in
// centimetres with Z up and another origin, must give the hand-fitted scene's
// hair (scenes/short_hair_scanned.json) within the tolerances stated below.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <map>

#include "core/error.h"
#include "head/fit.h"
#include "scene/model.h"
#include "scene/scene.h"

using namespace tressel;
namespace fs = std::filesystem;

namespace {

// What the fitted scene must meet against the hand-fitted one, in scene units
// (1 = 10 cm). Measured: scalp 0.79 mm mean, 1.40 mm max; 2 of 1092 hair quads
// changed; hair 1.14 mm mean, 95% within 1.86 mm, 2.6 cm max. The hair's
// differences are the style's answer to the 1.2 mm the fit centres the head
// by: nudging the hand-fitted head 1.2 mm gives the same figures (1.13 mm,
// 1.85 mm, 2.7 cm), the largest at the parting's and the whorl's corners.
constexpr float kScalpMean = 0.01f;      // 1 mm, the scalp vertices of the hair quads
constexpr float kScalpMax = 0.02f;       // 2 mm
constexpr float kQuadsChanged = 0.005f;  // hair quads gained or lost, at NoHair spheres' edges
constexpr float kHairMean = 0.015f;      // 1.5 mm, every sampled point of the hair
constexpr float kHairP95 = 0.025f;       // 2.5 mm
constexpr float kHairMax = 0.35f;        // 3.5 cm

const std::string kScanScene = std::string(TRESSEL_SOURCE_DIR) + "/scenes/short_hair_scanned.json";

/// Writes `mesh`'s triangles with each vertex mapped by `f`.
void write_obj(const fs::path& path, const TriMesh& mesh, const std::function<Vec3(Vec3)>& f) {
  std::ofstream out(path);
  char line[128];
  for (const Vec3& p : mesh.positions) {
    const Vec3 q = f(p);
    std::snprintf(line, sizeof line, "v %.9g %.9g %.9g\n", q.x, q.y, q.z);
    out << line;
  }
  for (const auto& t : mesh.triangles)
    out << "f " << t[0] + 1 << " " << t[1] + 1 << " " << t[2] + 1 << "\n";
}

/// A temporary directory for one test, removed with it.
struct TempDir {
  fs::path path;
  explicit TempDir(const std::string& name)
      : path(fs::temp_directory_path() / ("tressel_" + name + "_" + std::to_string(::getpid()))) {
    fs::create_directories(path);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};

/// The shipped scan in centimetres, Z up, the face toward -Y, the origin moved.
/// The hand-fitted scenes scale the scan by 7 (one scan unit is 70 cm) with Y
/// up and the face toward +Z; the rotation is -90 degrees about X undone.
Vec3 scan_to_centimetres_z_up(const Vec3& p) {
  return 70.0f * Vec3(p.x, -p.z, p.y) + Vec3(3.0f, -12.0f, 25.0f);
}

struct Distances {
  double mean = 0, max = 0;
  size_t n = 0;
  void add(const Vec3& a, const Vec3& b) {
    const double d = glm::length(a - b);
    mean += d, max = std::max(max, d), ++n;
  }
  void finish() { mean /= double(std::max<size_t>(n, 1)); }
};

/// A UV sphere mesh.
TriMesh uv_sphere(const Vec3& c, float r, int n) {
  TriMesh m;
  for (int i = 0; i <= n; ++i)
    for (int j = 0; j < 2 * n; ++j) {
      const float th = kPi * float(i) / n, ph = kPi * float(j) / n;
      m.positions.push_back(
          c + r * Vec3(std::sin(th) * std::cos(ph), std::cos(th), std::sin(th) * std::sin(ph)));
    }
  auto id = [&](int i, int j) { return uint32_t(i * 2 * n + (j % (2 * n))); };
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < 2 * n; ++j) {
      m.triangles.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      m.triangles.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  return m;
}

std::string fit_error(const TriMesh& mesh, const head::FitParams& p) {
  try {
    head::fit_head(mesh, p, "test.obj");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(HeadFit, SphereFitIsExactOnASphere) {
  const TriMesh s = uv_sphere(Vec3(1.0f, -3.0f, 0.5f), 2.0f, 48);
  const head::CraniumFit f = head::fit_cranium(s, Vec3(0, 1, 0));
  EXPECT_TRUE(f.settled);
  EXPECT_LT(glm::length(f.sphere.center - Vec3(1.0f, -3.0f, 0.5f)), 1e-4f);
  EXPECT_NEAR(f.sphere.radius, 2.0f, 1e-4f);
  EXPECT_LT(f.residual, 1e-4f);
  EXPECT_NEAR(f.cut, -3.0f, 1e-4f);  // the equator
  EXPECT_TRUE(f.centre_inside);
  EXPECT_NEAR(f.top_gap, 0.0f, 1e-4f);
}

TEST(HeadFit, RotationsBetweenAxesAreExactEulerAngles) {
  for (int u = 0; u < 6; ++u)
    for (int f = 0; f < 6; ++f) {
      if (u / 2 == f / 2) continue;
      const Vec3 up = head::axis_vector(head::Axis(u)), fw = head::axis_vector(head::Axis(f));
      const Mat3 r = glm::transpose(Mat3(glm::cross(up, fw), up, fw));
      const Vec3 deg = head::axis_rotation_degrees(r);
      const Mat3 m = rotation_xyz_degrees(deg);
      EXPECT_LT(glm::length(m * up - Vec3(0, 1, 0)), 1e-6f) << u << " " << f;
      EXPECT_LT(glm::length(m * fw - Vec3(0, 0, 1)), 1e-6f) << u << " " << f;
      for (int k = 0; k < 3; ++k) EXPECT_EQ(std::fmod(deg[k], 90.0f), 0.0f);
    }
}

TEST(HeadFit, DegenerateMeshesAreClearErrors) {
  head::FitParams given;
  given.up = head::Axis::py, given.forward = head::Axis::pz, given.units_per_scene_unit = 1;
  // A flat grid, seen from above and from the side.
  TriMesh flat;
  for (int i = 0; i < 10; ++i)
    for (int j = 0; j < 10; ++j) flat.positions.push_back(Vec3(float(i), 0.0f, float(j)));
  for (uint32_t i = 0; i < 9; ++i)
    for (uint32_t j = 0; j < 9; ++j) {
      flat.triangles.push_back({i * 10 + j, (i + 1) * 10 + j, (i + 1) * 10 + j + 1});
      flat.triangles.push_back({i * 10 + j, (i + 1) * 10 + j + 1, i * 10 + j + 1});
    }
  EXPECT_NE(fit_error(flat, given).find("lie on one plane or line"), std::string::npos)
      << fit_error(flat, given);
  head::FitParams sideways = given;
  sideways.up = head::Axis::px, sideways.forward = head::Axis::py;
  EXPECT_NE(fit_error(flat, sideways).find("one plane or line"), std::string::npos)
      << fit_error(flat, sideways);
  EXPECT_NE(fit_error(flat, {}).find("cannot infer the mesh's up axis"), std::string::npos)
      << fit_error(flat, {});
  // One triangle; triangles without area.
  TriMesh one;
  one.positions = {Vec3(0), Vec3(1, 0, 0), Vec3(0, 1, 0)};
  one.triangles = {{0, 1, 2}};
  EXPECT_NE(fit_error(one, given).find("too few to fit a sphere"), std::string::npos)
      << fit_error(one, given);
  TriMesh none = one;
  none.positions = {Vec3(1), Vec3(1), Vec3(1)};
  EXPECT_NE(fit_error(none, given).find("no triangle of the mesh has any area"), std::string::npos)
      << fit_error(none, given);
  // A sphere has no up, no face, and no units once its radius is no head's.
  const TriMesh ball = uv_sphere(Vec3(0), 0.9f, 32);
  EXPECT_NE(fit_error(ball, {}).find("cannot infer the mesh's up axis"), std::string::npos)
      << fit_error(ball, {});
  head::FitParams up_only;
  up_only.up = head::Axis::py;
  EXPECT_NE(fit_error(ball, up_only).find("cannot infer where the face looks"), std::string::npos)
      << fit_error(ball, up_only);
  head::FitParams oriented = up_only;
  oriented.forward = head::Axis::pz;
  const TriMesh huge = uv_sphere(Vec3(0), 20.0f, 32);  // 20 scene units, 2 m in centimetres
  EXPECT_NE(fit_error(huge, oriented).find("cannot infer the mesh's units"), std::string::npos)
      << fit_error(huge, oriented);
  EXPECT_EQ(fit_error(ball, oriented), "");
}

TEST(HeadFit, ScanInCentimetresZUpMatchesTheHandFittedScene) {
  scene::Scene hand = scene::load_scene(kScanScene);
  const std::string scan = scene::resolve_path(hand, hand.head.path);
  ASSERT_TRUE(fs::exists(scan)) << "the shipped scanned head is missing: " << scan;
  hand.hair.count = 8000;
  TempDir dir("head_fit");
  const fs::path obj = dir.path / "scan_cm_z_up.obj";
  write_obj(obj, head::load_obj(scan), scan_to_centimetres_z_up);

  // The same scene with only head.fit placing the export.
  scene::Scene fitted = hand;
  fitted.head.path = obj.string();
  fitted.head.transform = {};
  head::FitParams params;
  params.up = head::Axis::pz, params.forward = head::Axis::ny, params.units_per_scene_unit = 10;
  fitted.head.fit = params;

  accel::Device device;
  const scene::Model a = scene::build_model(hand, device);
  const scene::Model b = scene::build_model(fitted, device);
  ASSERT_TRUE(b.head_fit);
  const head::HeadFit& fit = *b.head_fit;
  EXPECT_FLOAT_EQ(fit.transform.scale, 0.1f);
  EXPECT_EQ(fit.transform.rotation_deg, Vec3(-90, 0, 0));
  EXPECT_TRUE(fit.warnings.empty());

  // "auto" finds the same axes and units, hence the same transform.
  const head::HeadFit inferred = head::fit_head(head::load_obj(obj.string()), {}, obj.string());
  EXPECT_TRUE(inferred.up_inferred && inferred.forward_inferred && inferred.units_inferred);
  EXPECT_EQ(inferred.up, head::Axis::pz);
  EXPECT_EQ(inferred.forward, head::Axis::ny);
  EXPECT_EQ(inferred.units_name, "centimetres");
  EXPECT_EQ(inferred.transform.scale, fit.transform.scale);
  EXPECT_EQ(inferred.transform.rotation_deg, fit.transform.rotation_deg);
  EXPECT_EQ(inferred.transform.translation, fit.transform.translation);

  // The heads differ by a translation: the hand fit leaves the scan's cranium
  // 1.2 mm off the midplane (X = 0), the fit centres it; up and down, front
  // and back they agree to the rounding of the fit's two constants.
  ASSERT_EQ(a.head.positions.size(), b.head.positions.size());
  const Vec3 offset = b.head.positions[0] - a.head.positions[0];
  for (size_t i = 0; i < a.head.positions.size(); ++i)
    ASSERT_LT(glm::length(b.head.positions[i] - a.head.positions[i] - offset), 1e-4f) << i;
  EXPECT_LT(std::fabs(offset.x), 0.02f);
  EXPECT_LT(std::fabs(offset.y), 0.001f);
  EXPECT_LT(std::fabs(offset.z), 0.001f);

  // The scalp where hair grows.
  Distances scalp;
  for (uint32_t q : a.scalp.hair_quads)
    for (uint32_t v : a.scalp.sphere.quads[q]) {
      ASSERT_TRUE(b.scalp.projected[v]) << v;
      scalp.add(a.scalp.positions[v], b.scalp.positions[v]);
    }
  scalp.finish();
  EXPECT_LT(scalp.mean, kScalpMean);
  EXPECT_LT(scalp.max, kScalpMax);
  // NoHair spheres stay where the scene puts them, so the 1.2 mm move can take
  // a quad at their edge in or out of the hair.
  std::vector<uint32_t> both;
  std::set_intersection(a.scalp.hair_quads.begin(), a.scalp.hair_quads.end(),
                        b.scalp.hair_quads.begin(), b.scalp.hair_quads.end(),
                        std::back_inserter(both));
  EXPECT_GE(both.size(), a.scalp.hair_quads.size() * (1 - kQuadsChanged));
  EXPECT_GE(both.size(), b.scalp.hair_quads.size() * (1 - kQuadsChanged));
  EXPECT_EQ(a.strands.size(), b.strands.size());

  // The hair, quad by quad where both grow it: each curly volume (every strand
  // is a blend of its corner curves) at 3 x 3 (u, v) and 9 t, roots to tips.
  std::map<uint32_t, size_t> b_volume;
  for (size_t k = 0; k < b.styled.volumes.size(); ++k) b_volume[b.styled.volume_quad[k]] = k;
  std::vector<float> hair;
  for (size_t k = 0; k < a.styled.volumes.size(); ++k) {
    auto it = b_volume.find(a.styled.volume_quad[k]);
    if (it == b_volume.end()) continue;
    const CurlyVolume &va = a.styled.volumes[k], &vb = b.styled.volumes[it->second];
    for (float u : {0.0f, 0.5f, 1.0f})
      for (float v : {0.0f, 0.5f, 1.0f})
        for (int t = 0; t <= 8; ++t)
          hair.push_back(glm::length(va.eval(u, v, t / 8.0f) - vb.eval(u, v, t / 8.0f)));
  }
  ASSERT_FALSE(hair.empty());
  std::sort(hair.begin(), hair.end());
  double hair_mean = 0;
  for (float d : hair) hair_mean += d;
  hair_mean /= double(hair.size());
  const float hair_p95 = hair[hair.size() * 95 / 100], hair_max = hair.back();
  std::printf(
      "head.fit against the hand fit (scene units): head offset (%.5f, %.5f, %.5f); scalp "
      "vertices of hair quads mean %.5f max %.5f; hair quads %zu and %zu, %zu shared; hair "
      "mean %.5f, 95%% within %.5f, max %.5f (%zu points)\n",
      offset.x, offset.y, offset.z, scalp.mean, scalp.max, a.scalp.hair_quads.size(),
      b.scalp.hair_quads.size(), both.size(), hair_mean, hair_p95, hair_max, hair.size());
  EXPECT_LT(hair_mean, kHairMean);
  EXPECT_LT(hair_p95, kHairP95);
  EXPECT_LT(hair_max, kHairMax);
}

// Every way of writing the scan (24 orientations, four units, another origin)
// places it as the fit of the file itself does, and "auto" infers each one.
TEST(HeadFit, PlacementDoesNotDependOnTheFilesAxesUnitsOrOrigin) {
  const scene::Scene hand = scene::load_scene(kScanScene);
  const TriMesh scan = head::load_obj(scene::resolve_path(hand, hand.head.path));
  // The scan's own frame is Tressel's (Y up, face +Z); one of its units is 7
  // scene units, as the hand-fitted scenes scale it.
  head::FitParams own;
  own.up = head::Axis::py, own.forward = head::Axis::pz, own.units_per_scene_unit = 1 / 7.0f;
  const head::HeadFit reference = head::fit_head(scan, own, "scan");
  TriMesh placed = scan;
  head::place_mesh(placed, reference.transform, "scan", "/head/fit");
  const struct {
    const char* name;
    float per_scene_unit;
  } units[] = {{"centimetres", 10}, {"millimetres", 100}, {"inches", 10 / 2.54f}, {"metres", 0.1f}};
  int cases = 0;
  for (int u = 0; u < 6; ++u)
    for (int f = 0; f < 6; ++f) {
      if (u / 2 == f / 2) continue;
      const Vec3 up = head::axis_vector(head::Axis(u)), fw = head::axis_vector(head::Axis(f));
      const Mat3 to_file(glm::cross(up, fw), up, fw);  // Tressel's axes -> the file's
      for (const auto& unit : units) {
        const float s = 7 * unit.per_scene_unit;
        const Vec3 origin = s * Vec3(0.4f, -1.3f, 2.1f);
        TriMesh file = scan;
        for (Vec3& p : file.positions) p = to_file * (s * p) + origin;
        const std::string what =
            head::axis_names()[u] + " up, " + head::axis_names()[f] + " forward, " + unit.name;
        for (bool automatic : {false, true}) {
          head::FitParams given;
          if (!automatic)
            given.up = head::Axis(u), given.forward = head::Axis(f),
            given.units_per_scene_unit = unit.per_scene_unit;
          head::HeadFit fit;
          try {
            fit = head::fit_head(file, given, what);
          } catch (const InputError& e) {
            ADD_FAILURE() << what << (automatic ? " (auto)" : "") << ": " << e.what();
            continue;
          }
          EXPECT_EQ(int(fit.up), u) << what;
          EXPECT_EQ(int(fit.forward), f) << what;
          EXPECT_NEAR(fit.units_per_scene_unit, unit.per_scene_unit, 1e-6f * unit.per_scene_unit)
              << what;
          TriMesh mesh = file;
          head::place_mesh(mesh, fit.transform, what, "/head/fit");
          float worst = 0;
          for (size_t i = 0; i < mesh.positions.size(); ++i)
            worst = std::max(worst, glm::length(mesh.positions[i] - placed.positions[i]));
          EXPECT_LT(worst, 1e-4f) << what << (automatic ? " (auto)" : "");  // 0.01 mm
          ++cases;
        }
      }
    }
  EXPECT_EQ(cases, 24 * 4 * 2);
}

// The procedural head, written in millimetres in each of the 24 orientations:
// "auto" orients it and finds millimetres, and the fit places its cranium where
// the scan's goes, 4.1 mm above and 2.7 mm in front of its own frame's
// placement (its proportions are not the scan's).
TEST(HeadFit, ProceduralHeadInAnyOrientationIsInferred) {
  const TriMesh native = head::make_procedural_head({64});
  const head::CraniumFit own = head::fit_cranium(native, Vec3(0, 1, 0));
  const Vec3 expected_move =
      Vec3(0, head::kCraniumHeight * own.sphere.radius, -head::kCraniumBehind * own.sphere.radius) -
      own.sphere.center;
  EXPECT_LT(glm::length(expected_move), 0.06f);  // under 6 mm
  for (int u = 0; u < 6; ++u)
    for (int f = 0; f < 6; ++f) {
      if (u / 2 == f / 2) continue;
      const Vec3 up = head::axis_vector(head::Axis(u)), fw = head::axis_vector(head::Axis(f));
      const Mat3 to_file(glm::cross(up, fw), up, fw);
      TriMesh file = native;
      for (Vec3& p : file.positions) p = to_file * (100.0f * p) + Vec3(-40, 250, 13);
      const std::string what = head::axis_names()[u] + " up, " + head::axis_names()[f] + " forward";
      head::HeadFit fit;
      try {
        fit = head::fit_head(file, {}, what);
      } catch (const InputError& e) {
        ADD_FAILURE() << e.what();
        continue;
      }
      EXPECT_EQ(int(fit.up), u) << what;
      EXPECT_EQ(int(fit.forward), f) << what;
      EXPECT_EQ(fit.units_name, "millimetres") << what;
      TriMesh mesh = file;
      head::place_mesh(mesh, fit.transform, what, "/head/fit");
      float worst = 0;
      for (size_t i = 0; i < mesh.positions.size(); ++i)
        worst =
            std::max(worst, glm::length(mesh.positions[i] - native.positions[i] - expected_move));
      EXPECT_LT(worst, 1e-4f) << what;
    }
}

// What `tressel info` prints reads back as a scene that places the head the
// same, bit for bit.
TEST(HeadFit, FrozenTransformReproducesTheFit) {
  const scene::Scene hand = scene::load_scene(kScanScene);
  TempDir dir("head_fit_frozen");
  write_obj(dir.path / "head.obj", head::load_obj(scene::resolve_path(hand, hand.head.path)),
            scan_to_centimetres_z_up);
  const scene::Scene fitted =
      scene::parse_scene(R"({ "head": { "source": "obj", "path": "head.obj", "fit": "auto" } })",
                         "fit.json", dir.path.string());
  ASSERT_TRUE(fitted.head.fit);
  EXPECT_FALSE(fitted.head.fit->up || fitted.head.fit->forward ||
               fitted.head.fit->units_per_scene_unit);
  accel::Device device;
  const scene::Model m = scene::build_model(fitted, device, scene::Stage::scalp);
  ASSERT_TRUE(m.head_fit);
  const std::string frozen = scene::frozen_head_json(fitted, m.head_fit->transform);
  EXPECT_EQ(frozen.rfind("\"head\": { \"source\": \"obj\", \"path\": \"head.obj\", \"transform\": "
                         "{ \"scale\": 0.1, \"rotation_deg\": [-90, 0, 0], \"translation\": [",
                         0),
            0u)
      << frozen;
  const scene::Scene again =
      scene::parse_scene("{ " + frozen + " }", "frozen.json", dir.path.string());
  EXPECT_FALSE(again.head.fit);
  const scene::Model n = scene::build_model(again, device, scene::Stage::scalp);
  EXPECT_FALSE(n.head_fit);
  EXPECT_EQ(m.head.positions, n.head.positions);
  EXPECT_EQ(m.scalp.positions, n.scalp.positions);
}

TEST(HeadFit, SceneKeysAreRead) {
  auto fit_of = [](const std::string& fit) {
    return scene::parse_scene(
               R"({ "head": { "source": "obj", "path": "h.obj", "fit": )" + fit + " } }", "s.json")
        .head.fit;
  };
  auto f = fit_of(R"({ "up": "+Z", "forward": "-Y", "units_per_scene_unit": 10 })");
  ASSERT_TRUE(f);
  EXPECT_EQ(f->up, head::Axis::pz);
  EXPECT_EQ(f->forward, head::Axis::ny);
  EXPECT_EQ(f->units_per_scene_unit, 10.0f);
  f = fit_of(R"({ "up": "-X", "forward": "auto" })");
  ASSERT_TRUE(f);
  EXPECT_EQ(f->up, head::Axis::nx);
  EXPECT_FALSE(f->forward || f->units_per_scene_unit);
  f = fit_of(R"({})");
  ASSERT_TRUE(f);
  EXPECT_FALSE(f->up || f->forward || f->units_per_scene_unit);
  // An identity transform beside the fit is no conflict; no fit is the default.
  EXPECT_TRUE(scene::parse_scene(R"({ "head": { "source": "obj", "path": "h.obj", "fit": "auto",
      "transform": { "scale": 1, "rotation_deg": [0, 0, 0], "translation": [0, 0, 0] } } })",
                                 "s.json")
                  .head.fit);
  EXPECT_FALSE(
      scene::parse_scene(R"({ "head": { "source": "obj", "path": "h.obj" } })", "s.json").head.fit);
  EXPECT_FALSE(scene::default_scene().head.fit);
}
