#include "hair/texel.h"

#include <algorithm>
#include <cmath>

namespace tressel::hair {

namespace {

/// Bilinear blend of corners 0..3 of one end, (u,v) = (0,0),(1,0),(0,1),(1,1).
inline Vec3 quad(const Vec3* c, float u, float v) {
  return (1 - v) * ((1 - u) * c[0] + u * c[1]) + v * ((1 - u) * c[2] + u * c[3]);
}

/// Ray against one bilinear patch q00 q10 q11 q01 (Reshetov 2019, "Cool patches"),
/// on the whole line (any sign of t). Appends the line parameters of the hits.
void patch_roots(const Vec3& q00, const Vec3& q10, const Vec3& q11, const Vec3& q01,
                 const Vec3& org, const Vec3& dir, float* roots, int* count) {
  // The line o + t d meets the segment A(u) -> B(u) where (A - o, B - A, d) are coplanar:
  // f(u) = ((A(u) - o) x d) . (B(u) - A(u)) = a + b u + c u^2.
  const glm::dvec3 d(dir), p00 = glm::dvec3(q00) - glm::dvec3(org),
                           p10 = glm::dvec3(q10) - glm::dvec3(org);
  const glm::dvec3 e10 = glm::dvec3(q10) - glm::dvec3(q00), e00 = glm::dvec3(q01) - glm::dvec3(q00),
                   e11 = glm::dvec3(q11) - glm::dvec3(q10);
  const double a = glm::dot(glm::cross(p00, d), e00);
  const double c = glm::dot(glm::cross(e10, d), e11 - e00);
  const double b = glm::dot(glm::cross(p10, d), e11) - a - c;
  double us[2];
  int nu = 0;
  const double scale = std::fabs(a) + std::fabs(b) + std::fabs(c);
  if (scale == 0) return;  // the line lies in the patch's ruling: grazing, no crossing
  if (std::fabs(c) <= 1e-12 * scale) {
    if (b != 0) us[nu++] = -a / b;
  } else {
    double disc = b * b - 4 * a * c;
    if (disc < 0) return;
    double q = -0.5 * (b + std::copysign(std::sqrt(disc), b));
    us[nu++] = q / c;
    if (q != 0) us[nu++] = a / q;
  }
  const double eps = 1e-6;
  for (int k = 0; k < nu; ++k) {
    double u = us[k];
    if (u < -eps || u > 1 + eps) continue;
    glm::dvec3 pa = p00 + u * e10, pb = e00 + u * (e11 - e00);
    glm::dvec3 n = glm::cross(d, pb);
    double det = glm::dot(n, n);
    if (det == 0) continue;
    double t = glm::dot(glm::cross(pa, pb), n) / det;
    double v = glm::dot(glm::cross(pa, d), n) / det;
    if (v < -eps || v > 1 + eps) continue;
    roots[(*count)++] = float(t);
  }
}

}  // namespace

Vec3 texel_point(const StraightTexel& tx, const Vec3& p) {
  return glm::mix(quad(&tx.corners[0], p.x, p.y), quad(&tx.corners[4], p.x, p.y), p.z);
}

std::array<Vec3, 3> texel_jacobian(const StraightTexel& tx, const Vec3& p) {
  const Vec3* a = &tx.corners[0];
  const Vec3* b = &tx.corners[4];
  const float u = p.x, v = p.y, s = p.z;
  Vec3 du0 = (1 - v) * (a[1] - a[0]) + v * (a[3] - a[2]);
  Vec3 du1 = (1 - v) * (b[1] - b[0]) + v * (b[3] - b[2]);
  Vec3 dv0 = (1 - u) * (a[2] - a[0]) + u * (a[3] - a[1]);
  Vec3 dv1 = (1 - u) * (b[2] - b[0]) + u * (b[3] - b[1]);
  return {glm::mix(du0, du1, s), glm::mix(dv0, dv1, s), quad(b, u, v) - quad(a, u, v)};
}

bool texel_inverse(const StraightTexel& tx, const Vec3& p, Vec3* uvs) {
  // Newton in double: the map is trilinear, so from a start inside the texel a few
  // steps converge quadratically; float rounding would stall the stopping test.
  using D3 = glm::dvec3;
  D3 c[8];
  for (int k = 0; k < 8; ++k) c[k] = D3(tx.corners[size_t(k)]);
  const D3 target(p);
  D3 x(*uvs);
  for (int it = 0; it < 16; ++it) {
    const double u = x.x, v = x.y, s = x.z;
    D3 q0 = (1 - v) * ((1 - u) * c[0] + u * c[1]) + v * ((1 - u) * c[2] + u * c[3]);
    D3 q1 = (1 - v) * ((1 - u) * c[4] + u * c[5]) + v * ((1 - u) * c[6] + u * c[7]);
    D3 f = (1 - s) * q0 + s * q1 - target;
    D3 ju = (1 - s) * ((1 - v) * (c[1] - c[0]) + v * (c[3] - c[2])) +
            s * ((1 - v) * (c[5] - c[4]) + v * (c[7] - c[6]));
    D3 jv = (1 - s) * ((1 - u) * (c[2] - c[0]) + u * (c[3] - c[1])) +
            s * ((1 - u) * (c[6] - c[4]) + u * (c[7] - c[5]));
    D3 js = q1 - q0;
    // Cramer's rule on J dx = -f.
    D3 c12 = glm::cross(jv, js);
    double det = glm::dot(ju, c12);
    if (!(std::fabs(det) > 1e-300)) break;
    D3 dx =
        -D3(glm::dot(f, c12), glm::dot(ju, glm::cross(f, js)), glm::dot(ju, glm::cross(jv, f))) /
        det;
    x += dx;
    if (!std::isfinite(x.x + x.y + x.z) || glm::dot(x, x) > 1e6) break;
    if (glm::dot(dx, dx) < 1e-20) {
      *uvs = Vec3(x);
      return true;
    }
  }
  *uvs = Vec3(x);
  return false;
}

bool clip_texel(const StraightTexel& tx, const Vec3& org, const Vec3& dir, float tnear, float tfar,
                float* t0, float* t1) {
  const auto& c = tx.corners;
  float roots[16];
  int n = 0;
  patch_roots(c[0], c[1], c[3], c[2], org, dir, roots, &n);  // s = 0
  patch_roots(c[4], c[5], c[7], c[6], org, dir, roots, &n);  // s = 1
  patch_roots(c[0], c[2], c[6], c[4], org, dir, roots, &n);  // u = 0
  patch_roots(c[1], c[3], c[7], c[5], org, dir, roots, &n);  // u = 1
  patch_roots(c[0], c[1], c[5], c[4], org, dir, roots, &n);  // v = 0
  patch_roots(c[2], c[3], c[7], c[6], org, dir, roots, &n);  // v = 1
  if (n < 2) return false;
  float lo = *std::min_element(roots, roots + n), hi = *std::max_element(roots, roots + n);
  lo = std::max(lo, tnear), hi = std::min(hi, tfar);
  if (!(lo < hi)) return false;
  *t0 = lo, *t1 = hi;
  return true;
}

float DensityMap::lookup(float u, float v, float level) const {
  if (levels.empty()) return 0;
  level = std::clamp(level, 0.0f, float(max_level()));
  auto at = [&](int l) {
    const int m = size >> l;
    const std::vector<float>& g = levels[size_t(l)];
    float x = std::clamp(u * m - 0.5f, 0.0f, float(m - 1)),
          y = std::clamp(v * m - 0.5f, 0.0f, float(m - 1));
    int x0 = std::min(int(x), m - 1), y0 = std::min(int(y), m - 1);
    int x1 = std::min(x0 + 1, m - 1), y1 = std::min(y0 + 1, m - 1);
    float fx = x - x0, fy = y - y0;
    return (1 - fy) * ((1 - fx) * g[size_t(y0 * m + x0)] + fx * g[size_t(y0 * m + x1)]) +
           fy * ((1 - fx) * g[size_t(y1 * m + x0)] + fx * g[size_t(y1 * m + x1)]);
  };
  int l0 = int(level);
  float f = level - l0;
  float a = at(l0);
  return f > 0 && l0 < max_level() ? a + f * (at(l0 + 1) - a) : a;
}

size_t TexelSet::bytes() const {
  size_t b = texels.size() * (sizeof(StraightTexel) + sizeof(Bounds3) + sizeof(float)) +
             volumes.size() * (sizeof(CurlyVolume) + sizeof(survival[0]) + sizeof(Vec3));
  for (const CurlyVolume& v : volumes)
    for (const BezierChain& e : v.edge) b += e.points.size() * sizeof(Vec3);
  for (const DensityMap& d : density)
    for (const auto& l : d.levels) b += l.size() * sizeof(float);
  return b;
}

TexelSample TexelSet::sample(uint32_t k, const Vec3& uvs, float footprint) const {
  const StraightTexel& tx = texels[k];
  const uint32_t vi = tx.volume;
  const float t = tx.t0 + uvs.z * (tx.t1 - tx.t0);
  TexelSample out;
  out.volume = vi;
  Vec3 T = volumes[vi].tangent(uvs.x, uvs.y, t);
  float len = glm::length(T);
  auto J = texel_jacobian(tx, uvs);
  out.tangent = len > 0 ? T / len : glm::normalize(J[2]);
  // Hairs per unit area perpendicular to the fibres: the (u,v) density divided by
  // the volume element (Pu x Pv) . T.
  Vec3 cross_uv = glm::cross(J[0], J[1]);
  float area = std::fabs(glm::dot(cross_uv, out.tangent));
  const DensityMap& dm = density[vi];
  float cell = std::sqrt(glm::length(cross_uv)) / float(std::max(1, dm.size));
  float level = footprint > cell ? std::log2(footprint / cell) : 0.0f;
  float n = dm.lookup(uvs.x, uvs.y, level) / std::max(area, 1e-12f);
  float st = std::clamp(t, 0.0f, 1.0f) * 16.0f;
  int i = std::min(int(st), 15);
  const auto& S = survival[vi];
  float alive = S[size_t(i)] + (st - i) * (S[size_t(i) + 1] - S[size_t(i)]);
  float r = root_radius + (tip_radius - root_radius) * t;
  out.extinction = n * 2.0f * r * alive;
  return out;
}

TexelSet make_texel_set(const style::Styled& styled, const Strands& strands, const HairParams& hair,
                        const TexelParams& params) {
  TexelSet ts;
  ts.texels = straight_texels(styled, params.tolerance);
  ts.volumes = styled.volumes;
  ts.root_radius = hair.root_radius, ts.tip_radius = hair.tip_radius;
  ts.hairs = strands.size();
  const size_t nv = styled.volumes.size();
  int m = 1;
  while (m < params.density_resolution) m *= 2;
  ts.density.resize(nv);
  for (DensityMap& d : ts.density) {
    d.size = m;
    for (int s = m; s >= 1; s /= 2) d.levels.emplace_back(size_t(s) * s, 0.0f);
  }
  std::vector<uint32_t> count(nv, 0);
  std::vector<std::array<uint32_t, 17>> reach(nv);
  for (auto& r : reach) r.fill(0);
  for (size_t h = 0; h < strands.size(); ++h) {
    uint32_t vi = strands.volume[h];
    if (vi >= nv) continue;
    ++count[vi];
    // Bilinear splat onto cell centres; weight beyond the border stays in the edge cells.
    std::vector<float>& g = ts.density[vi].levels[0];
    float x = std::clamp(strands.uv[h].x * m - 0.5f, 0.0f, float(m - 1)),
          y = std::clamp(strands.uv[h].y * m - 0.5f, 0.0f, float(m - 1));
    int x0 = std::min(int(x), m - 1), y0 = std::min(int(y), m - 1);
    int x1 = std::min(x0 + 1, m - 1), y1 = std::min(y0 + 1, m - 1);
    float fx = x - x0, fy = y - y0, w = float(m) * float(m);  // per unit (u,v) area
    g[size_t(y0 * m + x0)] += (1 - fx) * (1 - fy) * w;
    g[size_t(y0 * m + x1)] += fx * (1 - fy) * w;
    g[size_t(y1 * m + x0)] += (1 - fx) * fy * w;
    g[size_t(y1 * m + x1)] += fx * fy * w;
    float end = h < strands.t_end.size() ? strands.t_end[h] : 1.0f;
    for (int i = 0; i <= 16; ++i)
      if (end >= i / 16.0f - 1e-6f) ++reach[vi][size_t(i)];
  }
  ts.survival.resize(nv);
  ts.color.resize(nv, Vec3(-1));
  for (size_t vi = 0; vi < nv; ++vi) {
    DensityMap& d = ts.density[vi];
    for (size_t l = 1; l < d.levels.size(); ++l) {
      const int s = m >> l;
      const std::vector<float>& f = d.levels[l - 1];
      for (int y = 0; y < s; ++y)
        for (int x = 0; x < s; ++x)
          d.levels[l][size_t(y * s + x)] =
              0.25f *
              (f[size_t(2 * y * 2 * s + 2 * x)] + f[size_t(2 * y * 2 * s + 2 * x + 1)] +
               f[size_t((2 * y + 1) * 2 * s + 2 * x)] + f[size_t((2 * y + 1) * 2 * s + 2 * x + 1)]);
    }
    for (int i = 0; i <= 16; ++i)
      ts.survival[vi][size_t(i)] = count[vi] ? float(reach[vi][size_t(i)]) / count[vi] : 0.0f;
    if (vi < styled.volume_color.size()) ts.color[vi] = styled.volume_color[vi];
  }
  ts.bounds.resize(ts.texels.size());
  ts.width.resize(ts.texels.size());
  for (size_t k = 0; k < ts.texels.size(); ++k) {
    const auto& c = ts.texels[k].corners;
    for (const Vec3& p : c) ts.bounds[k].extend(p);
    float w = INFINITY;
    for (int e = 0; e < 2; ++e) {
      const Vec3* q = &c[size_t(4 * e)];
      w = std::min({w, glm::length(q[1] - q[0]), glm::length(q[3] - q[2]), glm::length(q[2] - q[0]),
                    glm::length(q[3] - q[1])});
    }
    ts.width[k] = std::max(w, 1e-6f);
  }
  return ts;
}

}  // namespace tressel::hair
