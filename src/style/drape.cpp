// Draping over the body: an extension of METHOD §3's two-segment edge-line
// model for hair long enough to reach the shoulders, back or chest of a mesh
// that has them (a bust scan). Where the model's vertical fall would rest on a
// surface facing up, the fall instead slides over the body at the clearance,
// like a heavy, slightly stiff strand: it follows the model's fall until the
// body is in the way, then the surface downhill (gravity projected on the
// tangent plane, biased outward along the curve's azimuth, so that it does not
// stall on a level shoulder); where the surface falls away it leaves it,
// bending back to the model's direction with a limited radius. The path is
// fitted by K cubics, C1 with the arc over the head and with each other, then
// pushed out locally (a knot with its two handles, which keeps C1) where a
// sample is closer than the clearance; draped volumes get an interior pass of
// their own. Every curve of a group takes the same K, since a volume blends its
// corner curves control point by control point. See docs/STYLING.md.
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include "style/phases.h"

namespace tressel::style {

namespace {

constexpr float kStep = 0.04f;         ///< march step along the path (4 mm)
constexpr float kBendRadius = 0.25f;   ///< tightest bend back to the model's fall (2.5 cm)
constexpr float kPathMargin = 1.25f;   ///< the path keeps this times the clearance
constexpr float kLateral = 0.25f;      ///< outward bias of the slide on a level surface
constexpr float kMarchReach = 0.25f;   ///< the march's probes are exact this far beyond it
constexpr float kPieceLength = 0.3f;   ///< the fall is cut into pieces about this long
constexpr int kMaxPieces = 8;          ///< at most this many (and at least 2)
constexpr int kSamplesPerPiece = 8;    ///< clearance samples per fitted piece, at least
constexpr float kEdgeSpacing = 0.03f;  ///< ... and at most this far apart (3 mm)
constexpr float kRestReach = 0.5f;     ///< a tip this near the body rests on it (5 cm)

/// The push that gives a sample at x, `deficit` short of its clearance with the
/// closest point's normal n, what it lacks. Under the head (below
/// body_height) and over its top: along n. Beside the head under its widest
/// point (an ear, the jaw) horizontally outward from the axis, as the model's
/// XZ correction moves hair, and by as much more as that direction is oblique to
/// n (at most 4 times): along an ear's normal, which can point forward or back
/// along it, a push would slide the hair into the ear instead of over it.
Vec3 push_for(const Ellipse& e, const Vec3& x, const Vec3& n, float deficit) {
  const float amount = 1.2f * deficit + 1e-5f;
  Vec3 out(x.x - e.axis.x, 0, x.z - e.axis.z);
  if (x.y < body_height(e) || x.y >= e.yc || glm::length(out) < 1e-6f) return n * amount;
  out = glm::normalize(out);
  return out * (amount / std::max(glm::dot(out, n), 0.25f));
}

/// Samples on segment b at most `spacing` apart, at least `least`, at most 32.
int sample_count(const CubicBezier& b, float spacing, int least) {
  return std::clamp(int(std::ceil(b.length(4) / spacing)), least, 32);
}

/// A polyline with its cumulative arc length.
struct Path {
  std::vector<Vec3> x;
  std::vector<float> s;
  Vec3 rest{0};  ///< the body normal where the end rests on the body, else 0
  Vec3 at(float len) const {
    if (len <= 0) return x.front();
    if (len >= s.back()) return x.back();
    const size_t i = size_t(std::upper_bound(s.begin(), s.end(), len) - s.begin());
    const float f = (len - s[i - 1]) / std::max(s[i] - s[i - 1], 1e-9f);
    return glm::mix(x[i - 1], x[i], f);
  }
  /// The unit tangent at `len`, smoothed over a few steps on either side.
  Vec3 tangent(float len) const {
    const float w = 2 * kStep;
    const Vec3 d = at(std::min(len + w, s.back())) - at(std::max(len - w, 0.0f));
    return glm::length(d) > 1e-9f ? glm::normalize(d) : Vec3(0, -1, 0);
  }
};

/// `d` turned toward `g` (both unit) by at most `angle` radians.
Vec3 turn_toward(const Vec3& d, const Vec3& g, float angle) {
  const float cosa = std::clamp(glm::dot(d, g), -1.0f, 1.0f);
  const float between = std::acos(cosa);
  if (between <= angle || between < 1e-6f) return g;
  Vec3 perp = g - cosa * d;
  const float pl = glm::length(perp);
  if (pl < 1e-6f) return d;
  perp /= pl;
  return std::cos(angle) * d + std::sin(angle) * perp;
}

/// Downhill on the tangent plane of normal n, biased along `lateral`.
Vec3 slide(const Vec3& n, const Vec3& lateral, const Vec3& fallback) {
  const Vec3 g(0, -1, 0);
  Vec3 d = (g - glm::dot(g, n) * n) + kLateral * (lateral - glm::dot(lateral, n) * n);
  const float l = glm::length(d);
  return l > 1e-6f ? d / l : fallback;
}

/// A cubic by arc length: the unit tangent at `len` from its start.
struct ArcTable {
  CubicBezier c;
  std::array<float, 33> s{};
  explicit ArcTable(const CubicBezier& b) : c(b) {
    for (int i = 1; i <= 32; ++i)
      s[i] = s[i - 1] + glm::length(c.eval(i / 32.0f) - c.eval((i - 1) / 32.0f));
  }
  float length() const { return s[32]; }
  Vec3 tangent(float len) const {
    const int i = int(std::upper_bound(s.begin(), s.end(), len) - s.begin());
    const float t = std::clamp(i - 1, 0, 31) / 32.0f + 1 / 64.0f;
    const Vec3 d = c.derivative(t);
    return glm::length(d) > 1e-9f ? glm::normalize(d) : Vec3(0, -1, 0);
  }
};

/// The path of a fall from `start`, heading `dir0`, at `keep` from the body:
/// it follows the model's fall `model` (parallel to it, by arc length) until
/// the body is in the way.
Path fall_path(const accel::MeshQuery& head, const Vec3& start, const Vec3& dir0,
               const Vec3& lateral, const ArcTable& model, float keep) {
  const float length = model.length();
  Path p;
  p.x.push_back(start);
  p.s.push_back(0);
  Vec3 x = start, dir = dir0, n_contact(0);
  bool slides = false, contact = false;
  float lower = -INFINITY;  // a lower bound on the distance at x
  float s = 0;
  for (int it = 0; it < int(4 * length / kStep) + 8 && s < length - 1e-6f; ++it) {
    const float step = std::min(kStep, length - s);
    const Vec3 d = slides ? slide(n_contact, lateral, dir)
                          : turn_toward(dir, model.tangent(s + step), step / kBendRadius);
    Vec3 x1 = x + step * d;
    const float lb = lower - step;  // distance is 1-Lipschitz
    contact = false;
    if (lb < keep) {
      Vec3 n;
      const Probe pr = probe_distance(head, x1, keep + kMarchReach, lb, &n);
      if (pr.exact && pr.sd < keep) {
        x1 += n * (keep - pr.sd);  // back onto the offset surface
        contact = true, n_contact = n;
        lower = -INFINITY;  // the projection's distance is only about `keep`
      } else {
        lower = pr.sd;
      }
    } else {
      lower = lb;
    }
    // On a surface facing up the fall slides downhill; a steeper one only pushes it out.
    slides = contact && n_contact.y > kBodyFacingUp;
    Vec3 moved = x1 - x;
    float ml = glm::length(moved);
    if (ml < 1e-6f) continue;  // stalled on landing: the next step slides
    if (s + ml > length) moved *= (length - s) / ml, ml = length - s;
    x += moved;
    s += ml;
    dir = moved / ml;
    p.x.push_back(x);
    p.s.push_back(s);
  }
  // The body under the tip, if near: a tip curl must not bend into it.
  Vec3 n;
  if (contact)
    p.rest = n_contact;
  else if (head.closest_point_within(x, kRestReach, nullptr, &n))
    p.rest = n;
  return p;
}

/// Appends K fall pieces fitted to `path` to `c`, whose last point is the
/// path's start and whose last handle the first piece mirrors (C1). Knots lie
/// on the path; the handles at each inner knot are equal and opposite (C1).
void fit_fall(const Path& path, int K, BezierChain& c) {
  const float L = path.s.back();
  const Vec3 j = c.points.back();
  Vec3 h = j - c.points[c.points.size() - 2];
  float hl = glm::length(h);
  const Vec3 t0 = hl > 1e-9f ? h / hl : Vec3(0, -1, 0);
  std::vector<float> s(size_t(K) + 1, 0.0f);
  const float first = K == 1 ? L : std::min(std::max(L / K, 2 * hl), 0.5f * L);
  for (int i = 1; i <= K; ++i)
    s[i] = first + float(i - 1) * (L - first) / float(std::max(K - 1, 1));
  s[K] = L;
  if (hl > 0.5f * s[1]) {  // as model_curve does: the arc's last handle is shortened to fit
    hl = 0.5f * s[1], h = t0 * hl;
    c.points[c.points.size() - 2] = j - h;
  }
  std::vector<Vec3> knot(size_t(K) + 1), handle(size_t(K) + 1);
  knot[0] = j, handle[0] = h;
  for (int i = 1; i <= K; ++i) {
    knot[i] = path.at(s[i]);
    const float span = i == K ? (s[K] - s[K - 1]) / 3 : (s[i + 1] - s[i - 1]) / 6;
    handle[i] = path.tangent(i == K ? L - kStep : s[i]) * span;
  }
  for (int i = 1; i <= K; ++i)
    c.points.insert(c.points.end(), {knot[i - 1] + handle[i - 1], knot[i] - handle[i], knot[i]});
}

/// Local pushes on segments first..n-1 of `c`: a sample closer than the
/// clearance moves both knots of its segment (each with both handles, so C1
/// holds, and the sample by the push itself) out (push_for). The knot
/// at the start of segment `first` is the arc's end, which such a push moves
/// away from the head (it only ever gains clearance).
void keep_fall_clearance(const accel::MeshQuery& head, const Ellipse& e, float clearance, int first,
                         BezierChain& c) {
  const int n = c.segments();
  for (int iter = 0; iter < 8; ++iter) {
    std::vector<Vec3> push(size_t(n) + 1, Vec3(0));
    bool any = false;
    Vec3 last = c.points[size_t(3 * first)];
    float last_sd = -INFINITY;
    auto ask = [&](int k, const Vec3& v) {
      if (glm::dot(v, v) > glm::dot(push[k], push[k])) push[k] = v;
    };
    for (int seg = first; seg < n; ++seg) {
      const CubicBezier b = c.segment(seg);
      float worst = 0;
      Vec3 worst_n(0), worst_x(0);
      const int samples = sample_count(b, kEdgeSpacing, kSamplesPerPiece);
      for (int m = 1; m <= samples; ++m) {
        const float t = float(m) / float(samples);
        const Vec3 x = b.eval(t);
        const float req = required_clearance(clearance, x, c.points[0]);
        const float lower = last_sd - glm::length(x - last);
        if (lower - req > kBoundSlack) continue;
        Vec3 nrm;
        const float sd = probe_distance(head, x, req + kProbeReach, lower, &nrm).sd;
        last = x, last_sd = sd;
        if (req - sd > worst) worst = req - sd, worst_n = nrm, worst_x = x;
      }
      if (worst <= 0) continue;
      any = true;
      const Vec3 v = push_for(e, worst_x, worst_n, worst);
      ask(seg, v), ask(seg + 1, v);  // both ends: the sample moves by v
    }
    if (!any) break;
    for (int k = first; k <= n; ++k) {
      if (push[k] == Vec3(0)) continue;
      const size_t i = size_t(3 * k);
      c.points[i] += push[k];
      c.points[i - 1] += push[k];
      if (i + 1 < c.points.size()) c.points[i + 1] += push[k];
    }
  }
}

}  // namespace

namespace {

float model_fall(const Ellipse& e, float clearance, const Vec3& P, const Vec3& dir, float length) {
  const float root_theta = std::asin(std::clamp((P.y - e.yc) / e.b, -1.0f, 1.0f));
  return model_curve_parts(e, dir, length, clearance, root_theta, 2).fall;
}

/// The drape of an edge curve pushed clear of the head with its fall under the
/// head left out (keep_edge_clearance with a BodyContact): the fall re-made from
/// the arc's end, along the pushed model fall until the body is in the way.
DrapedCurve drape_fall(const accel::MeshQuery& head, const Ellipse& e, float clearance,
                       const BezierChain& model, const Vec3& lateral, int pieces) {
  BezierChain c;
  c.points.assign(model.points.begin(), model.points.begin() + 4);
  const Vec3 h = c.points[3] - c.points[2];
  const Vec3 dir0 = glm::length(h) > 1e-9f ? glm::normalize(h) : Vec3(0, -1, 0);
  const Path path = fall_path(head, c.points[3], dir0, lateral, ArcTable(model.segment(1)),
                              kPathMargin * clearance);
  fit_fall(path, pieces, c);
  keep_fall_clearance(head, e, clearance, 1, c);
  return {std::move(c), path.rest};
}

}  // namespace

int fall_pieces(const Ellipse& e, float clearance, const Vec3& P, const Vec3& dir, float length) {
  const float fall = model_fall(e, clearance, P, dir, length);
  return std::clamp(int(std::ceil(fall / kPieceLength)), 2, kMaxPieces);
}

DrapedCurve draped_curve(const accel::MeshQuery& head, const Ellipse& e, float clearance,
                         const Vec3& P, const Vec3& dir, float length, int pieces) {
  if (model_fall(e, clearance, P, dir, length) <= 0) {
    // Ends on the arc: nothing to drape, in 1 + pieces pieces as the group's others.
    PlacedCurve m = place_model_curve(head, e, clearance, P, dir, length, 1 + pieces);
    keep_edge_clearance(head, clearance, m.chain);
    return {std::move(m.chain), Vec3(0)};
  }
  PlacedCurve m = place_model_curve(head, e, clearance, P, dir, length, 2);
  BodyContact body;
  keep_edge_clearance(head, clearance, m.chain, &body, body_height(e), true);
  return drape_fall(head, e, clearance, m.chain, m.lateral, pieces);
}

void drape(const accel::MeshQuery& head, const Ellipse& e, float clearance,
           const std::vector<DrapeJob>& jobs, CurvePool& pool) {
  tbb::parallel_for(size_t(0), jobs.size(), [&](size_t k) {
    const DrapeJob& j = jobs[k];
    // A curve pushed without its samples on the body is drape_fall's input as it is.
    const bool ready = j.pushed && model_fall(e, clearance, j.root, j.dir, j.length) > 0;
    DrapedCurve d = ready ? drape_fall(head, e, clearance, pool.curves[j.curve],
                                       horizontal(std::atan2(j.dir.x, j.dir.z)), j.pieces)
                          : draped_curve(head, e, clearance, j.root, j.dir, j.length, j.pieces);
    pool.curves[j.curve] = std::move(d.curve);
    pool.rest[j.curve] = d.rest;
    pool.draped[j.curve] = 1;
  });
}

void drape_where_resting(const accel::MeshQuery& head, const Ellipse& e, float clearance,
                         const GroupPlan& plan, const std::vector<BodyContact>& body,
                         std::vector<DrapeJob>& jobs, CurvePool& pool) {
  // A group with a curve that rests on the body is draped whole, every curve
  // with the same number of pieces (the group's volumes blend its curves). Once
  // some hair rests on the body, so is every group whose hair reaches under the
  // head: the model's 32 samples over a long curve (7 mm apart) can pass through
  // a scan's ear or graze a shoulder, the drape's local checks cannot.
  bool in_play = false;
  for (const BodyContact& b : body) in_play |= b.rests;
  std::vector<DrapeJob> todo;
  for (size_t g = 0; g + 1 < pool.first.size() && in_play; ++g) {
    if (plan.sideburn_of[g] >= 0) continue;
    bool drapes = false;
    for (size_t k = pool.first[g]; k < pool.first[g + 1]; ++k)
      drapes |= body[k].rests || pool.curves[k].points.back().y < body_height(e);
    if (!drapes) continue;
    int pieces = 0;
    for (size_t k = pool.first[g]; k < pool.first[g + 1]; ++k)
      pieces =
          std::max(pieces, fall_pieces(e, clearance, jobs[k].root, jobs[k].dir, jobs[k].length));
    for (size_t k = pool.first[g]; k < pool.first[g + 1]; ++k) {
      jobs[k].pieces = pieces;
      todo.push_back(jobs[k]);
    }
  }
  if (!todo.empty()) drape(head, e, clearance, todo, pool);
}

namespace {

constexpr int kGrid = 5;                   ///< the (u,v) grid, as the interior check's
constexpr int kInteriorSamples = 4;        ///< its samples per segment, at least
constexpr float kInteriorSpacing = 0.06f;  ///< ... and at most this far apart (in the group)
constexpr float kInteriorSlack = 1.3f;     ///< draped interiors keep this times their clearance

/// A chain sampled at m / count[s] of each segment s (m = 1..count[s]; the
/// samples of segment s from first[s]): points, signed distances (or, where no
/// deficit can come from, a lower bound) and the body normals where exact.
struct ChainSamples {
  std::vector<size_t> first;
  std::vector<Vec3> x, normal;
  std::vector<float> sd;
};

ChainSamples sample_chain(const accel::MeshQuery& head, const BezierChain& c, float cap,
                          const std::vector<int>& count) {
  ChainSamples s;
  size_t N = 0;
  for (int seg = 0; seg < c.segments(); ++seg) s.first.push_back(N), N += size_t(count[seg]);
  s.x.resize(N), s.normal.assign(N, Vec3(0)), s.sd.resize(N);
  Vec3 last = c.points[0];
  float last_sd = -1e-4f;  // the root lies on the scalp, up to float error
  for (int seg = 0; seg < c.segments(); ++seg) {
    const CubicBezier b = c.segment(seg);
    for (int m = 1; m <= count[seg]; ++m) {
      const size_t i = s.first[seg] + size_t(m - 1);
      s.x[i] = b.eval(float(m) / float(count[seg]));
      const float lower = last_sd - glm::length(s.x[i] - last);  // distance is 1-Lipschitz
      if (lower >= cap) {
        s.sd[i] = lower;
        continue;
      }
      s.sd[i] = probe_distance(head, s.x[i], cap, lower, &s.normal[i]).sd;
      last = s.x[i], last_sd = s.sd[i];
    }
  }
  return s;
}

/// The pushes a draped volume asks: for each segment s of its chains, the worst
/// sample under the head (below `below`) of the 5x5 (u,v) grid at each
/// m / count[s], as (segment, push); and the worst sample over the head as
/// (-1, push), which the whole curve takes (around a scan's ear, the closest
/// point's normal can point along the ear, and a local push would bend the fall
/// into it).
/// Grid corners are the corner curves' own samples; a sample the corners' bound
/// keeps clear is not measured.
std::vector<std::pair<int, Vec3>> volume_requests(const accel::MeshQuery& head, float need,
                                                  const std::array<const BezierChain*, 4>& edge,
                                                  const std::array<const ChainSamples*, 4>& cs,
                                                  const std::vector<int>& count, const Ellipse& e) {
  std::vector<std::pair<int, Vec3>> out;
  const float keep = kInteriorSlack * need;
  float head_worst = 0;
  Vec3 head_n(0), head_x(0);
  const float below = body_height(e);
  for (int seg = 0; seg < edge[0]->segments(); ++seg) {
    float worst = 0;
    Vec3 worst_n(0);
    for (size_t i = cs[0]->first[seg]; i < cs[0]->first[seg] + size_t(count[seg]); ++i) {
      for (int a = 0; a < kGrid; ++a)
        for (int b = 0; b < kGrid; ++b) {
          const auto w = bilinear_weights(a / float(kGrid - 1), b / float(kGrid - 1));
          Vec3 x(0), root(0);
          for (int k = 0; k < 4; ++k) x += w[k] * cs[k]->x[i], root += w[k] * edge[k]->points[0];
          const int corner = (a == 0 || a == kGrid - 1) && (b == 0 || b == kGrid - 1)
                                 ? (a == 0 ? 0 : 1) + (b == 0 ? 0 : 2)
                                 : -1;
          float sd;
          Vec3 n;
          if (corner >= 0) {
            sd = cs[corner]->sd[i], n = cs[corner]->normal[i];
          } else {
            float lower = -INFINITY;
            for (int k = 0; k < 4; ++k)
              lower = std::max(lower, cs[k]->sd[i] - glm::length(x - cs[k]->x[i]));
            if (keep - lower < -kBoundSlack) continue;
            sd = probe_distance(head, x, keep + kProbeReach, lower, &n).sd;
          }
          const float deficit = kInteriorSlack * required_clearance(need, x, root) - sd;
          if (x.y >= below) {  // the head's part (an ear): the model's whole-curve push
            if (deficit > head_worst) head_worst = deficit, head_n = n, head_x = x;
          } else if (deficit > worst) {
            worst = deficit, worst_n = n;
          }
        }
    }
    if (worst > 0) out.push_back({seg, worst_n * (1.2f * worst + 1e-5f)});
  }
  if (head_worst > 0) out.push_back({-1, push_for(e, head_x, head_n, head_worst)});
  return out;
}

/// Applies the pushes asked, in volume order: each knot of a corner curve takes
/// the largest asked of it and moves with both its handles (so the chain stays
/// C1). A segment's push moves both its knots (never the root), so a sample of
/// it moves by the push; a tip curl's (the segment past the curve's end) moves
/// the tip it hangs from; segment -1 (the head's part) moves every knot but the
/// root, as the model's push does. Returns the draped volumes touching a moved
/// curve.
std::vector<uint8_t> apply_knot_pushes(const VolumeCorners& corners,
                                       const std::vector<std::vector<std::pair<int, Vec3>>>& asks,
                                       const std::vector<uint8_t>& draped,
                                       std::vector<BezierChain>& pool) {
  std::vector<std::vector<Vec3>> push(pool.size());
  std::vector<uint8_t> moved(pool.size(), 0);
  for (size_t q = 0; q < corners.size(); ++q)
    for (const auto& [seg, v] : asks[q])
      for (size_t idx : corners[q]) {
        const int n = pool[idx].segments();
        std::vector<Vec3>& p = push[idx];
        if (p.empty()) p.assign(size_t(n) + 1, Vec3(0));
        for (int k = seg < 0 ? 1 : seg; k <= (seg < 0 ? n : seg + 1); ++k) {
          const size_t knot = size_t(std::min(k, n));
          if (knot > 0 && glm::dot(v, v) > glm::dot(p[knot], p[knot])) p[knot] = v;
        }
        moved[idx] = 1;
      }
  for (size_t idx = 0; idx < pool.size(); ++idx) {
    std::vector<Vec3>& pts = pool[idx].points;
    for (size_t k = 1; k < push[idx].size(); ++k) {
      const size_t i = 3 * k;
      pts[i] += push[idx][k], pts[i - 1] += push[idx][k];
      if (i + 1 < pts.size()) pts[i + 1] += push[idx][k];
    }
  }
  std::vector<uint8_t> again(corners.size(), 0);
  for (size_t q = 0; q < corners.size(); ++q)
    for (size_t idx : corners[q]) again[q] |= draped[q] & moved[idx];
  return again;
}

}  // namespace

std::vector<uint8_t> draped_volumes(const VolumeCorners& corners, const CurvePool& pool) {
  std::vector<uint8_t> d(corners.size(), 0);
  for (size_t q = 0; q < corners.size(); ++q)
    for (size_t idx : corners[q]) d[q] |= pool.draped[idx];
  return d;
}

void keep_draped_clearance(const ClearanceCheck& check, const Trim& trim,
                           const std::vector<uint8_t>& draped, std::vector<BezierChain>& pool) {
  const VolumeCorners& corners = check.corners;
  // Curled groups are checked curled (a push on the curl moves the tip it hangs
  // from); cut groups as they are, their cuts re-checked by cut_and_curl.
  std::vector<uint8_t> curled(trim.plan.curl_of.size(), 0);
  for (size_t g = 0; g < curled.size(); ++g) {
    curled[g] = trim.plan.curl_of[g] >= 0;
    for (const auto& in : trim.plan.in_cut) curled[g] &= !in[g];
  }
  // Corner samples are exact within the largest clearance plus the probe's reach.
  float cap = 0;
  for (size_t q = 0; q < corners.size(); ++q)
    if (draped[q]) cap = std::max(cap, kInteriorSlack * check.need[q] + kProbeReach);
  std::vector<uint8_t> active = draped;
  std::vector<std::vector<int>> count(curled.size());  // per group and segment
  for (int pass = 0; pass < 8; ++pass) {
    if (std::find(active.begin(), active.end(), 1) == active.end()) break;
    const std::vector<BezierChain> trimmed = trim.apply(pool, nullptr);
    auto view = [&](size_t idx) -> const BezierChain& {
      return curled[trim.curve_group[idx]] ? trimmed[idx] : pool[idx];
    };
    if (pass == 0)  // samples per segment: at most kInteriorSpacing apart on any of the group's
      for (size_t q = 0; q < corners.size(); ++q)
        for (size_t idx : corners[q]) {
          if (!draped[q]) continue;
          const BezierChain& c = view(idx);
          std::vector<int>& n = count[trim.curve_group[idx]];
          n.resize(size_t(c.segments()), 0);
          for (int seg = 0; seg < c.segments(); ++seg)
            n[seg] =
                std::max(n[seg], sample_count(c.segment(seg), kInteriorSpacing, kInteriorSamples));
        }
    std::vector<uint32_t> slot(pool.size(), UINT32_MAX);
    std::vector<size_t> curves;
    for (size_t q = 0; q < corners.size(); ++q)
      if (active[q])
        for (size_t idx : corners[q])
          if (slot[idx] == UINT32_MAX) slot[idx] = uint32_t(curves.size()), curves.push_back(idx);
    std::vector<ChainSamples> samples(curves.size());
    tbb::parallel_for(size_t(0), curves.size(), [&](size_t j) {
      samples[j] =
          sample_chain(check.head, view(curves[j]), cap, count[trim.curve_group[curves[j]]]);
    });
    std::vector<std::vector<std::pair<int, Vec3>>> asks(corners.size());
    tbb::parallel_for(size_t(0), corners.size(), [&](size_t q) {
      if (!active[q]) return;
      std::array<const BezierChain*, 4> edge;
      std::array<const ChainSamples*, 4> cs;
      for (int k = 0; k < 4; ++k)
        edge[k] = &view(corners[q][k]), cs[k] = &samples[slot[corners[q][k]]];
      asks[q] = volume_requests(check.head, check.need[q], edge, cs,
                                count[trim.curve_group[corners[q][0]]], trim.ellipse);
    });
    active = apply_knot_pushes(corners, asks, draped, pool);
  }
}

}  // namespace tressel::style
