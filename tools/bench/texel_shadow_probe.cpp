// tools/bench: where the texels' shadows part from the fibres'. For the visible strand
// at each pixel centre of one 32 x 32 tile, the first shadowed light's visibility read
// three ways: through the fibres (the strand renderer's shadow ray), by a texel march
// from the strand's point, and from the light cache at the strand's (u, v, t) (what
// render.shadows "texels" reads). Also the hairs the fibres' ray crosses and the
// texels' expected crossings, each split into the strand's own volume and the others;
// and the own volume's crossings marched in the curly volume's own coordinates (not
// the straight texels'), with a stretch next to the strand skipped (its neighbours keep
// apart), and the visibility they give with the texels' other volumes (and with the
// own volume's crossings exactly as the fibre shadow ray counted them, and as counted
// among the volume's hairs in its cross-section at the strand's t).
// A diagnostic for docs/TEXELS.md ("What is left"); it prints figures, asserts nothing.
//
// With "camera" after SIZE it follows the camera rays instead: at each pixel centre of
// the tile, the distinct hairs the ray crosses through the fibres (to the head) against
// the texels' expected crossings along it (their optical depth), split at volume t 0.2
// (the roots), and the strands' coverage (the ray meets a fibre) against the texels',
// also binned by the texels' depth on the ray (the coverage law the texels assume,
// 1 - exp(-kCameraCoverage depth), against the fibres'). X Y "frame frame": every
// pixel centre of the frame that meets hair.
//
//   tressel_texel_shadow_probe SCENE.json X Y [SIZE [camera]]   (the tile at (X, Y) of SIZE^2)
//   tressel_texel_shadow_probe SCENE.json frame frame SIZE camera
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <set>
#include <string>

#include "accel/accel.h"
#include "core/error.h"
#include "hair/texel.h"
#include "render/render.h"
#include "render/texels.h"
#include "scene/model.h"
#include "scene/scene.h"

using namespace tressel;

namespace {

/// The curly volume's own fibre terms at (u, v, t) of texel volume vi (as
/// hair::TexelSet::fibre_terms computes them, from the volume rather than a texel):
/// its Jacobian, the unit fibre direction, the hairs per world area across the fibres
/// and the fibre width 2 r alive.
struct VolumePoint {
  glm::mat3 J;  ///< columns Pu, Pv, Pt
  Vec3 T;
  float rho = 0, width = 0;
};

bool volume_point(const hair::TexelSet& ts, uint32_t vi, const Vec2& uv, float t,
                  VolumePoint* out) {
  const CurlyVolume& vol = ts.volumes[vi];
  const Vec3 Pu = vol.eval(1, uv.y, t) - vol.eval(0, uv.y, t);
  const Vec3 Pv = vol.eval(uv.x, 1, t) - vol.eval(uv.x, 0, t);
  const Vec3 Pt = vol.tangent(uv.x, uv.y, t);
  const float lt = glm::length(Pt);
  out->J = glm::mat3(Pu, Pv, Pt);
  if (!(lt > 0) || !(std::fabs(glm::determinant(out->J)) > 0)) return false;
  out->T = Pt / lt;
  const float r = ts.root_radius + (ts.tip_radius - ts.root_radius) * t;
  const float alive = ts.ends[vi].alive(uv.x, uv.y, t);
  const float hairs = vi < ts.volume_hairs.size() ? float(ts.volume_hairs[vi]) : 0.0f;
  const float area = std::max(
      {std::fabs(glm::dot(glm::cross(Pu, Pv), out->T)), hairs * alive * 4 * r * r, 1e-12f});
  out->rho = ts.density[vi].at(0)(uv.x, uv.y) / area;
  out->width = 2 * r * alive;
  return true;
}

float sin_to(const Vec3& L, const Vec3& T) {
  const float c = glm::dot(L, T);
  return std::sqrt(std::max(0.0f, 1 - c * c));
}

/// The own volume's expected crossings from (u, v, t) of texel volume vi toward L,
/// marched in the curly volume's own coordinates (Euler steps of the parameter path
/// d(u, v, t)/ds = J^-1 L, J re-evaluated every step) until the path leaves the volume
/// (its length to *exit); the first `exclusion` / sqrt(rho) of the path's length across
/// the fibres is skipped (a hair's neighbours keep apart by about 1 / sqrt(rho)).
double own_crossings(const hair::TexelSet& ts, uint32_t vi, Vec2 uv, float t, const Vec3& L,
                     float exclusion, float* exit = nullptr) {
  double depth = 0, across = 0, along = 0;
  VolumePoint q;
  for (int k = 0; k < 4000; ++k) {
    if (exit) *exit = float(along);
    if (uv.x < 0 || uv.x > 1 || uv.y < 0 || uv.y > 1 || t < 0 || t > 1) break;
    if (!volume_point(ts, vi, uv, t, &q)) break;
    const float sn = sin_to(L, q.T);
    const float ds = 0.02f * std::min(glm::length(q.J[0]), glm::length(q.J[1]));
    const float skip = q.rho > 0 ? exclusion / std::sqrt(q.rho) : 0.0f;
    if (across >= skip) depth += double(q.rho * q.width * sn * ds);
    across += sn * ds;
    along += ds;
    const Vec3 d = glm::inverse(q.J) * (ds * L);  // the parameters' change over ds
    uv += Vec2(d.x, d.y), t += d.z;
  }
  return depth;
}

/// The same, linearized at the start: the parameter path is the straight line
/// (u, v, t) + s J^-1 L to where it leaves the volume, the extinction the start's.
double own_crossings_linear(const hair::TexelSet& ts, uint32_t vi, Vec2 uv, float t, const Vec3& L,
                            float exclusion) {
  VolumePoint q;
  if (!volume_point(ts, vi, uv, t, &q)) return 0;
  const Vec3 d = glm::inverse(q.J) * L, x(uv, t);
  float s_exit = INFINITY;
  for (int a = 0; a < 3; ++a) {
    if (d[a] > 0) s_exit = std::min(s_exit, (1 - x[a]) / d[a]);
    if (d[a] < 0) s_exit = std::min(s_exit, -x[a] / d[a]);
  }
  if (!(s_exit < INFINITY)) return 0;
  const float across = s_exit * sin_to(L, q.T);
  const float skip = q.rho > 0 ? exclusion / std::sqrt(q.rho) : 0.0f;
  return double(q.rho * q.width * std::max(0.0f, across - skip));
}

/// The own volume's hairs that a line from p toward L crosses, counted in the volume's
/// cross-section at t (the hairs locally straight and parallel to the fibre direction
/// there): those alive at t, other than `self`, whose axis passes within their radius
/// of the line, ahead of p.
int own_crossings_in_section(const scene::Model& model, const std::vector<uint32_t>& hairs,
                             uint32_t self, const Vec3& p, const Vec2& uv, float t, const Vec3& L,
                             float root_radius, float tip_radius) {
  const CurlyVolume& vol = model.styled.volumes[model.strands.volume[self]];
  const Vec3 T = glm::normalize(vol.tangent(uv.x, uv.y, t));
  const Vec3 across = L - glm::dot(L, T) * T;
  if (!(glm::length(across) > 1e-4f)) return 0;
  const Vec3 l = glm::normalize(across);
  const float r = root_radius + (tip_radius - root_radius) * t;
  int n = 0;
  for (uint32_t o : hairs) {
    if (o == self || model.strands.t_end[o] < t) continue;
    Vec3 d = vol.eval(model.strands.uv[o].x, model.strands.uv[o].y, t) - p;
    d -= glm::dot(d, T) * T;
    if (glm::dot(d, l) > 0 && glm::length(glm::cross(d, l)) < r) ++n;
  }
  return n;
}

/// What both modes trace: the model, its texels and strands, and the key light.
struct Probe {
  scene::Scene sc;
  accel::Device device;
  scene::Model model;
  hair::TexelSet texels;
  std::unique_ptr<accel::RenderScene> head, strands;
  std::unique_ptr<accel::TexelScene> texel_scene;
  std::unique_ptr<render::TexelIntegrator> integrator;
  accel::CurveSet curves;
  std::unique_ptr<render::PinholeCamera> camera;
  size_t light_index = 0;
  Vec3 L{0};
  float opacity = 0;
  int size = 0;

  Probe(const char* path, int frame_size) : sc(scene::load_scene(path)) {
    const scene::Light* light = nullptr;
    for (size_t i = 0; i < sc.lights.size() && !light; ++i)
      if (sc.lights[i].shadows && sc.lights[i].type == scene::LightType::directional)
        light = &sc.lights[i], light_index = i;
    if (!light) throw InputError(std::string(path) + ": no directional light with shadows");
    size = sc.render.width = sc.render.height = frame_size;
    model = scene::build_model(sc, device);
    texels = hair::make_texel_set(model.styled, model.strands, sc.hair, scene::texel_params(sc));
    head = std::make_unique<accel::RenderScene>(device, &model.head, nullptr,
                                                accel::RenderScene::Options{});
    texel_scene = std::make_unique<accel::TexelScene>(device, texels.bounds, &texels.hulls);
    integrator = std::make_unique<render::TexelIntegrator>(
        render::TexelInput{&sc, &model.head, &texels, head.get(), texel_scene.get(), nullptr, false,
                           nullptr},
        false);
    curves = render::make_curve_set(model.strands, sc.material.hair.opacity, sc.render);
    strands = std::make_unique<accel::RenderScene>(device, &model.head, &curves,
                                                   render::render_scene_options(sc));
    camera = std::make_unique<render::PinholeCamera>(sc.camera, size, size);
    L = glm::normalize(light->direction);
    opacity = sc.material.hair.opacity;
  }
  /// Calls f(hair, hit) for each distinct hair the ray o + t d crosses over (0, tfar),
  /// nearest first (closest hit after closest hit), `skip` not counted; returns how many.
  template <class F>
  size_t for_each_hair(const Vec3& o, const Vec3& d, float tfar, uint32_t skip, F&& f) const {
    std::set<uint32_t> seen{skip};
    float t = 0;
    for (int k = 0; k < 100000; ++k) {
      const auto h = strands->intersect(o, d, t, tfar);
      if (!h || h->geom != 1) break;
      t = h->t + 1e-6f;
      const uint32_t hair = curves.segment_hair[h->prim];
      if (seen.insert(hair).second) f(hair, *h);
    }
    return seen.size() - 1;
  }
  /// The texels' expected crossings over some of a ray's intervals.
  double depth(const std::vector<accel::TexelInterval>& iv, const Vec3& o, const Vec3& d,
               render::TexelIntegrator::Scratch& scratch) const {
    return integrator->optical_depth(iv, o, d, sc.render.texel.steps, 0.0f, scratch, 50);
  }
};

/// The camera rays of the tile at (x0, y0) (tile px square), or of the whole frame.
void camera_rays(const Probe& P, int x0, int y0, int tile, bool frame) {
  render::TexelIntegrator::Scratch scratch;
  const scene::Model& model = P.model;
  constexpr float kRoot = 0.2f;
  double fib_root = 0, fib_rest = 0, tex_root = 0, tex_rest = 0, cov_f = 0, cov_t = 0;
  const float scales[] = {1.0f, 1.12f, 1.3f, 1.5f, 2.0f};
  double cov_s[5] = {0, 0, 0, 0, 0}, cov_f_root = 0, cov_s_root[5] = {0, 0, 0, 0, 0};
  int rays_root = 0, rays = 0;
  double by_n_rays[4] = {0, 0, 0, 0}, by_n_depth[4] = {0, 0, 0, 0}, by_n_low[4] = {0, 0, 0, 0};
  // The fibres' coverage against the texels' depth along the same ray, binned by it.
  const double bins[] = {0, 0.25, 0.5, 0.75, 1, 1.5, 2, 3, 1e30};
  double bin_rays[8] = {}, bin_hit[8] = {}, bin_depth[8] = {};
  const Vec3 eye = P.camera->eye;
  for (int y = y0; y < y0 + tile; ++y)
    for (int x = x0; x < x0 + tile; ++x) {
      const Vec3 d = P.camera->direction(float(x) + 0.5f, float(y) + 0.5f);
      const auto hh = P.head->intersect(eye, d, 0, INFINITY);
      const float tfar = hh ? hh->t : INFINITY;
      const size_t crossed =
          P.for_each_hair(eye, d, tfar, UINT32_MAX, [&](uint32_t hair, const accel::Hit& h) {
            const float vt = model.strands.volume_t(hair, P.curves.along(h.prim, h.u));
            (vt < kRoot ? fib_root : fib_rest)++;
          });
      std::vector<accel::TexelInterval> all, root, rest;
      P.texel_scene->gather(eye, d, 0.0f, tfar, &all);
      for (const auto& i : all) {
        const auto& tx = P.texels.texels[i.texel];
        (0.5f * (tx.t0 + tx.t1) < kRoot ? root : rest).push_back(i);
      }
      const double a = P.depth(root, eye, d, scratch), b = P.depth(rest, eye, d, scratch);
      if (frame && !crossed && a + b <= 0) continue;  // no hair on this ray
      const double hit = crossed ? 1 : 0;
      cov_f += hit;
      tex_root += a, tex_rest += b;
      const int nb = std::min<int>(3, int(crossed));
      by_n_rays[nb] += 1, by_n_depth[nb] += a + b, by_n_low[nb] += (a + b < 0.3) ? 1 : 0;
      int bi = 0;
      while (bi < 7 && !(a + b < bins[bi + 1])) ++bi;
      bin_rays[bi] += 1, bin_hit[bi] += hit, bin_depth[bi] += a + b;
      cov_t += 1 - std::exp(-render::TexelIntegrator::kCameraCoverage * (a + b));
      for (int j = 0; j < 5; ++j) cov_s[j] += 1 - std::exp(-scales[j] * (a + b));
      if (a > b) {
        ++rays_root;
        cov_f_root += hit;
        for (int j = 0; j < 5; ++j) cov_s_root[j] += 1 - std::exp(-scales[j] * (a + b));
      }
      ++rays;
    }
  if (frame)
    std::printf("the frame of %d^2: %d camera rays (pixel centres) that meet hair\n", P.size, rays);
  else
    std::printf("tile (%d, %d) of %d^2, %d camera rays (pixel centres)\n", x0, y0, P.size, rays);
  if (!rays) return;
  std::printf("  crossings: fibres %.3f roots (t < %.1f) + %.3f rest; texels %.3f + %.3f\n",
              fib_root / rays, kRoot, fib_rest / rays, tex_root / rays, tex_rest / rays);
  std::printf("  coverage: fibres %.3f, texels %.3f (1 - exp(-%.2f depth))\n", cov_f / rays,
              cov_t / rays, double(render::TexelIntegrator::kCameraCoverage));
  std::printf("  by the hairs the fibres' ray crosses (0, 1, 2, 3+): rays");
  for (int j = 0; j < 4; ++j) std::printf(" %.0f", by_n_rays[j]);
  std::printf("; texels' mean depth");
  for (int j = 0; j < 4; ++j)
    std::printf(" %.3f", by_n_rays[j] ? by_n_depth[j] / by_n_rays[j] : 0.0);
  std::printf("; share with depth < 0.3");
  for (int j = 0; j < 4; ++j) std::printf(" %.2f", by_n_rays[j] ? by_n_low[j] / by_n_rays[j] : 0.0);
  std::printf("\n");
  std::printf("  the fibres' coverage by the texels' depth on the ray:\n");
  for (int j = 0; j < 8; ++j)
    if (bin_rays[j] > 0) {
      const double m = bin_depth[j] / bin_rays[j];
      std::printf("    depth [%g, %g): %6.0f rays, mean depth %.3f: fibres %.3f, texels %.3f\n",
                  bins[j], j < 7 ? bins[j + 1] : INFINITY, bin_rays[j], m, bin_hit[j] / bin_rays[j],
                  1 - std::exp(-render::TexelIntegrator::kCameraCoverage * m));
    }
  std::printf("  texels' coverage with the depth scaled by 1, 1.12, 1.3, 1.5, 2:");
  for (int j = 0; j < 5; ++j) std::printf(" %.3f", cov_s[j] / rays);
  std::printf("\n  the %d rays mostly through roots: fibres %.3f, texels", rays_root,
              rays_root ? cov_f_root / rays_root : 0.0);
  for (int j = 0; j < 5; ++j) std::printf(" %.3f", rays_root ? cov_s_root[j] / rays_root : 0.0);
  std::printf("\n");
}

/// The key light's visibility at the visible strand of each pixel centre of the tile.
void shadow_points(const Probe& P, int x0, int y0, int tile) {
  render::TexelIntegrator::Scratch scratch;
  const scene::Model& model = P.model;
  const hair::TexelSet& texels = P.texels;
  const Vec3& L = P.L;
  const float opacity = P.opacity;
  double fibres = 0, march = 0, cache = 0, own_f = 0, other_f = 0, own_t = 0, other_t = 0;
  const float exclusions[] = {0.0f, 0.5f, 0.7f, 1.0f};
  double own_v[4] = {0, 0, 0, 0}, own_l[4] = {0, 0, 0, 0};
  double vis_fib = 0, vis_old = 0, vis_new = 0, vis_lin = 0, own_f_near = 0, own_t_far = 0,
         vis_hyb = 0, vis_exact_own = 0, own_section = 0, vis_section = 0;
  std::vector<std::vector<uint32_t>> of_volume(model.styled.volumes.size());
  for (size_t h = 0; h < model.strands.size(); ++h)
    if (model.strands.volume[h] < of_volume.size())
      of_volume[model.strands.volume[h]].push_back(uint32_t(h));
  int points = 0, counted = 0;
  for (int y = y0; y < y0 + tile; ++y)
    for (int x = x0; x < x0 + tile; ++x) {
      const Vec3 d = P.camera->direction(float(x) + 0.5f, float(y) + 0.5f);
      const auto hit = P.strands->intersect(P.camera->eye, d, 0, INFINITY);
      if (!hit || hit->geom != 1) continue;
      const uint32_t hair = P.curves.segment_hair[hit->prim], volume = model.strands.volume[hair];
      const Vec3 p = P.camera->eye + hit->t * d;
      const float c = P.curves.along(hit->prim, hit->u), vt = model.strands.volume_t(hair, c);
      const Vec2 uv = model.strands.uv_at(hair, c), tuv = texels.texel_uv(volume, uv);
      const float through_fibres = P.strands->transmittance(p, L, 0.0f, INFINITY, hair);
      fibres += through_fibres;
      march += P.integrator->transmittance(p, L, 1e-4f, INFINITY, scratch, 0.0f);
      cache += P.integrator->strand_visibility(P.light_index, volume, uv, vt, p, L, INFINITY);
      ++points;
      if (P.head->occluded(p, L, 1e-4f, INFINITY)) continue;
      // Where the own volume's march in its own coordinates leaves it.
      float exit_d = 0;
      own_crossings(texels, volume, tuv, vt, L, 0.0f, &exit_d);
      // The fibres: distinct hairs, closest hit after closest hit (the strand's own
      // hair skipped, as its shadow ray does).
      int own_here = 0;
      P.for_each_hair(p, L, INFINITY, hair, [&](uint32_t other, const accel::Hit& h) {
        if (model.strands.volume[other] != volume) {
          ++other_f;
          return;
        }
        ++own_f, ++own_here;
        if (h.t <= exit_d) ++own_f_near;
      });
      // The texels: expected crossings (optical depth at fibre opacity 1) by volume.
      std::vector<accel::TexelInterval> all, own, others, far;
      P.texel_scene->gather(p, L, 1e-4f, INFINITY, &all);
      for (const auto& i : all)
        (texels.texels[i.texel].volume == volume ? own : others).push_back(i);
      const double o = P.depth(own, p, L, scratch), x_others = P.depth(others, p, L, scratch);
      own_t += o, other_t += x_others;
      const double others_t = std::exp(-opacity * x_others);  // the other volumes' transmittance
      double e1 = 0, l1 = 0;
      for (int j = 0; j < 4; ++j) {
        const double e = own_crossings(texels, volume, tuv, vt, L, exclusions[j]);
        const double l = own_crossings_linear(texels, volume, tuv, vt, L, exclusions[j]);
        own_v[j] += e, own_l[j] += l;
        if (j == 3) e1 = e, l1 = l;
      }
      vis_fib += through_fibres;
      vis_old += std::exp(-opacity * o) * others_t;
      vis_new += std::exp(-opacity * e1) * others_t;
      vis_lin += std::exp(-opacity * l1) * others_t;
      for (auto iv : own)
        if (iv.t1 > exit_d) iv.t0 = std::max(iv.t0, exit_d), far.push_back(iv);
      const double of = P.depth(far, p, L, scratch);
      own_t_far += of;
      vis_hyb += std::exp(-opacity * (e1 + of)) * others_t;
      vis_exact_own += std::pow(1 - opacity, own_here) * others_t;
      if (!model.strands.is_curled(hair)) {
        const int n = own_crossings_in_section(model, of_volume[volume], hair, p, uv, vt, L,
                                               P.sc.hair.root_radius, P.sc.hair.tip_radius);
        own_section += n;
        vis_section += std::pow(1 - opacity, n) * others_t;
      }
      ++counted;
    }
  if (!points) {
    std::printf("tile (%d, %d) of %d^2: no strand is visible at its pixel centres\n", x0, y0,
                P.size);
    return;
  }
  std::printf("tile (%d, %d) of %d^2, light %zu, fibre opacity %g: %d visible strand points\n", x0,
              y0, P.size, P.light_index, opacity, points);
  std::printf("  visibility: fibres %.3f, texel march from the point %.3f, light cache %.3f\n",
              fibres / points, march / points, cache / points);
  if (!counted) return;
  const double n = counted;
  std::printf(
      "  crossings (%d points the head does not shadow): fibres %.3f own volume + %.3f others; "
      "texels %.3f + %.3f\n",
      counted, own_f / n, other_f / n, own_t / n, other_t / n);
  std::printf(
      "  own volume marched in its own coordinates, exclusion 0, 0.5, 0.7, 1: %.3f %.3f %.3f "
      "%.3f\n",
      own_v[0] / n, own_v[1] / n, own_v[2] / n, own_v[3] / n);
  std::printf("  linearized at the start, exclusion 0, 0.5, 0.7, 1: %.3f %.3f %.3f %.3f\n",
              own_l[0] / n, own_l[1] / n, own_l[2] / n, own_l[3] / n);
  std::printf(
      "  visibility over those points: fibres %.3f; texels (own + others) %.3f; "
      "own marched (exclusion 1) + others %.3f; own linearized + others %.3f\n",
      vis_fib / n, vis_old / n, vis_new / n, vis_lin / n);
  std::printf(
      "  fibres' own crossings within the march's exit %.3f (beyond %.3f); texels' own "
      "beyond it %.3f; own marched + texels' own beyond + others: visibility %.3f\n",
      own_f_near / n, (own_f - own_f_near) / n, own_t_far / n, vis_hyb / n);
  std::printf("  the fibres' own crossings exactly with the texels' others: visibility %.3f\n",
              vis_exact_own / n);
  std::printf(
      "  own crossings counted in the volume's cross-section (straight hairs): %.3f; "
      "with the texels' others: visibility %.3f\n",
      own_section / n, vis_section / n);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 4) {
    std::fprintf(stderr,
                 "usage: %s SCENE.json X Y [SIZE [camera]] | SCENE.json frame frame SIZE camera\n",
                 argv[0]);
    return 2;
  }
  try {
    // "frame frame": the camera mode over the whole frame.
    const bool frame = std::string(argv[2]) == "frame";
    const bool camera = argc > 5 && std::string(argv[5]) == "camera";
    const int x0 = frame ? 0 : std::atoi(argv[2]), y0 = frame ? 0 : std::atoi(argv[3]);
    const int size = argc > 4 ? std::atoi(argv[4]) : 1024;
    const int tile = frame ? size : 32;
    if (frame && !camera) throw InputError("\"frame frame\" is for the camera mode");
    if (size < 32 || x0 < 0 || y0 < 0 || x0 + tile > size || y0 + tile > size)
      throw InputError("the tile at (" + std::string(argv[2]) + ", " + argv[3] +
                       ") must lie inside a frame of at least 32 px");
    const Probe probe(argv[1], size);
    if (camera)
      camera_rays(probe, x0, y0, tile, frame);
    else
      shadow_points(probe, x0, y0, tile);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "tressel_texel_shadow_probe: error: %s\n", e.what());
    return 1;
  }
}
