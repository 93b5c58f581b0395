// The scene: every parameter of a still, as plain structs with defaults. The
// JSON scene file mirrors these structs one to one (key = field name). The
// defaults are the built-in default scene's values (tests/unit/
// scene_defaults_test.cpp checks every value default_scene_json() shows
// against them); its lists (lights, groups, style operations) are its content.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "hair/hair.h"
#include "head/head.h"
#include "scalp/scalp.h"
#include "style/style.h"

namespace tressel::scene {

/// Pinhole camera. World units; fov_y in degrees.
struct Camera {
  Vec3 position{2.6f, 1.2f, 6.9f};
  Vec3 look_at{0, -0.15f, 0};
  Vec3 up{0, 1, 0};
  float fov_y = 29.0f;
};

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

/// Lambertian skin.
struct Skin {
  Vec3 color{0.62f, 0.43f, 0.35f};
};

struct Material {
  KajiyaKay hair;
  Skin skin;
};

enum class HeadSource { procedural, obj };
const std::vector<std::string>& head_source_names();

struct Head {
  HeadSource source = HeadSource::procedural;
  int resolution = 128;           ///< procedural only
  std::string path;               ///< obj only; relative to the scene file
  head::MeshTransform transform;  ///< obj only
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

/// The texel renderer's discretization and march.
struct TexelSettings {
  float tolerance = 0.1f;      ///< straightness relative to the cross-section (METHOD §5)
  int density_resolution = 8;  ///< per-volume (u,v) density map size (power of two)
  float steps = 4.0f;          ///< march steps per texel width
  int light_samples = 3;       ///< light cache points across the fibres, per texel axis u and v
  /// light cache points along the fibres (texel axis s); the ends are shared along a volume
  int light_samples_along = 3;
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
  int curve_splits = 4;   ///< exact de Casteljau pieces per segment in the BVH (speed only)
  TexelSettings texel;
};

/// Hair made elsewhere: a cyHair (.hair) file rendered instead of the styled
/// hair, placed by `transform` (p_world = translation + rotation(p * scale)).
struct HairFile {
  std::string path;  ///< empty: generate hair from the style; relative to the scene file
  head::MeshTransform transform;
  bool use_colors = true;  ///< the file's colours (first point of each hair) over the material's
};

struct Output {
  std::string path = "tressel.exr";
  bool preview = true;  ///< also write <path without .exr>.png
};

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

}  // namespace tressel::scene
