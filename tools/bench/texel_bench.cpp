// tools/texel-bench: the default style with 1x, 4x and 16x the hairs per volume,
// rendered as strands (Embree curves) and as straight texels (ray-marched density),
// in one process. Prints, per hair count and mode, the median render time of
// several runs, the one-off preparation (BVH build; for texels also the light
// cache), and the memory of the render geometry (our arrays plus what Embree's
// memory monitor reports), then each mode's time ratio 16x / 1x.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "common.h"
#include "hair/texel.h"
#include "render/render.h"
#include "render/texels.h"
#include "scene/model.h"

using namespace tressel;

using bench::median;

namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

struct Row {
  int scale;
  size_t hairs;
  double strand_s, strand_prep, strand_mb;
  double texel_s, texel_prep, texel_mb;
};

}  // namespace

int main(int argc, char** argv) {
  bench::Args args{3, 512, 4};
  if (!bench::parse_args(argc, argv, "tressel_texel_bench", "", &args)) return 2;
  const int runs = args.runs, size = args.size, spp = args.spp;
  scene::Scene base = scene::default_scene();
  base.render.width = base.render.height = size;
  base.render.spp = spp;
  accel::Device device(base.render.threads);
  std::vector<Row> rows;
  for (int scale : {1, 4, 16}) {
    scene::Scene sc = base;
    sc.hair.count = base.hair.count * scale;
    scene::Model m = scene::build_model(sc, device);
    Row row{scale, m.strands.size(), 0, 0, 0, 0, 0, 0};
    {
      int64_t before = device.memory_bytes();
      auto t0 = std::chrono::steady_clock::now();
      accel::CurveSet curves =
          render::make_curve_set(m.strands, sc.material.hair.opacity, sc.render.curve_splits);
      accel::RenderScene rs(device, &m.head, &curves, {});
      row.strand_prep = seconds_since(t0);
      row.strand_mb = (double(device.memory_bytes() - before) +
                       double(curves.control.size() * sizeof(Vec4) +
                              curves.segment_first.size() * 2 * sizeof(uint32_t) +
                              curves.hairs() * (sizeof(float) + sizeof(Vec3)))) /
                      1048576.0;
      std::vector<double> t;
      for (int r = 0; r < runs; ++r) {
        render::RenderStats st;
        render::render({&sc, &m.head, &curves, &rs}, &st, false);
        t.push_back(st.seconds);
      }
      row.strand_s = median(t);
    }
    {
      int64_t before = device.memory_bytes();
      auto t0 = std::chrono::steady_clock::now();
      const scene::TexelSettings& ts = sc.render.texel;
      hair::TexelSet texels =
          hair::make_texel_set(m.styled, m.strands, sc.hair, {ts.tolerance, ts.density_resolution});
      accel::RenderScene head(device, &m.head, nullptr, {});
      accel::TexelScene tscene(device, texels.bounds);
      render::TexelIntegrator integrator({&sc, &m.head, &texels, &head, &tscene}, false);
      row.texel_prep = seconds_since(t0);
      row.texel_mb = (double(device.memory_bytes() - before) + double(texels.bytes()) +
                      double(integrator.cache_bytes())) /
                     1048576.0;
      std::vector<double> t;
      for (int r = 0; r < runs; ++r) {
        render::RenderStats st;
        integrator.render(&st, false);
        t.push_back(st.seconds);
      }
      row.texel_s = median(t);
    }
    std::fprintf(stderr, "%2dx: %zu hairs, strands %.2f s, texels %.2f s\n", scale, row.hairs,
                 row.strand_s, row.texel_s);
    rows.push_back(row);
  }
  std::printf("scene: default style, %dx%d, %d spp, median of %d runs per figure\n", size, size,
              spp, runs);
  std::printf("%6s %9s | %10s %10s %10s | %10s %10s %10s\n", "hairs", "count", "strands s",
              "prep s", "MB", "texels s", "prep s", "MB");
  for (const Row& r : rows)
    std::printf("%5dx %9zu | %10.3f %10.3f %10.1f | %10.3f %10.3f %10.1f\n", r.scale, r.hairs,
                r.strand_s, r.strand_prep, r.strand_mb, r.texel_s, r.texel_prep, r.texel_mb);
  std::printf("render time 16x / 1x: strands %.2f, texels %.2f (target for texels: <= 1.2)\n",
              rows.back().strand_s / rows.front().strand_s,
              rows.back().texel_s / rows.front().texel_s);
  return 0;
}
