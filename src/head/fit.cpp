#include "head/fit.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>

#include "core/error.h"

namespace tressel::head {

namespace {

constexpr int kMaxCutMoves = 30;
/// A fitted sphere this much larger than the mesh's bounding box diagonal is a
/// flat cap, not a cranium.
constexpr double kMaxRadiusOverSize = 5.0;

/// Auto up: the cap's sphere must meet the mesh's top within this many radii.
constexpr float kMaxTopGap = 0.15f;
/// Auto up: the runner-up's residual must be this much worse than the best's.
constexpr float kUpMargin = 1.25f;
/// Auto forward: the front-back line must be this asymmetric, and this many
/// times more than the left-right line.
constexpr float kMinAsymmetry = 0.1f, kAsymmetryMargin = 2.0f;

std::string fmt(double x, const char* format = "%.3g") {
  char buf[48];
  std::snprintf(buf, sizeof buf, format, x);
  return buf;
}

[[noreturn]] void fail(const std::string& key, const std::string& name, const std::string& what) {
  throw InputError("head fit: /head/fit" + key + ": " + name + ": " + what);
}

/// A third of each triangle's area to each of its vertices: the weight that
/// makes a least-squares fit over vertices one over the surface.
std::vector<double> vertex_areas(const TriMesh& mesh) {
  std::vector<double> w(mesh.positions.size(), 0.0);
  for (const auto& t : mesh.triangles) {
    const Vec3 &a = mesh.positions[t[0]], &b = mesh.positions[t[1]], &c = mesh.positions[t[2]];
    const double area = 0.5 * double(glm::length(glm::cross(b - a, c - a)));
    if (!std::isfinite(area)) continue;
    for (uint32_t v : t) w[v] += area / 3;
  }
  return w;
}

/// Solves the 4x4 system A x = b by elimination with partial pivoting; false
/// when a pivot vanishes (A's entries are O(1) here: the points are normalized).
bool solve4(std::array<std::array<double, 4>, 4> A, std::array<double, 4> b,
            std::array<double, 4>& x) {
  for (int i = 0; i < 4; ++i) {
    int p = i;
    for (int r = i + 1; r < 4; ++r)
      if (std::fabs(A[r][i]) > std::fabs(A[p][i])) p = r;
    if (!(std::fabs(A[p][i]) > 1e-10)) return false;
    std::swap(A[i], A[p]);
    std::swap(b[i], b[p]);
    for (int r = i + 1; r < 4; ++r) {
      const double f = A[r][i] / A[i][i];
      for (int c = i; c < 4; ++c) A[r][c] -= f * A[i][c];
      b[r] -= f * b[i];
    }
  }
  for (int i = 3; i >= 0; --i) {
    double s = b[i];
    for (int c = i + 1; c < 4; ++c) s -= A[i][c] * x[c];
    x[i] = s / A[i][i];
  }
  return true;
}

struct DSphere {
  glm::dvec3 center{0};
  double radius = 0;
};

/// The Kåsa sphere: least squares of |p|^2 = 2 c.p + (r^2 - |c|^2) over the
/// selected points, weighted. The points are centred and scaled to unit RMS
/// spread first, so the pivot test does not depend on the mesh's units.
DSphere kasa_sphere(const TriMesh& mesh, const std::vector<double>& w,
                    const std::vector<uint8_t>& in, const std::string& name, double size) {
  double W = 0;
  glm::dvec3 mean(0);
  for (size_t i = 0; i < in.size(); ++i)
    if (in[i]) W += w[i], mean += w[i] * glm::dvec3(mesh.positions[i]);
  mean /= W;
  double spread = 0;
  for (size_t i = 0; i < in.size(); ++i)
    if (in[i]) {
      const glm::dvec3 d = glm::dvec3(mesh.positions[i]) - mean;
      spread += w[i] * glm::dot(d, d);
    }
  spread = std::sqrt(spread / W);
  if (!(spread > 0))
    fail("", name, "the vertices above the cranium cut are all one point: no sphere fits");
  std::array<std::array<double, 4>, 4> A{};
  std::array<double, 4> b{}, x{};
  for (size_t i = 0; i < in.size(); ++i) {
    if (!in[i]) continue;
    const glm::dvec3 q = (glm::dvec3(mesh.positions[i]) - mean) / spread;
    const std::array<double, 4> v{q.x, q.y, q.z, 1.0};
    const double f = glm::dot(q, q);
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 4; ++c) A[r][c] += w[i] * v[r] * v[c] / W;
      b[r] += w[i] * v[r] * f / W;
    }
  }
  if (!solve4(A, b, x))
    fail("", name,
         "the vertices above the cranium cut lie on one plane or line: no sphere fits "
         "(is this a head?)");
  const glm::dvec3 c(x[0] / 2, x[1] / 2, x[2] / 2);
  const double r2 = x[3] + glm::dot(c, c);
  DSphere s{mean + spread * c, spread * std::sqrt(std::max(r2, 0.0))};
  if (!(r2 > 0) || !std::isfinite(s.radius) || s.radius > kMaxRadiusOverSize * size)
    fail("", name,
         "the top of the mesh is nearly flat (its sphere's radius " + fmt(s.radius) +
             " against a mesh " + fmt(size) + " across): no cranium to fit (is this a head?)");
  return s;
}

const std::array<Axis, 6> kAxes{Axis::px, Axis::nx, Axis::py, Axis::ny, Axis::pz, Axis::nz};

bool perpendicular(Axis a, Axis b) {
  return int(a) / 2 != int(b) / 2;
}

Axis negate(Axis a) {
  return Axis(int(a) ^ 1);
}

const std::string& axis_name(Axis a) {
  return axis_names()[size_t(a)];
}

/// How asymmetric the head is along the line of `e` (unit, horizontal), about
/// the cranium's centre, and to which side: the skew of the head's surface
/// (area-weighted third moment over the second's 3/2 power) plus the
/// difference of the farthest reach each way in the face band (from the
/// equator down one radius, within 0.15 r of the plane through `e` and up),
/// in radii. Both lean toward the face: the face and nose stand out in front,
/// the back of the head is round.
struct Asymmetry {
  double amount = 0;
  int skew_sign = 0, reach_sign = 0;
};

Asymmetry asymmetry(const TriMesh& mesh, const std::vector<double>& w, const DSphere& cranium,
                    const glm::dvec3& up, const glm::dvec3& e) {
  const glm::dvec3 other = glm::cross(up, e);
  const double r = cranium.radius;
  double W = 0, m2 = 0, m3 = 0, reach_pos = 0, reach_neg = 0;
  for (size_t i = 0; i < mesh.positions.size(); ++i) {
    if (!(w[i] > 0)) continue;
    const glm::dvec3 d = glm::dvec3(mesh.positions[i]) - cranium.center;
    const double h = glm::dot(d, up);
    const glm::dvec3 across = d - h * up;
    // The head: below the cranium down to the chin, not the shoulders.
    if (h < -1.2 * r || glm::length(across) > 1.5 * r) continue;
    const double x = glm::dot(d, e);
    W += w[i], m2 += w[i] * x * x, m3 += w[i] * x * x * x;
    if (h < 0 && h > -r && std::fabs(glm::dot(d, other)) < 0.15 * r) {
      reach_pos = std::max(reach_pos, x);
      reach_neg = std::max(reach_neg, -x);
    }
  }
  Asymmetry a;
  if (!(W > 0) || !(m2 > 0)) return a;
  m2 /= W, m3 /= W;
  const double skew = m3 / std::pow(m2, 1.5), reach = (reach_pos - reach_neg) / r;
  a.amount = std::fabs(skew) + std::fabs(reach);
  a.skew_sign = skew > 0 ? 1 : skew < 0 ? -1 : 0;
  a.reach_sign = reach > 0 ? 1 : reach < 0 ? -1 : 0;
  return a;
}

struct Unit {
  const char* name;
  float per_scene_unit;
};
const std::array<Unit, 5> kUnits{{{"scene units (10 cm)", 1.0f},
                                  {"centimetres", 10.0f},
                                  {"millimetres", 100.0f},
                                  {"metres", 0.1f},
                                  {"inches", 10.0f / 2.54f}}};

/// The cranium fit along each candidate up; the most spherical cap that meets
/// the mesh's top, if it stands out.
Axis infer_up(const TriMesh& mesh, const std::vector<Axis>& candidates, const std::string& name) {
  struct Candidate {
    Axis axis;
    float residual;
  };
  std::vector<Candidate> valid;
  std::string rejected;
  for (Axis a : candidates) {
    std::string why;
    try {
      CraniumFit f = fit_cranium(mesh, axis_vector(a), name);
      if (!f.settled)
        why = "its cut does not settle";
      else if (!f.centre_inside)
        why = "its sphere's centre lies outside the mesh";
      else if (std::fabs(f.top_gap) > kMaxTopGap)
        why = "its sphere misses the mesh's top by " + fmt(100 * std::fabs(f.top_gap), "%.0f") +
              "% of its radius";
      else
        valid.push_back({a, f.residual});
    } catch (const InputError&) {
      why = "no sphere fits its cap";
    }
    if (!why.empty()) rejected += (rejected.empty() ? "" : "; ") + axis_name(a) + ": " + why;
  }
  if (valid.empty())
    fail("/up", name,
         "cannot infer the mesh's up axis: no axis has a cranium-like cap (" + rejected +
             "); give \"up\" (one of \"+X\", \"-X\", \"+Y\", \"-Y\", \"+Z\", \"-Z\")");
  std::sort(valid.begin(), valid.end(),
            [](const Candidate& a, const Candidate& b) { return a.residual < b.residual; });
  if (valid.size() > 1 && valid[1].residual <= kUpMargin * valid[0].residual)
    fail("/up", name,
         "cannot infer the mesh's up axis: the caps along " + axis_name(valid[0].axis) + " and " +
             axis_name(valid[1].axis) + " are about as spherical (RMS residual " +
             fmt(100 * valid[0].residual, "%.1f") + "% and " +
             fmt(100 * valid[1].residual, "%.1f") + "% of the radius); give \"up\"");
  return valid[0].axis;
}

Axis infer_forward(const TriMesh& mesh, Axis up, const CraniumFit& cranium,
                   const std::string& name) {
  const std::vector<double> w = vertex_areas(mesh);
  const DSphere c{glm::dvec3(cranium.sphere.center), double(cranium.sphere.radius)};
  const glm::dvec3 u(axis_vector(up));
  // The two horizontal lines, each named by its positive axis; the face lies
  // along the more asymmetric one, on the side both cues lean to.
  std::vector<Axis> lines;
  for (Axis a : {Axis::px, Axis::py, Axis::pz})
    if (perpendicular(a, up)) lines.push_back(a);
  std::vector<Asymmetry> asym;
  for (Axis l : lines) asym.push_back(asymmetry(mesh, w, c, u, glm::dvec3(axis_vector(l))));
  size_t best = 0;
  for (size_t i = 1; i < lines.size(); ++i)
    if (asym[i].amount > asym[best].amount) best = i;
  double second = 0;
  for (size_t i = 0; i < lines.size(); ++i)
    if (i != best) second = std::max(second, asym[i].amount);
  const std::string line = "X Y Z";
  auto line_name = [&](size_t i) { return std::string(1, line[2 * (int(lines[i]) / 2)]); };
  if (asym[best].amount < kMinAsymmetry || asym[best].amount < kAsymmetryMargin * second)
    fail("/forward", name,
         "cannot infer where the face looks: the head is about as asymmetric along " +
             line_name(best) + " (" + fmt(asym[best].amount, "%.2f") + ") as across it (" +
             fmt(second, "%.2f") + "); give \"forward\"");
  const Asymmetry& a = asym[best];
  if (a.skew_sign == 0 || a.skew_sign != a.reach_sign)
    fail("/forward", name,
         "cannot infer where the face looks along " + line_name(best) +
             ": the surface's skew and the farthest reach (the nose) point opposite ways; give "
             "\"forward\"");
  return a.skew_sign > 0 ? lines[best] : negate(lines[best]);
}

}  // namespace

const std::vector<std::string>& axis_names() {
  static const std::vector<std::string> names{"+X", "-X", "+Y", "-Y", "+Z", "-Z"};
  return names;
}

Vec3 axis_vector(Axis a) {
  Vec3 v(0);
  v[int(a) / 2] = int(a) % 2 ? -1.0f : 1.0f;
  return v;
}

CraniumFit fit_cranium(const TriMesh& mesh, const Vec3& up_in, const std::string& name) {
  TRESSEL_CHECK(glm::length(up_in) > 0, "fit_cranium needs an up direction");
  const std::vector<double> w = vertex_areas(mesh);
  const glm::dvec3 up = glm::normalize(glm::dvec3(up_in));
  double hmin = INFINITY, hmax = -INFINITY, area = 0;
  Bounds3 box;
  for (size_t i = 0; i < w.size(); ++i) {
    if (!(w[i] > 0)) continue;  // in no triangle with area
    const double h = glm::dot(glm::dvec3(mesh.positions[i]), up);
    hmin = std::min(hmin, h), hmax = std::max(hmax, h), area += w[i];
    box.extend(mesh.positions[i]);
  }
  if (!(area > 0)) fail("", name, "no triangle of the mesh has any area: nothing to fit");
  const double size = double(glm::length(box.hi - box.lo));

  CraniumFit out;
  double cut = 0.5 * (hmin + hmax), last_cut = cut;
  DSphere s;
  std::vector<uint8_t> in(w.size()), last;
  for (;;) {
    size_t n = 0;
    for (size_t i = 0; i < w.size(); ++i) {
      in[i] = w[i] > 0 && glm::dot(glm::dvec3(mesh.positions[i]), up) >= cut;
      n += in[i];
    }
    if (!last.empty() && in == last) {
      out.settled = true;
      break;
    }
    if (out.iterations == kMaxCutMoves) {
      // Alternating between two nearly equal vertex sets is settled enough.
      out.settled = std::fabs(cut - last_cut) < 1e-3 * s.radius;
      in = last;
      break;
    }
    if (n < 4)
      fail("", name,
           "only " + std::to_string(n) +
               " vertices lie above the cranium cut: too few to fit "
               "a sphere");
    s = kasa_sphere(mesh, w, in, name, size);
    last = in;
    last_cut = cut;
    cut = glm::dot(s.center, up);
    ++out.iterations;
  }
  double W = 0, e2 = 0;
  size_t n = 0;
  for (size_t i = 0; i < w.size(); ++i) {
    if (!in[i]) continue;
    const double d = glm::length(glm::dvec3(mesh.positions[i]) - s.center) - s.radius;
    W += w[i], e2 += w[i] * d * d, ++n;
  }
  out.sphere = {Vec3(s.center), float(s.radius)};
  out.cut = float(glm::dot(s.center, up));
  out.vertices = n;
  out.residual = float(std::sqrt(e2 / W) / s.radius);
  out.top_gap = float((hmax - (glm::dot(s.center, up) + s.radius)) / s.radius);
  const Vec3 c = out.sphere.center;
  out.centre_inside =
      glm::all(glm::greaterThanEqual(c, box.lo)) && glm::all(glm::lessThanEqual(c, box.hi));
  return out;
}

Vec3 axis_rotation_degrees(const Mat3& rotation) {
  static const float angles[] = {0, 90, -90, 180};
  Vec3 best(0);
  float best_turn = INFINITY;
  for (float x : angles)
    for (float y : angles)
      for (float z : angles) {
        const Mat3 m = rotation_xyz_degrees(Vec3(x, y, z));
        float err = 0;
        for (int c = 0; c < 3; ++c)
          for (int r = 0; r < 3; ++r) err = std::max(err, std::fabs(m[c][r] - rotation[c][r]));
        const float turn = std::fabs(x) + std::fabs(y) + std::fabs(z);
        if (err < 1e-4f && turn < best_turn) best = Vec3(x, y, z), best_turn = turn;
      }
  TRESSEL_CHECK(std::isfinite(best_turn), "not a rotation between coordinate axes");
  return best;
}

HeadFit fit_head(const TriMesh& mesh, const FitParams& params, const std::string& name) {
  HeadFit out;
  double area = 0;
  for (double a : vertex_areas(mesh)) area += a;
  if (!(area > 0)) fail("", name, "no triangle of the mesh has any area: nothing to fit");
  if (params.up && params.forward && !perpendicular(*params.up, *params.forward))
    fail("/forward", name,
         "must be perpendicular to up (got up " + axis_name(*params.up) + ", forward " +
             axis_name(*params.forward) + ")");
  // Up.
  if (params.up) {
    out.up = *params.up;
  } else {
    std::vector<Axis> ups;
    for (Axis a : kAxes)
      if (!params.forward || perpendicular(a, *params.forward)) ups.push_back(a);
    out.up = infer_up(mesh, ups, name);
    out.up_inferred = true;
  }
  const CraniumFit raw = fit_cranium(mesh, axis_vector(out.up), name);
  if (!raw.settled)
    fail("/up", name,
         "the cranium cut does not settle with up " + axis_name(out.up) + " (is up right?)");
  if (!out.up_inferred && !raw.centre_inside)
    out.warnings.push_back(name + ": the cranium sphere's centre lies outside the mesh with up " +
                           axis_name(out.up) + ": is /head/fit/up right?");
  else if (!out.up_inferred && std::fabs(raw.top_gap) > kMaxTopGap)
    out.warnings.push_back(name + ": the cranium sphere misses the mesh's top by " +
                           fmt(100 * std::fabs(raw.top_gap), "%.0f") + "% of its radius with up " +
                           axis_name(out.up) + ": is /head/fit/up right?");
  // Forward.
  if (params.forward) {
    out.forward = *params.forward;
  } else {
    out.forward = infer_forward(mesh, out.up, raw, name);
    out.forward_inferred = true;
  }
  // Units, from the cranium's radius when not given.
  const float r_mesh = raw.sphere.radius;
  if (params.units_per_scene_unit) {
    out.units_per_scene_unit = *params.units_per_scene_unit;
    const float r = r_mesh / out.units_per_scene_unit;
    if (!(r >= kMinCraniumRadius / 10 && r <= kMaxCraniumRadius * 10))
      fail("/units_per_scene_unit", name,
           "the cranium sphere's radius would be " + fmt(10 * r) + " cm at " +
               fmt(out.units_per_scene_unit, "%g") + " mesh units per scene unit (it is " +
               fmt(r_mesh) +
               " mesh units), and a head's is 5 to 12.5 cm: give the mesh units in 10 cm, or "
               "\"auto\"");
    if (r < kMinCraniumRadius || r > kMaxCraniumRadius)
      out.warnings.push_back(name + ": the cranium sphere's radius is " + fmt(10 * r) + " cm at " +
                             fmt(out.units_per_scene_unit, "%g") +
                             " mesh units per scene unit, a head's is 5 to 12.5 cm: is "
                             "/head/fit/units_per_scene_unit right?");
  } else {
    std::string tried;
    for (const Unit& u : kUnits) {
      const float r = r_mesh / u.per_scene_unit;
      if (r >= kMinCraniumRadius && r <= kMaxCraniumRadius) {
        out.units_per_scene_unit = u.per_scene_unit;
        out.units_name = u.name;
      }
      tried += (tried.empty() ? "" : ", ") + fmt(10 * r) + " cm in " + u.name;
    }
    if (out.units_name.empty())
      fail("/units_per_scene_unit", name,
           "cannot infer the mesh's units: its cranium sphere's radius is " + fmt(r_mesh) +
               " mesh units (" + tried +
               "), and a head's is 5 to 12.5 cm; give \"units_per_scene_unit\" (mesh units in "
               "10 cm: 10 for centimetres)");
    out.units_inferred = true;
  }

  // Rows left, up, forward: up -> +Y, forward -> +Z, and the head's left
  // (up x forward) -> +X, Tressel's frame.
  const Vec3 u = axis_vector(out.up), f = axis_vector(out.forward);
  const Mat3 rotation = glm::transpose(Mat3(glm::cross(u, f), u, f));
  out.transform.rotation_deg = axis_rotation_degrees(rotation);
  out.transform.scale = 1.0f / out.units_per_scene_unit;
  // Fit once more in Tressel's frame, as the transform will place the mesh, so
  // the sphere reported is the placed head's.
  TriMesh placed = mesh;
  const Mat3 rot = rotation_xyz_degrees(out.transform.rotation_deg);
  for (Vec3& p : placed.positions) p = rot * (p * out.transform.scale);
  CraniumFit c = fit_cranium(placed, Vec3(0, 1, 0), name);
  const float r = c.sphere.radius;
  out.transform.translation = Vec3(0, kCraniumHeight * r, -kCraniumBehind * r) - c.sphere.center;
  c.sphere.center += out.transform.translation;
  c.cut += out.transform.translation.y;
  out.cranium = c;
  return out;
}

}  // namespace tressel::head
