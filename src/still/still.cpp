#include "still/still.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <memory>

#include "core/error.h"
#include "core/hash.h"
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

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

void ray_stats(Result& r, const render::RenderStats& s) {
  r.render_seconds = s.seconds;
  r.camera_rays = s.camera_rays;
  r.shadow_rays = s.shadow_rays;
  r.bounce_rays = s.bounce_rays;
}

/// The "hair model" stats line: the model that shaded the hair, and its parameters.
std::string hair_model_stat(const scene::Scene& sc, scene::RenderMode mode) {
  const scene::ChiangHair& c = sc.material.chiang;
  if (sc.material.hair_model != scene::HairModel::chiang) return "kajiya_kay";
  if (mode != scene::RenderMode::strands)
    return "kajiya_kay (chiang was asked for: the " + scene::render_mode_names()[size_t(mode)] +
           " renderer has Kajiya-Kay only)";
  std::string absorption;
  switch (c.absorption) {
    case scene::Absorption::sigma_a:
      absorption = format("sigma_a %g %g %g", c.sigma_a.x, c.sigma_a.y, c.sigma_a.z);
      break;
    case scene::Absorption::reflectance:
      absorption =
          format("reflectance %g %g %g", c.reflectance.x, c.reflectance.y, c.reflectance.z);
      break;
    default:
      absorption = format("eumelanin %g, pheomelanin %g", c.eumelanin, c.pheomelanin);
  }
  return format("chiang (eta %g, beta_m %g, beta_n %g, alpha %g deg, %s; %d bounces)", c.eta,
                c.beta_m, c.beta_n, c.alpha, absorption.c_str(), sc.render.bounces);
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
  view.output.layers.clear();
  return render::render({&view, &m, nullptr, &rs, nullptr, nullptr, {}}, nullptr, false);
}

namespace {

/// The straight texels of a model with their BVH, the head alone and the light cache:
/// what the texel renderer draws with, and where texel-shadowed strands read shadows.
struct TexelStack {
  hair::TexelSet texels;
  accel::RenderScene head;
  accel::TexelScene scene;
  std::unique_ptr<accel::TexelScene> camera;  ///< for the texel renderer's camera rays
  render::TexelIntegrator integrator;
  size_t warmed = 0;    ///< texels whose light cache the sparse pass before the render filled
  int warm_stride = 0;  ///< that pass's pixel spacing
  /// After the sparse pass (every `stride`th pixel) that fills the light cache.
  void warmed_by(int stride) { warmed = integrator.cache_filled(), warm_stride = stride; }
  TexelStack(const scene::Scene& sc, const scene::Model& model, accel::Device& device,
             bool progress, bool camera_rays, const CancelFlag* cancel)
      : texels(hair::make_texel_set(model.styled, model.strands, sc.hair, scene::texel_params(sc))),
        head(device, &model.head, nullptr, {}),
        scene(device, texels.bounds, &texels.hulls),
        camera(camera_rays
                   ? std::make_unique<accel::TexelScene>(device, texels.bounds, &texels.hulls,
                                                         render::camera_margin(sc, texels))
                   : nullptr),
        integrator({&sc, &model.head, &texels, &head, &scene, camera.get(), camera_rays, cancel},
                   progress) {}

  size_t bytes() const { return texels.bytes() + integrator.bytes(); }

  void add_stats(const scene::Scene& sc, Result& r) const {
    const scene::TexelSettings& t = sc.render.texel;
    const int m = texels.density.empty() ? 0 : texels.density[0].size;
    r.stats.push_back(
        {"straight texels",
         format("%zu (tolerance %g, %g where hairs end, %g where they leave the scalp), %d x %d "
                "density maps",
                texels.size(), t.tolerance, t.tip_tolerance, t.root_tolerance, m, m)});
    const size_t filled = integrator.cache_filled(), n = texels.size();
    r.stats.push_back(
        {"light cache",
         format("%zu of %zu texels read, so filled (%.0f%%): %zu by a pass over every %s "
                "pixel before the render, the rest when first read; %d x %d x %d points per "
                "texel and shadowed light",
                filled, n, n ? 100.0 * double(filled) / double(n) : 0.0, warmed,
                warm_stride == 2 ? "other" : format("%dth", warm_stride).c_str(), t.light_samples,
                t.light_samples, t.light_samples_along)});
    if (integrator.has_skin_cache())
      r.stats.push_back({"skin cache", format("%.3f s (the hair's shadow at each head vertex)",
                                              integrator.cache_seconds())});
  }
};

void need_volumes(const scene::Scene& sc, const scene::Model& model, const char* what) {
  if (model.styled.volumes.empty())
    throw InputError(sc.source + ": " + what +
                     " needs curly volumes, and this scene's hair comes from a file (use "
                     "\"strands\" with fibre shadows, or \"raster\")");
}

/// The head's name in the Cryptomatte manifest, and the name of hair from a file
/// (which has no groups); the prefix keeps them apart from any group's name.
constexpr const char* kHeadName = "tressel:head";
constexpr const char* kFileHairName = "tressel:hair";

std::string json_string(const std::string& text) {
  std::string out = "\"";
  for (char c : text) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

/// Cryptomatte's header attributes for the CryptoHair layer: its name, the hash
/// and conversion it uses, and the manifest of names and their hashes (hex).
void add_cryptomatte_metadata(const scene::Model& model, Image& img) {
  char key[16];
  std::snprintf(key, sizeof key, "%08x", murmur3_32(render::kCryptoLayer));
  const std::string prefix = "cryptomatte/" + std::string(key, 7) + "/";
  std::string manifest = "{";
  std::vector<std::string> names{kHeadName};
  for (const auto& g : model.scalp.groups) names.push_back(g.name);
  names.push_back(kFileHairName);
  for (size_t i = 0; i < names.size(); ++i) {
    const float id = cryptomatte_id(names[i]);
    uint32_t bits;
    std::memcpy(&bits, &id, 4);
    char hex[16];
    std::snprintf(hex, sizeof hex, "%08x", bits);
    manifest += (i ? ", " : "") + json_string(names[i]) + ": \"" + hex + "\"";
  }
  img.attributes.push_back({prefix + "name", render::kCryptoLayer});
  img.attributes.push_back({prefix + "hash", "MurmurHash3_32"});
  img.attributes.push_back({prefix + "conversion", "uint32_to_float32"});
  img.attributes.push_back({prefix + "manifest", manifest + "}"});
}

/// Per hair: 1 + the index of its volume's group in the scalp, 0 for hair from a file.
std::vector<uint32_t> hair_groups(const scene::Model& model) {
  std::vector<uint32_t> out(model.strands.size(), 0);
  const auto& vg = model.styled.volume_group;
  for (size_t h = 0; h < out.size(); ++h) {
    const uint32_t v = h < model.strands.volume.size() ? model.strands.volume[h] : UINT32_MAX;
    if (v < vg.size()) out[h] = uint32_t(vg[v]) + 1;
  }
  return out;
}

/// The group_id layer's table, as JSON: {"1": "top_front_left", ...}.
std::string group_table(const scene::Model& model) {
  std::string t = "{";
  for (size_t g = 0; g < model.scalp.groups.size(); ++g) {
    t += (g ? ", \"" : "\"") + std::to_string(g + 1) + "\": \"";
    for (char c : model.scalp.groups[g].name) {
      if (c == '"' || c == '\\') t += '\\';
      t += c;
    }
    t += "\"";
  }
  return t + "}";
}

void render_strands(const scene::Scene& sc, const scene::Model& model, accel::Device& device,
                    bool progress, const CancelFlag* cancel, Result& r,
                    std::chrono::steady_clock::time_point t0) {
  const bool texel_shadows =
      sc.render.shadows && sc.render.shadow_method == scene::ShadowMethod::texels;
  if (texel_shadows) need_volumes(sc, model, "/render/shadows: \"texels\"");
  const int64_t embree_before = device.memory_bytes();
  accel::CurveSet curves =
      render::make_curve_set(model.strands, sc.material.hair.opacity, sc.render);
  check_cancel(cancel);
  accel::RenderScene scene(device, &model.head, &curves, render::render_scene_options(sc));
  check_cancel(cancel);
  std::unique_ptr<TexelStack> stack;
  if (texel_shadows)
    stack = std::make_unique<TexelStack>(sc, model, device, progress, false, cancel);
  r.geometry_bytes = size_t(std::max<int64_t>(0, device.memory_bytes() - embree_before)) +
                     curves.control.size() * sizeof(Vec4) + scene.linear_bytes() +
                     curves.segment_first.size() * 3 * sizeof(uint32_t) +
                     curves.hairs() * (sizeof(float) + sizeof(Vec3)) + (stack ? stack->bytes() : 0);
  render::RenderStats rs;
  render::RenderInput in{&sc, &model.head, &curves, &scene, nullptr, nullptr, {}};
  in.cancel = cancel;
  if (stack) in.texel_shadows = &stack->integrator, in.strands = &model.strands;
  const bool crypto = sc.output.has(scene::Layer::cryptomatte);
  if (sc.output.has(scene::Layer::group_id) || crypto) in.hair_group = hair_groups(model);
  if (crypto) {
    in.crypto_id.push_back(cryptomatte_id(kHeadName));
    for (const auto& g : model.scalp.groups) in.crypto_id.push_back(cryptomatte_id(g.name));
    in.crypto_id.push_back(cryptomatte_id(kFileHairName));  // hair without a group
  }
  if (stack) {
    render::warm_texel_shadows(in, render::kTexelShadowWarmStride);
    stack->warmed_by(render::kTexelShadowWarmStride);
  }
  r.prepare_seconds = seconds_since(t0);
  r.image = render::render(in, &rs, progress);
  if (sc.output.has(scene::Layer::group_id))
    r.image.attributes.push_back({"tressel/group_ids", group_table(model)});
  if (crypto) add_cryptomatte_metadata(model, r.image);
  ray_stats(r, rs);
  const size_t cones = scene.linear_pieces();
  const bool auto_splits = sc.render.curve_splits <= 0;
  if (sc.render.curve_shape == scene::CurveShape::linear)
    r.stats.push_back(
        {"curve segments",
         format("%zu (%zu cones in the BVH: %.2f a segment, within %.3g pixels (%.3g fibre "
                "radii) of the exact curves%s)",
                model.strands.segments(), cones,
                double(cones) / double(std::max<size_t>(1, curves.segment_first.size())),
                double(scene.linear_error_pixels()), double(scene.linear_error()),
                auto_splits ? "; render.curve_tolerance" : "; render.curve_splits")});
  else
    r.stats.push_back({"curve segments",
                       format("%zu (%zu in the BVH: %d pieces each%s%s)", model.strands.segments(),
                              curves.segment_first.size(), curves.splits,
                              auto_splits && scene.flat_curves() ? ", 1 if straight" : "",
                              auto_splits ? "; render.curve_splits auto" : "")});
  const char* shape[] = {"round (tubes)", "flat (ribbons facing the ray)",
                         "linear (cones through the exact curves)"};
  r.stats.push_back({"curve shape", shape[size_t(sc.render.curve_shape)]});
  r.stats.push_back(
      {"BVH build", format("%.3f s%s", scene.build_seconds(),
                           scene.compact() ? " (compact: a million pieces or more)" : "")});
  r.stats.push_back({"shadows", !sc.render.shadows ? "off"
                                : texel_shadows    ? "texels (light cache; the head traced)"
                                                   : "fibres (a ray through every fibre)"});
  if (stack) stack->add_stats(sc, r);
}

void render_texels(const scene::Scene& sc, const scene::Model& model, accel::Device& device,
                   bool progress, const CancelFlag* cancel, Result& r,
                   std::chrono::steady_clock::time_point t0) {
  need_volumes(sc, model, "/render/mode: \"texels\"");
  const int64_t embree_before = device.memory_bytes();
  TexelStack stack(sc, model, device, progress, true, cancel);
  r.geometry_bytes =
      size_t(std::max<int64_t>(0, device.memory_bytes() - embree_before)) + stack.bytes();
  stack.integrator.warm_cache(render::TexelIntegrator::kWarmStride);
  stack.warmed_by(render::TexelIntegrator::kWarmStride);
  r.prepare_seconds = seconds_since(t0);
  render::RenderStats rs;
  r.image = stack.integrator.render(&rs, progress);
  ray_stats(r, rs);
  stack.add_stats(sc, r);
  r.stats.push_back(
      {"BVH build", format("%.3f s", stack.head.build_seconds() + stack.scene.build_seconds() +
                                         stack.camera->build_seconds())});
  r.stats.push_back({"march", format("%g steps per texel width", sc.render.texel.steps)});
}

void render_raster(const scene::Scene& sc, const scene::Model& model, bool progress,
                   const CancelFlag* cancel, Result& r) {
  raster::RasterStats s;
  r.image = raster::render({&sc, &model.head, &model.strands, cancel}, &s, progress);
  r.render_seconds = s.draw_seconds;
  r.prepare_seconds = s.context_seconds + s.tessellate_seconds;
  r.stats.push_back({"OpenGL", s.renderer + ", " + s.version});
  r.stats.push_back({"antialiasing", format("%d samples = %dx multisampling x %d jittered passes",
                                            s.msaa_samples * s.passes, s.msaa_samples, s.passes)});
  r.stats.push_back(
      {"prisms", format("%zu rings, %zu triangles with the head", s.hair_rings, s.triangles)});
  r.stats.push_back({"shadows", "none (the raster reference has no shadow map)"});
  r.stats.push_back({"GL context", format("%.3f s", s.context_seconds)});
  r.stats.push_back({"tessellation", format("%.3f s", s.tessellate_seconds)});
}

}  // namespace

float fibre_pixels(const scene::Scene& sc, const hair::Strands& strands) {
  const Vec3 eye = sc.camera.position;
  const Vec3 forward = glm::normalize(sc.camera.look_at - sc.camera.position);
  const float pixel_angle =
      2.0f * std::tan(radians(sc.camera.fov_y) * 0.5f) / float(sc.render.height);
  // Every hair's midpoint control point, its radius there: the mean diameter on screen.
  double sum = 0;
  size_t n = 0;
  for (size_t h = 0; h < strands.size(); ++h) {
    const uint32_t mid = (strands.offset[h] + strands.offset[h + 1] - 1) / 2;
    const float depth = glm::dot(strands.points[mid] - eye, forward);
    if (!(depth > 0)) continue;
    sum += 2.0 * strands.radius[mid] / (double(depth) * pixel_angle);
    ++n;
  }
  return n ? float(sum / double(n)) : 0.0f;
}

ModeChoice choose_mode(const scene::Scene& sc, const scene::Model& model) {
  ModeChoice c;
  c.mode = sc.render.mode;
  if (c.mode != scene::RenderMode::automatic) return c;
  c.fibre_pixels = fibre_pixels(sc, model.strands);
  if (model.styled.volumes.empty()) {
    c.mode = scene::RenderMode::strands;
    c.reason = "strands: the hair comes from a file (no curly volumes for texels)";
  } else if (c.fibre_pixels < kTexelFibrePixels) {
    c.mode = scene::RenderMode::texels;
    c.reason =
        format("texels: mean fibre diameter %.3g px < %g px", c.fibre_pixels, kTexelFibrePixels);
  } else {
    c.mode = scene::RenderMode::strands;
    c.reason =
        format("strands: mean fibre diameter %.3g px >= %g px", c.fibre_pixels, kTexelFibrePixels);
  }
  return c;
}

scene::Scene frame_view(const scene::Scene& sc) {
  scene::Scene f = sc;
  f.camera = scene::orbit_camera(sc.camera, sc.render.frame);
  f.seed = scene::sample_seed(sc.seed, sc.render.frame);
  return f;
}

Result render(const scene::Scene& scene_in, const scene::Model& model, accel::Device& device,
              bool progress, const CancelFlag* cancel) {
  // The frame's camera and sample seed (the model was built with the scene's own seed).
  const scene::Scene sc = scene_in.render.frame == 0 ? scene_in : frame_view(scene_in);
  Result r;
  auto t0 = std::chrono::steady_clock::now();
  const ModeChoice choice = choose_mode(sc, model);
  r.mode = choice.mode;
  if (sc.render.mode == scene::RenderMode::automatic)
    r.stats.push_back({"auto mode", choice.reason});
  if (!sc.output.layers.empty() && choice.mode != scene::RenderMode::strands)
    r.warnings.push_back("output.layers: the " + scene::render_mode_names()[size_t(choice.mode)] +
                         " renderer writes R G B A Z coverage only; the compositing layers "
                         "come from the strand renderer (render.mode \"strands\")");
  switch (choice.mode) {
    case scene::RenderMode::texels:
      render_texels(sc, model, device, progress, cancel, r, t0);
      break;
    case scene::RenderMode::raster:
      render_raster(sc, model, progress, cancel, r);
      break;
    default:
      render_strands(sc, model, device, progress, cancel, r, t0);
      break;
  }
  if (sc.material.hair_model == scene::HairModel::chiang &&
      choice.mode != scene::RenderMode::strands)
    r.warnings.push_back("material.hair.model \"chiang\": the " +
                         scene::render_mode_names()[size_t(choice.mode)] +
                         " renderer shades the hair with Kajiya-Kay (chiang is the strand "
                         "renderer's, render.mode \"strands\")");
  r.stats.push_back({"hair model", hair_model_stat(sc, choice.mode)});
  r.stats.push_back({"render", format("%.3f s", r.render_seconds)});
  const uint64_t traced = r.camera_rays + r.shadow_rays + r.bounce_rays;
  const double mrays = r.render_seconds > 0 ? double(traced) / r.render_seconds * 1e-6 : 0.0;
  if (r.camera_rays && r.bounce_rays)
    r.stats.push_back(
        {"rays", format("%llu camera + %llu shadow + %llu bounce = %.2f Mrays/s",
                        (unsigned long long)r.camera_rays, (unsigned long long)r.shadow_rays,
                        (unsigned long long)r.bounce_rays, mrays)});
  else if (r.camera_rays)
    r.stats.push_back({"rays", format("%llu camera + %llu shadow = %.2f Mrays/s",
                                      (unsigned long long)r.camera_rays,
                                      (unsigned long long)r.shadow_rays, mrays)});
  return r;
}

}  // namespace tressel::still
