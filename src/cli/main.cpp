// The `tressel` command: render stills, print the default scene, report counts.
#include <sys/stat.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <iostream>

#include "accel/accel.h"
#include "core/error.h"
#include "image/image_io.h"
#include "render/render.h"
#include "scene/model.h"
#include "scene/scene.h"
#include "tressel/version.h"

using namespace tressel;

namespace {

struct RenderOptions {
  std::string scene_path, output;
  int spp = 0, width = 0, height = 0, threads = -1;
  bool quiet = false, no_preview = false;
};

scene::Scene load(const std::string& path) {
  return path.empty() ? scene::default_scene() : scene::load_scene(path);
}

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

void check_output_path(const std::string& path) {
  if (!ends_with(path, ".exr")) throw InputError("output " + path + ": must end in .exr");
  auto slash = path.find_last_of('/');
  if (slash == std::string::npos) return;
  std::string dir = path.substr(0, slash);
  struct stat st;
  if (!dir.empty() && (stat(dir.c_str(), &st) != 0 || !S_ISDIR(st.st_mode)))
    throw InputError("output " + path + ": directory " + dir + " does not exist");
}

int cmd_render(const RenderOptions& o) {
  scene::Scene sc = load(o.scene_path);
  if (o.spp) sc.render.spp = o.spp;
  if (o.width) sc.render.width = o.width;
  if (o.height) sc.render.height = o.height;
  if (o.threads >= 0) sc.render.threads = o.threads;
  if (!o.output.empty()) sc.output.path = o.output;
  if (o.no_preview) sc.output.preview = false;
  check_output_path(sc.output.path);

  accel::Device device(sc.render.threads);
  if (!o.quiet) std::fprintf(stderr, "modeling %s ...\n", sc.source.c_str());
  scene::Model model = scene::build_model(sc, device);
  accel::CurveSet curves =
      render::make_curve_set(model.strands, sc.material.hair.opacity, sc.render.curve_splits);
  accel::RenderScene rs(device, &model.head, &curves, {});
  render::RenderStats stats;
  Image img = render::render({&sc, &model.head, &curves, &rs}, &stats, !o.quiet);
  image::write_exr(sc.output.path, img);
  std::string png;
  if (sc.output.preview) {
    png = image::preview_path(sc.output.path);
    image::write_png_preview(png, img, sc.render.exposure);
  }
  if (!o.quiet) {
    uint64_t rays = stats.camera_rays + stats.shadow_rays;
    std::printf("wrote %s%s%s\n", sc.output.path.c_str(), png.empty() ? "" : " and ", png.c_str());
    std::printf("  image           %d x %d, %d spp\n", sc.render.width, sc.render.height,
                sc.render.spp);
    std::printf("  hair quads      %zu (curly volumes)\n", model.styled.volumes.size());
    std::printf("  hairs           %zu\n", model.strands.size());
    std::printf("  curve segments  %zu (%zu in the BVH)\n", model.strands.segments(),
                curves.segment_first.size());
    std::printf("  modeling        %.3f s (head %.3f, scalp %.3f, style %.3f, hair %.3f)\n",
                model.total_seconds(), model.head_seconds, model.scalp_seconds, model.style_seconds,
                model.hair_seconds);
    std::printf("  BVH build       %.3f s\n", rs.build_seconds());
    std::printf("  render          %.3f s\n", stats.seconds);
    std::printf("  rays            %llu camera + %llu shadow = %.2f Mrays/s\n",
                (unsigned long long)stats.camera_rays, (unsigned long long)stats.shadow_rays,
                stats.seconds > 0 ? rays / stats.seconds * 1e-6 : 0.0);
  }
  return 0;
}

int cmd_info(const std::string& path) {
  scene::Scene sc = load(path);
  accel::Device device(sc.render.threads);
  scene::Model model = scene::build_model(sc, device);
  std::printf("scene           %s\n", sc.source.c_str());
  std::printf("head triangles  %zu\n", model.head.triangles.size());
  std::printf("scalp quads     %zu (n = %d), %zu grow hair\n", model.scalp.sphere.quads.size(),
              model.scalp.sphere.n, model.scalp.hair_quads.size());
  std::printf("curly volumes   %zu\n", model.styled.volumes.size());
  std::printf("hairs           %zu\n", model.strands.size());
  std::printf("curve segments  %zu\n", model.strands.segments());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Tressel: hairstyles from curly volumetric textures, ray traced with Embree."};
  app.set_version_flag("--version", std::string("tressel ") + TRESSEL_VERSION);
  app.require_subcommand(1);

  RenderOptions ro;
  auto* render = app.add_subcommand("render", "Render a still to EXR (plus a PNG preview).");
  render
      ->add_option("scene", ro.scene_path, "Scene file (JSON); omitted: the built-in default scene")
      ->check(CLI::ExistingFile);
  render->add_option("-o,--output", ro.output,
                     "Output EXR path (default: the scene's output.path)");
  render->add_option("--spp", ro.spp, "Samples per pixel, 1..4096")->check(CLI::Range(1, 4096));
  render->add_option("--width", ro.width, "Image width in pixels, 1..16384")
      ->check(CLI::Range(1, 16384));
  render->add_option("--height", ro.height, "Image height in pixels, 1..16384")
      ->check(CLI::Range(1, 16384));
  render->add_option("--threads", ro.threads, "Worker threads, 0 = all cores (0..1024)")
      ->check(CLI::Range(0, 1024));
  render->add_flag("-q,--quiet", ro.quiet, "No progress line and no stats");
  render->add_flag("--no-preview", ro.no_preview, "Do not write the PNG preview");

  auto* def = app.add_subcommand("default-scene",
                                 "Print the built-in default scene as a scene file to start from.");
  std::string info_path;
  auto* info = app.add_subcommand("info", "Model a scene and print its counts.");
  info->add_option("scene", info_path, "Scene file; omitted: the built-in default")
      ->check(CLI::ExistingFile);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  try {
    if (*render) return cmd_render(ro);
    if (*def) {
      std::cout << scene::default_scene_json();
      return 0;
    }
    if (*info) return cmd_info(info_path);
  } catch (const InputError& e) {
    std::fprintf(stderr, "tressel: error: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "tressel: error: %s\n", e.what());
    return 3;
  }
  return 0;
}
