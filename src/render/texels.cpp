#include "render/texels.h"

#include <tbb/parallel_for.h>

#include <atomic>
#include <chrono>
#include <cmath>

#include "core/progress.h"
#include "render/internal.h"

namespace tressel::render {

namespace {

/// The point's (u, v, s) in texel `k`, warm-started from *uvs; false if it lies outside.
bool locate(const hair::StraightTexel& tx, const Vec3& p, Vec3* uvs) {
  const float slack = 1e-4f;
  Vec3 x = *uvs;
  if (!hair::texel_inverse(tx, p, &x)) {
    x = Vec3(0.5f);
    if (!hair::texel_inverse(tx, p, &x)) return false;
  }
  *uvs = x;
  if (x.x < -slack || x.y < -slack || x.z < -slack || x.x > 1 + slack || x.y > 1 + slack ||
      x.z > 1 + slack) {
    *uvs = Vec3(0.5f);  // a poor start for the next step; begin again from the centre
    return false;
  }
  *uvs = glm::clamp(x, Vec3(0), Vec3(1));
  return true;
}

/// Marches a ray through its texels in depth order. `iv` are box stretches sorted
/// by entry; a texel is clipped exactly (hair::clip_texel) only when the march
/// reaches its box, so texels behind an opaque layer cost nothing. Between
/// consecutive ends of the exact stretches the set of texels the ray is inside is
/// fixed; that stretch is cut into equal steps no longer than the smallest active
/// texel's width / steps, and at each step's midpoint p `visit(texel, uvs, p)` is called
/// for every texel that holds it, then `step_end(t, dt)`, which returns false to stop.
template <class Visit, class StepEnd>
void march_intervals(const hair::TexelSet& ts, const std::vector<accel::TexelInterval>& iv,
                     const Vec3& org, const Vec3& dir, float steps, TexelIntegrator::Scratch& s,
                     Visit&& visit, StepEnd&& step_end) {
  using Span = TexelIntegrator::Scratch::Span;
  if (iv.empty()) return;
  s.uvs.assign(iv.size(), Vec3(0.5f));
  s.ready.clear();
  s.active.clear();
  const float dir_len = glm::length(dir);
  size_t next = 0;  // the first box not yet clipped
  float a = iv[0].t0;
  for (;;) {
    while (next < iv.size() && iv[next].t0 <= a) {
      float t0, t1;
      if (hair::clip_texel(ts.texels[iv[next].texel], org, dir, iv[next].t0, iv[next].t1, &t0, &t1))
        s.ready.push_back({int(next), t0, t1});
      ++next;
    }
    for (size_t r = 0; r < s.ready.size();)
      if (s.ready[r].t0 <= a) {
        s.active.push_back(s.ready[r]);
        s.ready[r] = s.ready.back();
        s.ready.pop_back();
      } else {
        ++r;
      }
    float b = next < iv.size() ? iv[next].t0 : INFINITY;
    for (const Span& r : s.ready) b = std::min(b, r.t0);
    for (const Span& l : s.active) b = std::min(b, l.t1);
    if (!(b < INFINITY)) return;  // nothing left on the ray
    if (!s.active.empty() && b > a) {
      float h = INFINITY;
      for (const Span& l : s.active) h = std::min(h, ts.width[iv[size_t(l.index)].texel] / steps);
      h /= dir_len;  // world length to ray parameter
      const int n = std::max(1, int(std::ceil((b - a) / h)));
      const float dt = (b - a) / float(n);
      for (int j = 0; j < n; ++j) {
        const float t = a + (j + 0.5f) * dt;
        const Vec3 p = org + t * dir;
        for (const Span& l : s.active) {
          const uint32_t k = iv[size_t(l.index)].texel;
          if (locate(ts.texels[k], p, &s.uvs[size_t(l.index)])) visit(k, s.uvs[size_t(l.index)], p);
        }
        if (!step_end(t, dt * dir_len)) return;
      }
    }
    a = b;
    s.active.erase(
        std::remove_if(s.active.begin(), s.active.end(), [&](const Span& l) { return l.t1 <= a; }),
        s.active.end());
  }
}

inline float sin_between(const Vec3& unit_dir, const Vec3& T) {
  float c = glm::dot(unit_dir, T);
  return std::sqrt(std::max(0.0f, 1.0f - c * c));
}

}  // namespace

TexelIntegrator::TexelIntegrator(const TexelInput& in, bool progress_enabled) : in_(in) {
  const scene::Scene& sc = *in.scene;
  grid_ = std::max(1, sc.render.texel.light_samples);
  cache_slot_.assign(sc.lights.size(), -1);
  if (sc.render.shadows)
    for (size_t l = 0; l < sc.lights.size(); ++l)
      if (sc.lights[l].shadows) cache_slot_[l] = slots_++;
  const size_t per_texel = size_t(slots_) * grid_ * grid_ * grid_;
  const size_t n = in.texels->size();
  cache_.assign(n * per_texel, 1.0f);
  if (!slots_ || !n) return;
  auto t0 = std::chrono::steady_clock::now();
  const size_t chunk = 64;
  const size_t chunks = (n + chunk - 1) / chunk;
  Progress progress("light cache", int64_t(chunks), progress_enabled);
  tbb::task_arena arena(sc.render.threads > 0 ? sc.render.threads : tbb::task_arena::automatic);
  arena.execute([&] {
    tbb::parallel_for(size_t(0), chunks, [&](size_t c) {
      Scratch scratch;
      for (size_t k = c * chunk; k < std::min(n, (c + 1) * chunk); ++k) {
        const hair::StraightTexel& tx = in.texels->texels[k];
        const float footprint = in.texels->width[k] / float(grid_);
        float* out = &cache_[k * per_texel];
        for (size_t l = 0; l < sc.lights.size(); ++l) {
          if (cache_slot_[l] < 0) continue;
          float* slot = out + size_t(cache_slot_[l]) * grid_ * grid_ * grid_;
          for (int i = 0; i < grid_ * grid_ * grid_; ++i) {
            Vec3 uvs((i % grid_ + 0.5f) / grid_, ((i / grid_) % grid_ + 0.5f) / grid_,
                     (i / (grid_ * grid_) + 0.5f) / grid_);
            Vec3 x = hair::texel_point(tx, uvs);
            detail::LightSample ls = detail::sample_light(sc.lights[l], x);
            slot[i] = transmittance(x, ls.L, 0.0f, ls.tfar, scratch, footprint);
          }
        }
      }
      progress.advance();
    });
  });
  progress.finish();
  cache_seconds_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

float TexelIntegrator::cached_visibility(uint32_t texel, int slot, const Vec3& uvs) const {
  const int g = grid_;
  const float* c = &cache_[(size_t(texel) * slots_ + size_t(slot)) * g * g * g];
  // Trilinear on the cell-centred grid, clamped at the texel's faces.
  float f[3];
  int i0[3], i1[3];
  for (int a = 0; a < 3; ++a) {
    float x = std::clamp(uvs[a] * g - 0.5f, 0.0f, float(g - 1));
    i0[a] = std::min(int(x), g - 1);
    i1[a] = std::min(i0[a] + 1, g - 1);
    f[a] = x - i0[a];
  }
  auto at = [&](int x, int y, int z) { return c[(z * g + y) * g + x]; };
  float r = 0;
  for (int corner = 0; corner < 8; ++corner) {
    int x = corner & 1 ? i1[0] : i0[0], y = corner & 2 ? i1[1] : i0[1],
        z = corner & 4 ? i1[2] : i0[2];
    float w = (corner & 1 ? f[0] : 1 - f[0]) * (corner & 2 ? f[1] : 1 - f[1]) *
              (corner & 4 ? f[2] : 1 - f[2]);
    r += w * at(x, y, z);
  }
  return r;
}

double TexelIntegrator::optical_depth(const std::vector<accel::TexelInterval>& iv, const Vec3& org,
                                      const Vec3& dir, float steps, float footprint, Scratch& s,
                                      double max_depth) const {
  const hair::TexelSet& ts = *in_.texels;
  const Vec3 unit = glm::normalize(dir);
  double tau = 0, sigma = 0;
  march_intervals(
      ts, iv, org, dir, steps, s,
      [&](uint32_t k, const Vec3& uvs, const Vec3&) {
        hair::TexelSample smp = ts.sample(k, uvs, footprint);
        sigma += smp.extinction * sin_between(unit, smp.tangent);
      },
      [&](float, float dl) {
        tau += sigma * dl;
        sigma = 0;
        return tau < max_depth;
      });
  return tau;
}

float TexelIntegrator::transmittance(const Vec3& org, const Vec3& dir, float tnear, float tfar,
                                     Scratch& s, float footprint) const {
  if (in_.head_scene->occluded(org, dir, tnear, tfar)) return 0.0f;
  in_.texel_scene->gather(org, dir, tnear, tfar, &s.intervals);
  if (s.intervals.empty()) return 1.0f;
  // Each fibre crossed passes 1 - opacity of the light, as in the strand renderer, so one
  // unit of fibre optical depth attenuates by -log(1 - opacity). Like the strand shadow
  // rays, stop once less than 1e-3 gets through (the result is then 0).
  const double per_fibre =
      -std::log(std::max(1e-6, 1.0 - double(in_.scene->material.hair.opacity)));
  if (per_fibre <= 0) return 1.0f;
  const double max_depth = -std::log(1e-3) / per_fibre;
  double tau =
      optical_depth(s.intervals, org, dir, in_.scene->render.texel.steps, footprint, s, max_depth);
  return tau >= max_depth ? 0.0f : float(std::exp(-per_fibre * tau));
}

TexelIntegrator::Radiance TexelIntegrator::march(const Vec3& org, const Vec3& dir, float tfar,
                                                 float pixel_angle, float steps, Scratch& s) const {
  const hair::TexelSet& ts = *in_.texels;
  const scene::Scene& sc = *in_.scene;
  Radiance r;
  in_.texel_scene->gather(org, dir, 0.0f, tfar, &s.intervals);
  if (s.intervals.empty()) return r;
  const Vec3 unit = glm::normalize(dir);
  const float dir_len = glm::length(dir);
  double T = 1;
  float sigma = 0;
  Vec3 emitted(0);
  float t_here = 0;
  march_intervals(
      ts, s.intervals, org, dir, steps, s,
      [&](uint32_t k, const Vec3& uvs, const Vec3& x) {
        const float footprint = t_here * dir_len * pixel_angle;
        hair::TexelSample smp = ts.sample(k, uvs, footprint);
        float sk = smp.extinction * sin_between(unit, smp.tangent);
        if (!(sk > 0)) return;
        scene::KajiyaKay m = sc.material.hair;
        if (ts.color[smp.volume].x >= 0) m.color = ts.color[smp.volume];
        Vec3 S = sc.render.ambient * m.color;
        for (size_t l = 0; l < sc.lights.size(); ++l) {
          detail::LightSample ls = detail::sample_light(sc.lights[l], x);
          Vec3 f = kajiya_kay(m, smp.tangent, ls.L, unit);
          if (f.x + f.y + f.z <= 0) continue;
          float v = cache_slot_[l] >= 0 ? cached_visibility(k, cache_slot_[l], uvs) : 1.0f;
          S += v * ls.intensity * f;
        }
        sigma += sk;
        emitted += sk * S;
      },
      [&](float t, float dl) {
        t_here = t;
        if (sigma > 0) {
          double a = 1.0 - std::exp(-double(sigma) * dl);
          r.L += float(T * a) * (emitted / sigma);
          T *= 1.0 - a;
          if (r.depth == 0 && T < 0.5) r.depth = t;
        }
        sigma = 0;
        emitted = Vec3(0);
        return T > 1e-3;  // as the strand shadow rays: what is left behind is negligible
      });
  r.transmittance = float(T);
  return r;
}

Image TexelIntegrator::render(RenderStats* stats, bool progress_enabled) const {
  const scene::Scene& sc = *in_.scene;
  const int W = sc.render.width, H = sc.render.height, N = sc.render.spp;
  PinholeCamera cam(sc.camera, W, H);
  detail::PixelSampler sampler(N, sc.render.filter_radius);
  const float pixel_angle = 2.0f * std::tan(radians(sc.camera.fov_y) * 0.5f) / float(H);
  Image img(W, H, {"R", "G", "B", "A", "Z", "coverage"});
  std::atomic<uint64_t> camera_rays{0}, shadow_rays{0};
  const int tiles = ((W + 15) / 16) * ((H + 15) / 16);
  Progress progress("rendering texels", tiles, progress_enabled);
  auto t0 = std::chrono::steady_clock::now();
  detail::for_each_tile(W, H, sc.render.threads, &progress, [&](int x0, int y0, int x1, int y1) {
    Scratch scratch;
    std::vector<Vec2> samples(N);
    uint64_t rays = 0, shadows = 0;
    for (int py = y0; py < y1; ++py)
      for (int px = x0; px < x1; ++px) {
        sampler.generate(sc.seed, px, py, W, samples.data());
        Vec3 sum(0);
        float alpha = 0, coverage = 0, zmin = INFINITY;
        for (int k = 0; k < N; ++k) {
          Vec3 dir = cam.direction(samples[k].x, samples[k].y);
          ++rays;
          auto h = in_.head_scene->intersect(cam.eye, dir, 0.0f, INFINITY);
          Radiance rad =
              march(cam.eye, dir, h ? h->t : INFINITY, pixel_angle, sc.render.texel.steps, scratch);
          sum += rad.L;
          coverage += 1 - rad.transmittance;
          float depth = rad.depth > 0 ? rad.depth : h ? h->t : 0.0f;
          if (depth > 0) zmin = std::min(zmin, depth * glm::dot(dir, cam.forward));
          if (h) {
            alpha += 1;
            if (rad.transmittance > 0)
              sum += rad.transmittance *
                     detail::shade_skin(
                         *in_.head, sc, *h, cam.eye, dir,
                         [&](const scene::Light& l, const Vec3& x, const detail::LightSample& ls) {
                           if (!sc.render.shadows || !l.shadows) return 1.0f;
                           ++shadows;
                           return transmittance(x, ls.L, 0.0f, ls.tfar, scratch);
                         });
          } else {
            alpha += 1 - rad.transmittance;
            sum += rad.transmittance * sc.render.background;
          }
        }
        float* p = img.pixel(px, py);
        Vec3 c = sum / float(N);
        p[0] = c.x, p[1] = c.y, p[2] = c.z;
        p[3] = alpha / N;
        p[4] = std::isfinite(zmin) ? zmin : 0.0f;
        p[5] = coverage / N;
      }
    camera_rays += rays;
    shadow_rays += shadows;
  });
  progress.finish();
  detail::finish_stats(stats, t0, camera_rays, shadow_rays);
  return img;
}

}  // namespace tressel::render
