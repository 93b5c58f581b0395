#include "still/still.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdarg>
#include <cstdio>

#include "core/error.h"
#include "hair/texel.h"
#include "raster/raster.h"
#include "render/render.h"
#include "render/texels.h"

namespace tressel::still {

namespace {

std::string format(const char* fmt, ...) __attribute__((format(printf, 1, 2)));
std::string format(const char* fmt, ...) {
  char buf[512];
  va_list ap;
  va_start(ap, fmt);
  std::vsnprintf(buf, sizeof buf, fmt, ap);
  va_end(ap);
  return buf;
}

/// A colour per group (golden-angle hues), for pictures of the grouping.
Vec3 group_color(size_t g) {
  float h = std::fmod(0.61803398875f * float(g) + 0.1f, 1.0f) * 6.0f;
  float x = 1.0f - std::fabs(std::fmod(h, 2.0f) - 1.0f);
  Vec3 c = h < 1   ? Vec3(1, x, 0)
           : h < 2 ? Vec3(x, 1, 0)
           : h < 3 ? Vec3(0, 1, x)
           : h < 4 ? Vec3(0, x, 1)
           : h < 5 ? Vec3(x, 0, 1)
                   : Vec3(1, 0, x);
  return 0.15f + 0.7f * c;
}

void ray_stats(Result& r, const render::RenderStats& s) {
  r.render_seconds = s.seconds;
  r.camera_rays = s.camera_rays;
  r.shadow_rays = s.shadow_rays;
}

/// The scalp as a triangle mesh, each group's quads in its colour (a
/// checkerboard inside each group shows its array), NoHair quads dark, the rest pale.
TriMesh scalp_mesh(const scalp::Scalp& s) {
  TriMesh m;
  m.positions = s.positions;
  std::vector<int> parity(s.sphere.quads.size(), 0);
  for (const auto& g : s.groups)
    for (int r = 0; r < g.rows; ++r)
      for (int c = 0; c < g.cols; ++c) parity[g.quad(r, c)] = (r + c) & 1;
  for (uint32_t q = 0; q < s.sphere.quads.size(); ++q) {
    const auto& v = s.sphere.quads[q];
    bool grows = std::binary_search(s.hair_quads.begin(), s.hair_quads.end(), q);
    Vec3 c = s.quad_group[q] < 0 ? Vec3(0.8f)
             : grows             ? group_color(size_t(s.quad_group[q]))
                                 : Vec3(0.08f);
    bool bald = false;
    for (uint32_t x : v) bald |= s.no_hair[x] != 0;
    if (s.quad_group[q] < 0 && bald) c = Vec3(0.08f);
    if (parity[q]) c *= 0.8f;
    m.triangles.push_back({v[0], v[1], v[2]});
    m.triangles.push_back({v[0], v[2], v[3]});
    m.face_colors.push_back(c);
    m.face_colors.push_back(c);
  }
  m.compute_normals();
  return m;
}

}  // namespace

Image scalp_picture(const scene::Scene& sc, const scalp::Scalp& s, accel::Device& device) {
  TriMesh m = scalp_mesh(s);
  accel::RenderScene rs(device, &m, nullptr, {});
  scene::Scene view = sc;
  view.render.shadows = false;
  return render::render({&view, &m, nullptr, &rs}, nullptr, false);
}

Result render(const scene::Scene& sc, const scene::Model& model, accel::Device& device,
              bool progress) {
  Result r;
  auto t0 = std::chrono::steady_clock::now();
  auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  render::RenderStats rs;
  switch (sc.render.mode) {
    case scene::RenderMode::strands: {
      accel::CurveSet curves =
          render::make_curve_set(model.strands, sc.material.hair.opacity, sc.render.curve_splits);
      accel::RenderScene scene(device, &model.head, &curves, {});
      r.prepare_seconds = elapsed();
      r.image = render::render({&sc, &model.head, &curves, &scene}, &rs, progress);
      ray_stats(r, rs);
      r.stats.push_back({"curve segments", format("%zu (%zu in the BVH)", model.strands.segments(),
                                                  curves.segment_first.size())});
      r.stats.push_back({"BVH build", format("%.3f s", scene.build_seconds())});
      break;
    }
    case scene::RenderMode::texels: {
      if (model.styled.volumes.empty())
        throw InputError(sc.source +
                         ": /render/mode: \"texels\" needs curly volumes, and this scene's hair "
                         "comes from a file (use \"strands\" or \"raster\")");
      const scene::TexelSettings& t = sc.render.texel;
      hair::TexelSet texels = hair::make_texel_set(model.styled, model.strands, sc.hair,
                                                   {t.tolerance, t.density_resolution});
      accel::RenderScene head(device, &model.head, nullptr, {});
      accel::TexelScene scene(device, texels.bounds);
      render::TexelIntegrator integrator({&sc, &model.head, &texels, &head, &scene}, progress);
      r.prepare_seconds = elapsed();
      r.image = integrator.render(&rs, progress);
      ray_stats(r, rs);
      const int m = texels.density.empty() ? 0 : texels.density[0].size;
      r.stats.push_back({"straight texels", format("%zu (tolerance %g), %d x %d density maps",
                                                   texels.size(), t.tolerance, m, m)});
      r.stats.push_back(
          {"BVH build", format("%.3f s", head.build_seconds() + scene.build_seconds())});
      r.stats.push_back({"light cache", format("%.3f s (%d^3 points per texel and shadowed light)",
                                               integrator.cache_seconds(), t.light_samples)});
      r.stats.push_back({"march", format("%g steps per texel width", t.steps)});
      break;
    }
    case scene::RenderMode::raster: {
      raster::RasterStats s;
      r.image = raster::render({&sc, &model.head, &model.strands}, &s, progress);
      r.render_seconds = s.draw_seconds;
      r.prepare_seconds = s.context_seconds + s.tessellate_seconds;
      r.stats.push_back({"OpenGL", s.renderer + ", " + s.version});
      r.stats.push_back(
          {"antialiasing", format("%d samples = %dx multisampling x %d jittered passes",
                                  s.msaa_samples * s.passes, s.msaa_samples, s.passes)});
      r.stats.push_back(
          {"prisms", format("%zu rings, %zu triangles with the head", s.hair_rings, s.triangles)});
      r.stats.push_back({"shadows", "none (the raster reference has no shadow map)"});
      r.stats.push_back({"GL context", format("%.3f s", s.context_seconds)});
      r.stats.push_back({"tessellation", format("%.3f s", s.tessellate_seconds)});
      break;
    }
  }
  r.stats.push_back({"render", format("%.3f s", r.render_seconds)});
  if (r.camera_rays)
    r.stats.push_back(
        {"rays", format("%llu camera + %llu shadow = %.2f Mrays/s",
                        (unsigned long long)r.camera_rays, (unsigned long long)r.shadow_rays,
                        r.render_seconds > 0
                            ? double(r.camera_rays + r.shadow_rays) / r.render_seconds * 1e-6
                            : 0.0)});
  return r;
}

}  // namespace tressel::still
