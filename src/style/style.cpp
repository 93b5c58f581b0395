#include "style/style.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <set>

#include "core/error.h"
#include "core/rng.h"

namespace tressel::style {

namespace {

Vec3 horizontal(float azimuth) {
  return Vec3(std::sin(azimuth), 0.0f, std::cos(azimuth));
}

float smoothstep01(float x) {
  x = std::clamp(x, 0.0f, 1.0f);
  return x * x * (3 - 2 * x);
}

/// Cuts a cubic at arc length `len` from its start (bisection on the parameter).
float param_at_length(const CubicBezier& c, float len) {
  float lo = 0, hi = 1;
  for (int it = 0; it < 40; ++it) {
    float mid = 0.5f * (lo + hi);
    (c.sub(0, mid).length(4) < len ? lo : hi) = mid;
  }
  return 0.5f * (lo + hi);
}

/// Horizontal distance from the axis to the head's outer surface at height y, azimuth phi.
float head_reach(const accel::MeshQuery& head, const Ellipse& e, float phi, float y) {
  Vec3 o(e.axis.x, y, e.axis.z);
  auto hit = head.outermost_hit(o, horizontal(phi));
  if (!hit) return 0.0f;
  return glm::length(Vec2(hit->x - o.x, hit->z - o.z));
}

}  // namespace

Ellipse fit_ellipse(const accel::MeshQuery& head, const Vec3& center) {
  Ellipse e;
  e.axis = center;
  e.yc = center.y;
  float sum = 0;
  int n = 0;
  for (int k = 0; k < 32; ++k) {
    float phi = 2 * kPi * k / 32;
    if (auto hit = head.outermost_hit(center, horizontal(phi))) {
      sum += glm::length(*hit - center);
      ++n;
    }
  }
  auto top = head.outermost_hit(center, Vec3(0, 1, 0));
  if (n == 0 || !top)
    throw InputError("scalp centre " + std::to_string(center.x) + "," + std::to_string(center.y) +
                     "," + std::to_string(center.z) + " is not inside the head (rays miss it)");
  e.a = sum / n;
  e.b = top->y - center.y;
  return e;
}

BezierChain model_curve(const Ellipse& e, const Vec3& dir, float length, float c, float min_theta) {
  // Work in the (r, y) half-plane of the direction's azimuth; x of Vec2 is r.
  Vec3 d = glm::normalize(dir);
  float horiz = std::sqrt(d.x * d.x + d.z * d.z);
  // Ellipse point whose outward normal (cos/a, sin/b) has the elevation of d;
  // never below the root's own height on the ellipse (a direction turned
  // sideways at the top of the head still starts its arc at the top).
  float theta0 = std::max(std::atan2(e.b * d.y, e.a * std::max(horiz, 1e-6f)), min_theta);
  const float A = e.a + c, B = e.b + c;  // the clearance-offset ellipse
  auto on = [&](float th, float sa, float sb) {
    return Vec2(sa * std::cos(th), e.yc + sb * std::sin(th));
  };
  std::array<Vec2, 7> p;
  CubicBezier first2d;
  float h;  // handle length at the join (vertical)
  if (theta0 > 1e-4f) {
    // Arc from theta0 down to the widest point: the affine image of the circle-arc
    // cubic, handle 4/3 tan(angle/4); the root lies on the head ellipse itself.
    float k = 4.0f / 3.0f * std::tan(theta0 / 4);
    Vec2 root = on(theta0, e.a, e.b);
    Vec2 a0 = on(theta0, A, B);
    Vec2 p1 = a0 + k * Vec2(A * std::sin(theta0), -B * std::cos(theta0));
    h = k * B;
    p[0] = root, p[1] = p1, p[2] = Vec2(A, e.yc + h), p[3] = Vec2(A, e.yc);
  } else {
    // Root at or below the widest point: leave the head along its normal, then fall.
    Vec2 root = on(theta0, e.a, e.b);
    float drop = std::min(0.25f * length, 0.3f);
    h = drop / 3;
    p[0] = root, p[1] = root + Vec2(std::cos(theta0), std::sin(theta0)) * (1.5f * c);
    p[3] = Vec2(root.x + c, root.y - drop), p[2] = p[3] + Vec2(0, h);
  }
  auto to3 = [](const Vec2& q) { return Vec3(q.x, q.y, 0); };
  CubicBezier first{{to3(p[0]), to3(p[1]), to3(p[2]), to3(p[3])}};
  float s1 = first.length();
  BezierChain chain;
  if (length <= s1) {
    // Short hair ends on the arc: keep [0, t], then split it in two (the halves
    // of a de Casteljau split join C1 under the chain's uniform parametrization).
    CubicBezier kept = first.sub(0, param_at_length(first, length));
    auto [l, r] = kept.split(0.5f);
    chain.points = {l.p[0], l.p[1], l.p[2], l.p[3], r.p[1], r.p[2], r.p[3]};
  } else {
    float l2 = length - s1;
    // C1 at the join: the second segment's first handle mirrors the first's last.
    if (h > 0.5f * l2) {
      h = 0.5f * l2;
      first.p[2] = first.p[3] + Vec3(0, h, 0);
    }
    Vec3 j = first.p[3];
    Vec3 tip = j - Vec3(0, l2, 0);
    chain.points = {
        first.p[0], first.p[1], first.p[2], j, j - Vec3(0, h, 0), tip + Vec3(0, l2 / 3, 0), tip};
  }
  // Revolve into 3D about the vertical axis at the direction's azimuth.
  float phi = horiz > 1e-6f ? std::atan2(d.x, d.z) : 0.0f;
  Vec3 hdir = horizontal(phi);
  for (Vec3& q : chain.points) q = Vec3(e.axis.x, q.y, e.axis.z) + hdir * q.x;
  return chain;
}

namespace {

/// Distance from the root within which hair rises to its clearance (1 cm).
constexpr float kRootRamp = 0.1f;

/// Signed distance to the head (negative inside).
float signed_distance(const accel::MeshQuery& head, const Vec3& x, Vec3* normal) {
  Vec3 cp = head.closest_point(x, nullptr, normal);
  float d = glm::length(x - cp);
  return glm::dot(x - cp, *normal) < 0 ? -d : d;
}

/// The clearance a hair point x must keep: 0 at its root, which sits on the
/// scalp, ramping to the full clearance once x is kRootRamp from the root.
float required_clearance(float clearance, const Vec3& x, const Vec3& root) {
  return clearance * smoothstep01(glm::length(x - root) / kRootRamp);
}

/// The edge curve of a hair falling in direction `dir` from scalp vertex P
/// (METHOD §3): the model curve, conformed to the head in XZ, placed at P, and
/// pushed out wherever it comes closer to the head than the clearance.
BezierChain edge_curve(const accel::MeshQuery& head, const Ellipse& e, const StyleParams& params,
                       const Vec3& P, const Vec3& dir, float length) {
  const float root_theta = std::asin(std::clamp((P.y - e.yc) / e.b, -1.0f, 1.0f));
  BezierChain c = model_curve(e, dir, length, params.clearance, root_theta);
  // XZ correction: shift each control point horizontally by how far the head
  // reaches beyond the ellipse at its height; below the widest point keep the
  // shift of the widest point, so the hair keeps falling along gravity.
  float phi = std::atan2(dir.x, dir.z);
  Vec3 h = horizontal(phi);
  float reach_c = head_reach(head, e, phi, e.yc);
  for (Vec3& q : c.points) {
    float shift;
    if (q.y >= e.yc) {
      float s = std::clamp((q.y - e.yc) / e.b, 0.0f, 0.95f);
      shift =
          head_reach(head, e, phi, std::min(q.y, e.yc + 0.95f * e.b)) - e.a * std::sqrt(1 - s * s);
    } else {
      shift = std::max(reach_c - e.a, head_reach(head, e, phi, q.y) - e.a);
    }
    q += h * shift;
  }
  Vec3 offset = P - c.points[0];
  for (Vec3& q : c.points) q += offset;
  // Guarantee the clearance: push every non-root control point out along the
  // head normal where a sample is too close.
  for (int iter = 0; iter < 16; ++iter) {
    float worst = 0;
    Vec3 push(0);
    for (int k = 1; k <= 32; ++k) {
      float t = float(k) / 32;
      Vec3 n;
      float deficit = required_clearance(params.clearance, c.eval(t), c.points[0]) -
                      signed_distance(head, c.eval(t), &n);
      if (deficit > worst) worst = deficit, push = n;
    }
    if (worst <= 0) break;
    for (size_t i = 1; i < c.points.size(); ++i) c.points[i] += push * (1.2f * worst + 1e-5f);
  }
  return c;
}

}  // namespace

const std::vector<std::string>& cut_kind_names() {
  static const std::vector<std::string> names{"plane", "angle", "length"};
  return names;
}

float first_crossing(const BezierChain& c, const std::function<float(const Vec3&)>& f, int steps) {
  const float f0 = f(c.eval(0));
  float prev = 0;
  for (int k = 1; k <= steps; ++k) {
    float t = float(k) / steps;
    float v = f(c.eval(t));
    if ((v < 0) != (f0 < 0) || v == 0) {
      float lo = prev, hi = t;
      for (int it = 0; it < 40; ++it) {
        float mid = 0.5f * (lo + hi);
        float fm = f(c.eval(mid));
        (((fm < 0) != (f0 < 0) || fm == 0) ? hi : lo) = mid;
      }
      return hi;
    }
    prev = t;
  }
  return -1;
}

BezierChain cut_chain(const BezierChain& c, float t, std::vector<std::pair<float, float>>* ranges) {
  const int n = c.segments();
  auto [s, local] = chain_locate(n, t);
  // Keep segments before s, and [0, local] of segment s; then split the last
  // piece in half until there are n again (de Casteljau halves join C1).
  std::vector<CubicBezier> pieces;
  std::vector<std::pair<float, float>> range;
  for (int k = 0; k < s; ++k) {
    pieces.push_back(c.segment(k));
    range.push_back({float(k) / n, float(k + 1) / n});
  }
  pieces.push_back(c.segment(s).sub(0, local));
  range.push_back({float(s) / n, t});
  while (int(pieces.size()) < n) {
    auto [l, r] = pieces.back().split(0.5f);
    auto [t0, t1] = range.back();
    pieces.back() = l;
    range.back() = {t0, 0.5f * (t0 + t1)};
    pieces.push_back(r);
    range.push_back({0.5f * (t0 + t1), t1});
  }
  if (ranges) *ranges = range;
  BezierChain out;
  out.points.push_back(pieces[0].p[0]);
  for (const auto& p : pieces) out.points.insert(out.points.end(), {p.p[1], p.p[2], p.p[3]});
  return out;
}

namespace {

/// The hair of a sideburn: down along the skin from P, `length` long, at `clearance`.
BezierChain sideburn_curve(const accel::MeshQuery& head, const Vec3& P, const Vec3& N, float length,
                           float clearance) {
  Vec3 down = Vec3(0, -1, 0) - N * glm::dot(Vec3(0, -1, 0), N);
  down = glm::length(down) > 1e-4f ? glm::normalize(down) : Vec3(0, -1, 0);
  BezierChain c;
  c.points.push_back(P);
  Vec3 x = P;
  for (int k = 1; k <= 6; ++k) {
    // March along the surface: step down, project back onto the head, lift by the clearance.
    Vec3 n;
    Vec3 cp = head.closest_point(x + down * (length / 6), nullptr, &n);
    x = cp + n * clearance;
    Vec3 d2 = Vec3(0, -1, 0) - n * glm::dot(Vec3(0, -1, 0), n);
    if (glm::length(d2) > 1e-4f) down = glm::normalize(d2);
    c.points.push_back(x);
  }
  // Make it C1 at the join: the two handles around point 3 must be collinear and equal.
  Vec3 j = c.points[3];
  Vec3 h = 0.5f * (c.points[4] - c.points[2]);
  c.points[2] = j - 0.5f * h;
  c.points[4] = j + 0.5f * h;
  return c;
}

/// Appends a cubic to `c`, C1 with its last segment, `length` long, bending by `bend` (a vector).
void append_curl(BezierChain& c, float length, const Vec3& bend) {
  const size_t m = c.points.size();
  Vec3 E = c.points[m - 1], prev = c.points[m - 2];
  Vec3 h = E - prev;  // C1: the new first handle mirrors the old last one
  float hl = glm::length(h);
  Vec3 T = hl > 0 ? h / hl : Vec3(0, -1, 0);
  if (hl > 0.45f * length) h = T * (0.45f * length), hl = 0.45f * length;
  // The previous segment's last handle must mirror h exactly.
  c.points[m - 2] = E - h;
  Vec3 p1 = E + h;
  Vec3 p3 = E + T * (0.75f * length) + bend;
  Vec3 p2 = p3 - T * (0.3f * length) + 0.3f * bend;
  c.points.insert(c.points.end(), {p1, p2, p3});
}

Vec3 rotate(const Vec3& v, const Vec3& axis, float deg) {
  if (deg == 0 || glm::length(axis) == 0) return v;
  return rotation_axis(glm::normalize(axis), radians(deg)) * v;
}

/// "Down" on the head at a point with outward normal n: -Y leaning back, in the tangent plane.
Vec3 head_down(const Vec3& n) {
  Vec3 d = Vec3(0, -1, -0.5f) - n * glm::dot(Vec3(0, -1, -0.5f), n);
  return glm::normalize(d);
}

}  // namespace

Styled build(const scalp::Scalp& scalp, const accel::MeshQuery& head, const StyleParams& params,
             uint64_t seed) {
  Styled out;
  out.ellipse = fit_ellipse(head, scalp.center);
  const Ellipse& e = out.ellipse;
  const auto& groups = scalp.groups;
  const size_t G = groups.size();

  // Resolve the operations' group names; an unknown name is an error that lists the groups.
  std::map<std::string, size_t> index;
  for (size_t g = 0; g < G; ++g) index[groups[g].name] = g;
  std::vector<std::string> problems;
  auto lookup = [&](const std::string& what, const std::string& name) -> long {
    auto it = index.find(name);
    if (it != index.end()) return long(it->second);
    std::string list;
    for (const auto& gr : groups) list += (list.empty() ? "" : ", ") + gr.name;
    problems.push_back("style: " + what + " names group '" + name +
                       "', which does not exist (groups: " + list + ")");
    return -1;
  };
  for (const auto& [name, gs] : params.groups) lookup("/style/groups", name);
  std::vector<GroupStyle> gstyle(G, params.base);
  for (size_t g = 0; g < G; ++g) {
    auto it = params.groups.find(groups[g].name);
    if (it != params.groups.end()) gstyle[g] = it->second;
  }
  std::vector<int> sideburn_of(G, -1), curl_of(G, -1);
  for (size_t k = 0; k < params.sideburns.size(); ++k)
    for (const auto& n : params.sideburns[k].groups)
      if (long g = lookup("/style/sideburns/" + std::to_string(k), n); g >= 0)
        sideburn_of[g] = int(k);
  for (size_t k = 0; k < params.tip_curls.size(); ++k)
    for (const auto& n : params.tip_curls[k].groups)
      if (long g = lookup("/style/tip_curls/" + std::to_string(k), n); g >= 0) curl_of[g] = int(k);
  for (size_t k = 0; k < params.whorls.size(); ++k)
    for (const auto& n : params.whorls[k].groups) lookup("/style/whorls/" + std::to_string(k), n);
  for (size_t k = 0; k < params.cuts.size(); ++k)
    for (const auto& n : params.cuts[k].groups) lookup("/style/cuts/" + std::to_string(k), n);
  for (size_t k = 0; k < params.partings.size(); ++k) {
    lookup("/style/partings/" + std::to_string(k) + "/left", params.partings[k].left);
    lookup("/style/partings/" + std::to_string(k) + "/right", params.partings[k].right);
  }
  for (size_t k = 0; k < params.lifts.size(); ++k) {
    lookup("/style/lifts/" + std::to_string(k) + "/left", params.lifts[k].left);
    lookup("/style/lifts/" + std::to_string(k) + "/right", params.lifts[k].right);
  }
  if (!problems.empty()) throw InputError(problems);

  // Corner start directions (METHOD §3, Fig. 3): the scalp normals at the four
  // corners, corner k = (0,0), (0,C), (R,0), (R,C), then the user's rotations.
  std::vector<std::array<Vec3, 4>> corner(G);
  auto corner_vertex = [&](size_t g, int k) {
    const auto& a = groups[g];
    return a.vertex(k < 2 ? 0 : a.rows, (k & 1) ? a.cols : 0);
  };
  for (size_t g = 0; g < G; ++g)
    for (int k = 0; k < 4; ++k) {
      uint32_t v = corner_vertex(g, k);
      Vec3 n = scalp.normals[v];
      Vec3 d = rotate(n, Vec3(0, 1, 0), gstyle[g].corner_rotation_deg[k].x);
      d = rotate(d, glm::cross(n, head_down(n)), -gstyle[g].corner_rotation_deg[k].y);
      corner[g][k] = glm::normalize(d);
    }

  // Whorl: bring each group's corner azimuths together about the vertical.
  for (const Whorl& w : params.whorls)
    for (const auto& name : w.groups) {
      size_t g = index[name];
      Vec2 mean(0);
      for (const Vec3& d : corner[g]) mean += Vec2(d.x, d.z);
      if (glm::length(mean) < 1e-6f) continue;
      float target = std::atan2(mean.x, mean.y);
      for (Vec3& d : corner[g]) {
        float horiz = std::sqrt(d.x * d.x + d.z * d.z);
        float az = horiz > 1e-6f ? std::atan2(d.x, d.z) : target;
        float delta = std::remainder(target - az, 2 * kPi);
        d = glm::normalize(rotate(d, Vec3(0, 1, 0), degrees(w.amount * delta)));
      }
    }

  // Partings and lifts: rotate the corners on the shared line outward.
  auto open_line = [&](const Parting& p, const std::string& what, bool lift) {
    size_t ga = index[p.left], gb = index[p.right];
    std::set<uint32_t> vb(groups[gb].vertices.begin(), groups[gb].vertices.end());
    std::set<uint32_t> va(groups[ga].vertices.begin(), groups[ga].vertices.end());
    for (size_t g : {ga, gb}) {
      const std::set<uint32_t>& other = g == ga ? vb : va;
      std::vector<int> on;
      for (int k = 0; k < 4; ++k)
        if (other.count(corner_vertex(g, k))) on.push_back(k);
      if (on.size() != 2) {
        problems.push_back("style: " + what + ": groups '" + p.left + "' and '" + p.right +
                           "' do not share a whole edge of their arrays (group '" + groups[g].name +
                           "' has " + std::to_string(on.size()) + " corners on the other)");
        return;
      }
      Vec3 pa = scalp.positions[corner_vertex(g, on[0])],
           pb = scalp.positions[corner_vertex(g, on[1])];
      const Vec3 key(0, -0.5f, 1);
      int front = glm::dot(pa, key) >= glm::dot(pb, key) ? on[0] : on[1];
      int rear = front == on[0] ? on[1] : on[0];
      Vec3 axis =
          scalp.positions[corner_vertex(g, front)] - scalp.positions[corner_vertex(g, rear)];
      Vec3 centroid(0);
      for (int k = 0; k < 4; ++k) centroid += 0.25f * scalp.positions[corner_vertex(g, k)];
      Vec3 side = centroid - 0.5f * (pa + pb);
      for (auto [k, deg] : {std::pair<int, float>{front, p.front_deg}, {rear, p.rear_deg}}) {
        Vec3 d = corner[g][k];
        if (lift) {
          // Up and out: rotate toward the vertical plus the group's (horizontal) side.
          Vec3 sh = Vec3(side.x, 0, side.z);
          Vec3 target =
              glm::normalize(Vec3(0, 1, 0) + (glm::length(sh) > 0 ? glm::normalize(sh) : Vec3(0)));
          Vec3 ax = glm::cross(d, target);
          float room = degrees(std::acos(std::clamp(glm::dot(d, target), -1.0f, 1.0f)));
          if (glm::length(ax) > 1e-6f) d = rotate(d, ax, std::min(deg, room));
        } else {
          Vec3 plus = rotate(d, axis, deg), minus = rotate(d, axis, -deg);
          d = glm::dot(plus, side) >= glm::dot(minus, side) ? plus : minus;
        }
        corner[g][k] = glm::normalize(d);
      }
    }
  };
  for (size_t k = 0; k < params.partings.size(); ++k)
    open_line(params.partings[k], "/style/partings/" + std::to_string(k), false);
  for (size_t k = 0; k < params.lifts.size(); ++k)
    open_line(params.lifts[k], "/style/lifts/" + std::to_string(k), true);
  if (!problems.empty()) throw InputError(problems);

  // Perturbation of the corner directions (seeded per group and corner).
  if (params.perturb.direction_deg > 0)
    for (size_t g = 0; g < G; ++g)
      for (int k = 0; k < 4; ++k) {
        Rng rng(seed, 0x6469726563ull /* "direc" */, g, uint64_t(k));
        Vec3 d = corner[g][k];
        Vec3 a = glm::cross(d, std::fabs(d.y) < 0.9f ? Vec3(0, 1, 0) : Vec3(1, 0, 0));
        a = rotate(a, d, 360.0f * rng.uniform());
        corner[g][k] =
            glm::normalize(rotate(d, a, params.perturb.direction_deg * (2 * rng.uniform() - 1)));
      }

  out.corner_directions = corner;

  // Interpolation (METHOD §3): the normalized bilinear blend at every array
  // vertex; corners keep their direction exactly.
  out.directions.resize(G);
  for (size_t g = 0; g < G; ++g) {
    const auto& a = groups[g];
    auto& dirs = out.directions[g];
    dirs.resize(size_t(a.rows + 1) * (a.cols + 1));
    for (int r = 0; r <= a.rows; ++r)
      for (int c = 0; c <= a.cols; ++c) {
        float u = a.cols ? float(c) / a.cols : 0, v = a.rows ? float(r) / a.rows : 0;
        bool at_corner = (r == 0 || r == a.rows) && (c == 0 || c == a.cols);
        Vec3 d = (1 - u) * (1 - v) * corner[g][0] + u * (1 - v) * corner[g][1] +
                 (1 - u) * v * corner[g][2] + u * v * corner[g][3];
        if (at_corner)
          d = corner[g][(r ? 2 : 0) + (c ? 1 : 0)];
        else
          d = glm::length(d) > 1e-6f ? glm::normalize(d) : scalp.normals[a.vertex(r, c)];
        dirs[size_t(r) * (a.cols + 1) + c] = d;
      }
  }

  std::vector<float> fallback_azimuth(G, 0.0f);
  for (size_t g = 0; g < G; ++g) {
    Vec2 mean(0);
    for (const Vec3& d : corner[g]) mean += Vec2(d.x, d.z);
    Vec3 centre(0);
    for (int k = 0; k < 4; ++k) centre += 0.25f * scalp.positions[corner_vertex(g, k)];
    if (glm::length(mean) < 1e-4f) mean = Vec2(centre.x - e.axis.x, centre.z - e.axis.z);
    fallback_azimuth[g] = std::atan2(mean.x, mean.y);
  }

  // Edge curves: one per array vertex of each group, shared by the group's quads
  // (groups keep their own, which is where partings show). Each is independent,
  // so the parallel loop gives the same result on any thread count.
  struct Job {
    size_t g;
    int r, c;
  };
  std::vector<Job> jobs;
  std::vector<size_t> first(G + 1, 0);
  for (size_t g = 0; g < G; ++g) {
    first[g] = jobs.size();
    for (int r = 0; r <= groups[g].rows; ++r)
      for (int c = 0; c <= groups[g].cols; ++c) jobs.push_back({g, r, c});
  }
  first[G] = jobs.size();
  std::vector<BezierChain> pool(jobs.size());
  std::vector<size_t> pool_group(jobs.size());
  for (size_t k = 0; k < jobs.size(); ++k) pool_group[k] = jobs[k].g;
  tbb::parallel_for(size_t(0), jobs.size(), [&](size_t k) {
    const Job& j = jobs[k];
    const auto& a = groups[j.g];
    uint32_t v = a.vertex(j.r, j.c);
    const GroupStyle& gs = gstyle[j.g];
    float length = gs.length;
    if (gs.length_variation > 0) {
      Rng rng(seed, 0x6c656e677468ull /* "length" */, j.g, v);
      length *= 1.0f + gs.length_variation * (2 * rng.uniform() - 1);
    }
    if (sideburn_of[j.g] >= 0) {
      const Sideburns& sb = params.sideburns[sideburn_of[j.g]];
      pool[k] = sideburn_curve(head, scalp.positions[v], scalp.normals[v], sb.length, sb.clearance);
    } else {
      // Where the direction is (nearly) vertical its azimuth says nothing: comb
      // it the way its group combs (the mean azimuth of the group's corners).
      Vec3 dir = out.directions[j.g][size_t(j.r) * (a.cols + 1) + j.c];
      if (dir.x * dir.x + dir.z * dir.z < 0.05f * 0.05f)
        dir = glm::normalize(Vec3(0, dir.y, 0) + 0.05f * horizontal(fallback_azimuth[j.g]));
      pool[k] = edge_curve(head, e, params, scalp.positions[v], dir, length);
    }
  });

  // Volumes: one per hair quad of each group; quads whose corners diverge by
  // more than 45 degrees get curves of their own (see Styled::own_curve_quads).
  std::vector<uint8_t> grows(scalp.sphere.quads.size(), 0);
  for (uint32_t q : scalp.hair_quads) grows[q] = 1;
  std::vector<std::array<size_t, 4>> corners_of;
  const float max_divergence = std::cos(radians(45.0f));
  for (size_t g = 0; g < G; ++g) {
    const auto& a = groups[g];
    for (int r = 0; r < a.rows; ++r)
      for (int c = 0; c < a.cols; ++c) {
        uint32_t q = a.quad(r, c);
        if (!grows[q]) continue;
        std::array<size_t, 4> idx{first[g] + size_t(r) * (a.cols + 1) + c,
                                  first[g] + size_t(r) * (a.cols + 1) + c + 1,
                                  first[g] + size_t(r + 1) * (a.cols + 1) + c,
                                  first[g] + size_t(r + 1) * (a.cols + 1) + c + 1};
        std::array<uint32_t, 4> verts{a.vertex(r, c), a.vertex(r, c + 1), a.vertex(r + 1, c),
                                      a.vertex(r + 1, c + 1)};
        if (sideburn_of[g] < 0) {
          // How far apart do the four corners comb? (Their start directions'
          // azimuths; a vertical direction combs the way its group does.)
          float min_dot = 1;
          std::array<Vec2, 4> h;
          const int cell[4][2] = {{r, c}, {r, c + 1}, {r + 1, c}, {r + 1, c + 1}};
          for (int i = 0; i < 4; ++i) {
            Vec3 d = out.directions[g][size_t(cell[i][0]) * (a.cols + 1) + cell[i][1]];
            h[i] = Vec2(d.x, d.z);
            if (glm::length(h[i]) < 0.05f)
              h[i] = Vec2(std::sin(fallback_azimuth[g]), std::cos(fallback_azimuth[g]));
            h[i] = glm::normalize(h[i]);
          }
          for (int i = 0; i < 4; ++i)
            for (int j2 = i + 1; j2 < 4; ++j2) min_dot = std::min(min_dot, glm::dot(h[i], h[j2]));
          if (min_dot < max_divergence) {
            Vec3 dir(0);
            for (int i = 0; i < 4; ++i) dir += scalp.normals[verts[i]];
            dir = glm::normalize(dir);
            for (int i = 0; i < 4; ++i) {
              pool.push_back(
                  edge_curve(head, e, params, scalp.positions[verts[i]], dir, gstyle[g].length));
              pool_group.push_back(g);
              idx[i] = pool.size() - 1;
            }
            ++out.own_curve_quads;
          }
        }
        corners_of.push_back(idx);
        out.volume_quad.push_back(q);
        out.volume_group.push_back(uint32_t(g));
        out.volume_cell.push_back({r, c});
        out.volume_corners.push_back(verts);
        out.volume_area.push_back(scalp.quad_area(q));
        out.volume_density.push_back(gstyle[g].density);
        out.volume_color.push_back(gstyle[g].color);
      }
  }

  // The blend of corner curves that each keep the clearance may still dip
  // toward the head between them (over the ears, in concave places): check
  // every volume's interior and push its corner curves out where needed. Each
  // pass measures in parallel, then applies the pushes in a fixed order (a
  // curve shared by several volumes takes the largest push asked of it), so the
  // result is independent of thread count; later passes check only volumes
  // with a curve that moved. Sideburns keep their own, smaller clearance.
  std::vector<float> need(corners_of.size());
  for (size_t q = 0; q < corners_of.size(); ++q) {
    int sb = sideburn_of[out.volume_group[q]];
    need[q] = sb >= 0 ? 0.5f * params.sideburns[sb].clearance : 0.5f * params.clearance;
  }
  // measure(P, active): for each active volume, the push its corner curves in
  // P need (zero if none), checked on a 5x5 (u,v) grid, 16 samples in t.
  auto measure = [&](const std::vector<BezierChain>& P, const std::vector<uint8_t>& active) {
    std::vector<Vec3> push(corners_of.size(), Vec3(0));
    tbb::parallel_for(size_t(0), corners_of.size(), [&](size_t q) {
      if (!active[q]) return;
      const auto& c = corners_of[q];
      float worst = 0;
      for (float u : {0.0f, 0.25f, 0.5f, 0.75f, 1.0f})
        for (float v : {0.0f, 0.25f, 0.5f, 0.75f, 1.0f}) {
          auto w = bilinear_weights(u, v);
          for (int k = 1; k <= 16; ++k) {
            float t = float(k) / 16;
            Vec3 x(0), root(0);
            for (int i = 0; i < 4; ++i)
              x += w[i] * P[c[i]].eval(t), root += w[i] * P[c[i]].points[0];
            Vec3 n;
            float deficit = required_clearance(need[q], x, root) - signed_distance(head, x, &n);
            if (deficit > worst) worst = deficit, push[q] = n * (1.2f * deficit + 1e-5f);
          }
        }
    });
    return push;
  };
  // apply: moves every non-root control point of each pushed curve in `pool`;
  // a curve shared by several volumes takes the largest push asked of it, in
  // volume order, so the result is independent of thread count. Returns the
  // volumes touching a moved curve (to check again), empty if nothing moved.
  auto apply = [&](const std::vector<Vec3>& push) {
    std::vector<Vec3> curve_push(pool.size(), Vec3(0));
    std::vector<uint8_t> moved(pool.size(), 0);
    bool any = false;
    for (size_t q = 0; q < corners_of.size(); ++q) {
      if (push[q] == Vec3(0)) continue;
      any = true;
      for (size_t idx : corners_of[q]) {
        if (glm::dot(push[q], push[q]) > glm::dot(curve_push[idx], curve_push[idx]))
          curve_push[idx] = push[q];
        moved[idx] = 1;
      }
    }
    for (size_t idx = 0; idx < pool.size(); ++idx)
      if (moved[idx])
        for (size_t i = 1; i < pool[idx].points.size(); ++i) pool[idx].points[i] += curve_push[idx];
    std::vector<uint8_t> again;
    if (!any) return again;
    again.resize(corners_of.size());
    for (size_t q = 0; q < corners_of.size(); ++q)
      again[q] = moved[corners_of[q][0]] | moved[corners_of[q][1]] | moved[corners_of[q][2]] |
                 moved[corners_of[q][3]];
    return again;
  };
  {
    std::vector<uint8_t> active(corners_of.size(), 1);
    for (int pass = 0; pass < 8 && !active.empty(); ++pass) active = apply(measure(pool, active));
  }

  // Cuts (METHOD §4): de Casteljau at each edge curve's first crossing of the
  // cut, keeping the root side; then tip curls, appended C1 to the (cut) end.
  std::vector<std::function<float(const Vec3&)>> cut_f(params.cuts.size());
  std::vector<std::vector<uint8_t>> in_cut(params.cuts.size(), std::vector<uint8_t>(G, 0));
  for (size_t k = 0; k < params.cuts.size(); ++k) {
    const Cut& cut = params.cuts[k];
    for (const auto& name : cut.groups) in_cut[k][index[name]] = 1;
    if (cut.kind == CutKind::plane) {
      Vec3 n = glm::normalize(cut.normal);
      Vec3 p0 = cut.point;
      cut_f[k] = [=](const Vec3& x) { return glm::dot(x - p0, n); };
    } else if (cut.kind == CutKind::angle) {
      float target = radians(cut.angle_deg);
      Vec3 c0(e.axis.x, e.yc, e.axis.z);
      cut_f[k] = [=](const Vec3& x) {
        Vec3 rel = x - c0;
        return std::atan2(rel.y, std::sqrt(rel.x * rel.x + rel.z * rel.z)) - target;
      };
    }
  }
  auto cut_and_curl = [&](const std::vector<BezierChain>& src, std::vector<size_t>* reached) {
    std::vector<BezierChain> P = src;
    for (size_t k = 0; k < params.cuts.size(); ++k) {
      const Cut& cut = params.cuts[k];
      for (size_t idx = 0; idx < P.size(); ++idx) {
        if (!in_cut[k][pool_group[idx]]) continue;
        BezierChain& c = P[idx];
        float t = -1;
        if (cut.kind == CutKind::length) {
          if (c.length() > cut.length) {  // bisection on the kept part's arc length
            float lo = 0, hi = 1;
            for (int it = 0; it < 40; ++it) {
              float mid = 0.5f * (lo + hi);
              (cut_chain(c, mid).length() < cut.length ? lo : hi) = mid;
            }
            t = 0.5f * (lo + hi);
          }
        } else {
          t = first_crossing(c, cut_f[k]);
        }
        if (t > 0 && t < 1) {
          c = cut_chain(c, t);
          if (reached) ++(*reached)[k];
        }
      }
    }
    for (size_t idx = 0; idx < P.size(); ++idx) {
      int tc_index = curl_of[pool_group[idx]];
      if (tc_index < 0) continue;
      const TipCurl& tc = params.tip_curls[tc_index];
      BezierChain& c = P[idx];
      Vec3 tip = c.points.back();
      Vec3 outward = tip - Vec3(e.axis.x, tip.y, e.axis.z);
      outward = glm::length(outward) > 1e-6f ? glm::normalize(outward) : Vec3(0, 0, 1);
      append_curl(c, tc.length, -outward * (tc.amount * tc.length));
    }
    return P;
  };
  std::vector<uint8_t> changed_group(G, 0);
  for (size_t k = 0; k < params.cuts.size(); ++k)
    for (size_t g = 0; g < G; ++g) changed_group[g] |= in_cut[k][g];
  for (size_t g = 0; g < G; ++g) changed_group[g] |= curl_of[g] >= 0;
  std::vector<uint8_t> changed(corners_of.size(), 0);
  bool any_changed = false;
  for (size_t q = 0; q < corners_of.size(); ++q)
    any_changed |= (changed[q] = changed_group[out.volume_group[q]]);
  std::vector<BezierChain> final_pool;
  if (any_changed) {
    // Each corner of a volume is cut at its own parameter, so the hairs of a cut
    // volume blend other pieces of the corners than before: check the cut and
    // curled volumes, push their *uncut* curves and cut again, so the final
    // curves stay exact cuts of the curves they came from.
    std::vector<uint8_t> active = changed;
    for (int pass = 0; pass < 8 && !active.empty(); ++pass)
      active = apply(measure(cut_and_curl(pool, nullptr), active));
    std::vector<size_t> reached(params.cuts.size(), 0);
    final_pool = cut_and_curl(pool, &reached);
    for (size_t k = 0; k < params.cuts.size(); ++k)
      if (reached[k] == 0) {
        size_t total = 0;
        for (size_t idx = 0; idx < pool.size(); ++idx) total += in_cut[k][pool_group[idx]];
        problems.push_back("style: /style/cuts/" + std::to_string(k) + ": no hair of its " +
                           std::to_string(total) +
                           " edge curves reaches the cut (it lies beyond the hair)");
      }
    if (!problems.empty()) throw InputError(problems);
  }
  const std::vector<BezierChain>& uncut = pool;
  const std::vector<BezierChain>& result = any_changed ? final_pool : pool;

  out.volumes.reserve(corners_of.size());
  out.uncut_volumes.reserve(corners_of.size());
  for (const auto& c : corners_of) {
    CurlyVolume vol, before;
    for (int i = 0; i < 4; ++i) vol.edge[i] = result[c[i]], before.edge[i] = uncut[c[i]];
    out.volumes.push_back(std::move(vol));
    out.uncut_volumes.push_back(std::move(before));
  }
  return out;
}

}  // namespace tressel::style
