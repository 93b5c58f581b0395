// Cuts and tip curls (METHOD §4): de Casteljau cuts of every edge curve where
// it first reaches the cut, and C1 cubics appended to the (cut) ends.
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <functional>

#include "core/error.h"
#include "style/phases.h"

namespace tressel::style {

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

namespace {

/// The signed function whose sign change along a curve marks a plane or angle cut.
std::function<float(const Vec3&)> cut_function(const Cut& cut, const Ellipse& e) {
  if (cut.kind == CutKind::plane) {
    Vec3 n = glm::normalize(cut.normal);
    Vec3 p0 = cut.point;
    return [=](const Vec3& x) { return glm::dot(x - p0, n); };
  }
  if (cut.kind == CutKind::angle) {
    float target = radians(cut.angle_deg);
    Vec3 c0(e.axis.x, e.yc, e.axis.z);
    return [=](const Vec3& x) {
      Vec3 rel = x - c0;
      return std::atan2(rel.y, std::sqrt(rel.x * rel.x + rel.z * rel.z)) - target;
    };
  }
  return {};
}

/// The chain parameter where `cut` ends curve c, or -1 if c does not reach it.
float cut_parameter(const Cut& cut, const std::function<float(const Vec3&)>& f,
                    const BezierChain& c) {
  if (cut.kind != CutKind::length) return first_crossing(c, f);
  if (c.length() <= cut.length) return -1;
  float lo = 0, hi = 1;  // bisection on the kept part's arc length
  for (int it = 0; it < 40; ++it) {
    float mid = 0.5f * (lo + hi);
    (cut_chain(c, mid).length() < cut.length ? lo : hi) = mid;
  }
  return 0.5f * (lo + hi);
}

}  // namespace

std::vector<uint8_t> Trim::changed_volumes(const Styled& out) const {
  const size_t G = plan.curl_of.size();
  std::vector<uint8_t> changed_group(G, 0);
  for (const auto& in : plan.in_cut)
    for (size_t g = 0; g < G; ++g) changed_group[g] |= in[g];
  for (size_t g = 0; g < G; ++g) changed_group[g] |= plan.curl_of[g] >= 0;
  std::vector<uint8_t> changed(out.volume_group.size(), 0);
  for (size_t q = 0; q < changed.size(); ++q) changed[q] = changed_group[out.volume_group[q]];
  return changed;
}

std::vector<BezierChain> Trim::apply(const std::vector<BezierChain>& src,
                                     std::vector<size_t>* reached,
                                     const std::vector<uint8_t>* only) const {
  std::vector<BezierChain> P = src;
  // Each curve on its own, in parallel: the cuts in order, then the tip curl.
  std::vector<std::function<float(const Vec3&)>> f;
  for (const Cut& cut : params.cuts) f.push_back(cut_function(cut, ellipse));
  std::vector<uint8_t> cut_at(reached ? P.size() * params.cuts.size() : 0, 0);
  tbb::parallel_for(size_t(0), P.size(), [&](size_t idx) {
    if (only && !(*only)[idx]) return;
    bool was_cut = false;
    for (size_t k = 0; k < params.cuts.size(); ++k) {
      if (!plan.in_cut[k][curve_group[idx]]) continue;
      float t = cut_parameter(params.cuts[k], f[k], P[idx]);
      if (t > 0 && t < 1) {
        P[idx] = cut_chain(P[idx], t);
        was_cut = true;
        if (reached) cut_at[idx * params.cuts.size() + k] = 1;
      }
    }
    int tc_index = plan.curl_of[curve_group[idx]];
    if (tc_index < 0) return;
    const TipCurl& tc = params.tip_curls[tc_index];
    BezierChain& c = P[idx];
    Vec3 tip = c.points.back();
    Vec3 outward = tip - Vec3(ellipse.axis.x, tip.y, ellipse.axis.z);
    outward = glm::length(outward) > 1e-6f ? glm::normalize(outward) : Vec3(0, 0, 1);
    Vec3 bend = -outward * (tc.amount * tc.length);
    // A tip that rests on the body (a draped curve, uncut) does not curl into it.
    if (!was_cut && idx < rest.size())
      bend -= std::min(0.0f, glm::dot(bend, rest[idx])) * rest[idx];
    append_curl(c, tc.length, bend);
  });
  if (reached)
    for (size_t idx = 0; idx < P.size(); ++idx)
      for (size_t k = 0; k < params.cuts.size(); ++k)
        (*reached)[k] += cut_at[idx * params.cuts.size() + k];
  return P;
}

std::vector<BezierChain> cut_and_curl(const Trim& trim, const ClearanceCheck& check,
                                      const Styled& out, std::vector<BezierChain>& pool) {
  // Each corner of a volume is cut at its own parameter, so the hairs of a cut
  // volume blend other pieces of the corners than before: check the cut and
  // curled volumes, push their *uncut* curves and cut again, so the final
  // curves stay exact cuts of the curves they came from.
  std::vector<uint8_t> active = trim.changed_volumes(out);
  for (int pass = 0; pass < 8 && !active.empty(); ++pass) {
    // Only the active volumes' curves are measured, so only they need trimming.
    std::vector<uint8_t> used(pool.size(), 0);
    for (size_t q = 0; q < active.size(); ++q)
      if (active[q])
        for (size_t idx : check.corners[q]) used[idx] = 1;
    active = apply_pushes(
        check.corners,
        measure_pushes(check, trim.apply(pool, nullptr, &used), active, nullptr, PushSize::deficit),
        pool);
  }
  const auto& cuts = trim.params.cuts;
  std::vector<size_t> reached(cuts.size(), 0);
  std::vector<BezierChain> result = trim.apply(pool, &reached);
  std::vector<std::string> problems;
  for (size_t k = 0; k < cuts.size(); ++k)
    if (reached[k] == 0) {
      size_t total = 0;
      for (size_t idx = 0; idx < pool.size(); ++idx)
        total += trim.plan.in_cut[k][trim.curve_group[idx]];
      problems.push_back("style: /style/cuts/" + std::to_string(k) + ": no hair of its " +
                         std::to_string(total) +
                         " edge curves reaches the cut (it lies beyond the hair)");
    }
  if (!problems.empty()) throw InputError(problems);
  return result;
}

}  // namespace tressel::style
