#include "scene/model.h"

#include <chrono>
#include <cstdio>
#include <sstream>

#include "core/error.h"
#include "hair/export.h"
#include "scene/validate.h"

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

std::vector<std::string> lines(const std::string& text) {
  std::vector<std::string> out;
  std::string line;
  for (std::istringstream in(text); std::getline(in, line);) out.push_back(line);
  return out;
}

}  // namespace

std::string resolve_path(const Scene& scene, const std::string& path) {
  if (path.empty() || path[0] == '/') return path;
  return scene.base_dir + "/" + path;
}

Model build_model(const Scene& scene, accel::Device& device, Stage stage,
                  const CancelFlag* cancel) {
  validate(scene);
  check_cancel(cancel);
  Model m;
  auto t0 = std::chrono::steady_clock::now();
  if (scene.head.source == HeadSource::procedural) {
    m.head = head::make_procedural_head({scene.head.resolution});
  } else if (scene.head.source == HeadSource::scan) {
    m.head = head::load_scan(scene.head.transform);
  } else if (scene.head.fit) {
    const std::string path = resolve_path(scene, scene.head.path);
    m.head = head::load_obj(path);
    try {
      m.head_fit = head::fit_head(m.head, *scene.head.fit, path);
    } catch (const InputError& e) {
      throw InputError(locate(scene, lines(e.what())));
    }
    head::place_mesh(m.head, m.head_fit->transform, path, "/head/fit");
  } else {
    m.head = head::load_obj(resolve_path(scene, scene.head.path), scene.head.transform);
  }
  m.head_seconds = since(t0);
  m.phases.push_back({"head", m.head_seconds});
  check_cancel(cancel);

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
    m.phases.push_back({"hair file", m.hair_seconds});
    return m;
  }

  t0 = std::chrono::steady_clock::now();
  accel::MeshQuery query(device, m.head);
  m.scalp = scalp::build_scalp(scene.scalp, query);
  m.scalp_seconds = since(t0);
  m.phases.push_back({"scalp", m.scalp_seconds});
  if (stage == Stage::scalp) return m;
  check_cancel(cancel);
  std::vector<std::string> names;
  for (const scalp::GroupArray& g : m.scalp.groups) names.push_back(g.name);
  validate_style_names(scene, names);

  t0 = std::chrono::steady_clock::now();
  try {
    m.styled = style::build(m.scalp, query, scene.style, scene.seed);
  } catch (const InputError& e) {
    // The style reports key paths; point at them in the scene file.
    throw InputError(locate(scene, lines(e.what())));
  }
  m.style_seconds = since(t0);
  for (const style::PhaseTime& p : m.styled.phases)
    m.phases.push_back({"style: " + p.name, p.seconds});
  check_cancel(cancel);

  t0 = std::chrono::steady_clock::now();
  m.strands = hair::make_strands(m.styled, scene.hair, scene.seed, scene.style.perturb.tip);
  if (!m.strands.curled.empty()) {
    // Curled strands leave their volumes: keep them outside the head (hair.h).
    hair::keep_curls_outside(
        m.strands, m.styled,
        [&](const Vec3& p, float radius) -> std::optional<std::pair<float, Vec3>> {
          Vec3 normal;
          const std::optional<Vec3> c = query.closest_point_within(p, radius, nullptr, &normal);
          if (!c) return std::nullopt;
          const float d = glm::length(p - *c);
          return std::make_pair(glm::dot(p - *c, normal) < 0 ? -d : d, normal);
        },
        0.5f * scene.style.clearance);
  }
  m.hair_seconds = since(t0);
  m.phases.push_back({"hair", m.hair_seconds});
  return m;
}

hair::TexelParams texel_params(const Scene& scene) {
  hair::TexelParams p;
  p.tolerance = scene.render.texel.tolerance;
  p.tip_tolerance = scene.render.texel.tip_tolerance;
  p.root_tolerance = scene.render.texel.root_tolerance;
  p.density_resolution = scene.render.texel.density_resolution;
  return p;
}

}  // namespace tressel::scene
