#include "scene/model.h"

#include <chrono>
#include <cstdio>

#include "core/error.h"
#include "hair/export.h"

namespace tressel::scene {

namespace {
double since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

/// The hair file's points and thickness after its transform, against the
/// coordinate bound the reader applied before it (Embree must never see more).
void check_coordinate_bound(const std::string& path, const char* key,
                            const std::vector<Vec3>& points, const std::vector<float>& thickness,
                            float default_thickness) {
  auto beyond = [&](const std::string& what) {
    char bound[32];
    std::snprintf(bound, sizeof bound, "%g", kMaxCoordinate);
    throw InputError(path + ": " + what + " lies beyond the coordinate bound (|x| <= " + bound +
                     ") after " + key);
  };
  for (size_t i = 0; i < points.size(); ++i)
    if (!within_coordinate_bound(points[i])) beyond("point " + std::to_string(i));
  for (size_t i = 0; i < thickness.size(); ++i)
    if (!(thickness[i] <= kMaxCoordinate)) beyond("the thickness of point " + std::to_string(i));
  if (thickness.empty() && !(default_thickness <= kMaxCoordinate)) beyond("the default thickness");
}

}  // namespace

std::string resolve_path(const Scene& scene, const std::string& path) {
  if (path.empty() || path[0] == '/') return path;
  return scene.base_dir + "/" + path;
}

Model build_model(const Scene& scene, accel::Device& device, Stage stage) {
  Model m;
  auto t0 = std::chrono::steady_clock::now();
  if (scene.head.source == HeadSource::procedural)
    m.head = head::make_procedural_head({scene.head.resolution});
  else
    m.head = head::load_obj(resolve_path(scene, scene.head.path), scene.head.transform);
  m.head_seconds = since(t0);

  if (!scene.hair_file.path.empty() && stage == Stage::hair) {
    // Hair made elsewhere: no scalp and no style, the file's strands as they are.
    t0 = std::chrono::steady_clock::now();
    hair::Polylines p = hair::read_cyhair(scene.hair_file.path);
    const head::MeshTransform& xf = scene.hair_file.transform;
    Mat3 rot = rotation_xyz_degrees(xf.rotation_deg);
    for (Vec3& q : p.points) q = xf.translation + rot * (q * xf.scale);
    for (float& w : p.thickness) w *= xf.scale;
    p.default_thickness *= xf.scale;
    check_coordinate_bound(scene.hair_file.path, "/hair/transform", p.points, p.thickness,
                           p.default_thickness);
    m.strands = hair::strands_from_polylines(p, scene.hair_file.use_colors);
    m.hair_seconds = since(t0);
    return m;
  }

  t0 = std::chrono::steady_clock::now();
  accel::MeshQuery query(device, m.head);
  m.scalp = scalp::build_scalp(scene.scalp, query);
  m.scalp_seconds = since(t0);
  if (stage == Stage::scalp) return m;

  t0 = std::chrono::steady_clock::now();
  m.styled = style::build(m.scalp, query, scene.style, scene.seed);
  m.style_seconds = since(t0);

  t0 = std::chrono::steady_clock::now();
  m.strands = hair::make_strands(m.styled, scene.hair, scene.seed, scene.style.perturb.tip);
  m.hair_seconds = since(t0);
  return m;
}

}  // namespace tressel::scene
