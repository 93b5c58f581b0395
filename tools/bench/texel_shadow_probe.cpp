// tools/bench: where the texels' shadows part from the fibres'. For the visible strand
// at each pixel centre of one 32 x 32 tile, the first shadowed light's visibility read
// three ways: through the fibres (the strand renderer's shadow ray), by a texel march
// from the strand's point, and from the light cache at the strand's (u, v, t) (what
// render.shadows "texels" reads). Also the hairs the fibres' ray crosses and the
// texels' expected crossings, each split into the strand's own volume and the others.
// A diagnostic for docs/TEXELS.md ("What is left"); it prints figures, asserts nothing.
//
//   tressel_texel_shadow_probe SCENE.json X Y [SIZE]   (the tile at pixel (X, Y) of SIZE^2)
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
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

int main(int argc, char** argv) {
  if (argc < 4) {
    std::fprintf(stderr, "usage: %s SCENE.json X Y [SIZE]\n", argv[0]);
    return 2;
  }
  try {
    scene::Scene sc = scene::load_scene(argv[1]);
    const int x0 = std::atoi(argv[2]), y0 = std::atoi(argv[3]);
    const int size = argc > 4 ? std::atoi(argv[4]) : 1024, tile = 32;
    if (size < tile || x0 < 0 || y0 < 0 || x0 + tile > size || y0 + tile > size)
      throw InputError("the tile at (" + std::string(argv[2]) + ", " + argv[3] +
                       ") must lie inside a frame of at least 32 px");
    const scene::Light* light = nullptr;
    size_t light_index = 0;
    for (size_t i = 0; i < sc.lights.size() && !light; ++i)
      if (sc.lights[i].shadows && sc.lights[i].type == scene::LightType::directional)
        light = &sc.lights[i], light_index = i;
    if (!light) throw InputError(std::string(argv[1]) + ": no directional light with shadows");
    sc.render.width = sc.render.height = size;

    accel::Device device;
    scene::Model model = scene::build_model(sc, device);
    const hair::TexelSet texels =
        hair::make_texel_set(model.styled, model.strands, sc.hair, scene::texel_params(sc));
    accel::RenderScene head(device, &model.head, nullptr, {});
    accel::TexelScene texel_scene(device, texels.bounds, &texels.hulls);
    render::TexelIntegrator integrator(
        {&sc, &model.head, &texels, &head, &texel_scene, nullptr, false, nullptr}, false);
    const accel::CurveSet curves =
        render::make_curve_set(model.strands, sc.material.hair.opacity, sc.render.curve_splits,
                               sc.render.curve_shape == scene::CurveShape::flat);
    accel::RenderScene strands(device, &model.head, &curves,
                               render::render_scene_options(sc.render));
    const render::PinholeCamera camera(sc.camera, size, size);
    const Vec3 L = glm::normalize(light->direction);
    const float opacity = sc.material.hair.opacity;
    render::TexelIntegrator::Scratch scratch;

    double fibres = 0, march = 0, cache = 0, own_f = 0, other_f = 0, own_t = 0, other_t = 0;
    int points = 0, counted = 0;
    for (int y = y0; y < y0 + tile; ++y)
      for (int x = x0; x < x0 + tile; ++x) {
        const Vec3 d = camera.direction(float(x) + 0.5f, float(y) + 0.5f);
        const auto hit = strands.intersect(camera.eye, d, 0, INFINITY);
        if (!hit || hit->geom != 1) continue;
        const uint32_t hair = curves.segment_hair[hit->prim], volume = model.strands.volume[hair];
        const Vec3 p = camera.eye + hit->t * d;
        const float c = curves.along(hit->prim, hit->u);
        fibres += strands.transmittance(p, L, 0.0f, INFINITY, hair);
        march += integrator.transmittance(p, L, 1e-4f, INFINITY, scratch, 0.0f);
        cache += integrator.strand_visibility(light_index, volume, model.strands.uv_at(hair, c),
                                              model.strands.volume_t(hair, c), p, L, INFINITY);
        ++points;
        if (head.occluded(p, L, 1e-4f, INFINITY)) continue;
        // The fibres: distinct hairs, closest hit after closest hit (the strand's own
        // hair skipped, as its shadow ray does).
        std::set<uint32_t> seen{hair};
        float t = 0;
        for (int k = 0; k < 100000; ++k) {
          const auto h = strands.intersect(p, L, t, INFINITY);
          if (!h || h->geom != 1) break;
          t = h->t + 1e-6f;
          const uint32_t other = curves.segment_hair[h->prim];
          if (seen.insert(other).second)
            (model.strands.volume[other] == volume ? own_f : other_f)++;
        }
        // The texels: expected crossings (optical depth at fibre opacity 1) by volume.
        std::vector<accel::TexelInterval> all, own, others;
        texel_scene.gather(p, L, 1e-4f, INFINITY, &all);
        for (const auto& i : all)
          (texels.texels[i.texel].volume == volume ? own : others).push_back(i);
        own_t += integrator.optical_depth(own, p, L, sc.render.texel.steps, 0.0f, scratch, 50);
        other_t += integrator.optical_depth(others, p, L, sc.render.texel.steps, 0.0f, scratch, 50);
        ++counted;
      }
    if (!points) {
      std::printf("tile (%d, %d) of %d^2: no strand is visible at its pixel centres\n", x0, y0,
                  size);
      return 0;
    }
    std::printf("tile (%d, %d) of %d^2, light %zu, fibre opacity %g: %d visible strand points\n",
                x0, y0, size, light_index, opacity, points);
    std::printf("  visibility: fibres %.3f, texel march from the point %.3f, light cache %.3f\n",
                fibres / points, march / points, cache / points);
    if (counted)
      std::printf(
          "  crossings (%d points the head does not shadow): fibres %.3f own volume + %.3f others; "
          "texels %.3f + %.3f\n",
          counted, own_f / counted, other_f / counted, own_t / counted, other_t / counted);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "tressel_texel_shadow_probe: error: %s\n", e.what());
    return 1;
  }
}
