// Corner start directions (METHOD §3, paper Fig. 3) and the operations that
// turn them (METHOD §4): whorl, partings, lifts, perturbation.
#include <cmath>
#include <set>

#include "core/error.h"
#include "core/rng.h"
#include "style/phases.h"

namespace tressel::style {

namespace {

/// "Down" on the head at a point with outward normal n: -Y leaning back, in the tangent plane.
Vec3 head_down(const Vec3& n) {
  Vec3 d = Vec3(0, -1, -0.5f) - n * glm::dot(Vec3(0, -1, -0.5f), n);
  return glm::normalize(d);
}

/// Turns the corners of group g that lie on the line it shares with `other`
/// (paper §4: parting and lift). Returns false if it does not share two corners.
bool open_line_of(const scalp::Scalp& scalp, size_t g, const std::set<uint32_t>& other,
                  const Parting& p, bool lift, std::array<Vec3, 4>& corner, size_t* on_count) {
  const auto& a = scalp.groups[g];
  std::vector<int> on;
  for (int k = 0; k < 4; ++k)
    if (other.count(corner_vertex(a, k))) on.push_back(k);
  *on_count = on.size();
  if (on.size() != 2) return false;
  auto pos = [&](int k) { return scalp.positions[corner_vertex(a, k)]; };
  Vec3 pa = pos(on[0]), pb = pos(on[1]);
  const Vec3 key(0, -0.5f, 1);
  int front = glm::dot(pa, key) >= glm::dot(pb, key) ? on[0] : on[1];
  int rear = front == on[0] ? on[1] : on[0];
  Vec3 axis = pos(front) - pos(rear);
  Vec3 centroid(0);
  for (int k = 0; k < 4; ++k) centroid += 0.25f * pos(k);
  Vec3 side = centroid - 0.5f * (pa + pb);
  for (auto [k, deg] : {std::pair<int, float>{front, p.front_deg}, {rear, p.rear_deg}}) {
    Vec3 d = corner[k];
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
    corner[k] = glm::normalize(d);
  }
  return true;
}

}  // namespace

Vec3 rotate(const Vec3& v, const Vec3& axis, float deg) {
  if (deg == 0 || glm::length(axis) == 0) return v;
  return rotation_axis(glm::normalize(axis), radians(deg)) * v;
}

uint32_t corner_vertex(const scalp::GroupArray& a, int k) {
  return a.vertex(k < 2 ? 0 : a.rows, (k & 1) ? a.cols : 0);
}

CornerDirections corner_directions(const scalp::Scalp& scalp, const GroupPlan& plan) {
  const size_t G = scalp.groups.size();
  CornerDirections corner(G);
  for (size_t g = 0; g < G; ++g)
    for (int k = 0; k < 4; ++k) {
      uint32_t v = corner_vertex(scalp.groups[g], k);
      Vec3 n = scalp.normals[v];
      Vec3 d = rotate(n, Vec3(0, 1, 0), plan.style[g].corner_rotation_deg[k].x);
      d = rotate(d, glm::cross(n, head_down(n)), -plan.style[g].corner_rotation_deg[k].y);
      corner[g][k] = glm::normalize(d);
    }
  return corner;
}

void apply_whorls(const std::vector<Whorl>& whorls, const GroupPlan& plan,
                  CornerDirections& corner) {
  for (const Whorl& w : whorls)
    for (const auto& name : w.groups) {
      size_t g = plan.index.at(name);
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
}

void apply_partings(const scalp::Scalp& scalp, const StyleParams& params, const GroupPlan& plan,
                    CornerDirections& corner) {
  std::vector<std::string> problems;
  auto open_line = [&](const Parting& p, const std::string& what, bool lift) {
    size_t ga = plan.index.at(p.left), gb = plan.index.at(p.right);
    const auto& groups = scalp.groups;
    std::set<uint32_t> vb(groups[gb].vertices.begin(), groups[gb].vertices.end());
    std::set<uint32_t> va(groups[ga].vertices.begin(), groups[ga].vertices.end());
    for (size_t g : {ga, gb}) {
      size_t on = 0;
      if (!open_line_of(scalp, g, g == ga ? vb : va, p, lift, corner[g], &on)) {
        problems.push_back("style: " + what + ": groups '" + p.left + "' and '" + p.right +
                           "' do not share a whole edge of their arrays (group '" + groups[g].name +
                           "' has " + std::to_string(on) + " corners on the other)");
        return;
      }
    }
  };
  for (size_t k = 0; k < params.partings.size(); ++k)
    open_line(params.partings[k], "/style/partings/" + std::to_string(k), false);
  for (size_t k = 0; k < params.lifts.size(); ++k)
    open_line(params.lifts[k], "/style/lifts/" + std::to_string(k), true);
  if (!problems.empty()) throw InputError(problems);
}

void perturb_directions(const Perturb& perturb, uint64_t seed, CornerDirections& corner) {
  if (perturb.direction_deg <= 0) return;
  for (size_t g = 0; g < corner.size(); ++g)
    for (int k = 0; k < 4; ++k) {
      Rng rng(seed, 0x6469726563ull /* "direc" */, g, uint64_t(k));
      Vec3 d = corner[g][k];
      Vec3 a = glm::cross(d, std::fabs(d.y) < 0.9f ? Vec3(0, 1, 0) : Vec3(1, 0, 0));
      a = rotate(a, d, 360.0f * rng.uniform());
      corner[g][k] = glm::normalize(rotate(d, a, perturb.direction_deg * (2 * rng.uniform() - 1)));
    }
}

}  // namespace tressel::style
