// The scene: every parameter of a still, as plain structs with defaults. The
// JSON scene file mirrors these structs one to one (key = field name). The
// defaults are the built-in default scene's values (tests/unit/
// scene_defaults_test.cpp checks every value default_scene_json() shows
// against them); its lists (lights, groups, style operations) are its content.
#pragma once

#include <algorithm>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "hair/hair.h"
#include "head/fit.h"
#include "head/head.h"
#include "scalp/scalp.h"
#include "style/style.h"

namespace tressel::scene {

/// A turntable: frame k of `frames` turns the camera (position, look_at, up) by
/// degrees * k / frames about `axis` through `center`. frames 0: no orbit.
struct Orbit {
  Vec3 axis{0, 1, 0};
  float degrees = 360.0f;
  int frames = 0;
  Vec3 center{0};
};

/// Pinhole camera. World units; fov_y in degrees.
struct Camera {
  Vec3 position{2.6f, 1.2f, 6.9f};
  Vec3 look_at{0, -0.15f, 0};
  Vec3 up{0, 1, 0};
  float fov_y = 29.0f;
  Orbit orbit;
};

/// The camera of frame `frame` (0 .. orbit.frames - 1) of the camera's orbit.
Camera orbit_camera(const Camera& c, int frame);

enum class LightType { directional, point };
/// The string table shared by the scene parser and any CLI that names light types.
const std::vector<std::string>& light_type_names();

/// A light. Directional: `direction` points from the scene toward the light.
/// Point: `position`, with inverse-square falloff. Radiance scale = color * intensity.
struct Light {
  LightType type = LightType::directional;
  Vec3 direction{0, 1, 1};
  Vec3 position{0, 5, 5};
  Vec3 color{1, 1, 1};
  float intensity = 1.0f;
  bool shadows = true;
};

/// Kajiya-Kay hair parameters (Kajiya & Kay 1989): diffuse kd sin(T,L) times
/// color, specular ks ((T.L)(T.E) + sin(T,L) sin(T,E))^exponent times
/// specular_color; opacity is the fraction of light one fibre blocks in shadows.
struct KajiyaKay {
  Vec3 color{0.22f, 0.12f, 0.055f};
  Vec3 specular_color{1.0f, 0.9f, 0.78f};
  float kd = 0.85f;
  float ks = 0.18f;
  float exponent = 60.0f;
  float opacity = 0.55f;
};

/// The hair's shading model: Kajiya-Kay (the paper's; the default) or Chiang et al.
/// 2016's physically based fibre (strands mode only; texels and raster shade with
/// Kajiya-Kay and warn).
enum class HairModel { kajiya_kay, chiang };
const std::vector<std::string>& hair_model_names();

/// Where the chiang model's absorption comes from: melanin concentrations, sigma_a
/// given directly, or a reflectance colour inverted through beta_n (Chiang 2016).
enum class Absorption { melanin, sigma_a, reflectance };

/// Chiang et al. 2016 hair parameters, named as pbrt-v4 and Mitsuba 3 name them: index
/// of refraction, longitudinal and azimuthal roughness, cuticle tilt in degrees,
/// and the absorption (per unit of fibre radius) by one of three routes.
struct ChiangHair {
  float eta = 1.55f;
  float beta_m = 0.3f;
  float beta_n = 0.3f;
  float alpha = 2.0f;
  Absorption absorption = Absorption::melanin;
  float eumelanin = 1.3f;
  float pheomelanin = 0.0f;
  Vec3 sigma_a{0.06f, 0.1f, 0.2f};      ///< with absorption sigma_a
  Vec3 reflectance{0.3f, 0.2f, 0.12f};  ///< with absorption reflectance
};

/// Lambertian skin.
struct Skin {
  Vec3 color{0.62f, 0.43f, 0.35f};
};

/// The scene file's /material/hair object fills `hair` (Kajiya-Kay and the shadow
/// opacity, which both models use), `hair_model` (its "model") and `chiang`.
struct Material {
  KajiyaKay hair;
  HairModel hair_model = HairModel::kajiya_kay;
  ChiangHair chiang;
  Skin skin;
};

enum class HeadSource { procedural, obj, scan };
const std::vector<std::string>& head_source_names();

struct Head {
  HeadSource source = HeadSource::scan;  ///< scan: the built-in Lee Perry-Smith scan
  int resolution = 128;                  ///< procedural only
  std::string path;                      ///< obj only; relative to the scene file
  head::MeshTransform transform;         ///< obj and scan (for scan: after its own placement)
  /// obj only: find the transform instead (head::fit_head); absent: use `transform`
  std::optional<head::FitParams> fit;
};

/// Which renderer draws the hair: the ray tracer on strands (Embree curves), the
/// ray tracer on straight texels (volumetric, Kajiya-Kay 1989), or the OpenGL
/// rasterizer on four-sided prisms (the paper's reference path).
/// `auto` picks strands or texels for the whole image from the fibres' size on
/// screen (still::choose_mode).
enum class RenderMode { strands, texels, raster, automatic };
const std::vector<std::string>& render_mode_names();

/// How the strand renderer shadows hair: a shadow ray through every fibre (each
/// passing 1 - opacity), or the texels' light cache read at the strand's (u, v, t).
enum class ShadowMethod { fibres, texels };
const std::vector<std::string>& shadow_method_names();

/// The strands' Embree curve primitive (render.curve_shape): "round" tubes (the
/// default), or "flat" ribbons that face each ray (pbrt-v4's hair curves): the
/// same Bézier centre line and width as seen along the ray, intersected by a
/// cheaper test; the silhouettes agree, the hit lies in the ribbon instead of on
/// the tube's near side (docs/SHADING.md); or "linear": cones through points of the
/// exact curve, each segment cut into as many as keep every cone's axis within
/// render.curve_tolerance pixels of the Bézier (Embree's cone linear curves: the
/// same fibres to within that, about 40% less render time; docs/PERFORMANCE.md).
enum class CurveShape { round, flat, linear };
const std::vector<std::string>& curve_shape_names();

/// The texel renderer's discretization and march.
struct TexelSettings {
  float tolerance = 0.1f;        ///< straightness relative to the cross-section (METHOD §5)
  float tip_tolerance = 0.03f;   ///< the same where hairs end (TEXELS.md)
  float root_tolerance = 0.01f;  ///< the same where hairs leave the scalp (TEXELS.md)
  int density_resolution = 8;    ///< per-volume (u,v) density map size (power of two)
  float steps = 4.0f;            ///< march steps per texel width
  int light_samples = 3;         ///< light cache points across the fibres, per texel axis u and v
  /// light cache points along the fibres (texel axis s); the ends are shared along a volume
  int light_samples_along = 3;
};

/// A region of the frame, in pbrt-v4's --pixelbounds convention: pixels
/// [x0, x1) x [y0, y1), x right and y down from the top-left corner. The default
/// (all zero) is the whole frame.
struct PixelBounds {
  int x0 = 0, x1 = 0, y0 = 0, y1 = 0;
  bool whole() const { return x0 == 0 && x1 == 0 && y0 == 0 && y1 == 0; }
  int width() const { return x1 - x0; }
  int height() const { return y1 - y0; }
};

/// Render settings; the CLI may override these (and output).
struct RenderSettings {
  RenderMode mode = RenderMode::strands;
  int width = 768, height = 768;
  int spp = 16;                ///< samples per pixel
  int threads = 0;             ///< 0 = all cores
  float filter_radius = 1.0f;  ///< tent filter radius in pixels
  bool shadows = true;         ///< "shadows": false, true (= "fibres") or "texels"
  ShadowMethod shadow_method = ShadowMethod::fibres;
  Vec3 background{0.05f, 0.055f, 0.065f};
  Vec3 ambient{0.07f, 0.07f, 0.08f};
  float exposure = 1.0f;  ///< PNG preview only; the EXR stays scene-referred
  /// Exact de Casteljau pieces per segment in the BVH (speed and memory only); 0: "auto",
  /// chosen from the segment count (render::auto_curve_splits).
  int curve_splits = 0;
  CurveShape curve_shape = CurveShape::round;
  /// curve_shape "linear" with curve_splits "auto": how far (in pixels of the frame, at
  /// the segment's distance from the eye) the cones' axes may stray from the exact curve.
  float curve_tolerance = 0.25f;
  /// Strands with the chiang model: path-traced bounces through the hair after the
  /// direct lighting (importance-sampled, Russian roulette); 0 = direct only.
  int bounces = 0;
  TexelSettings texel;
  PixelBounds pixel_bounds;  ///< the region to render (a tile); whole() = the frame
  /// Frame of the camera's orbit (0 without one); seeds the pixel samples with
  /// (seed, frame), so the frames of a turntable do not share their noise.
  int frame = 0;

  /// The region rendered: pixel_bounds, or the whole width x height frame.
  PixelBounds region() const {
    return pixel_bounds.whole() ? PixelBounds{0, width, 0, height} : pixel_bounds;
  }
};

/// Why `b` is not a region of a width x height frame (empty when it is).
std::string pixel_bounds_problem(const PixelBounds& b, int width, int height);

/// The seed of the pixel samples: the scene's seed for frame 0, else one derived
/// from (seed, frame). The hair's seed stays the scene's: every frame draws the same hair.
uint64_t sample_seed(uint64_t seed, int frame);

/// Hair made elsewhere: a cyHair (.hair) file rendered instead of the styled
/// hair, placed by `transform` (p_world = translation + rotation(p * scale)).
struct HairFile {
  std::string path;  ///< empty: generate hair from the style; relative to the scene file
  head::MeshTransform transform;
  bool use_colors = true;  ///< the file's colours (first point of each hair) over the material's
};

/// Compositing layers the EXR may carry besides R G B A Z coverage (strands
/// mode; the others write the beauty only): diffuse, specular, ambient and
/// background radiance (they sum to R G B), each light's visibility, the hair
/// tangent, an integer id per hair group (the table in the EXR header), and a
/// Cryptomatte layer of the hair groups and the head (CryptoHair, six ranks).
enum class Layer { diffuse, specular, ambient, background, shadow, tangent, group_id, cryptomatte };
const std::vector<std::string>& layer_names();

struct Output {
  std::string path = "tressel.exr";
  bool preview = true;        ///< also write <path without .exr>.png
  std::vector<Layer> layers;  ///< none by default; "all" or a list in the scene file
  bool has(Layer l) const { return std::find(layers.begin(), layers.end(), l) != layers.end(); }
};

/// Layers from "all" or a comma-separated list of layer names (the CLI's --layers);
/// throws InputError naming `what` and the valid names.
std::vector<Layer> parse_layers(const std::string& text, const std::string& what);

struct Scene {
  uint64_t seed = 1;
  Camera camera;
  std::vector<Light> lights;
  Head head;
  scalp::ScalpParams scalp;
  style::StyleParams style;
  hair::HairParams hair;
  HairFile hair_file;
  Material material;
  RenderSettings render;
  Output output;

  std::string source = "<built-in default>";  ///< where it came from, for messages
  /// Where each value of the scene file starts (line, column), by key path
  /// (JSON pointer), so that checks after parsing can locate their problems.
  std::map<std::string, std::pair<int, int>> positions;
  std::string base_dir = ".";  ///< relative paths resolve against this
};

/// The built-in default scene as JSON text (what `tressel default-scene` prints).
const std::string& default_scene_json();
/// The built-in default scene, parsed from default_scene_json().
Scene default_scene();
/// Parses scene JSON over the built-in default: a key that is present replaces
/// the default's value (an array such as /lights replaces it whole), a key that
/// is absent keeps it. `name` is used in messages. Throws InputError listing every
/// problem as "name:line:col: /key/path: what was expected (got ...)".
Scene parse_scene(const std::string& text, const std::string& name,
                  const std::string& base_dir = ".");
/// Reads and parses a scene file.
Scene load_scene(const std::string& path);

/// The `"head": { ... }` object that places the scene's OBJ head by `xf`
/// instead of its `fit` (what `tressel info` prints, to paste into the scene).
std::string frozen_head_json(const Scene& scene, const head::MeshTransform& xf);

}  // namespace tressel::scene
