// tressel_texel_bench: texels against strands as the hair gets denser, in one process.
//
// The default style (or a scene file) with 1x, 4x and 16x its hairs (the same curly
// volumes, more hairs in each), each rendered three ways through still::render:
// strands with fibre shadows, strands with texel shadows (render.shadows "texels"),
// and texels (and, for the shadows' share of the render, the strands unshadowed). Per
// configuration: modeling, prep (curve BVH; texel set, BVHs, the skin cache and the light cache
// of the texels a sparse camera pass reads), render, total
// (prep + render; medians of `runs`, the configurations' runs interleaved, and each ratio the
// median of the runs' own ratios), and the process's peak resident memory while it ran (VmHWM,
// reset before each render; it includes the model, whose strands grow with the count), and
// the renderer's own geometry (still::Result::geometry_bytes: arrays and Embree's BVH memory).
// Then, at 1x: the tile-wise faithfulness of texels and of texel-shadowed strands to
// fibre-shadowed strands (Gaussian blur of 6 px, 32 x 32 tiles, mean absolute RGB
// over 0.03), on the scene and on scenes/long_hair.json; and time to equal noise:
// each mode's RMSE against its own 256-spp image at 1..64 spp, and the spp and time
// at which it reaches the RMSE strands reach at 16 spp. Prints figures, asserts
// nothing.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include "common.h"
#include "image/image_io.h"
#include "scene/model.h"
#include "still/still.h"

using namespace tressel;

namespace {

struct Config {
  const char* name;
  scene::RenderMode mode;
  scene::ShadowMethod shadows;
};
const Config kConfigs[] = {
    {"strands, fibre shadows", scene::RenderMode::strands, scene::ShadowMethod::fibres},
    {"strands, texel shadows", scene::RenderMode::strands, scene::ShadowMethod::texels},
    {"texels", scene::RenderMode::texels, scene::ShadowMethod::fibres},
};

scene::Scene configured(scene::Scene sc, const Config& c) {
  sc.render.mode = c.mode;
  sc.render.shadow_method = c.shadows;
  return sc;
}

/// Peak resident set of this process since the last reset, in MB.
double peak_rss_mb() {
  std::ifstream f("/proc/self/status");
  std::string line;
  while (std::getline(f, line))
    if (line.rfind("VmHWM:", 0) == 0) return std::atof(line.c_str() + 6) / 1024.0;
  return 0;
}
void reset_peak_rss() {
  std::ofstream("/proc/self/clear_refs") << "5";
}

struct Timing {
  double prep = 0, render = 0, total = 0, peak_mb = 0, geometry_mb = 0;
  std::vector<double> renders, totals;  ///< per run, in run order
  Image image;
};

/// Times the configurations `runs` times each, interleaved (run 1 of every
/// configuration, then run 2, ...), so that a drift in the machine's speed falls on all
/// of them alike; the ratios below are taken run by run. Peak memory is reset before
/// each render; a configuration's figure is its largest.
std::vector<Timing> time_configs(const std::vector<scene::Scene>& scenes, const scene::Model& m,
                                 accel::Device& device, int runs) {
  std::vector<Timing> t(scenes.size());
  std::vector<std::vector<double>> prep(scenes.size());
  for (int r = 0; r < runs; ++r)
    for (size_t c = 0; c < scenes.size(); ++c) {
      reset_peak_rss();
      still::Result res = still::render(scenes[c], m, device, false);
      t[c].peak_mb = std::max(t[c].peak_mb, peak_rss_mb());
      prep[c].push_back(res.prepare_seconds);
      t[c].renders.push_back(res.render_seconds);
      t[c].totals.push_back(res.prepare_seconds + res.render_seconds);
      t[c].geometry_mb = double(res.geometry_bytes) / 1048576.0;
      if (r + 1 == runs) t[c].image = std::move(res.image);
    }
  for (size_t c = 0; c < scenes.size(); ++c) {
    t[c].prep = bench::median(prep[c]);
    t[c].render = bench::median(t[c].renders);
    t[c].total = bench::median(t[c].totals);
  }
  return t;
}

/// The median over runs of a[r] / b[r]: each run's pair was timed back to back.
double paired_ratio(const std::vector<double>& a, const std::vector<double>& b) {
  std::vector<double> q;
  for (size_t r = 0; r < std::min(a.size(), b.size()); ++r) q.push_back(a[r] / b[r]);
  return bench::median(q);
}

void faithfulness(const char* label, const scene::Scene& base, accel::Device& device,
                  const Image* fibres_image) {
  scene::Model m = scene::build_model(base, device);
  Image ref = fibres_image ? *fibres_image
                           : still::render(configured(base, kConfigs[0]), m, device, false).image;
  for (int c = 1; c < 3; ++c) {
    Image img = still::render(configured(base, kConfigs[c]), m, device, false).image;
    image::TileComparison t = image::compare_tiles(img, ref, 6.0f, 32, 0.03);
    std::printf("  %-22s %-24s %4d of %4d tiles over 0.03, worst %.4f (%+.4f) at (%d, %d)\n", label,
                kConfigs[c].name, t.over, t.tiles, t.worst, t.worst_signed, t.worst_x, t.worst_y);
  }
}

/// log-log interpolation of x where y (falling in x) reaches `target`.
double cross(const std::vector<double>& x, const std::vector<double>& y, double target) {
  for (size_t i = 0; i + 1 < x.size(); ++i)
    if (y[i] >= target && y[i + 1] <= target) {
      if (y[i] == y[i + 1]) return x[i];
      double f = std::log(y[i] / target) / std::log(y[i] / y[i + 1]);
      return std::exp(std::log(x[i]) + f * std::log(x[i + 1] / x[i]));
    }
  return y.empty() || y[0] <= target ? (x.empty() ? 0 : x[0]) : NAN;
}

void noise(const scene::Scene& base, int size, accel::Device& device) {
  scene::Scene sc = base;
  sc.render.width = sc.render.height = size;
  scene::Model m = scene::build_model(sc, device);
  const std::vector<int> spps{1, 4, 16, 64};
  std::printf("\ntime to equal noise (%dx%d; RMSE of R G B against the mode's own 256-spp image)\n",
              size, size);
  std::printf("  %-24s", "mode");
  for (int s : spps) std::printf(" %7d spp", s);
  std::printf("   spp to match   render s there\n");
  double target = 0;
  for (const Config& c : kConfigs) {
    scene::Scene s = configured(sc, c);
    s.render.spp = 256;
    still::Result ref = still::render(s, m, device, false);
    std::vector<double> x, rmse, secs;
    for (int spp : spps) {
      s.render.spp = spp;
      still::Result r = still::render(s, m, device, false);
      x.push_back(spp);
      rmse.push_back(image::compare(r.image, ref.image, 3, 1.0f).rmse);
      secs.push_back(r.render_seconds);
    }
    if (&c == &kConfigs[0]) target = rmse[2];  // strands with fibre shadows at 16 spp
    const double need = cross(x, rmse, target);
    double t_need = NAN;
    if (std::isfinite(need))
      t_need = std::exp(std::log(secs.front()) + std::log(need / x.front()) /
                                                     std::log(x.back() / x.front()) *
                                                     std::log(secs.back() / secs.front()));
    std::printf("  %-24s", c.name);
    for (double e : rmse) std::printf(" %11.5f", e);
    std::printf("   %12.1f   %14.3f\n", need, t_need);
    std::printf("  %-24s", "  render s");
    for (double t : secs) std::printf(" %11.3f", t);
    std::printf("\n");
  }
  std::printf("  target: the RMSE of strands with fibre shadows at 16 spp = %.5f\n", target);
}

}  // namespace

int main(int argc, char** argv) {
  bench::Args args{3, 1024, 16};
  std::vector<int> scales{1, 4, 16};
  int noise_size = 512;
  std::string scene_path;
  std::vector<char*> positional{argv[0]};
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--scales") && i + 1 < argc) {
      scales.clear();
      for (char* p = std::strtok(argv[++i], ","); p; p = std::strtok(nullptr, ","))
        scales.push_back(std::max(1, std::atoi(p)));
    } else if (!std::strcmp(argv[i], "--noise-size") && i + 1 < argc) {
      noise_size = std::atoi(argv[++i]);
    } else if (!std::strcmp(argv[i], "--scene") && i + 1 < argc) {
      scene_path = argv[++i];
    } else {
      positional.push_back(argv[i]);
    }
  }
  if (!bench::parse_args(int(positional.size()), positional.data(), "tressel_texel_bench",
                         " [--scales 1,4,16] [--noise-size N (0: skip)] [--scene FILE]", &args))
    return 2;
  scene::Scene base = scene_path.empty() ? scene::default_scene() : scene::load_scene(scene_path);
  base.render.width = base.render.height = args.size;
  base.render.spp = args.spp;
  accel::Device device(base.render.threads);
  std::printf("scene: %s, %dx%d, %d spp, median of %d runs per figure (interleaved)\n",
              base.source.c_str(), args.size, args.size, args.spp, args.runs);
  std::printf("%5s %8s %7s | %-24s %8s %8s %8s %8s %8s\n", "hairs", "count", "model s", "mode",
              "prep s", "render s", "total s", "peak MB", "geom MB");
  std::vector<std::vector<Timing>> all;
  for (int scale : scales) {
    scene::Scene sc = base;
    sc.hair.count = base.hair.count * scale;
    scene::Model m = scene::build_model(sc, device);
    std::vector<scene::Scene> scenes;
    for (const Config& c : kConfigs) scenes.push_back(configured(sc, c));
    // The same strands unshadowed: what the camera rays cost, for the shadows' share.
    scenes.push_back(configured(sc, kConfigs[0]));
    scenes.back().render.shadows = false;
    std::vector<Timing> row = time_configs(scenes, m, device, args.runs);
    for (size_t c = 0; c < row.size(); ++c) {
      const Timing& t = row[c];
      std::printf("%4dx %8zu %7.3f | %-24s %8.3f %8.3f %8.3f %8.0f %8.1f\n", scale,
                  m.strands.size(), m.total_seconds(),
                  c < 3 ? kConfigs[c].name : "strands, no shadows", t.prep, t.render, t.total,
                  t.peak_mb, t.geometry_mb);
    }
    std::fflush(stdout);
    all.push_back(std::move(row));
  }
  std::printf("\nratios (targets in parentheses; the median of the runs' own ratios)\n");
  const auto& first = all.front();
  const auto& last = all.back();
  std::printf("  %dx: texel render / strand render           %.3f  (<= 1)\n", scales.front(),
              paired_ratio(first[2].renders, first[0].renders));
  std::printf("  %dx: texel-shadowed / fibre-shadowed render  %.3f  (<= 0.6)\n", scales.front(),
              paired_ratio(first[1].renders, first[0].renders));
  std::printf("  %dx: texel total / strand total             %.3f  (<= 0.2)\n", scales.back(),
              paired_ratio(last[2].totals, last[0].totals));
  std::printf("  %dx / %dx render: strands %.2f, texel-shadowed strands %.2f, texels %.2f\n",
              scales.back(), scales.front(), last[0].render / first[0].render,
              last[1].render / first[1].render, last[2].render / first[2].render);
  std::printf(
      "  shadows' share of the render (render - unshadowed render), %dx -> %dx: fibre shadows "
      "%.3f -> %.3f s, texel shadows %.3f -> %.3f s\n",
      scales.front(), scales.back(), first[0].render - first[3].render,
      last[0].render - last[3].render, first[1].render - first[3].render,
      last[1].render - last[3].render);
  std::printf(
      "  %dx / %dx peak MB (process): strands %.2f, texels %.2f; render geometry MB: "
      "strands %.2f, texels %.2f\n",
      scales.back(), scales.front(), last[0].peak_mb / first[0].peak_mb,
      last[2].peak_mb / first[2].peak_mb, last[0].geometry_mb / first[0].geometry_mb,
      last[2].geometry_mb / first[2].geometry_mb);

  std::printf("\nfaithfulness at %dx%d, %d spp, against strands with fibre shadows\n", args.size,
              args.size, args.spp);
  {
    scene::Scene sc = base;
    sc.hair.count = base.hair.count * scales.front();
    faithfulness(scene_path.empty() ? "default" : scene_path.c_str(), sc, device,
                 scales.front() == 1 ? &first[0].image : nullptr);
  }
  const std::string long_path = std::string(TRESSEL_SOURCE_DIR) + "/scenes/long_hair.json";
  scene::Scene lh = scene::load_scene(long_path);
  lh.render.width = lh.render.height = args.size;
  lh.render.spp = args.spp;
  faithfulness("scenes/long_hair.json", lh, device, nullptr);
  if (noise_size > 0) noise(base, noise_size, device);
  return 0;
}
