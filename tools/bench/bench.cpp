// tools/bench: modeling time, BVH build time and render throughput for the
// default scene, and in the same run the same strands traced with bare Embree
// (primary ray + one occlusion ray per hit, no shading, no filter), with the
// ratio. Prints the median of several runs of each.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "common.h"
#include "render/render.h"
#include "scene/model.h"

using namespace tressel;

using bench::median;

int main(int argc, char** argv) {
  bench::Args args{3, 1024, 16};
  if (!bench::parse_args(argc, argv, "tressel_bench", " [scene.json]", &args)) return 2;
  const int runs = args.runs, size = args.size, spp = args.spp;
  scene::Scene sc = argc > 4 ? scene::load_scene(argv[4]) : scene::default_scene();
  sc.render.width = sc.render.height = size;
  sc.render.spp = spp;
  accel::Device device(sc.render.threads);

  std::vector<double> model_s, build_s, bare_build_s, render_s, bare_s, render_rate, bare_rate;
  for (int r = 0; r < runs; ++r) {
    auto t0 = std::chrono::steady_clock::now();
    scene::Model m = scene::build_model(sc, device);
    model_s.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    accel::CurveSet curves = render::make_curve_set(m.strands, sc.material.hair.opacity, sc.render);
    accel::RenderScene full(device, &m.head, &curves, render::render_scene_options(sc));
    build_s.push_back(full.build_seconds());
    render::RenderStats st;
    render::render({&sc, &m.head, &curves, &full}, &st, false);
    render_s.push_back(st.seconds);
    const double samples = double(size) * size * spp;
    render_rate.push_back(samples / st.seconds);

    accel::RenderScene::Options bare_opt = render::render_scene_options(sc);
    bare_opt.transmittance_filter = false;
    accel::RenderScene bare(device, &m.head, &curves, bare_opt);
    bare_build_s.push_back(bare.build_seconds());
    double secs = 0;
    render::trace_bare(sc, bare, &secs);
    bare_s.push_back(secs);
    bare_rate.push_back(samples / secs);
    std::fprintf(stderr, "run %d/%d: model %.2fs, full render %.2fs, bare %.2fs\n", r + 1, runs,
                 model_s.back(), st.seconds, secs);
    if (r == 0)
      std::printf(
          "scene: %s, %dx%d, %d spp, %zu hairs, %zu curve pieces (%s; %zu BVH primitives), "
          "%zu shadowed lights\n",
          argc > 4 ? argv[4] : "default", size, size, spp, m.strands.size(),
          curves.segment_first.size(),
          full.flat_curves()         ? "flat"
          : full.linear_pieces() > 0 ? "linear cones"
                                     : "round",
          full.linear_pieces() > 0 ? full.linear_pieces() : curves.segment_first.size(),
          size_t(std::count_if(sc.lights.begin(), sc.lights.end(),
                               [](auto& l) { return l.shadows; })));
  }
  std::printf("median of %d runs\n", runs);
  std::printf("  modeling            %.3f s\n", median(model_s));
  std::printf("  BVH build           %.3f s (bare scene %.3f s)\n", median(build_s),
              median(bare_build_s));
  std::printf(
      "  full render         %.3f s  %.3f Msamples/s (Kajiya-Kay, shadows with fibre opacity)\n",
      median(render_s), median(render_rate) * 1e-6);
  std::printf("  bare Embree         %.3f s  %.3f Msamples/s (primary + 1 occlusion ray per hit)\n",
              median(bare_s), median(bare_rate) * 1e-6);
  std::printf("  ratio full / bare   %.3f\n", median(render_rate) / median(bare_rate));
  return 0;
}
