#include "hair/hair.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <numeric>

#include "core/error.h"
#include "core/rng.h"

namespace tressel::hair {

size_t Strands::segments() const {
  size_t s = 0;
  for (size_t h = 0; h < size(); ++h) s += (offset[h + 1] - offset[h] - 1) / 3;
  return s;
}

BezierChain Strands::chain(size_t h) const {
  BezierChain c;
  c.points.assign(points.begin() + offset[h], points.begin() + offset[h + 1]);
  return c;
}

std::vector<uint32_t> allocate_by_area(const std::vector<float>& area, int count) {
  std::vector<uint32_t> n(area.size(), 0);
  double total = 0;
  for (float a : area) total += std::max(0.0f, a);
  if (area.empty() || total <= 0 || count <= 0) return n;
  std::vector<std::pair<double, size_t>> rem;
  long assigned = 0;
  for (size_t i = 0; i < area.size(); ++i) {
    double exact = count * std::max(0.0f, area[i]) / total;
    n[i] = uint32_t(std::floor(exact));
    assigned += n[i];
    rem.push_back({exact - n[i], i});
  }
  std::sort(rem.begin(), rem.end(), [](auto& a, auto& b) {
    return a.first != b.first ? a.first > b.first : a.second < b.second;
  });
  for (long k = 0; k < count - assigned; ++k) n[rem[size_t(k) % rem.size()].second]++;
  return n;
}

namespace {

float smoothstep01(float x) {
  x = std::clamp(x, 0.0f, 1.0f);
  return x * x * (3 - 2 * x);
}
float smoothstep01_derivative(float x) {
  return x <= 0 || x >= 1 ? 0.0f : 6 * x * (1 - x);
}

/// A point of a curled hair: its (u, v) and world position with their derivatives
/// with respect to the volume parameter t.
struct CurlKnot {
  Vec2 uv;
  Vec3 p, dp;
};

/// The frame across a hair at t: the unit fibre direction and two unit normals, n1
/// along the volume's u direction (made perpendicular), n2 = tangent x n1.
struct CurlFrame {
  glm::dvec3 n1, n2;
};
CurlFrame curl_frame(const CurlyVolume& vol, const BezierChain& base, Vec2 uv0, float t) {
  const std::array<float, 4> wu{-(1 - uv0.y), 1 - uv0.y, -uv0.y, uv0.y};
  glm::dvec3 eu(0);
  for (size_t e = 0; e < 4; ++e) eu += double(wu[e]) * glm::dvec3(vol.edge[e].eval(t));
  const glm::dvec3 tau = glm::normalize(glm::dvec3(base.derivative(t)));
  const glm::dvec3 n1 = glm::normalize(eu - glm::dot(eu, tau) * tau);
  return {n1, glm::cross(tau, n1)};
}

/// The curled hair at volume parameter t, with arc length `length` from the root
/// along the un-curled hair `base` and `speed` = d length / dt there. The offset
/// (curl_offset, in units of the volume's root cross-section `width`) lies in the
/// plane across the fibre, in the frame curl_frame; the frame's derivative is a
/// central difference (the offset's own derivative is exact).
CurlKnot curl_knot(const CurlyVolume& vol, const BezierChain& base, Vec2 uv0, float t, float length,
                   float speed, float width, const style::Curl& curl, const style::Frizz& frizz,
                   float phase, const std::vector<Vec2>& frizz_knots, float total) {
  const CurlOffset o = curl_offset(curl, frizz, phase, frizz_knots, length, total);
  const CurlFrame f = curl_frame(vol, base, uv0, t);
  const float dt = 1e-4f, ta = std::max(0.0f, t - dt), tb = std::min(1.0f, t + dt);
  const CurlFrame fa = curl_frame(vol, base, uv0, ta), fb = curl_frame(vol, base, uv0, tb);
  const glm::dvec3 dn1 = (fb.n1 - fa.n1) / double(tb - ta), dn2 = (fb.n2 - fa.n2) / double(tb - ta);
  const glm::dvec3 off = double(width) * (double(o.d.x) * f.n1 + double(o.d.y) * f.n2);
  const glm::dvec3 doff =
      double(width) * (double(o.dd.x * speed) * f.n1 + double(o.dd.y * speed) * f.n2 +
                       double(o.d.x) * dn1 + double(o.d.y) * dn2);
  CurlKnot k;
  k.p = base.eval(t) + Vec3(off);
  k.dp = base.derivative(t) + Vec3(doff);
  // Its (u, v): the offset in the cross-section's (d/du, d/dv) by least squares.
  const std::array<float, 4> wu{-(1 - uv0.y), 1 - uv0.y, -uv0.y, uv0.y},
      wv{-(1 - uv0.x), -uv0.x, 1 - uv0.x, uv0.x};
  glm::dvec3 eu(0), ev(0);
  for (size_t e = 0; e < 4; ++e) {
    const glm::dvec3 q(vol.edge[e].eval(t));
    eu += double(wu[e]) * q, ev += double(wv[e]) * q;
  }
  const double a = glm::dot(eu, eu), b = glm::dot(eu, ev), c = glm::dot(ev, ev);
  const double x = glm::dot(eu, off), y = glm::dot(ev, off), det = a * c - b * b;
  k.uv = uv0;
  if (det > 1e-30) k.uv += Vec2(float((c * x - b * y) / det), float((a * y - b * x) / det));
  return k;
}

/// Arc length of `c` over chain parameters [a, b] (4-point Gauss-Legendre).
float arc_length(const BezierChain& c, float a, float b) {
  static const float x[4] = {-0.8611363116f, -0.3399810436f, 0.3399810436f, 0.8611363116f};
  static const float w[4] = {0.3478548451f, 0.6521451549f, 0.6521451549f, 0.3478548451f};
  const float m = 0.5f * (a + b), h = 0.5f * (b - a);
  float sum = 0;
  for (int i = 0; i < 4; ++i) sum += w[i] * glm::length(c.derivative(m + h * x[i]));
  return sum * h;
}

/// The number of Bézier pieces a curled hair gets: kCurlPiecesPerTurn per turn on its
/// longest segment (and 3 per frizz knot), for each of its segments, bounded by
/// kMaxCurlSegments.
int curl_pieces(const BezierChain& c, const style::Curl& curl, const style::Frizz& frizz) {
  float longest = 0;
  for (int i = 0; i < c.segments(); ++i) longest = std::max(longest, c.segment(i).length());
  float per = 1;
  if (curl.active()) per += kCurlPiecesPerTurn * curl.frequency * longest;
  if (frizz.active()) per += 3 * frizz.frequency * longest;
  const float n = std::min(float(kMaxCurlSegments), std::ceil(per) * float(c.segments()));
  return std::max(1, int(n));
}

/// Appends hair (vi, k) curled: exact cubic Hermite pieces uniform in t over [0, t_end].
void add_curled(Strands& s, const CurlyVolume& vol, Vec2 uv0, float t_end, const style::Curl& curl,
                const style::Frizz& frizz, uint64_t seed, size_t vi, uint32_t k) {
  const BezierChain base = vol.hair(uv0.x, uv0.y);
  const float total = std::max(base.length(), 1e-12f);
  const float width = curl_width(vol);
  // Phase: the volume's, spread per hair; frizz: seeded control values in the unit disc.
  Rng vrng(seed, 0x6375726cull /* "curl" */, vi, ~0ull);
  Rng hrng(seed, 0x6375726cull, vi, k);
  const float phase = 2 * kPi * (vrng.uniform() + curl.phase_spread * hrng.uniform());
  std::vector<Vec2> knots;
  if (frizz.active()) {
    Rng frng(seed, 0x6672697aull /* "friz" */, vi, k);
    const int n = std::max(1, int(std::ceil(frizz.frequency * total)));
    for (int i = 0; i < n + 3; ++i) {
      const float r = std::sqrt(frng.uniform()), a = 2 * kPi * frng.uniform();
      knots.push_back(r * Vec2(std::cos(a), std::sin(a)));
    }
  }
  const int n = curl_pieces(base, curl, frizz);
  const float h = t_end / float(n);
  float length = 0;
  CurlKnot prev{};
  for (int j = 0; j <= n; ++j) {
    const float t = j == n ? t_end : h * float(j);
    if (j > 0) length += arc_length(base, h * float(j - 1), t);
    const float speed = glm::length(base.derivative(t));
    const CurlKnot kn =
        curl_knot(vol, base, uv0, t, length, speed, width, curl, frizz, phase, knots, total);
    if (j > 0) {
      s.points.push_back(prev.p + (h / 3) * prev.dp);
      s.points.push_back(kn.p - (h / 3) * kn.dp);
    }
    s.points.push_back(kn.p);
    s.knot_uv.push_back(kn.uv);
    prev = kn;
  }
}

}  // namespace

float curl_width(const CurlyVolume& vol) {
  const auto& e = vol.edge;
  return 0.25f * (glm::length(e[1].points[0] - e[0].points[0]) +
                  glm::length(e[3].points[0] - e[2].points[0]) +
                  glm::length(e[2].points[0] - e[0].points[0]) +
                  glm::length(e[3].points[0] - e[1].points[0]));
}

CurlOffset curl_offset(const style::Curl& curl, const style::Frizz& frizz, float phase,
                       const std::vector<Vec2>& frizz_knots, float length, float total) {
  CurlOffset o;
  const float s = length / total;
  if (curl.active()) {
    const float x = curl.ramp > 0 ? s / curl.ramp : 1.0f;
    const float a = curl.amplitude * smoothstep01(x);
    const float da =
        curl.ramp > 0 ? curl.amplitude * smoothstep01_derivative(x) / (curl.ramp * total) : 0.0f;
    const float w = 2 * kPi * curl.frequency;
    const float th = w * length + phase;
    const Vec2 dir(std::cos(th), std::sin(th)), perp(-dir.y, dir.x);
    o.d += a * dir;
    o.dd += da * dir + a * w * perp;
  }
  if (frizz.active() && frizz_knots.size() >= 4) {
    const int n = int(frizz_knots.size()) - 3;
    const float x = std::clamp(s, 0.0f, 1.0f) * float(n);
    const int i = std::min(int(x), n - 1);
    const float tau = x - float(i), m = 1 - tau;
    // Uniform cubic B-spline (C2; inside the control values' convex hull).
    const float b[4] = {m * m * m / 6, (3 * tau * tau * tau - 6 * tau * tau + 4) / 6,
                        (-3 * tau * tau * tau + 3 * tau * tau + 3 * tau + 1) / 6,
                        tau * tau * tau / 6};
    const float db[4] = {-m * m / 2, 1.5f * tau * tau - 2 * tau, -1.5f * tau * tau + tau + 0.5f,
                         tau * tau / 2};
    Vec2 B(0), dB(0);
    for (int j = 0; j < 4; ++j) {
      B += b[j] * frizz_knots[size_t(i + j)];
      dB += db[j] * frizz_knots[size_t(i + j)];
    }
    const float sc = std::clamp(s, 0.0f, 1.0f);
    o.d += frizz.amount * sc * B;
    o.dd += frizz.amount * (B + sc * float(n) * dB) / total;
  }
  return o;
}

float Strands::volume_t(size_t h, float c) const {
  const uint32_t n = (offset[h + 1] - offset[h] - 1) / 3;
  if (is_curled(h)) return std::clamp(c / float(n), 0.0f, 1.0f) * t_end[h];
  const uint32_t sg = std::min(uint32_t(std::max(c, 0.0f)), n - 1);
  const float w = c - float(sg), end = t_end[h] * float(n);
  const float len = sg + 1 == n ? end - float(sg) : 1.0f;
  return (float(sg) + w * len) / float(n);
}

Vec2 Strands::uv_at(size_t h, float c) const {
  if (!is_curled(h)) return uv[h];
  const uint32_t n = (offset[h + 1] - offset[h] - 1) / 3;
  c = std::clamp(c, 0.0f, float(n));
  const uint32_t i = std::min(uint32_t(c), n - 1);
  const Vec2* k = &knot_uv[knot_first(h) + i];
  return glm::mix(k[0], k[1], c - float(i));
}

Strands make_strands(const style::Styled& styled, const HairParams& params, uint64_t seed,
                     float tip) {
  std::vector<float> weight = styled.volume_area;
  for (size_t v = 0; v < weight.size() && v < styled.volume_density.size(); ++v)
    weight[v] *= styled.volume_density[v];
  auto per_volume = allocate_by_area(weight, params.count);
  auto curl_of = [&](size_t vi) {
    return vi < styled.volume_curl.size() ? styled.volume_curl[vi] : style::Curl{};
  };
  auto frizz_of = [&](size_t vi) {
    return vi < styled.volume_frizz.size() ? styled.volume_frizz[vi] : style::Frizz{};
  };
  bool any_curl = false;
  for (size_t vi = 0; vi < styled.volumes.size(); ++vi)
    any_curl |= per_volume[vi] > 0 && (curl_of(vi).active() || frizz_of(vi).active());
  // R2 sequence (Roberts 2018): the plastic-number lattice, well spread in 2D.
  const double g = 1.32471795724474602596;
  const double a1 = 1.0 / g, a2 = 1.0 / (g * g);
  // Each volume's hairs depend only on the volume and the seed: grow them in
  // parallel, one part per volume, then join the parts in volume order.
  auto grow = [&](size_t vi, Strands& s) {
    const CurlyVolume& vol = styled.volumes[vi];
    const style::Curl curl = curl_of(vi);
    const style::Frizz frizz = frizz_of(vi);
    const bool curled = curl.active() || frizz.active();
    Rng rng(seed, 0x68616972ull /* "hair" */, vi);
    double su = rng.uniform(), sv = rng.uniform();
    for (uint32_t k = 0; k < per_volume[vi]; ++k) {
      float u = float(std::fmod(su + a1 * (k + 1), 1.0)),
            v = float(std::fmod(sv + a2 * (k + 1), 1.0));
      const size_t first = s.points.size();
      float t_end = 1.0f;
      if (curled) {
        if (tip > 0) {
          Rng trng(seed, 0x746970ull /* "tip" */, vi, k);
          t_end = 1.0f - tip * trng.uniform() / float(vol.segments());
        }
        add_curled(s, vol, Vec2(u, v), t_end, curl, frizz, seed, vi, k);
      } else {
        BezierChain c = vol.hair(u, v);
        if (tip > 0) {
          // Uneven tips (METHOD §4): each hair ends a seeded fraction of its last
          // segment early, its end point slid back along the curve, so the hair
          // stays exactly on its volume's curve and keeps its clearance.
          Rng trng(seed, 0x746970ull /* "tip" */, vi, k);
          t_end = 1.0f - tip * trng.uniform() / float(c.segments());
          c = style::cut_chain(c, t_end);
        }
        s.points.insert(s.points.end(), c.points.begin(), c.points.end());
        if (any_curl) s.knot_uv.insert(s.knot_uv.end(), size_t(c.segments() + 1), Vec2(u, v));
      }
      const size_t np = s.points.size() - first;
      for (size_t i = 0; i < np; ++i) {
        float t =
            float(i) / float(np - 1);  // control points are equally spaced in the chain parameter
        // A radius linear in t is exact as Bézier control radii at t = i/(3n).
        s.radius.push_back(params.root_radius + (params.tip_radius - params.root_radius) * t);
      }
      s.offset.push_back(uint32_t(s.points.size()));
      s.volume.push_back(uint32_t(vi));
      s.uv.push_back(Vec2(u, v));
      s.t_end.push_back(t_end);
      if (any_curl) s.curled.push_back(curled ? 1 : 0);
      s.color.push_back(vi < styled.volume_color.size() ? styled.volume_color[vi] : Vec3(-1));
    }
  };
  std::vector<Strands> parts(styled.volumes.size());
  tbb::parallel_for(size_t(0), parts.size(), [&](size_t vi) { grow(vi, parts[vi]); });
  size_t points = 0, hairs = 0, knots = 0;
  for (const Strands& p : parts)
    points += p.points.size(), hairs += p.size(), knots += p.knot_uv.size();
  Strands s;
  s.points.reserve(points);
  s.radius.reserve(points);
  s.offset.reserve(hairs + 1);
  s.volume.reserve(hairs);
  s.uv.reserve(hairs);
  s.t_end.reserve(hairs);
  s.color.reserve(hairs);
  s.knot_uv.reserve(knots);
  if (any_curl) s.curled.reserve(hairs);
  for (Strands& p : parts) {
    const uint32_t base = uint32_t(s.points.size());
    for (size_t h = 1; h < p.offset.size(); ++h) s.offset.push_back(base + p.offset[h]);
    s.points.insert(s.points.end(), p.points.begin(), p.points.end());
    s.radius.insert(s.radius.end(), p.radius.begin(), p.radius.end());
    s.volume.insert(s.volume.end(), p.volume.begin(), p.volume.end());
    s.uv.insert(s.uv.end(), p.uv.begin(), p.uv.end());
    s.t_end.insert(s.t_end.end(), p.t_end.begin(), p.t_end.end());
    s.color.insert(s.color.end(), p.color.begin(), p.color.end());
    s.curled.insert(s.curled.end(), p.curled.begin(), p.curled.end());
    s.knot_uv.insert(s.knot_uv.end(), p.knot_uv.begin(), p.knot_uv.end());
    p = Strands();  // freed as it is joined: the peak stays near one copy of the hair
  }
  return s;
}

namespace {

/// keep_curls_outside for hair h; returns the knots it moved.
size_t keep_outside(Strands& s, size_t h, const style::Styled& styled, const HeadDistance& head,
                    float clearance) {
  size_t moved = 0;
  const size_t vi = s.volume[h];
  const style::Curl curl = vi < styled.volume_curl.size() ? styled.volume_curl[vi] : style::Curl{};
  const style::Frizz frizz =
      vi < styled.volume_frizz.size() ? styled.volume_frizz[vi] : style::Frizz{};
  // How deep a curled point can be: its offset from the un-curled hair, which is outside.
  const float reach =
      clearance + curl_width(styled.volumes[vi]) * ((curl.active() ? curl.amplitude : 0.0f) +
                                                    (frizz.active() ? frizz.amount : 0.0f));
  Vec3* p = &s.points[s.offset[h]];
  const int n = int(s.offset[h + 1] - s.offset[h] - 1) / 3;
  const Vec3 root = p[0];
  for (int pass = 0; pass < 2; ++pass) {
    size_t moved_here = 0;
    for (int j = 1; j <= n; ++j) {
      auto need = [&](const Vec3& x) {
        return clearance * std::min(1.0f, glm::length(x - root) / 0.1f);
      };
      auto mid = [&](int k) {  // midpoint of piece k
        return 0.125f * (p[3 * k] + 3.0f * p[3 * k + 1] + 3.0f * p[3 * k + 2] + p[3 * k + 3]);
      };
      const Vec3 m0 = mid(j - 1), m1 = j < n ? mid(j) : p[3 * j];
      const float dm = std::max(glm::length(m0 - p[3 * j]), glm::length(m1 - p[3 * j]));
      // Distance is 1-Lipschitz: a knot farther than reach + dm has its midpoints
      // beyond `reach` too, so one query settles most knots.
      const auto dk = head(p[3 * j], reach + dm);
      if (!dk) continue;
      Vec3 normal = dk->second;
      float push = need(p[3 * j]) - dk->first;
      for (const Vec3& x : {m0, m1}) {
        if (dk->first - dm >= need(x) + 0.1f * dm) continue;  // that midpoint keeps it
        const auto d = head(x, reach);
        if (d && need(x) - d->first > push) push = need(x) - d->first, normal = d->second;
      }
      if (!(push > 0)) continue;
      const Vec3 delta = push * normal;
      p[3 * j] += delta;
      p[3 * j - 1] += delta;
      if (j < n) p[3 * j + 1] += delta;
      ++moved_here;
    }
    moved += moved_here;
    if (!moved_here) break;
  }
  return moved;
}

}  // namespace

size_t keep_curls_outside(Strands& s, const style::Styled& styled, const HeadDistance& head,
                          float clearance) {
  // Hairs are independent (each moves only its own points), so the result does not
  // depend on how they are split among threads.
  std::atomic<size_t> moved{0};
  tbb::parallel_for(size_t(0), s.size(), [&](size_t h) {
    if (s.is_curled(h)) moved += keep_outside(s, h, styled, head, clearance);
  });
  return moved.load();
}

}  // namespace tressel::hair
