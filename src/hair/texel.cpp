#include "hair/texel.h"

#include <algorithm>
#include <cmath>

namespace tressel::hair {

namespace {

/// Bilinear blend of corners 0..3 of one end, (u,v) = (0,0),(1,0),(0,1),(1,1).
inline Vec3 quad(const Vec3* c, float u, float v) {
  return (1 - v) * ((1 - u) * c[0] + u * c[1]) + v * ((1 - u) * c[2] + u * c[3]);
}

/// A root of the ray against one face: the line parameter and the face's own patch
/// parameters there.
struct Root {
  float t;
  float pu, pv;
};

/// The faces as patches q00 q10 q11 q01 (corner indices); their (pu, pv) become the
/// texel's (u, v, s) as uvs_on_face says.
constexpr int kFaces[6][4] = {{0, 1, 3, 2}, {4, 5, 7, 6}, {0, 2, 6, 4},
                              {1, 3, 7, 5}, {0, 1, 5, 4}, {2, 3, 7, 6}};

Vec3 uvs_on_face(int f, float pu, float pv) {
  switch (f) {
    case 0:
      return Vec3(pu, pv, 0);
    case 1:
      return Vec3(pu, pv, 1);
    case 2:
      return Vec3(0, pu, pv);
    case 3:
      return Vec3(1, pu, pv);
    case 4:
      return Vec3(pu, 0, pv);
    default:
      return Vec3(pu, 1, pv);
  }
}

/// The crossing of the line with face f's ruling at patch parameter u (found by
/// face_roots or face_us): appended to roots if it lies on the face.
inline void ruling_root(const TexelFaces& tf, int f, const Vec3& dir, float u, Root* roots,
                        int* count) {
  const Vec3 &p00 = tf.rel[size_t(kFaces[f][0])], &p10 = tf.rel[size_t(kFaces[f][1])],
             &p11 = tf.rel[size_t(kFaces[f][2])], &p01 = tf.rel[size_t(kFaces[f][3])];
  const Vec3 e10 = p10 - p00, e00 = p01 - p00, de = (p11 - p10) - e00;
  const float eps = 1e-5f;
  // The ruling at u, pa + v pb, meets the line where pa + v pb is parallel to dir.
  const Vec3 pa = p00 + u * e10, pb = e00 + u * de;
  const Vec3 n = glm::cross(dir, pb);
  const float det = glm::dot(n, n);
  if (det == 0) return;
  const float inv = 1.0f / det;
  const float t = glm::dot(glm::cross(pa, pb), n) * inv;
  const float v = glm::dot(glm::cross(pa, dir), n) * inv;
  if (v < -eps || v > 1 + eps) return;
  roots[(*count)++] = {t, std::clamp(u, 0.0f, 1.0f), std::clamp(v, 0.0f, 1.0f)};
}

/// Ray against face f (Reshetov 2019, "Cool patches"), on the whole line (any sign of
/// t), given the face's quadratic a + b u + c u^2 for this direction (see TexelFaces).
/// Appends the hits.
void face_roots(const TexelFaces& tf, int f, const Vec3& dir, float a, float b, float c,
                Root* roots, int* count) {
  float us[2];
  int nu = 0;
  const float scale = std::fabs(a) + std::fabs(b) + std::fabs(c);
  if (scale == 0) return;  // the line lies in the patch's ruling: grazing, no crossing
  if (std::fabs(c) <= 1e-6f * scale) {
    if (b != 0) us[nu++] = -a / b;
  } else {
    float disc = b * b - 4 * a * c;
    if (disc < 0) return;
    float q = -0.5f * (b + std::copysign(std::sqrt(disc), b));
    us[nu++] = q / c;
    if (q != 0) us[nu++] = a / q;
  }
  const float eps = 1e-5f;
  for (int k = 0; k < nu; ++k)
    if (us[k] >= -eps && us[k] <= 1 + eps) ruling_root(tf, f, dir, us[k], roots, count);
}

/// face_roots' u roots for the six faces at once (padded to 8), branch-free so that the compiler
/// vectorizes it: the same values, each NaN where face_roots has no such root.
inline void face_us(const float* qa, const float* qb, const float* qc, float* u0, float* u1) {
  for (int f = 0; f < 8; ++f) {
    const float a = qa[f], b = qb[f], c = qc[f];
    const float scale = std::fabs(a) + std::fabs(b) + std::fabs(c);
    const bool linear = std::fabs(c) <= 1e-6f * scale;
    const float disc = b * b - 4 * a * c;
    const float q = -0.5f * (b + std::copysign(std::sqrt(std::max(disc, 0.0f)), b));
    const float r0 = linear ? -a / b : q / c, r1 = a / q;
    const bool some = scale != 0;
    u0[f] = some && (linear ? b != 0 : disc >= 0) ? r0 : NAN;
    u1[f] = some && !linear && disc >= 0 && q != 0 ? r1 : NAN;
  }
}

/// Where a volume's hairs end: t from its shortest hair's end to its longest's
/// (empty, lo > hi, for a volume without hairs).
struct TipRange {
  float lo = 1, hi = 0;
};

std::vector<TipRange> tip_ranges(const Strands& strands, size_t volumes) {
  std::vector<TipRange> tips(volumes);
  for (size_t h = 0; h < strands.size(); ++h) {
    const uint32_t v = strands.volume[h];
    if (v >= volumes) continue;
    const float end = h < strands.t_end.size() ? strands.t_end[h] : 1.0f;
    tips[v].lo = std::min(tips[v].lo, end), tips[v].hi = std::max(tips[v].hi, end);
  }
  return tips;
}

/// The volumes the texels are cut from: curled strands need them widened (straight
/// strands of the same style, as a test may make, keep the volumes as they are).
std::vector<CurlyVolume> volumes_for(const style::Styled& styled, const Strands& strands) {
  return strands.curled.empty() ? styled.volumes : texel_volumes(styled);
}

std::vector<StraightTexel> straight_texels_of(const std::vector<CurlyVolume>& volumes,
                                              float tolerance,
                                              const std::vector<TipRange>& tips = {},
                                              float tip_tolerance = 0, float root_tolerance = 0);

}  // namespace

std::vector<float> texel_inflation(const style::Styled& st) {
  constexpr float kMaxWidening = 3.0f;
  std::vector<float> k(st.volumes.size(), 1.0f);
  for (size_t v = 0; v < st.volumes.size(); ++v) {
    const style::Curl curl = v < st.volume_curl.size() ? st.volume_curl[v] : style::Curl{};
    const style::Frizz frizz = v < st.volume_frizz.size() ? st.volume_frizz[v] : style::Frizz{};
    const float a =
        (curl.active() ? curl.amplitude : 0.0f) + (frizz.active() ? frizz.amount : 0.0f);
    if (!(a > 0)) continue;
    const CurlyVolume& vol = st.volumes[v];
    float mean = 0;
    for (int i = 0; i <= 8; ++i) {
      std::array<Vec3, 4> c;
      for (size_t e = 0; e < 4; ++e) c[e] = vol.edge[e].eval(i / 8.0f);
      mean += 0.25f *
              (glm::length(c[1] - c[0]) + glm::length(c[3] - c[2]) + glm::length(c[2] - c[0]) +
               glm::length(c[3] - c[1])) /
              9.0f;
    }
    // Bounded where a volume narrows to a sliver: its texels would balloon.
    k[v] = 1 + 2 * a * std::clamp(curl_width(vol) / std::max(mean, 1e-6f), 0.25f, kMaxWidening);
  }
  return k;
}

std::vector<CurlyVolume> texel_volumes(const style::Styled& st) {
  std::vector<CurlyVolume> out = st.volumes;
  const std::vector<float> k = texel_inflation(st);
  for (size_t v = 0; v < out.size(); ++v) {
    if (k[v] == 1.0f) continue;
    const CurlyVolume& vol = st.volumes[v];
    for (size_t e = 0; e < 4; ++e) {
      const float u = 0.5f + k[v] * (float(e & 1) - 0.5f), w = 0.5f + k[v] * (float(e >> 1) - 0.5f);
      const std::array<float, 4> b = bilinear_weights(u, w);
      for (size_t i = 0; i < vol.edge[e].points.size(); ++i) {
        Vec3 p(0);
        for (size_t c = 0; c < 4; ++c) p += b[c] * vol.edge[c].points[i];
        out[v].edge[e].points[i] = p;
      }
    }
  }
  return out;
}

std::vector<StraightTexel> straight_texels(const style::Styled& styled, float tolerance) {
  return straight_texels_of(texel_volumes(styled), tolerance);
}

std::vector<StraightTexel> straight_texels(const style::Styled& styled, const Strands& strands,
                                           const TexelParams& params) {
  const std::vector<CurlyVolume> volumes = volumes_for(styled, strands);
  return straight_texels_of(volumes, params.tolerance, tip_ranges(strands, volumes.size()),
                            params.tip_tolerance, params.root_tolerance);
}

namespace {

/// The texel's Jacobian determinant at (u, v, s): its sign says which way the map turns.
float jacobian_det(const StraightTexel& tx, float u, float v, float s) {
  const auto J = texel_jacobian(tx, Vec3(u, v, s));
  return glm::dot(glm::cross(J[0], J[1]), J[2]);
}

/// Appends tx to out, cut across where its map folds (see straight_texels): the
/// Jacobian's sign is sampled on a 3 x 3 x 3 grid; where it changes along u (or else
/// v) through the texel's middle, the texel is cut there, at the sign change, into
/// two that are each the volume's own part (corners on the volume), and each is
/// checked again (two levels: at most four pieces). A fold within a tenth of the
/// texel's side is left: the sliver it covers twice holds little hair.
void unfold(const CurlyVolume& vol, const StraightTexel& tx, int depth,
            std::vector<StraightTexel>& out) {
  int pos = 0, neg = 0;
  for (int k = 0; k < 27; ++k) {
    const float d = jacobian_det(tx, float(k % 3) / 2, float(k / 3 % 3) / 2, float(k / 9) / 2);
    pos += d > 0, neg += d < 0;
  }
  if (depth >= 2 || !pos || !neg) {
    out.push_back(tx);
    return;
  }
  // The axis whose two sides turn opposite ways through the middle; its sign change.
  auto root = [&](int axis) {
    auto det = [&](float x) {
      return axis == 0 ? jacobian_det(tx, x, 0.5f, 0.5f) : jacobian_det(tx, 0.5f, x, 0.5f);
    };
    float a = 0, b = 1;
    const float da = det(a), db = det(b);
    if (!(da * db < 0)) return -1.0f;
    for (int i = 0; i < 24; ++i) {
      const float m = 0.5f * (a + b);
      (det(m) * da > 0 ? a : b) = m;
    }
    return 0.5f * (a + b);
  };
  int axis = 0;
  float x = root(0);
  if (x < 0) axis = 1, x = root(1);
  if (x < 0.1f || x > 0.9f) {
    out.push_back(tx);
    return;
  }
  for (int half = 0; half < 2; ++half) {
    StraightTexel part = tx;
    const float cut = tx.lo[axis] + x * (tx.hi[axis] - tx.lo[axis]);
    (half == 0 ? part.hi : part.lo)[axis] = cut;
    for (int c = 0; c < 8; ++c) {
      const Vec2 uv = part.volume_uv(float(c & 1), float(c >> 1 & 1));
      part.corners[size_t(c)] = vol.eval(uv.x, uv.y, c < 4 ? tx.t0 : tx.t1);
    }
    unfold(vol, part, depth + 1, out);
  }
}

std::vector<StraightTexel> straight_texels_of(const std::vector<CurlyVolume>& volumes,
                                              float tolerance, const std::vector<TipRange>& tips,
                                              float tip_tolerance, float root_tolerance) {
  std::vector<StraightTexel> out;
  for (size_t v = 0; v < volumes.size(); ++v) {
    const CurlyVolume& vol = volumes[v];
    const TipRange tip = v < tips.size() ? tips[v] : TipRange{};
    auto corners_at = [&](float t) {
      std::array<Vec3, 4> c;
      for (int e = 0; e < 4; ++e) c[e] = vol.edge[e].eval(t);
      return c;
    };
    std::vector<std::pair<float, float>> stack{{0.0f, 1.0f}};
    std::vector<std::pair<float, float>> pieces;
    while (!stack.empty()) {
      auto [t0, t1] = stack.back();
      stack.pop_back();
      auto a = corners_at(t0), b = corners_at(t1);
      float size = 0.5f *
                   (glm::length(a[3] - a[0]) + glm::length(a[2] - a[1]) + glm::length(b[3] - b[0]) +
                    glm::length(b[2] - b[1])) /
                   2.0f;
      float dev = 0;
      for (int e = 0; e < 4; ++e)
        for (int k = 1; k < 8; ++k) {
          float s = k / 8.0f;
          Vec3 straight = glm::mix(a[e], b[e], s), curved = vol.edge[e].eval(t0 + s * (t1 - t0));
          dev = std::max(dev, glm::length(curved - straight));
        }
      // A piece that holds hair ends is cut finer: there the fibres thin out and end,
      // and density on a chord that strays from their arc misplaces the fringe's edge
      // and its shadow (docs/TEXELS.md, "Why the ends are cut finer"). So, finer still,
      // is the piece that leaves the scalp, where the hairs rise and bend most: its
      // chord left the partings barer than the strands do.
      // (Without these tolerances, as the paper's uniform cut, nothing is finer.)
      float tol = tolerance;
      if (tip_tolerance > 0 && t1 > tip.lo && t0 < tip.hi) tol = std::min(tol, tip_tolerance);
      if (root_tolerance > 0 && t0 == 0) tol = std::min(tol, root_tolerance);
      if (dev <= tol * std::max(size, 1e-6f) || t1 - t0 < 1.0f / 4096) {
        pieces.push_back({t0, t1});
      } else {
        float m = 0.5f * (t0 + t1);
        stack.push_back({m, t1});
        stack.push_back({t0, m});
      }
    }
    std::sort(pieces.begin(), pieces.end());
    for (auto [t0, t1] : pieces) {
      StraightTexel tx;
      tx.volume = uint32_t(v);
      tx.t0 = t0, tx.t1 = t1;
      auto a = corners_at(t0), b = corners_at(t1);
      for (int e = 0; e < 4; ++e) tx.corners[e] = a[e], tx.corners[4 + e] = b[e];
      unfold(vol, tx, 0, out);
    }
  }
  return out;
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

TexelFaces texel_faces(const StraightTexel& tx, const Vec3& org) {
  TexelFaces tf;
  for (size_t k = 0; k < 8; ++k) tf.rel[k] = tx.corners[k] - org;
  for (int f = 0; f < 6; ++f) {
    // The line o + t d meets the segment A(u) -> B(u) of the patch where (A - o, B - A,
    // d) are coplanar: ((A(u) - o) x d) . (B(u) - A(u)) = a + b u + c u^2, and each
    // coefficient is d . (a fixed vector). In float: the corners are taken relative to
    // the origin first, and the clip only needs t to a small fraction of the texel's
    // width (the tests hold it to 1e-3 of it).
    const Vec3 &p00 = tf.rel[size_t(kFaces[f][0])], &p10 = tf.rel[size_t(kFaces[f][1])],
               &p11 = tf.rel[size_t(kFaces[f][2])], &p01 = tf.rel[size_t(kFaces[f][3])];
    const Vec3 e10 = p10 - p00, e00 = p01 - p00, e11 = p11 - p10, de = e11 - e00;
    const Vec3 A = glm::cross(e00, p00), C = glm::cross(de, e10);
    const Vec3 B = glm::cross(e11, p10) - A - C;
    for (int i = 0; i < 3; ++i)
      tf.a[size_t(i)][size_t(f)] = A[i], tf.b[size_t(i)][size_t(f)] = B[i],
      tf.c[size_t(i)][size_t(f)] = C[i];
  }
  return tf;
}

namespace {

/// The clip from the roots found on faces face_of[]: the smallest and the largest.
bool clip_from_roots(const Root* roots, const int* face_of, int n, float tnear, float tfar,
                     TexelClip* out, uint8_t* faces) {
  int lo = 0, hi = 0;
  for (int i = 1; i < n; ++i) {
    if (roots[i].t < roots[lo].t) lo = i;
    if (roots[i].t > roots[hi].t) hi = i;
  }
  out->t0 = roots[lo].t, out->t1 = roots[hi].t;
  out->exact0 = out->t0 >= tnear, out->exact1 = out->t1 <= tfar;
  out->t0 = std::max(out->t0, tnear), out->t1 = std::min(out->t1, tfar);
  // A hint only from a clean crossing: where the line meets the boundary more than
  // twice (a texel whose faces bend), the next ray's two faces need not be its ends.
  if (faces) *faces = n == 2 ? uint8_t(face_of[lo] | face_of[hi] << 3) : kNoFaces;
  if (!(out->t0 < out->t1)) return false;
  out->uvs0 = uvs_on_face(face_of[lo], roots[lo].pu, roots[lo].pv);
  out->uvs1 = uvs_on_face(face_of[hi], roots[hi].pu, roots[hi].pv);
  return true;
}

inline void face_quadratic(const TexelFaces& tf, const Vec3& dir, size_t f, float* a, float* b,
                           float* c) {
  *a = dir.x * tf.a[0][f] + dir.y * tf.a[1][f] + dir.z * tf.a[2][f];
  *b = dir.x * tf.b[0][f] + dir.y * tf.b[1][f] + dir.z * tf.b[2][f];
  *c = dir.x * tf.c[0][f] + dir.y * tf.c[1][f] + dir.z * tf.c[2][f];
}

}  // namespace

bool clip_texel(const TexelFaces& tf, const Vec3& dir, float tnear, float tfar, TexelClip* out,
                uint8_t* faces) {
  Root roots[12];
  int face_of[12];
  int n = 0;
  int hinted[2] = {-1, -1};  // faces already solved
  if (faces && *faces != kNoFaces) {
    // The hinted faces only: a ray of the same pixel most often crosses the same two.
    hinted[0] = *faces & 7, hinted[1] = *faces >> 3 & 7;
    for (int i = 0; i < (hinted[0] == hinted[1] ? 1 : 2); ++i) {
      const int f = hinted[i];
      float a, b, c;
      face_quadratic(tf, dir, size_t(f), &a, &b, &c);
      const int before = n;
      face_roots(tf, f, dir, a, b, c, roots, &n);
      for (int j = before; j < n; ++j) face_of[j] = f;
    }
    if (n == 2) return clip_from_roots(roots, face_of, n, tnear, tfar, out, faces);
  }
  // The six faces' quadratics at once (laid out for the compiler to vectorize); the
  // hinted faces' roots are in already.
  float qa[8], qb[8], qc[8], u0[8], u1[8];
  for (size_t f = 0; f < 6; ++f) face_quadratic(tf, dir, f, &qa[f], &qb[f], &qc[f]);
  qa[6] = qa[7] = qb[6] = qb[7] = qc[6] = qc[7] = 0;  // padding: no roots
  face_us(qa, qb, qc, u0, u1);
  const float eps = 1e-5f;
  for (int f = 0; f < 6; ++f) {
    if (f == hinted[0] || f == hinted[1]) continue;
    const int before = n;
    if (u0[f] >= -eps && u0[f] <= 1 + eps) ruling_root(tf, f, dir, u0[f], roots, &n);
    if (u1[f] >= -eps && u1[f] <= 1 + eps) ruling_root(tf, f, dir, u1[f], roots, &n);
    for (int i = before; i < n; ++i) face_of[i] = f;
  }
  if (n < 2) {
    if (faces) *faces = kNoFaces;
    return false;
  }
  return clip_from_roots(roots, face_of, n, tnear, tfar, out, faces);
}

bool clip_texel(const TexelFaces& tf, const Vec3& dir, float tnear, float tfar, TexelClip* out) {
  return clip_texel(tf, dir, tnear, tfar, out, nullptr);
}

bool clip_texel(const StraightTexel& tx, const Vec3& org, const Vec3& dir, float tnear, float tfar,
                TexelClip* out) {
  return clip_texel(texel_faces(tx, org), dir, tnear, tfar, out);
}

bool clip_texel(const StraightTexel& tx, const Vec3& org, const Vec3& dir, float tnear, float tfar,
                float* t0, float* t1) {
  TexelClip c;
  if (!clip_texel(tx, org, dir, tnear, tfar, &c)) return false;
  *t0 = c.t0, *t1 = c.t1;
  return true;
}

float HairEnds::alive(float u, float v, float t) const {
  const float x = t - b * u - c * v;
  if (x <= r0) return survival[0];
  if (x > r1) return 0.0f;
  const float f = (x - r0) / (r1 - r0) * 16.0f;  // r1 > r0 here
  const int i = std::min(int(f), 15);
  return survival[size_t(i)] + (f - float(i)) * (survival[size_t(i) + 1] - survival[size_t(i)]);
}

HairEnds HairEnds::fit(const std::vector<Vec3>& p) {
  HairEnds e;
  if (p.empty()) return e;
  // Least squares t_end = a + b u + c v, by the normal equations about the means.
  const double n = double(p.size());
  glm::dvec3 mean(0);
  for (const Vec3& q : p) mean += glm::dvec3(q) / n;
  double suu = 0, suv = 0, svv = 0, sut = 0, svt = 0, stt = 0;
  for (const Vec3& q : p) {
    const glm::dvec3 d = glm::dvec3(q) - mean;
    suu += d.x * d.x, suv += d.x * d.y, svv += d.y * d.y;
    sut += d.x * d.z, svt += d.y * d.z, stt += d.z * d.z;
  }
  const double det = suu * svv - suv * suv;
  if (stt > 1e-12 && det > 1e-9 * n * n) {
    e.b = float((sut * svv - svt * suv) / det);
    e.c = float((svt * suu - sut * suv) / det);
  }
  std::vector<float> r(p.size());
  for (size_t i = 0; i < p.size(); ++i) r[i] = p[i].z - e.b * p[i].x - e.c * p[i].y;
  std::sort(r.begin(), r.end());
  e.r0 = r.front(), e.r1 = r.back();
  for (int i = 0; i <= 16; ++i) {
    // The fraction of residuals at or beyond the sample (the last one: the longest hairs).
    const float x = e.r1 > e.r0 ? e.r0 + (e.r1 - e.r0) * float(i) / 16.0f : e.r0;
    const auto first = std::lower_bound(r.begin(), r.end(), x - 1e-6f);
    e.survival[size_t(i)] = float(r.end() - first) / float(r.size());
  }
  return e;
}

size_t TexelSet::bytes() const {
  size_t b = texels.size() * (sizeof(StraightTexel) + sizeof(Bounds3) + sizeof(float)) +
             hulls.size() * sizeof(hulls[0]) +
             volumes.size() * (sizeof(CurlyVolume) + sizeof(HairEnds) + sizeof(Vec3));
  for (const CurlyVolume& v : volumes)
    for (const BezierChain& e : v.edge) b += e.points.size() * sizeof(Vec3);
  for (const DensityMap& d : density)
    for (const auto& l : d.levels) b += l.size() * sizeof(float);
  return b + (stretch.size() + spread.size()) * sizeof(stretch[0]) +
         inflation.size() * sizeof(float);
}

TexelSet::FibreTerms TexelSet::fibre_terms(uint32_t k, const Vec3& uvs, Vec3* tangent) const {
  const StraightTexel& tx = texels[k];
  const uint32_t vi = tx.volume;
  const float t = tx.t0 + uvs.z * (tx.t1 - tx.t0);
  const CurlyVolume& vol = volumes[vi];
  const Vec2 uv = tx.volume_uv(uvs.x, uvs.y);
  Vec3 T = vol.tangent(uv.x, uv.y, t);
  float len = glm::length(T);
  *tangent = len > 0 ? T / len : glm::normalize(texel_jacobian(tx, uvs)[2]);
  // Hairs per unit area perpendicular to the fibres: the (u,v) density divided by the
  // volume's element (Pu x Pv) . T. The volume is bilinear across, so Pu and Pv are
  // exact differences of its sides. (The straight texel's own Jacobian is not: its
  // cross-section may lean against the true tangent, and the area then vanishes.)
  const Vec3 Pu = vol.eval(1, uv.y, t) - vol.eval(0, uv.y, t);
  const Vec3 Pv = vol.eval(uv.x, 1, t) - vol.eval(uv.x, 0, t);
  const float alive = vi < ends.size() ? ends[vi].alive(uv.x, uv.y, t) : 1.0f;
  float r = root_radius + (tip_radius - root_radius) * t;
  float stretched = 1.0f;  // curled fibres: their length per unit of the volume's
  if (vi < stretch.size()) {
    const float st = std::clamp(t, 0.0f, 1.0f) * 16.0f;
    const int i = std::min(int(st), 15);
    const auto& L = stretch[vi];
    stretched = L[size_t(i)] + (st - float(i)) * (L[size_t(i) + 1] - L[size_t(i)]);
  }
  const float hairs = vi < volume_hairs.size() ? float(volume_hairs[vi]) : 0.0f;
  const float packed = hairs * alive * 4.0f * r * r;
  return {2.0f * r * alive * stretched,
          std::max({std::fabs(glm::dot(glm::cross(Pu, Pv), *tangent)), packed, 1e-12f})};
}

float TexelSet::spread_at(uint32_t k, const Vec3& uvs) const {
  const StraightTexel& tx = texels[k];
  if (tx.volume >= spread.size()) return 0.0f;
  const float st = std::clamp(tx.t0 + uvs.z * (tx.t1 - tx.t0), 0.0f, 1.0f) * 16.0f;
  const int i = std::min(int(st), 15);
  const auto& S = spread[tx.volume];
  return S[size_t(i)] + (st - i) * (S[size_t(i) + 1] - S[size_t(i)]);
}

namespace {

/// Splats weight `w` (hairs) at (u, v) bilinearly onto the cell centres of an m x m
/// map; weight beyond the border stays in the edge cells.
void splat(std::vector<float>& g, int m, Vec2 uv, float w) {
  float x = std::clamp(uv.x * m - 0.5f, 0.0f, float(m - 1)),
        y = std::clamp(uv.y * m - 0.5f, 0.0f, float(m - 1));
  int x0 = std::min(int(x), m - 1), y0 = std::min(int(y), m - 1);
  int x1 = std::min(x0 + 1, m - 1), y1 = std::min(y0 + 1, m - 1);
  float fx = x - x0, fy = y - y0;
  w *= float(m) * float(m);  // per unit (u,v) area
  g[size_t(y0 * m + x0)] += (1 - fx) * (1 - fy) * w;
  g[size_t(y0 * m + x1)] += fx * (1 - fy) * w;
  g[size_t(y1 * m + x0)] += (1 - fx) * fy * w;
  g[size_t(y1 * m + x1)] += fx * fy * w;
}

/// A curled hair's path into its volume's density map (each knot weighted by the t it
/// spans), and its stretch and spread at t = i/16 into the sums (with the count of
/// hairs alive there). `inflation`: the texels' widening of the volume (texel_inflation).
void gather_curled(const Strands& strands, size_t h, const CurlyVolume& vol, float inflation,
                   std::vector<float>& g, int m, std::array<float, 17>& stretch,
                   std::array<float, 17>& spread, std::array<uint32_t, 17>& alive) {
  const size_t n = (strands.offset[h + 1] - strands.offset[h] - 1) / 3;
  const Vec2* knots = &strands.knot_uv[strands.knot_first(h)];
  for (size_t j = 0; j <= n; ++j)
    splat(g, m, Vec2(0.5f) + (knots[j] - Vec2(0.5f)) / inflation,
          (j == 0 || j == n ? 0.5f : 1.0f) / float(n));
  const BezierChain c = strands.chain(h);
  const float end = strands.t_end[h];
  for (int i = 0; i <= 16; ++i) {
    const float t = i / 16.0f;
    if (t > end + 1e-6f) break;
    const float pos = std::min(t / end, 1.0f);  // chain parameter
    const Vec3 dp = c.derivative(pos) / end;
    const Vec2 uv = strands.uv_at(h, pos * float(n));
    const Vec3 dt = vol.tangent(uv.x, uv.y, t);
    const float lp = glm::length(dp), lt = glm::length(dt);
    if (!(lp > 0 && lt > 0)) continue;
    stretch[size_t(i)] += lp / lt;
    spread[size_t(i)] += std::min(1.0f, glm::length(glm::cross(dp, dt)) / (lp * lt));
    ++alive[size_t(i)];
  }
}

}  // namespace

std::array<Vec4, 6> texel_hull(const StraightTexel& tx) {
  const auto& c = tx.corners;
  Vec3 centre(0);
  for (const Vec3& p : c) centre += p / 8.0f;
  std::array<Vec4, 6> out;
  for (int f = 0; f < 6; ++f) {
    const Vec3 &a = c[size_t(kFaces[f][0])], &b = c[size_t(kFaces[f][1])],
               &q = c[size_t(kFaces[f][2])], &d = c[size_t(kFaces[f][3])];
    Vec3 n = glm::cross(q - a, d - b);  // the diagonals' normal
    const float len = glm::length(n);
    if (!(len > 0)) {
      out[size_t(f)] = Vec4(0, 0, 0, 1);  // degenerate face: no cut
      continue;
    }
    n /= len;
    if (glm::dot(n, 0.25f * (a + b + q + d) - centre) < 0) n = -n;
    float off = -INFINITY;
    for (const Vec3& p : c) off = std::max(off, glm::dot(n, p));
    // A little slack for rounding in the ray's plane test.
    off += 1e-5f * (std::fabs(off) + 1.0f);
    out[size_t(f)] = Vec4(n, off);
  }
  return out;
}

TexelSet make_texel_set(const style::Styled& styled, const Strands& strands, const HairParams& hair,
                        const TexelParams& params) {
  TexelSet ts;
  ts.volumes = volumes_for(styled, strands);
  ts.texels =
      straight_texels_of(ts.volumes, params.tolerance, tip_ranges(strands, ts.volumes.size()),
                         params.tip_tolerance, params.root_tolerance);
  if (!strands.curled.empty()) ts.inflation = texel_inflation(styled);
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
  const bool curls = !strands.curled.empty();
  std::vector<std::array<float, 17>> stretch(curls ? nv : 0), spread(curls ? nv : 0);
  std::vector<std::array<uint32_t, 17>> curled_alive(curls ? nv : 0);
  for (size_t vi = 0; curls && vi < nv; ++vi)
    stretch[vi].fill(0), spread[vi].fill(0), curled_alive[vi].fill(0);
  std::vector<std::vector<Vec3>> uv_end(nv);
  for (size_t h = 0; h < strands.size(); ++h) {
    uint32_t vi = strands.volume[h];
    if (vi >= nv) continue;
    ++count[vi];
    if (strands.is_curled(h))
      gather_curled(strands, h, styled.volumes[vi], ts.inflation[vi], ts.density[vi].levels[0], m,
                    stretch[vi], spread[vi], curled_alive[vi]);
    else
      splat(ts.density[vi].levels[0], m, strands.uv[h], 1.0f);
    // Where it ends, at its root's (u, v) in the texels' volume (widened when curled).
    const float end = h < strands.t_end.size() ? strands.t_end[h] : 1.0f;
    uv_end[vi].push_back(Vec3(ts.texel_uv(vi, strands.uv[h]), end));
  }
  ts.volume_hairs = count;
  ts.ends.resize(nv);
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
    ts.ends[vi] = HairEnds::fit(uv_end[vi]);
    if (vi < styled.volume_color.size()) ts.color[vi] = styled.volume_color[vi];
    for (size_t i = 0; curls && i < 17; ++i) {
      const uint32_t a = curled_alive[vi][i];
      stretch[vi][i] = a ? stretch[vi][i] / float(a) : 1.0f;
      spread[vi][i] = a ? spread[vi][i] / float(a) : 0.0f;
    }
  }
  ts.stretch = std::move(stretch);
  ts.spread = std::move(spread);
  ts.bounds.resize(ts.texels.size());
  ts.width.resize(ts.texels.size());
  for (size_t k = 0; k < ts.texels.size(); ++k) {
    const auto& c = ts.texels[k].corners;
    for (const Vec3& p : c) ts.bounds[k].extend(p);
    // The march's scale: the smallest side of the volume's whole cross-section at the
    // texel's ends, so that the parts of a fold (StraightTexel::lo, hi) step as the
    // whole would (a part's side along the fold's crease is short: the map is singular
    // there).
    const StraightTexel& tx = ts.texels[k];
    std::array<Vec3, 8> whole = c;
    if (tx.lo != Vec2(0) || tx.hi != Vec2(1))
      for (size_t e = 0; e < 4; ++e)
        whole[e] = ts.volumes[tx.volume].edge[e].eval(tx.t0),
        whole[4 + e] = ts.volumes[tx.volume].edge[e].eval(tx.t1);
    float w = INFINITY;
    for (int e = 0; e < 2; ++e) {
      const Vec3* q = &whole[size_t(4 * e)];
      w = std::min({w, glm::length(q[1] - q[0]), glm::length(q[3] - q[2]), glm::length(q[2] - q[0]),
                    glm::length(q[3] - q[1])});
    }
    ts.width[k] = std::max(w, 1e-6f);
  }
  ts.hulls.resize(ts.texels.size());
  for (size_t k = 0; k < ts.texels.size(); ++k) ts.hulls[k] = texel_hull(ts.texels[k]);
  return ts;
}

}  // namespace tressel::hair
