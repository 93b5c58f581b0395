// Internals the integrators share (strands and texels): pixel sampling, the tile
// loop and light sampling. Not part of the render module's interface.
#pragma once

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <utility>
#include <vector>

#include "accel/accel.h"
#include "core/cancel.h"
#include "core/mesh.h"
#include "core/progress.h"
#include "core/rng.h"
#include "render/render.h"
#include "scene/scene.h"

namespace tressel::render::detail {

/// Camera sample k of n in pixel (px, py): stratified (jittered grid when n is a
/// square, Latin hypercube otherwise), then warped by the tent filter.
struct PixelSampler {
  int n, grid;
  float radius;
  PixelSampler(int spp, float filter_radius) : n(spp), radius(filter_radius) {
    grid = int(std::lround(std::sqrt(double(spp))));
    if (grid * grid != spp) grid = 0;
  }
  static float tent(float x) { return x < 0.5f ? std::sqrt(2 * x) - 1 : 1 - std::sqrt(2 - 2 * x); }
  void generate(uint64_t seed, int px, int py, int width, Vec2* out) const {
    Rng rng(seed, 0x706978656cull /* "pixel" */, uint64_t(py) * uint64_t(width) + uint64_t(px));
    if (grid) {
      for (int k = 0; k < n; ++k) {
        float sx = (k % grid + rng.uniform()) / grid, sy = (k / grid + rng.uniform()) / grid;
        out[k] = Vec2(sx, sy);
      }
    } else {
      for (int k = 0; k < n; ++k) out[k] = Vec2((k + rng.uniform()) / n, 0);
      // Shuffle the y strata (Fisher-Yates) so x and y strata are independent.
      std::vector<int> perm(n);
      for (int k = 0; k < n; ++k) perm[k] = k;
      for (int k = n - 1; k > 0; --k) std::swap(perm[k], perm[rng.next_u64() % uint64_t(k + 1)]);
      for (int k = 0; k < n; ++k) out[k].y = (perm[k] + rng.uniform()) / n;
    }
    for (int k = 0; k < n; ++k)
      out[k] = Vec2(px + 0.5f + radius * tent(out[k].x), py + 0.5f + radius * tent(out[k].y));
  }
};

/// The 16 x 16 tiles of `region` (pixel bounds of the frame), over TBB; f(x0, y0,
/// x1, y1) gets each tile's frame pixels [x0, x1) x [y0, y1). With `cancel` given
/// and set, the tiles not yet begun are skipped and Cancelled is thrown once the
/// running ones finish.
template <class F>
inline void for_each_tile(const scene::PixelBounds& region, int threads, Progress* progress,
                          const CancelFlag* cancel, F&& f) {
  const int T = 16;
  const int tx = (region.width() + T - 1) / T, ty = (region.height() + T - 1) / T;
  tbb::task_arena arena(threads > 0 ? threads : tbb::task_arena::automatic);
  arena.execute([&] {
    tbb::parallel_for(
        tbb::blocked_range<int>(0, tx * ty, 1),
        [&](const tbb::blocked_range<int>& r) {
          for (int t = r.begin(); t != r.end(); ++t) {
            if (is_cancelled(cancel)) return;
            int x0 = region.x0 + (t % tx) * T, y0 = region.y0 + (t / tx) * T;
            f(x0, y0, std::min(x0 + T, region.x1), std::min(y0 + T, region.y1));
            if (progress) progress->advance();
          }
        },
        tbb::simple_partitioner());
  });
  check_cancel(cancel);
}

template <class F>
inline void for_each_tile(const scene::PixelBounds& region, int threads, Progress* progress,
                          F&& f) {
  for_each_tile(region, threads, progress, nullptr, std::forward<F>(f));
}

/// A sparse pass over the render's region before the render: the pixels `stride` apart
/// in x and y (from stride / 2 in), over for_each_tile (no progress line); f(px, py,
/// scratch) with one default-constructed Scratch per tile.
template <class Scratch, class F>
inline void for_each_sparse_pixel(const scene::Scene& sc, int stride, const CancelFlag* cancel,
                                  F&& f) {
  const scene::PixelBounds region = sc.render.region();
  const int s = std::max(1, stride);
  for_each_tile(region, sc.render.threads, nullptr, cancel, [&](int x0, int y0, int x1, int y1) {
    Scratch scratch;
    for (int py = y0; py < y1; ++py) {
      if ((py - region.y0) % s != s / 2) continue;
      for (int px = x0; px < x1; ++px)
        if ((px - region.x0) % s == s / 2) f(px, py, scratch);
    }
  });
}

/// The number of tiles for_each_tile visits in `region`.
inline int tile_count(const scene::PixelBounds& region) {
  return ((region.width() + 15) / 16) * ((region.height() + 15) / 16);
}

/// The film of `region` in a width x height frame: its pixels are the region's
/// (pixel(px - region.x0, py - region.y0)), its data window is the region.
inline Image region_image(const scene::PixelBounds& region, int width, int height,
                          std::vector<std::string> channels) {
  Image img(region.width(), region.height(), std::move(channels));
  img.x = region.x0, img.y = region.y0;
  img.full_width = width, img.full_height = height;
  return img;
}

/// Fills `stats` (if given) at the end of a render that began at t0.
inline void finish_stats(RenderStats* stats, std::chrono::steady_clock::time_point t0,
                         uint64_t camera_rays, uint64_t shadow_rays) {
  if (!stats) return;
  stats->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  stats->camera_rays = camera_rays;
  stats->shadow_rays = shadow_rays;
}

/// Direction to the light, its unoccluded irradiance scale, and the shadow ray's extent.
struct LightSample {
  Vec3 L, intensity;
  float tfar;
};

inline LightSample sample_light(const scene::Light& l, const Vec3& x) {
  if (l.type == scene::LightType::directional)
    return {l.direction, l.color * l.intensity, INFINITY};
  Vec3 d = l.position - x;
  float dist = glm::length(d);
  return {d / dist, l.color * (l.intensity / std::max(dist * dist, 1e-8f)), dist * (1 - 1e-4f)};
}

/// Lambert skin at a head hit, lit by every light; `visibility(light, shadow_origin,
/// light_sample)` says how much of each light arrives (it is asked only for lights
/// the skin faces). With `ambient`, that term of the result is also stored there.
template <class Visibility>
Vec3 shade_skin(const TriMesh& mesh, const scene::Scene& sc, const accel::Hit& h, const Vec3& org,
                const Vec3& dir, Visibility&& visibility, Vec3* ambient = nullptr) {
  const auto& tri = mesh.triangles[h.prim];
  Vec3 ng = glm::normalize(h.ng);
  if (glm::dot(ng, dir) > 0) ng = -ng;
  Vec3 n = ng;
  if (mesh.normals.size() == mesh.positions.size()) {
    n = glm::normalize((1 - h.u - h.v) * mesh.normals[tri[0]] + h.u * mesh.normals[tri[1]] +
                       h.v * mesh.normals[tri[2]]);
    if (glm::dot(n, ng) < 0) n = -n;
  }
  Vec3 x = org + h.t * dir;
  Vec3 shadow_org = x + ng * (1e-4f * (1.0f + glm::length(x)));
  const Vec3& albedo = mesh.face_colors.empty() ? sc.material.skin.color : mesh.face_colors[h.prim];
  Vec3 L_out = sc.render.ambient * albedo;
  if (ambient) *ambient = L_out;
  for (const scene::Light& l : sc.lights) {
    LightSample ls = sample_light(l, x);
    float c = glm::dot(n, ls.L);
    if (c <= 0) continue;
    L_out += visibility(l, shadow_org, ls) * c * ls.intensity * albedo;
  }
  return L_out;
}

}  // namespace tressel::render::detail
