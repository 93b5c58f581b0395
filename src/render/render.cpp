#include "render/render.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <optional>
#include <stdexcept>

#include "core/progress.h"
#include "core/rng.h"
#include "render/chiang.h"
#include "render/internal.h"
#include "render/texels.h"

namespace tressel::render {

PinholeCamera::PinholeCamera(const scene::Camera& c, int w, int h) : width(w), height(h) {
  eye = c.position;
  forward = glm::normalize(c.look_at - c.position);
  Vec3 r = glm::normalize(glm::cross(forward, c.up));
  Vec3 u = glm::cross(r, forward);
  float tan_half = std::tan(radians(c.fov_y) * 0.5f);
  right = r * (tan_half * float(w) / float(h));
  up = u * tan_half;
}

Vec3 PinholeCamera::direction(float x, float y) const {
  return glm::normalize(forward + right * (2.0f * x / width - 1.0f) +
                        up * (1.0f - 2.0f * y / height));
}

namespace {
/// Kajiya-Kay's two terms: diffuse and specular.
std::pair<Vec3, Vec3> kajiya_kay_terms(const scene::KajiyaKay& m, const Vec3& T, const Vec3& L,
                                       const Vec3& E) {
  float tl = glm::dot(T, L), te = glm::dot(T, E);
  float sin_tl = std::sqrt(std::fmax(0.0f, 1.0f - tl * tl));
  float sin_te = std::sqrt(std::fmax(0.0f, 1.0f - te * te));
  float cos_spec = std::fmax(0.0f, tl * te + sin_tl * sin_te);
  return {m.kd * sin_tl * m.color, m.ks * std::pow(cos_spec, m.exponent) * m.specular_color};
}
}  // namespace

Vec3 kajiya_kay(const scene::KajiyaKay& m, const Vec3& T, const Vec3& L, const Vec3& E) {
  auto [d, sp] = kajiya_kay_terms(m, T, L, E);
  return d + sp;
}

std::vector<std::string> render_channels(const scene::Scene& sc) {
  std::vector<std::string> ch{"R", "G", "B", "A", "Z", "coverage"};
  for (scene::Layer l : sc.output.layers) {
    const std::string name = scene::layer_names()[size_t(l)];
    switch (l) {
      case scene::Layer::shadow:
        for (size_t k = 0; k < sc.lights.size(); ++k)
          ch.push_back("shadow.light" + std::to_string(k));
        break;
      case scene::Layer::tangent:
        for (const char* c : {"X", "Y", "Z"}) ch.push_back(name + "." + c);
        break;
      case scene::Layer::group_id:
        ch.push_back(name);
        break;
      case scene::Layer::cryptomatte:
        for (int k = 0; k < kCryptoRanks / 2; ++k)
          for (const char* c : {"R", "G", "B", "A"})
            ch.push_back(std::string(kCryptoLayer) + (k < 10 ? "0" : "") + std::to_string(k) + "." +
                         c);
        break;
      default:
        for (const char* c : {"R", "G", "B"}) ch.push_back(name + "." + c);
    }
  }
  return ch;
}

accel::RenderScene::Options render_scene_options(const scene::Scene& sc) {
  const scene::RenderSettings& settings = sc.render;
  accel::RenderScene::Options o;
  o.flat_curves = settings.curve_shape == scene::CurveShape::flat;
  o.linear_curves = settings.curve_shape == scene::CurveShape::linear;
  o.linear_pieces = settings.curve_splits;
  o.linear_tolerance = settings.curve_tolerance;
  o.eye = sc.camera.position;
  o.pixel_slope = 2 * std::tan(radians(sc.camera.fov_y) * 0.5f) / float(settings.height);
  return o;
}

accel::CurveSet make_curve_set(const hair::Strands& strands, float opacity,
                               const scene::RenderSettings& settings) {
  const bool linear = settings.curve_shape == scene::CurveShape::linear;
  return make_curve_set(strands, opacity, linear ? 1 : settings.curve_splits,
                        settings.curve_shape == scene::CurveShape::flat);
}

int auto_curve_splits(size_t segments) {
  return segments < 1000000 ? 4 : 3;
}

namespace {

/// Distance from p to the line through a and b.
float line_distance(const Vec3& p, const Vec3& a, const Vec3& b) {
  const Vec3 d = b - a;
  const float len = glm::length(d);
  return len > 0 ? glm::length(glm::cross(p - a, d / len)) : glm::length(p - a);
}

}  // namespace

int auto_segment_splits(const Vec3* p, float radius, int splits) {
  // A cubic strays from its chord by at most 3/4 of its control points' distance from it.
  const float bend =
      0.75f * std::max(line_distance(p[1], p[0], p[3]), line_distance(p[2], p[0], p[3]));
  return bend <= 0.25f * radius ? 1 : splits;
}

accel::CurveSet make_curve_set(const hair::Strands& strands, float opacity, int asked, bool flat) {
  accel::CurveSet cs;
  const int splits = asked > 0 ? asked : auto_curve_splits(strands.segments());
  if (splits > 16)  // CurveSet::piece_where holds 4 bits of a segment's piece count
    throw std::invalid_argument("make_curve_set: at most 16 pieces a segment (got " +
                                std::to_string(splits) + ")");
  cs.splits = splits;
  const size_t hairs = strands.size();
  cs.hair_opacity.assign(hairs, opacity);
  cs.hair_color = strands.color;
  cs.hair_color.resize(hairs, Vec3(-1));
  // Each segment's pieces: `splits`, or with "auto" for flat ribbons one where the
  // segment is straight. A first pass counts each hair's pieces, a prefix sum places
  // them; hair h's control points start at h plus 3 times its first piece (its own
  // first point before each piece's three). Every hair writes its own slots, in
  // parallel, and the arrays are the same on any thread count.
  const bool adaptive = asked <= 0 && flat;
  auto pieces_of = [&](size_t h, int s) {
    const size_t i = strands.offset[h] + 3 * size_t(s);
    return adaptive ? auto_segment_splits(&strands.points[i], strands.radius[i], splits) : splits;
  };
  std::vector<size_t> first(hairs + 1, 0);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, hairs, 1024), [&](const auto& range) {
    for (size_t h = range.begin(); h != range.end(); ++h) {
      const int n = int((strands.offset[h + 1] - strands.offset[h] - 1) / 3);
      size_t count = 0;
      for (int s = 0; s < n; ++s) count += size_t(pieces_of(h, s));
      first[h + 1] = count;
    }
  });
  for (size_t h = 0; h < hairs; ++h) first[h + 1] += first[h];
  const size_t pieces = first[hairs];
  cs.control.resize(hairs + 3 * pieces);
  cs.segment_first.resize(pieces);
  cs.segment_hair.resize(pieces);
  cs.piece_where.resize(pieces);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, hairs, 1024), [&](const auto& range) {
    for (size_t h = range.begin(); h != range.end(); ++h) {
      const Vec3* p = &strands.points[strands.offset[h]];
      const int n = int((strands.offset[h + 1] - strands.offset[h] - 1) / 3);
      const float r0 = strands.radius[strands.offset[h]],
                  r1 = strands.radius[strands.offset[h + 1] - 1];
      auto radius_at = [&](float t) { return r0 + (r1 - r0) * t; };  // hair radii are linear in t
      const size_t piece0 = first[h], base = h + 3 * piece0;
      cs.control[base] = Vec4(p[0], r0);
      size_t index = 0;
      for (int s = 0; s < n; ++s) {
        const CubicBezier seg{{p[3 * s], p[3 * s + 1], p[3 * s + 2], p[3 * s + 3]}};
        const int k_n = pieces_of(h, s);
        for (int k = 0; k < k_n; ++k, ++index) {
          const CubicBezier piece = seg.sub(float(k) / k_n, float(k + 1) / k_n);
          for (int j = 1; j <= 3; ++j)
            cs.control[base + 3 * index + size_t(j)] =
                Vec4(piece.p[j], radius_at((float(s * k_n + k) + j / 3.0f) / float(n * k_n)));
          cs.segment_first[piece0 + index] = uint32_t(base + 3 * index);
          cs.segment_hair[piece0 + index] = uint32_t(h);
          cs.piece_where[piece0 + index] = uint32_t(s) << 8 | uint32_t(k) << 4 | uint32_t(k_n - 1);
        }
      }
    }
  });
  return cs;
}

namespace {

using detail::for_each_tile;
using detail::PixelSampler;

/// One camera sample's radiance by term, and each light's visibility, for the layers.
struct Parts {
  Vec3 diffuse{0}, specular{0}, ambient{0};
  std::vector<float> visibility;  ///< per light
  Vec3 tangent{0};
};

/// The chiang model's values for a render, computed once.
struct ChiangShading {
  Chiang m;
  Vec3 albedo;  ///< chiang_albedo(m), for the ambient term
};

struct Shader {
  const RenderInput& in;
  const scene::Scene& sc;
  uint64_t shadow_rays = 0;
  Parts* parts = nullptr;  ///< filled by shade_hair and shade_head when layers are written
  const ChiangShading* chiang = nullptr;  ///< set: the hair is shaded with chiang
  uint64_t pixel = 0, sample = 0;         ///< the camera sample, keying the bounces' numbers
  uint64_t bounce_rays = 0;

  using LightSample = detail::LightSample;
  static LightSample sample_light(const scene::Light& l, const Vec3& x) {
    return detail::sample_light(l, x);
  }

  float visibility(const scene::Light& l, const Vec3& org, const LightSample& ls,
                   uint32_t skip_hair) {
    if (!sc.render.shadows || !l.shadows) return 1.0f;
    ++shadow_rays;
    return in.accel->transmittance(org, ls.L, 0.0f, ls.tfar, skip_hair);
  }

  float hair_visibility(const scene::Light& l, const Vec3& x, const LightSample& ls, uint32_t hair,
                        const accel::Hit& h) {
    if (!in.texel_shadows || !sc.render.shadows || !l.shadows) return visibility(l, x, ls, hair);
    const size_t li = size_t(&l - sc.lights.data());
    ++shadow_rays;  // a lookup, and the head's shadow traced where its edge is near
    const float c = in.curves->along(h.prim, h.u);
    return in.texel_shadows->strand_visibility(li, in.strands->volume[hair],
                                               in.strands->uv_at(hair, c),
                                               in.strands->volume_t(hair, c), x, ls.L, ls.tfar);
  }

  Vec3 shade_hair(accel::Hit h, const Vec3& org, const Vec3& dir) {
    const accel::CurveSet& cs = *in.curves;
    const Vec3 T = hit_tangent(h, dir);
    Vec3 x = org + h.t * dir;
    if (in.accel->flat_curves()) x = as_tube_hit(h, T, dir, x);
    uint32_t hair = cs.segment_hair[h.prim];
    if (chiang) return shade_chiang(h, T, x, dir, hair);
    scene::KajiyaKay m = sc.material.hair;
    if (hair < cs.hair_color.size() && cs.hair_color[hair].x >= 0) m.color = cs.hair_color[hair];
    Vec3 L_out = sc.render.ambient * m.color;
    if (parts) {
      parts->ambient = L_out, parts->tangent = T, parts->diffuse = parts->specular = Vec3(0);
      std::fill(parts->visibility.begin(), parts->visibility.end(), 0.0f);
    }
    for (const scene::Light& l : sc.lights) {
      LightSample ls = sample_light(l, x);
      auto [fd, fs] = kajiya_kay_terms(m, T, ls.L, dir);
      Vec3 f = fd + fs;
      if (f.x + f.y + f.z <= 0) continue;
      float v = hair_visibility(l, x, ls, hair, h);
      L_out += v * ls.intensity * f;
      if (parts) {
        parts->diffuse += v * ls.intensity * fd;
        parts->specular += v * ls.intensity * fs;
        parts->visibility[size_t(&l - sc.lights.data())] = v;
      }
    }
    return L_out;
  }

  /// The unit tangent of the curve piece at a hit.
  Vec3 hit_tangent(const accel::Hit& h, const Vec3& dir) const {
    const accel::CurveSet& cs = *in.curves;
    const uint32_t first = cs.segment_first[h.prim];
    CubicBezier seg{{Vec3(cs.control[first]), Vec3(cs.control[first + 1]),
                     Vec3(cs.control[first + 2]), Vec3(cs.control[first + 3])}};
    Vec3 T = seg.derivative(h.u);
    const float len = glm::length(T);
    return len > 0 ? T / len : glm::normalize(glm::cross(dir, Vec3(0, 1, 0)) + Vec3(1e-3f));
  }

  /// The chiang material of hair `hair`: the scene's, or its sigma_a from the hair's
  /// own colour (a file's colours) by the reflectance inversion.
  Chiang hair_chiang(uint32_t hair, Vec3* albedo) const {
    const accel::CurveSet& cs = *in.curves;
    Chiang m = chiang->m;
    *albedo = chiang->albedo;
    if (hair < cs.hair_color.size() && cs.hair_color[hair].x >= 0) {
      m.sigma_a = sigma_a_from_reflectance(cs.hair_color[hair], sc.material.chiang.beta_n);
      *albedo = cs.hair_color[hair];
    }
    return m;
  }

  /// Every light's contribution through the chiang model at a fibre hit seen along
  /// `dir`; the R lobe's share also goes to `r_lobe`. Fills parts' visibility if asked.
  Vec3 chiang_direct(const Chiang& m, const FibreFrame& fr, const Vec3& x, const Vec3& dir,
                     uint32_t hair, const accel::Hit& h, Vec3* r_lobe, bool fill_parts) {
    const Vec3 wo = fr.to_local(-dir);
    Vec3 L(0);
    for (const scene::Light& l : sc.lights) {
      LightSample ls = sample_light(l, x);
      Vec3 lobes[kChiangLobes];
      chiang_lobes(m, fr.h, wo, fr.to_local(ls.L), lobes);
      const Vec3 f = lobes[0] + lobes[1] + lobes[2] + lobes[3];
      if (!(f.x + f.y + f.z > 0)) continue;
      const float v = hair_visibility(l, x, ls, hair, h);
      L += v * ls.intensity * f;
      if (r_lobe) *r_lobe += v * ls.intensity * lobes[0];
      if (fill_parts && parts) parts->visibility[size_t(&l - sc.lights.data())] = v;
    }
    return L;
  }

  /// The chiang model at a camera ray's fibre hit: ambient (render.ambient times the
  /// fibre's albedo), direct lighting, and render.bounces path-traced bounces.
  Vec3 shade_chiang(const accel::Hit& h, const Vec3& T, const Vec3& x, const Vec3& dir,
                    uint32_t hair) {
    const FibreFrame fr = fibre_frame(T, -dir, h.ng);
    Vec3 albedo;
    const Chiang m = hair_chiang(hair, &albedo);
    const Vec3 ambient = sc.render.ambient * albedo;
    if (parts) {
      parts->ambient = ambient, parts->tangent = T, parts->diffuse = parts->specular = Vec3(0);
      std::fill(parts->visibility.begin(), parts->visibility.end(), 0.0f);
    }
    Vec3 r_lobe(0);
    const Vec3 direct = chiang_direct(m, fr, x, dir, hair, h, &r_lobe, true);
    const Vec3 indirect = sc.render.bounces > 0 ? chiang_bounces(m, fr, h, dir) : Vec3(0);
    if (parts) parts->specular = r_lobe, parts->diffuse = direct - r_lobe + indirect;
    return ambient + direct + indirect;
  }

  /// Where a bounce ray leaves the fibre of hit h along wi: from the curve's centre
  /// at the hit, just past the tube of its radius there (so that a transmitted ray
  /// does not hit its own fibre's far side).
  Vec3 exit_point(const accel::Hit& h, const Vec3& T, const Vec3& wi) const {
    const Vec4 c = centre(h);
    const float sin_t = std::max(0.05f, std::sqrt(std::max(0.0f, 1 - sqr(glm::dot(wi, T)))));
    return Vec3(c) + wi * (1.02f * c.w / sin_t + 1e-5f * (1 + glm::length(Vec3(c))));
  }
  static float sqr(float x) { return x * x; }

  /// The curve's centre and radius (x y z r) at a fibre hit (for linear curves the
  /// cone's, which lies within the tolerance of the curve's).
  Vec4 centre(const accel::Hit& h) const {
    if (h.cone != UINT32_MAX) return in.accel->cone_centre(h);
    const accel::CurveSet& cs = *in.curves;
    const uint32_t f = cs.segment_first[h.prim];
    const float t = h.u, s = 1 - t;
    const float b[4] = {s * s * s, 3 * s * s * t, 3 * s * t * t, t * t * t};
    Vec4 c(0);
    for (int k = 0; k < 4; ++k) c += b[k] * cs.control[f + uint32_t(k)];
    return c;
  }

  /// A flat ribbon's hit made the round tube's it stands for: the ribbon's hit at x
  /// lies across the centre line; the tube's point facing the ray at the same offset
  /// across the fibre is where a round curve's hit would be. Sets h's normal to the
  /// tube's there (chiang's h follows from it as from a tube's) and returns the point,
  /// so that shadow rays start where a tube's do (from the ribbon, a radius further
  /// back, they would miss some neighbours a tube's rays cross and cross others).
  Vec3 as_tube_hit(accel::Hit& h, const Vec3& T, const Vec3& dir, const Vec3& x) const {
    const Vec4 c = centre(h);
    const FibreFrame fr = fibre_frame(T, -dir, T);  // the frame alone (no normal: h unused)
    const float off = c.w > 0 ? std::clamp(glm::dot(x - Vec3(c), fr.y) / c.w, -1.0f, 1.0f) : 0.0f;
    h.ng = off * fr.y + std::sqrt(std::max(0.0f, 1 - off * off)) * fr.z;
    return Vec3(c) + c.w * h.ng;
  }

  /// render.bounces bounces from a camera ray's fibre hit: each samples the chiang
  /// model (lobe, M_p, N_p), traces the ray and adds the direct light where it lands
  /// (another fibre, or the skin, where the path ends); Russian roulette after the
  /// first bounce. Random numbers keyed by (seed, pixel, sample): deterministic.
  Vec3 chiang_bounces(const Chiang& m0, const FibreFrame& fr0, const accel::Hit& h0,
                      const Vec3& dir0) {
    Rng rng(sc.seed, 0x626f756e6365ull /* "bounce" */, pixel, sample);
    Chiang m = m0;
    FibreFrame fr = fr0;
    accel::Hit h = h0;
    Vec3 dir = dir0, beta(1), L(0);
    for (int b = 0; b < sc.render.bounces; ++b) {
      const float u[4] = {rng.uniform(), rng.uniform(), rng.uniform(), rng.uniform()};
      const ChiangSample s = chiang_sample(m, fr.h, fr.to_local(-dir), u);
      if (!(s.pdf > 0)) break;
      beta *= s.weight;
      if (b > 0) {
        const float q = std::min(1.0f, std::max(beta.x, std::max(beta.y, beta.z)));
        if (rng.uniform() >= q) break;
        beta /= q;
      }
      const Vec3 wi = glm::normalize(fr.to_world(s.wi));
      const Vec3 o = exit_point(h, fr.x, wi);
      ++bounce_rays;
      auto next = in.accel->intersect(o, wi, 0.0f, INFINITY);
      if (!next) break;
      Vec3 x = o + next->t * wi;
      if (next->geom != 1) {  // the skin, lit directly (its ambient left out)
        Vec3 amb(0);
        const Vec3 skin = detail::shade_skin(
            *in.head, sc, *next, o, wi,
            [&](const scene::Light& l, const Vec3& p, const LightSample& ls) {
              return visibility(l, p, ls, UINT32_MAX);
            },
            &amb);
        L += beta * (skin - amb);
        break;
      }
      h = *next, dir = wi;
      const uint32_t hair = in.curves->segment_hair[h.prim];
      const Vec3 T = hit_tangent(h, dir);
      if (in.accel->flat_curves()) x = as_tube_hit(h, T, dir, x);
      fr = fibre_frame(T, -dir, h.ng);
      Vec3 albedo;
      m = hair_chiang(hair, &albedo);
      L += beta * chiang_direct(m, fr, x, dir, hair, h, nullptr, false);
    }
    return L;
  }

  Vec3 shade_head(const accel::Hit& h, const Vec3& org, const Vec3& dir) {
    if (parts) std::fill(parts->visibility.begin(), parts->visibility.end(), 0.0f);
    Vec3 ambient(0);
    Vec3 L = detail::shade_skin(
        *in.head, sc, h, org, dir,
        [&](const scene::Light& l, const Vec3& x, const LightSample& ls) {
          float v = visibility(l, x, ls, UINT32_MAX);
          if (parts) parts->visibility[size_t(&l - sc.lights.data())] = v;
          return v;
        },
        &ambient);
    if (parts)
      parts->ambient = ambient, parts->diffuse = L - ambient, parts->tangent = Vec3(0),
      parts->specular = Vec3(0);
    return L;
  }
};

}  // namespace

namespace {

/// Where each layer's channels start in a pixel, -1 for a layer not written.
struct LayerSlots {
  int diffuse = -1, specular = -1, ambient = -1, background = -1, shadow = -1, tangent = -1,
      group_id = -1, crypto = -1;
  bool any = false;
  explicit LayerSlots(const scene::Scene& sc) {
    int c = 6;
    for (scene::Layer l : sc.output.layers) {
      any = true;
      int* slot = nullptr;
      int width = 3;
      switch (l) {
        case scene::Layer::diffuse:
          slot = &diffuse;
          break;
        case scene::Layer::specular:
          slot = &specular;
          break;
        case scene::Layer::ambient:
          slot = &ambient;
          break;
        case scene::Layer::background:
          slot = &background;
          break;
        case scene::Layer::shadow:
          slot = &shadow, width = int(sc.lights.size());
          break;
        case scene::Layer::tangent:
          slot = &tangent;
          break;
        case scene::Layer::group_id:
          slot = &group_id, width = 1;
          break;
        case scene::Layer::cryptomatte:
          slot = &crypto, width = 2 * kCryptoRanks;
          break;
      }
      *slot = c;
      c += width;
    }
  }
};

/// A pixel's layer sums over its samples.
struct LayerSums {
  Vec3 diffuse{0}, specular{0}, ambient{0}, background{0}, tangent{0};
  std::vector<float> visibility;
  std::vector<std::pair<uint32_t, int>> groups;  ///< (group id, samples), few per pixel
  std::vector<std::pair<float, int>> crypto;     ///< (Cryptomatte id, samples)
  int hair_samples = 0;

  void reset(size_t lights) {
    *this = LayerSums();
    visibility.assign(lights, 0.0f);
  }
  void add(const Parts& p) {
    diffuse += p.diffuse, specular += p.specular, ambient += p.ambient;
    for (size_t k = 0; k < visibility.size(); ++k) visibility[k] += p.visibility[k];
  }
  void add_miss(const Vec3& bg) {
    background += bg;
    for (float& v : visibility) v += 1.0f;
  }
  void add_group(uint32_t id) {
    for (auto& g : groups)
      if (g.first == id) return void(++g.second);
    groups.push_back({id, 1});
  }
  void add_crypto(float id) {
    for (auto& c : crypto)
      if (c.first == id) return void(++c.second);
    crypto.push_back({id, 1});
  }
  /// The group most samples hit; ties go to the lower id; 0 for none.
  uint32_t majority() const {
    uint32_t best = 0;
    int count = 0;
    for (const auto& g : groups)
      if (g.second > count || (g.second == count && g.first < best))
        best = g.first, count = g.second;
    return best;
  }
  void write(const LayerSlots& s, float* p, int n) const {
    auto put = [&](int slot, const Vec3& v) {
      if (slot >= 0) p[slot] = v.x / n, p[slot + 1] = v.y / n, p[slot + 2] = v.z / n;
    };
    put(s.diffuse, diffuse);
    put(s.specular, specular);
    put(s.ambient, ambient);
    put(s.background, background);
    if (s.tangent >= 0 && hair_samples > 0) {
      const Vec3 t = tangent / float(hair_samples);
      p[s.tangent] = t.x, p[s.tangent + 1] = t.y, p[s.tangent + 2] = t.z;
    }
    if (s.shadow >= 0)
      for (size_t k = 0; k < visibility.size(); ++k) p[s.shadow + int(k)] = visibility[k] / n;
    if (s.group_id >= 0) p[s.group_id] = float(majority());
    if (s.crypto >= 0) {
      // Ranks by coverage, most first; equal coverage in the ids' bit order (deterministic).
      auto ranked = crypto;
      auto bits = [](float f) {
        uint32_t u;
        std::memcpy(&u, &f, 4);
        return u;
      };
      std::sort(ranked.begin(), ranked.end(), [&](const auto& a, const auto& b) {
        return a.second != b.second ? a.second > b.second : bits(a.first) < bits(b.first);
      });
      for (int k = 0; k < kCryptoRanks; ++k) {
        const bool has = size_t(k) < ranked.size();
        p[s.crypto + 2 * k] = has ? ranked[size_t(k)].first : 0.0f;
        p[s.crypto + 2 * k + 1] = has ? float(ranked[size_t(k)].second) / float(n) : 0.0f;
      }
    }
  }
};

}  // namespace

void warm_texel_shadows(const RenderInput& in, int stride) {
  const scene::Scene& sc = *in.scene;
  if (!in.texel_shadows || !sc.render.shadows || !in.curves) return;
  const PinholeCamera cam(sc.camera, sc.render.width, sc.render.height);
  struct None {};
  detail::for_each_sparse_pixel<None>(sc, stride, in.cancel, [&](int px, int py, None&) {
    const Vec3 dir = cam.direction(px + 0.5f, py + 0.5f);
    const auto h = in.accel->intersect(cam.eye, dir, 0.0f, INFINITY);
    if (!h || h->geom != 1) return;
    Shader shader{in, sc};
    const Vec3 x = cam.eye + h->t * dir;
    const uint32_t hair = in.curves->segment_hair[h->prim];
    for (const scene::Light& l : sc.lights)
      if (in.texel_shadows->cached(size_t(&l - sc.lights.data())))
        shader.hair_visibility(l, x, Shader::sample_light(l, x), hair, *h);
  });
}

Image render(const RenderInput& in, RenderStats* stats, bool progress_enabled) {
  const scene::Scene& sc = *in.scene;
  const int W = sc.render.width, H = sc.render.height, N = sc.render.spp;
  PinholeCamera cam(sc.camera, W, H);
  PixelSampler sampler(N, sc.render.filter_radius);
  const scene::PixelBounds region = sc.render.region();
  Image img = detail::region_image(region, W, H, render_channels(sc));
  const LayerSlots slots(sc);
  std::atomic<uint64_t> camera_rays{0}, shadow_rays{0};
  Progress progress("rendering", detail::tile_count(region), progress_enabled);
  auto t0 = std::chrono::steady_clock::now();
  const int threads = sc.render.threads;
  std::optional<ChiangShading> chiang;
  if (sc.material.hair_model == scene::HairModel::chiang) {
    const Chiang m = chiang_material(sc.material.chiang);
    chiang = ChiangShading{m, chiang_albedo(m)};
  }
  std::atomic<uint64_t> bounce_rays{0};
  for_each_tile(region, threads, &progress, in.cancel, [&](int x0, int y0, int x1, int y1) {
    Shader shader{in, sc};
    if (chiang) shader.chiang = &*chiang;
    Parts parts;
    LayerSums layers;
    if (slots.any) {
      parts.visibility.resize(sc.lights.size());
      shader.parts = &parts;
    }
    std::vector<Vec2> samples(N);
    std::vector<Vec3> dirs(N);
    std::vector<std::optional<accel::Hit>> hits_of(N);
    uint64_t rays = 0;
    for (int py = y0; py < y1; ++py)
      for (int px = x0; px < x1; ++px) {
        sampler.generate(sc.seed, px, py, W, samples.data());
        for (int k = 0; k < N; ++k) dirs[size_t(k)] = cam.direction(samples[k].x, samples[k].y);
        // The pixel's camera rays share the eye and nearly their direction: Embree
        // traverses them together, 16 at a time.
        for (int k = 0; k < N; k += 16)
          in.accel->intersect_packet(cam.eye, &dirs[size_t(k)], std::min(16, N - k),
                                     &hits_of[size_t(k)]);
        Vec3 sum(0);
        int hits = 0, hair_hits = 0;
        float zmin = INFINITY;
        if (slots.any) layers.reset(sc.lights.size());
        for (int k = 0; k < N; ++k) {
          const Vec3 dir = dirs[size_t(k)];
          ++rays;
          const std::optional<accel::Hit>& h = hits_of[size_t(k)];
          if (!h) {
            sum += sc.render.background;
            if (slots.any) layers.add_miss(sc.render.background);
            continue;
          }
          ++hits;
          zmin = std::min(zmin, h->t * glm::dot(dir, cam.forward));
          if (h->geom == 1) {
            ++hair_hits;
            shader.pixel = uint64_t(py) * uint64_t(W) + uint64_t(px), shader.sample = uint64_t(k);
            sum += shader.shade_hair(*h, cam.eye, dir);
            if (slots.any) {
              const uint32_t hair = in.curves->segment_hair[h->prim];
              layers.tangent += parts.tangent;
              ++layers.hair_samples;
              const uint32_t g = hair < in.hair_group.size() ? in.hair_group[hair] : 0;
              layers.add_group(g);
              if (!in.crypto_id.empty())
                layers.add_crypto(g > 0 && g + 1 < in.crypto_id.size() ? in.crypto_id[g]
                                                                       : in.crypto_id.back());
            }
          } else {
            sum += shader.shade_head(*h, cam.eye, dir);
            if (slots.any && !in.crypto_id.empty()) layers.add_crypto(in.crypto_id[0]);
          }
          if (slots.any) layers.add(parts);
        }
        float* p = img.pixel(px - region.x0, py - region.y0);
        Vec3 c = sum / float(N);
        p[0] = c.x, p[1] = c.y, p[2] = c.z;
        p[3] = float(hits) / N;
        p[4] = hits ? zmin : 0.0f;
        p[5] = float(hair_hits) / N;
        if (slots.any) layers.write(slots, p, N);
      }
    camera_rays += rays;
    shadow_rays += shader.shadow_rays;
    bounce_rays += shader.bounce_rays;
  });
  progress.finish();
  detail::finish_stats(stats, t0, camera_rays, shadow_rays);
  if (stats) stats->bounce_rays = bounce_rays;
  return img;
}

uint64_t trace_bare(const scene::Scene& sc, const accel::RenderScene& bare, double* seconds) {
  const int W = sc.render.width, H = sc.render.height, N = sc.render.spp;
  PinholeCamera cam(sc.camera, W, H);
  PixelSampler sampler(N, sc.render.filter_radius);
  Vec3 L = sc.lights.empty() ? Vec3(0, 1, 0) : sc.lights[0].direction;
  std::atomic<uint64_t> total{0};
  auto t0 = std::chrono::steady_clock::now();
  for_each_tile(
      sc.render.region(), sc.render.threads, nullptr, [&](int x0, int y0, int x1, int y1) {
        std::vector<Vec2> samples(N);
        std::vector<Vec3> dirs(N);
        std::vector<std::optional<accel::Hit>> hits(N);
        uint64_t rays = 0;
        for (int py = y0; py < y1; ++py)
          for (int px = x0; px < x1; ++px) {
            sampler.generate(sc.seed, px, py, W, samples.data());
            for (int k = 0; k < N; ++k) dirs[size_t(k)] = cam.direction(samples[k].x, samples[k].y);
            for (int k = 0; k < N; k += 16)  // as the renderer does
              bare.intersect_packet(cam.eye, &dirs[size_t(k)], std::min(16, N - k),
                                    &hits[size_t(k)]);
            for (int k = 0; k < N; ++k) {
              const Vec3 dir = dirs[size_t(k)];
              ++rays;
              const std::optional<accel::Hit>& h = hits[size_t(k)];
              if (!h) continue;
              Vec3 x = cam.eye + h->t * dir;
              ++rays;
              // Off the surface: a flat ribbon's Ng runs along the fibre, so back
              // toward the eye there.
              const Vec3 off = bare.flat_curves() && h->geom == 1 ? -dir : glm::normalize(h->ng);
              bare.occluded(x + 1e-4f * off, L, 1e-4f, INFINITY);
            }
          }
        total += rays;
      });
  if (seconds)
    *seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return total;
}

}  // namespace tressel::render
