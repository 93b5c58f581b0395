// tools/bench: modeling time of the issue-18 cases, each phase's median of
// several runs (head, scalp, every style phase, hair) and the total's median.
// Cases: the default scene (the short style on the built-in scan); `procedural`, the
// same style on the procedural head (the default before issue 15, which issue 18's
// figures measured), and on that head: 1,000,000 hairs; scalp.subdivisions 256 (300
// hairs); and a 2-million-triangle head (a 1000 x 1000 UV sphere OBJ whose pole rows
// repeat one point, written to a temporary file, 300 hairs).
// Usage: tressel_model_bench [runs=5] [case...]
//        (cases: default procedural hairs1m sphere2m sub256)
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include "common.h"
#include "scene/model.h"

using namespace tressel;

namespace {

/// A unit UV sphere (about the procedural head's size): rows of `n`
/// vertices from pole to pole, n rows of quads as two triangles each (2 n^2
/// triangles); the pole rows repeat one point, so the caps are fans of
/// degenerate triangles, as scans often have.
void write_uv_sphere(const std::string& path, int n) {
  std::ofstream out(path);
  char line[96];
  for (int i = 0; i <= n; ++i) {
    double th = M_PI * i / n;
    for (int j = 0; j < n; ++j) {
      double ph = 2 * M_PI * j / n;
      std::snprintf(line, sizeof line, "v %.6f %.6f %.6f\n", std::sin(th) * std::sin(ph),
                    std::cos(th), std::sin(th) * std::cos(ph));
      out << line;
    }
  }
  auto id = [n](int i, int j) { return i * n + (j % n) + 1; };
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      int a = id(i, j), b = id(i + 1, j), c = id(i + 1, j + 1), d = id(i, j + 1);
      std::snprintf(line, sizeof line, "f %d %d %d\nf %d %d %d\n", a, b, c, a, c, d);
      out << line;
    }
}

scene::Scene make_case(const std::string& name, const std::string& sphere_path) {
  scene::Scene sc = scene::default_scene();
  if (name == "default") return sc;
  // The procedural head with its NoHair spheres at the ears (scenes/short_hair.json).
  sc.head.source = scene::HeadSource::procedural;
  sc.scalp.no_hair.spheres = {{Vec3(0.99f, 0.02f, -0.11f), 0.22f},
                              {Vec3(-0.99f, 0.02f, -0.11f), 0.22f}};
  if (name == "hairs1m") {
    sc.hair.count = 1000000;
  } else if (name == "sphere2m") {
    sc.head.source = scene::HeadSource::obj;
    sc.head.path = sphere_path;
    sc.hair.count = 300;
  } else if (name == "sub256") {
    sc.scalp.subdivisions = 256;
    sc.hair.count = 300;
  } else if (name != "procedural") {
    std::fprintf(stderr, "unknown case %s (default, procedural, hairs1m, sphere2m, sub256)\n",
                 name.c_str());
    std::exit(2);
  }
  return sc;
}

}  // namespace

int main(int argc, char** argv) {
  int runs = argc > 1 ? std::atoi(argv[1]) : 5;
  if (runs < 1) {
    std::fprintf(stderr,
                 "usage: tressel_model_bench [runs>=1] "
                 "[default|procedural|hairs1m|sphere2m|sub256...]\n");
    return 2;
  }
  std::vector<std::string> cases;
  for (int k = 2; k < argc; ++k) cases.push_back(argv[k]);
  if (cases.empty()) cases = {"default", "procedural", "hairs1m", "sphere2m", "sub256"};
  std::string sphere = "/tmp/tressel_model_bench_sphere_" + std::to_string(getpid()) + ".obj";
  for (const std::string& c : cases)
    if (c == "sphere2m") {
      write_uv_sphere(sphere, 1000);
      break;
    }
  accel::Device device(0);
  for (const std::string& c : cases) {
    scene::Scene sc = make_case(c, sphere);
    std::vector<std::string> order;
    std::map<std::string, std::vector<double>> phase;
    std::vector<double> total;
    size_t hairs = 0, volumes = 0, triangles = 0;
    for (int r = 0; r < runs; ++r) {
      auto t0 = std::chrono::steady_clock::now();
      scene::Model m = scene::build_model(sc, device);
      total.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
      for (const auto& p : m.phases) {
        if (!phase.count(p.name)) order.push_back(p.name);
        phase[p.name].push_back(p.seconds);
      }
      hairs = m.strands.size(), volumes = m.styled.volumes.size(), triangles = m.head.triangles.size();
      std::fprintf(stderr, "%s run %d/%d: %.3f s\n", c.c_str(), r + 1, runs, total.back());
    }
    std::printf("%s: %zu head triangles, %zu volumes, %zu hairs; median of %d runs\n", c.c_str(),
                triangles, volumes, hairs, runs);
    for (const auto& name : order)
      std::printf("  %-26s %8.3f s\n", name.c_str(), bench::median(phase[name]));
    std::printf("  %-26s %8.3f s\n", "modeling (total)", bench::median(total));
  }
  std::remove(sphere.c_str());
  return 0;
}
