#include "scene/scene.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <set>
#include <sstream>

#include "core/error.h"
#include "scene/json_reader.h"

namespace tressel::scene {

const std::vector<std::string>& light_type_names() {
  static const std::vector<std::string> names{"directional", "point"};
  return names;
}

const std::vector<std::string>& shadow_method_names() {
  static const std::vector<std::string> names{"fibres", "texels"};
  return names;
}

const std::vector<std::string>& curve_shape_names() {
  static const std::vector<std::string> names{"round", "flat", "linear"};
  return names;
}

const std::vector<std::string>& render_mode_names() {
  static const std::vector<std::string> names{"strands", "texels", "raster", "auto"};
  return names;
}

const std::vector<std::string>& hair_model_names() {
  static const std::vector<std::string> names{"kajiya_kay", "chiang"};
  return names;
}

const std::vector<std::string>& head_source_names() {
  static const std::vector<std::string> names{"procedural", "obj", "scan"};
  return names;
}

const std::string& default_scene_json() {
  // The built-in default: the same structure as any scene file, every key shown.
  static const std::string text = R"json({
  // Tressel scene file. Units: 1 = 10 cm; Y up, the face looks toward +Z.
  "seed": 1,
  "camera": {
    "position": [2.6, 1.2, 6.9],
    "look_at": [0.0, -0.15, 0.0],
    "up": [0.0, 1.0, 0.0],
    "fov_y": 29.0
    // "orbit": { "axis": [0, 1, 0], "degrees": 360, "frames": 120, "center": [0, 0, 0] }
    // makes a turntable: `tressel render --frame K` renders frame K (docs/FARM.md)
  },
  "lights": [
    // direction points from the scene toward the light
    { "type": "directional", "direction": [-0.45, 0.75, 0.55], "color": [1.0, 0.96, 0.9], "intensity": 2.2, "shadows": true },
    { "type": "directional", "direction": [0.8, 0.2, 0.3], "color": [0.55, 0.65, 0.85], "intensity": 0.2, "shadows": false },
    { "type": "point", "position": [1.5, 3.0, -6.0], "color": [1.0, 0.9, 0.8], "intensity": 5.0, "shadows": false }
  ],
  // "scan": the Lee Perry-Smith head scan built into Tressel ("Infinite, 3D Head Scan"
  // by Lee Perry-Smith, CC-BY 3.0, www.triplegangers.com; data/heads/), placed on the
  // scalp sphere, then moved by "transform". "procedural": the built-in procedural head
  // ({ "source": "procedural", "resolution": 128 }). "obj" reads "path" (relative to
  // this file), placed by "transform": { "scale", "rotation_deg", "translation" }, or
  // found by "fit": "auto" or { "up": "+Z", "forward": "-Y", "units_per_scene_unit": 10 }
  // (a mesh in centimetres with Z up, the face toward -Y); `tressel info` prints the
  // transform the fit found
  "head": { "source": "scan",
            "transform": { "scale": 1.0, "rotation_deg": [0.0, 0.0, 0.0], "translation": [0.0, 0.0, 0.0] } },
  "scalp": {
    "subdivisions": 20,
    "center": [0.0, 0.0, 0.0],
    "rotation_deg": [0.0, 0.0, 0.0],
    "scale": [1.0, 1.0, 1.0],
    // "default": the built-in 20-group layout for this subdivision (see `tressel info`),
    // or a list: [ { "name": "top", "rects": [ { "face": "+Y", "i": [0, 9], "j": [0, 19] } ] } ]
    "groups": "default",
    // "obj": "scalp.obj" reads vertices and groups written by `tressel scalp` (and edited)
    // NoHair at the scan's ears (the procedural head's: [+-0.99, 0.02, -0.11], radius 0.22)
    "no_hair": { "vertices": [], "groups": [],
                 "spheres": [ { "center": [0.66, -0.1, -0.1], "radius": 0.22 },
                              { "center": [-0.66, -0.1, -0.1], "radius": 0.22 } ] },
    "max_aspect": 8.0
  },
  // The paper's short hairstyle (Fig. 4-5), as scenes/short_hair_scanned.json.
  "style": {
    "clearance": 0.03,
    "groups": {
      "default": {
        "length": 1.15,
        "length_variation": 0.06,
        "density": 1.0,
        // curl: a helix across each strand (amplitude in root cross-sections, frequency in
        // turns per unit length); frizz: a seeded smooth offset (docs/STYLING.md)
        "curl": { "amplitude": 0.0, "frequency": 0.0, "ramp": 0.2, "phase_spread": 0.15 },
        "frizz": { "amount": 0.0, "frequency": 2.0 }
      },
      "top_front_left": {
        "length": 0.95
      },
      "top_front_right": {
        "length": 0.95
      },
      "forehead_left": {
        "length": 0.45
      },
      "forehead_right": {
        "length": 0.45
      },
      "temple_left": {
        "length": 0.5
      },
      "temple_right": {
        "length": 0.5
      },
      "side_left_front": {
        "length": 0.8
      },
      "side_right_front": {
        "length": 0.8
      }
    },
    "whorls": [
      {
        "groups": [
          "crown_left",
          "crown_right"
        ],
        "amount": 0.8
      }
    ],
    "partings": [
      {
        "left": "top_front_left",
        "right": "top_front_right",
        "front_deg": 90.0,
        "rear_deg": 0.0
      }
    ],
    "lifts": [
      {
        "left": "forehead_left",
        "right": "forehead_right",
        "angle_deg": 30.0
      }
    ],
    "cuts": [
      {
        "groups": [
          "top_front_left",
          "top_front_right",
          "forehead_left",
          "forehead_right",
          "temple_left",
          "temple_right"
        ],
        "kind": "angle",
        "angle_deg": 22.0
      }
    ],
    "sideburns": [
      {
        "groups": [
          "sideburn_left",
          "sideburn_right"
        ],
        "length": 0.3,
        "clearance": 0.008
      }
    ],
    "tip_curls": [],
    "perturb": {
      "direction_deg": 2.0,
      "tip": 0.25
    }
  },
  "hair": { "count": 40600, "root_radius": 0.0009, "tip_radius": 0.0003 },
  "material": {
    "hair": {
      "color": [0.22, 0.12, 0.055],
      "specular_color": [1.0, 0.9, 0.78],
      "kd": 0.85,
      "ks": 0.18,
      "exponent": 60.0,
      "opacity": 0.55,
      // "chiang": Chiang et al. 2016's fibre model (strands mode; docs/SHADING.md).
      // Its absorption: "eumelanin"/"pheomelanin", or "sigma_a": [r, g, b], or
      // "reflectance": [r, g, b] (one of the three).
      "model": "kajiya_kay",
      "eta": 1.55,
      "beta_m": 0.3,
      "beta_n": 0.3,
      "alpha": 2.0,
      "eumelanin": 1.3,
      "pheomelanin": 0.0
    },
    "skin": { "color": [0.62, 0.43, 0.35] }
  },
  "render": {
    "mode": "strands",
    "width": 768,
    "height": 768,
    "spp": 16,
    "threads": 0,
    "filter_radius": 1.0,
    "shadows": true,
    "background": [0.05, 0.055, 0.065],
    "ambient": [0.07, 0.07, 0.08],
    "exposure": 1.0,
    "curve_splits": "auto",
    "curve_shape": "round",
    "curve_tolerance": 0.25,
    "bounces": 0,
    "texel": { "tolerance": 0.1, "tip_tolerance": 0.03, "root_tolerance": 0.01,
               "density_resolution": 8, "steps": 4, "light_samples": 3, "light_samples_along": 3 }
    // "pixel_bounds": [x0, x1, y0, y1] renders only that region (a tile; docs/FARM.md)
  },
  // "layers": "all", or a list of "diffuse", "specular", "ambient", "background",
  // "shadow", "tangent", "group_id", "cryptomatte", adds compositing layers to the EXR
  // (strands mode)
  "output": { "path": "tressel.exr", "preview": true }
}
)json";
  return text;
}

namespace {

void read_camera(ReadContext& ctx, const json* j, Camera& c) {
  ObjectReader r(ctx, j, "/camera");
  r.vec3("position", c.position);
  r.vec3("look_at", c.look_at);
  r.vec3("up", c.up);
  r.number("fov_y", c.fov_y, 0.0f, 179.0f, true);
  if (const json* o = r.take("orbit")) {
    ObjectReader orbit(ctx, o, "/camera/orbit");
    orbit.vec3("axis", c.orbit.axis, -1e6f, 1e6f);
    orbit.number("degrees", c.orbit.degrees, -36000.0f, 36000.0f);
    c.orbit.frames = 0;
    orbit.integer("frames", c.orbit.frames, 1, 1000000);
    orbit.vec3("center", c.orbit.center);
    if (orbit.ok() && c.orbit.frames == 0)
      ctx.problem("/camera/orbit/frames", "is required: the number of frames, 1..1000000");
    if (orbit.ok() && glm::length(c.orbit.axis) < 1e-6f)
      ctx.problem("/camera/orbit/axis", "must not be zero");
  }
  if (r.ok()) {
    Vec3 f = c.look_at - c.position;
    if (glm::length(f) < 1e-6f)
      ctx.problem("/camera/look_at", "must differ from /camera/position");
    else if (glm::length(glm::cross(glm::normalize(f), c.up)) < 1e-4f)
      ctx.problem("/camera/up", "must not be parallel to the view direction");
  }
}

void read_lights(ReadContext& ctx, const json* j, std::vector<Light>& lights) {
  if (!j) return;
  if (!j->is_array()) {
    ctx.problem("/lights",
                "must be an array of light objects (got " + std::string(j->type_name()) + ")");
    return;
  }
  lights.clear();
  for (size_t i = 0; i < j->size(); ++i) {
    std::string path = "/lights/" + std::to_string(i);
    Light l;
    ObjectReader r(ctx, &(*j)[i], path);
    r.enumeration("type", l.type, light_type_names());
    if (l.type == LightType::directional) {
      r.vec3("direction", l.direction);
      if (glm::length(l.direction) < 1e-6f)
        ctx.problem(path + "/direction", "must not be zero");
      else
        l.direction = glm::normalize(l.direction);
    } else {
      r.vec3("position", l.position);
    }
    r.vec3("color", l.color, 0.0f, 1e6f);
    r.number("intensity", l.intensity, 0.0f, 1e9f);
    r.boolean("shadows", l.shadows);
    lights.push_back(l);
  }
}

/// An axis of head.fit: one of axis_names(), or "auto" (empty).
void read_fit_axis(ReadContext& ctx, const json* v, const std::string& path,
                   std::optional<head::Axis>& out) {
  out.reset();
  if (!v || (v->is_string() && v->get<std::string>() == "auto")) return;
  const auto& names = head::axis_names();
  if (v->is_string())
    for (size_t i = 0; i < names.size(); ++i)
      if (names[i] == v->get<std::string>()) {
        out = head::Axis(i);
        return;
      }
  std::string list;
  for (const std::string& n : names) list += "\"" + n + "\", ";
  ctx.problem(path, "must be one of " + list + "or \"auto\" (got " + v->dump() + ")");
}

/// head.fit: "auto", or { up, forward, units_per_scene_unit }, each a value or
/// "auto" (as is a key left out).
void read_head_fit(ReadContext& ctx, const json& j, std::optional<head::FitParams>& fit) {
  head::FitParams p;
  if (j.is_string() && j.get<std::string>() == "auto") {
    fit = p;
    return;
  }
  if (!j.is_object()) {
    ctx.problem("/head/fit",
                "must be \"auto\" or an object { \"up\", \"forward\", "
                "\"units_per_scene_unit\" } (got " +
                    j.dump() + ")");
    return;
  }
  ObjectReader r(ctx, &j, "/head/fit");
  read_fit_axis(ctx, r.take("up"), "/head/fit/up", p.up);
  read_fit_axis(ctx, r.take("forward"), "/head/fit/forward", p.forward);
  if (p.up && p.forward && int(*p.up) / 2 == int(*p.forward) / 2)
    ctx.problem("/head/fit/forward", "must be perpendicular to /head/fit/up (got up \"" +
                                         head::axis_names()[size_t(*p.up)] + "\", forward \"" +
                                         head::axis_names()[size_t(*p.forward)] + "\")");
  if (const json* v = r.take("units_per_scene_unit")) {
    const bool automatic = v->is_string() && v->get<std::string>() == "auto";
    const double x = v->is_number() ? v->get<double>() : 0.0;
    if (!automatic && !(v->is_number() && std::isfinite(x) && x >= 1e-6 && x <= 1e6))
      ctx.problem("/head/fit/units_per_scene_unit",
                  "must be a number in [1e-06, 1e+06], the mesh units in one scene unit (10 cm: "
                  "10 for centimetres, 100 for millimetres), or \"auto\" (got " +
                      v->dump() + ")");
    else if (!automatic)
      p.units_per_scene_unit = float(x);
  }
  fit = p;
}

void read_head_transform(ReadContext& ctx, ObjectReader& r, head::MeshTransform& xf) {
  ObjectReader t(ctx, r.take("transform"), "/head/transform");
  t.number("scale", xf.scale, 0.0f, 1e6f, true);
  t.vec3("rotation_deg", xf.rotation_deg, -360.0f, 360.0f);
  t.vec3("translation", xf.translation);
}

void read_head(ReadContext& ctx, const json* j, Head& h) {
  ObjectReader r(ctx, j, "/head");
  r.enumeration("source", h.source, head_source_names());
  if (h.source == HeadSource::procedural) {
    r.integer("resolution", h.resolution, 8, 2048);
  } else if (h.source == HeadSource::scan) {
    read_head_transform(ctx, r, h.transform);
  } else {
    r.string("path", h.path);
    if (r.ok() && h.path.empty())
      ctx.problem("/head/path", "is required when /head/source is \"obj\"");
    read_head_transform(ctx, r, h.transform);
    if (const json* f = r.take("fit")) read_head_fit(ctx, *f, h.fit);
    const head::MeshTransform& xf = h.transform;
    if (h.fit && (xf.scale != 1 || xf.rotation_deg != Vec3(0) || xf.translation != Vec3(0)))
      ctx.problem("/head/fit",
                  "cannot be combined with a /head/transform other than the identity: the fit "
                  "finds the transform (remove /head/transform, or remove /head/fit to keep the "
                  "transform)");
  }
}

bool valid_group_name(const std::string& n) {
  if (n.empty() || n == "NoHair" || n == "ungrouped") return false;
  for (char c : n)
    if (std::isspace(static_cast<unsigned char>(c))) return false;
  return true;
}

void read_int_pair(ReadContext& ctx, const json* v, const std::string& path, int& lo, int& hi) {
  if (!v) {
    ctx.problem(path, "is required: [first, last] cell indices");
    return;
  }
  if (!v->is_array() || v->size() != 2 || !(*v)[0].is_number_integer() ||
      !(*v)[1].is_number_integer()) {
    ctx.problem(path, "must be [first, last] cell indices (got " + v->dump() + ")");
    return;
  }
  lo = (*v)[0].get<int>(), hi = (*v)[1].get<int>();
  if (lo < 0 || hi < lo)
    ctx.problem(path, "must satisfy 0 <= first <= last (got " + v->dump() + ")");
}

void read_groups(ReadContext& ctx, const json* j, scalp::ScalpParams& s) {
  if (!j) return;
  if (j->is_string() && j->get<std::string>() == "default") {
    s.default_groups = true;
    s.groups.clear();
    return;
  }
  if (!j->is_array()) {
    ctx.problem("/scalp/groups",
                "must be \"default\" or an array of groups (got " + j->dump() + ")");
    return;
  }
  s.default_groups = false;
  s.groups.clear();
  std::set<std::string> names;
  for (size_t g = 0; g < j->size(); ++g) {
    std::string path = "/scalp/groups/" + std::to_string(g);
    scalp::LayoutGroup lg;
    ObjectReader r(ctx, &(*j)[g], path);
    r.string("name", lg.name);
    if (r.ok() && !valid_group_name(lg.name))
      ctx.problem(
          path + "/name",
          "must be a non-empty name without spaces, other than NoHair and ungrouped (got \"" +
              lg.name + "\")");
    else if (r.ok() && !names.insert(lg.name).second)
      ctx.problem(path + "/name", "names a second group \"" + lg.name + "\"");
    const json* rects = r.take("rects");
    if (r.ok() && (!rects || !rects->is_array() || rects->empty())) {
      ctx.problem(path + "/rects", "must be a non-empty array of { face, i, j } rectangles");
    } else if (rects) {
      for (size_t k = 0; k < rects->size(); ++k) {
        std::string rp = path + "/rects/" + std::to_string(k);
        scalp::LayoutRect rect;
        ObjectReader rr(ctx, &(*rects)[k], rp);
        rr.enumeration("face", rect.face, scalp::cube_face_names());
        if (rr.ok()) {
          read_int_pair(ctx, rr.take("i"), rp + "/i", rect.i0, rect.i1);
          read_int_pair(ctx, rr.take("j"), rp + "/j", rect.j0, rect.j1);
        }
        lg.rects.push_back(rect);
      }
    }
    s.groups.push_back(lg);
  }
}

void read_no_hair(ReadContext& ctx, const json* j, scalp::NoHair& nh) {
  ObjectReader r(ctx, j, "/scalp/no_hair");
  if (const json* v = r.take("vertices")) {
    nh.vertices.clear();
    if (!v->is_array())
      ctx.problem("/scalp/no_hair/vertices", "must be an array of vertex indices");
    else
      for (size_t i = 0; i < v->size(); ++i) {
        if (!(*v)[i].is_number_integer())
          ctx.problem("/scalp/no_hair/vertices/" + std::to_string(i),
                      "must be a vertex index (got " + (*v)[i].dump() + ")");
        else
          nh.vertices.push_back((*v)[i].get<int64_t>());
      }
  }
  if (const json* v = r.take("groups")) {
    nh.groups.clear();
    if (!v->is_array())
      ctx.problem("/scalp/no_hair/groups", "must be an array of group names");
    else
      for (size_t i = 0; i < v->size(); ++i) {
        if (!(*v)[i].is_string())
          ctx.problem("/scalp/no_hair/groups/" + std::to_string(i),
                      "must be a group name (got " + (*v)[i].dump() + ")");
        else
          nh.groups.push_back((*v)[i].get<std::string>());
      }
  }
  if (const json* v = r.take("spheres")) {
    nh.spheres.clear();
    if (!v->is_array())
      ctx.problem("/scalp/no_hair/spheres", "must be an array of { center, radius }");
    else
      for (size_t i = 0; i < v->size(); ++i) {
        scalp::NoHairSphere sp;
        ObjectReader sr(ctx, &(*v)[i], "/scalp/no_hair/spheres/" + std::to_string(i));
        sr.vec3("center", sp.center);
        sr.number("radius", sp.radius, 0.0f, 1e6f, true);
        nh.spheres.push_back(sp);
      }
  }
}

void read_scalp(ReadContext& ctx, const json* j, scalp::ScalpParams& s,
                const std::string& base_dir) {
  ObjectReader r(ctx, j, "/scalp");
  r.integer("subdivisions", s.subdivisions, 1, 256);
  r.vec3("center", s.center);
  r.vec3("rotation_deg", s.rotation_deg, -360.0f, 360.0f);
  r.vec3("scale", s.scale, 1e-3f, 1e3f);
  read_groups(ctx, r.take("groups"), s);
  std::string obj;
  r.string("obj", obj);
  if (!obj.empty()) s.obj = obj[0] == '/' ? obj : base_dir + "/" + obj;
  read_no_hair(ctx, r.take("no_hair"), s.no_hair);
  r.number("max_aspect", s.max_aspect, 1.0f, 1e6f);
}

/// The chiang keys of /material/hair; the absorption may be given one way only.
void read_chiang(ReadContext& ctx, ObjectReader& h, Material& m) {
  h.enumeration("model", m.hair_model, hair_model_names());
  ChiangHair& c = m.chiang;
  h.number("eta", c.eta, 1.0f, 3.0f, true);
  h.number("beta_m", c.beta_m, 0.0f, 1.0f, true);
  h.number("beta_n", c.beta_n, 0.0f, 1.0f, true);
  h.number("alpha", c.alpha, -30.0f, 30.0f);
  const std::string base = "/material/hair/";
  std::vector<std::string> given;
  for (const char* k : {"eumelanin", "pheomelanin", "sigma_a", "reflectance"})
    if (ctx.positions.count(base + k)) given.push_back(k);
  auto has = [&](const char* k) { return std::find(given.begin(), given.end(), k) != given.end(); };
  const bool melanin = has("eumelanin") || has("pheomelanin");
  const int ways = int(melanin) + int(has("sigma_a")) + int(has("reflectance"));
  if (ways > 1) {
    std::string list;
    for (const std::string& g : given) list += (list.empty() ? "" : ", ") + g;
    ctx.problem(base + given.back(),
                "the absorption is given one way: \"eumelanin\"/\"pheomelanin\", "
                "\"sigma_a\" or \"reflectance\" (got " +
                    list + ")");
  }
  h.number("eumelanin", c.eumelanin, 0.0f, 100.0f);
  h.number("pheomelanin", c.pheomelanin, 0.0f, 100.0f);
  h.vec3("sigma_a", c.sigma_a, 0.0f, 1000.0f);
  h.vec3("reflectance", c.reflectance, 0.001f, 1.0f);
  if (melanin)
    c.absorption = Absorption::melanin;
  else if (has("sigma_a"))
    c.absorption = Absorption::sigma_a;
  else if (has("reflectance"))
    c.absorption = Absorption::reflectance;
}

void read_material(ReadContext& ctx, const json* j, Material& m) {
  ObjectReader r(ctx, j, "/material");
  ObjectReader h(ctx, r.take("hair"), "/material/hair");
  h.vec3("color", m.hair.color, 0.0f, 1.0f);
  h.vec3("specular_color", m.hair.specular_color, 0.0f, 1.0f);
  h.number("kd", m.hair.kd, 0.0f, 10.0f);
  h.number("ks", m.hair.ks, 0.0f, 10.0f);
  h.number("exponent", m.hair.exponent, 0.0f, 10000.0f);
  h.number("opacity", m.hair.opacity, 0.0f, 1.0f);
  read_chiang(ctx, h, m);
  ObjectReader s(ctx, r.take("skin"), "/material/skin");
  s.vec3("color", m.skin.color, 0.0f, 1.0f);
}

void read_render(ReadContext& ctx, const json* j, RenderSettings& s) {
  ObjectReader r(ctx, j, "/render");
  r.enumeration("mode", s.mode, render_mode_names());
  r.integer("width", s.width, 1, 16384);
  r.integer("height", s.height, 1, 16384);
  r.integer("spp", s.spp, 1, 4096);
  r.integer("threads", s.threads, 0, 1024);
  r.number("filter_radius", s.filter_radius, 0.0f, 4.0f, true);
  if (const json* v = r.take("shadows")) {
    // true / false, or the method: "fibres" (true's) or "texels".
    if (v->is_boolean()) {
      s.shadows = v->get<bool>();
    } else if (v->is_string() && v->get<std::string>() == "fibres") {
      s.shadows = true, s.shadow_method = ShadowMethod::fibres;
    } else if (v->is_string() && v->get<std::string>() == "texels") {
      s.shadows = true, s.shadow_method = ShadowMethod::texels;
    } else {
      ctx.problem("/render/shadows",
                  "must be true, false, \"fibres\" or \"texels\" (got " + v->dump() + ")");
    }
  }
  r.vec3("background", s.background, 0.0f, 1e6f);
  r.vec3("ambient", s.ambient, 0.0f, 1e6f);
  r.number("exposure", s.exposure, 0.0f, 1e6f, true);
  if (const json* v = r.take("curve_splits")) {
    // "auto" (from the segment count: render::auto_curve_splits) or 1..16 pieces.
    if (v->is_string() && v->get<std::string>() == "auto") {
      s.curve_splits = 0;
    } else if (v->is_number_integer() && v->get<long long>() >= 1 && v->get<long long>() <= 16) {
      s.curve_splits = int(v->get<long long>());
    } else {
      ctx.problem("/render/curve_splits",
                  "must be \"auto\" or an integer in [1, 16] (got " + v->dump() + ")");
    }
  }
  r.enumeration("curve_shape", s.curve_shape, curve_shape_names());
  r.number("curve_tolerance", s.curve_tolerance, 0.01f, 16.0f);
  r.integer("bounces", s.bounces, 0, 64);
  if (const json* b = r.take("pixel_bounds")) {
    // [x0, x1, y0, y1], half-open pixel ranges; checked against the size in validate.
    const bool ok =
        b->is_array() && b->size() == 4 && std::all_of(b->begin(), b->end(), [](const json& v) {
          return v.is_number_integer() && v.get<int64_t>() >= 0 && v.get<int64_t>() <= 16384;
        });
    if (!ok)
      ctx.problem("/render/pixel_bounds",
                  "must be [x0, x1, y0, y1]: four integers 0..16384 (got " + b->dump() + ")");
    else if ((*b)[0].get<int>() >= (*b)[1].get<int>() || (*b)[2].get<int>() >= (*b)[3].get<int>())
      ctx.problem("/render/pixel_bounds",
                  "must be x0 < x1 and y0 < y1 (the ranges are half-open; got " + b->dump() + ")");
    else
      s.pixel_bounds = {(*b)[0].get<int>(), (*b)[1].get<int>(), (*b)[2].get<int>(),
                        (*b)[3].get<int>()};
  }
  ObjectReader t(ctx, r.take("texel"), "/render/texel");
  t.number("tolerance", s.texel.tolerance, 0.0f, 10.0f, true);
  t.number("tip_tolerance", s.texel.tip_tolerance, 0.0f, 10.0f, true);
  t.number("root_tolerance", s.texel.root_tolerance, 0.0f, 10.0f, true);
  t.integer("density_resolution", s.texel.density_resolution, 1, 256);
  t.number("steps", s.texel.steps, 0.0f, 1024.0f, true);
  t.integer("light_samples", s.texel.light_samples, 1, 8);
  t.integer("light_samples_along", s.texel.light_samples_along, 1, 8);
}

std::vector<std::string> read_names(ReadContext& ctx, const json* v, const std::string& path) {
  std::vector<std::string> out;
  if (!v) {
    ctx.problem(path, "is required: an array of group names");
    return out;
  }
  if (!v->is_array() || v->empty()) {
    ctx.problem(path, "must be a non-empty array of group names (got " + v->dump() + ")");
    return out;
  }
  for (size_t i = 0; i < v->size(); ++i) {
    if (!(*v)[i].is_string())
      ctx.problem(path + "/" + std::to_string(i),
                  "must be a group name (got " + (*v)[i].dump() + ")");
    else
      out.push_back((*v)[i].get<std::string>());
  }
  return out;
}

/// Reads an array of objects at `key` into `list` (replacing it), calling
/// f(reader, path) for each element.
template <class T, class F>
void read_list(ReadContext& ctx, ObjectReader& parent, const char* key, const std::string& path,
               std::vector<T>& list, F&& f) {
  const json* v = parent.take(key);
  if (!v) return;
  list.clear();
  if (!v->is_array()) {
    ctx.problem(path, "must be an array (got " + std::string(v->type_name()) + ")");
    return;
  }
  for (size_t i = 0; i < v->size(); ++i) {
    std::string p = path + "/" + std::to_string(i);
    ObjectReader r(ctx, &(*v)[i], p);
    if (r.ok()) f(r, p);
  }
}

/// The most turns a curled hair may make (its segments grow with them; see
/// hair::kMaxCurlSegments).
constexpr float kMaxCurlTurns = 100.0f;

/// `curl` and `frizz` of a group (style::Curl, style::Frizz).
void read_curl(ReadContext& ctx, ObjectReader& r, const std::string& path, style::GroupStyle& g) {
  if (const json* c = r.take("curl")) {
    ObjectReader o(ctx, c, path + "/curl");
    o.number("amplitude", g.curl.amplitude, 0.0f, 4.0f);
    o.number("frequency", g.curl.frequency, 0.0f, 50.0f);
    o.number("ramp", g.curl.ramp, 0.0f, 1.0f);
    o.number("phase_spread", g.curl.phase_spread, 0.0f, 1.0f);
  }
  if (const json* f = r.take("frizz")) {
    ObjectReader o(ctx, f, path + "/frizz");
    o.number("amount", g.frizz.amount, 0.0f, 4.0f);
    o.number("frequency", g.frizz.frequency, 0.0f, 50.0f, true);
  }
  const float turns = g.curl.frequency * g.length * (1 + g.length_variation);
  if (g.curl.active() && turns > kMaxCurlTurns) {
    char buf[160];
    std::snprintf(buf, sizeof buf,
                  "must make at most %g turns over the group's longest hair (%g x %g = %g): "
                  "lower the frequency or the length",
                  double(kMaxCurlTurns), double(g.curl.frequency),
                  double(g.length * (1 + g.length_variation)), double(turns));
    ctx.problem(path + "/curl/frequency", buf);
  }
}

void read_group_style(ReadContext& ctx, const json* j, const std::string& path,
                      style::GroupStyle& g) {
  ObjectReader r(ctx, j, path);
  r.number("length", g.length, 0.0f, 100.0f, true);
  r.number("length_variation", g.length_variation, 0.0f, 0.9f);
  r.number("density", g.density, 0.0f, 100.0f);
  r.vec3("color", g.color, 0.0f, 1.0f);
  read_curl(ctx, r, path, g);
  if (const json* v = r.take("corner_rotation_deg")) {
    bool ok = v->is_array() && v->size() == 4;
    for (size_t k = 0; ok && k < 4; ++k)
      ok = (*v)[k].is_array() && (*v)[k].size() == 2 && (*v)[k][0].is_number() &&
           (*v)[k][1].is_number();
    if (!ok) {
      ctx.problem(path + "/corner_rotation_deg",
                  "must be 4 pairs [about_vertical, tilt_down] in degrees, for corners (0,0), "
                  "(0,cols), (rows,0), "
                  "(rows,cols) (got " +
                      v->dump() + ")");
    } else {
      for (size_t k = 0; k < 4; ++k) {
        Vec2 a((*v)[k][0].get<float>(), (*v)[k][1].get<float>());
        if (std::fabs(a.x) > 180 || std::fabs(a.y) > 180)
          ctx.problem(path + "/corner_rotation_deg/" + std::to_string(k),
                      "angles must be in [-180, 180] (got " + (*v)[k].dump() + ")");
        else
          g.corner_rotation_deg[k] = a;
      }
    }
  }
}

void read_style(ReadContext& ctx, const json* j, style::StyleParams& s) {
  ObjectReader r(ctx, j, "/style");
  r.number("clearance", s.clearance, 0.0f, 1.0f);
  if (const json* g = r.take("groups")) {
    if (!g->is_object()) {
      ctx.problem("/style/groups",
                  "must be an object of group names (got " + std::string(g->type_name()) + ")");
    } else {
      s.groups.clear();
      if (g->contains("default"))
        read_group_style(ctx, &(*g)["default"], "/style/groups/default", s.base);
      for (auto it = g->begin(); it != g->end(); ++it) {
        if (it.key() == "default") continue;
        style::GroupStyle gs = s.base;
        read_group_style(ctx, &it.value(), "/style/groups/" + it.key(), gs);
        s.groups[it.key()] = gs;
      }
    }
  }
  read_list(ctx, r, "whorls", "/style/whorls", s.whorls,
            [&](ObjectReader& o, const std::string& p) {
              style::Whorl w;
              w.groups = read_names(ctx, o.take("groups"), p + "/groups");
              o.number("amount", w.amount, 0.0f, 1.0f);
              s.whorls.push_back(w);
            });
  auto read_parting = [&](ObjectReader& o, const std::string& p, bool lift) {
    style::Parting pt;
    o.string("left", pt.left);
    o.string("right", pt.right);
    if (pt.left.empty()) ctx.problem(p + "/left", "is required: a group name");
    if (pt.right.empty()) ctx.problem(p + "/right", "is required: a group name");
    if (lift) {
      float a = 30;
      o.number("angle_deg", a, -90.0f, 90.0f);
      pt.front_deg = pt.rear_deg = a;
    } else {
      o.number("front_deg", pt.front_deg, -180.0f, 180.0f);
      o.number("rear_deg", pt.rear_deg, -180.0f, 180.0f);
    }
    return pt;
  };
  read_list(ctx, r, "partings", "/style/partings", s.partings,
            [&](ObjectReader& o, const std::string& p) {
              s.partings.push_back(read_parting(o, p, false));
            });
  read_list(ctx, r, "lifts", "/style/lifts", s.lifts, [&](ObjectReader& o, const std::string& p) {
    s.lifts.push_back(read_parting(o, p, true));
  });
  read_list(ctx, r, "cuts", "/style/cuts", s.cuts, [&](ObjectReader& o, const std::string& p) {
    style::Cut c;
    c.groups = read_names(ctx, o.take("groups"), p + "/groups");
    o.enumeration("kind", c.kind, style::cut_kind_names());
    if (c.kind == style::CutKind::plane) {
      o.vec3("point", c.point);
      o.vec3("normal", c.normal);
      if (glm::length(c.normal) < 1e-6f) ctx.problem(p + "/normal", "must not be zero");
    } else if (c.kind == style::CutKind::angle) {
      o.number("angle_deg", c.angle_deg, -89.0f, 89.0f);
    } else {
      o.number("length", c.length, 0.0f, 100.0f, true);
    }
    s.cuts.push_back(c);
  });
  read_list(ctx, r, "sideburns", "/style/sideburns", s.sideburns,
            [&](ObjectReader& o, const std::string& p) {
              style::Sideburns sb;
              sb.groups = read_names(ctx, o.take("groups"), p + "/groups");
              o.number("length", sb.length, 0.0f, 10.0f, true);
              o.number("clearance", sb.clearance, 0.0f, 1.0f);
              s.sideburns.push_back(sb);
            });
  read_list(ctx, r, "tip_curls", "/style/tip_curls", s.tip_curls,
            [&](ObjectReader& o, const std::string& p) {
              style::TipCurl tc;
              tc.groups = read_names(ctx, o.take("groups"), p + "/groups");
              o.number("amount", tc.amount, -2.0f, 2.0f);
              o.number("length", tc.length, 0.0f, 10.0f, true);
              s.tip_curls.push_back(tc);
            });
  ObjectReader pr(ctx, r.take("perturb"), "/style/perturb");
  pr.number("direction_deg", s.perturb.direction_deg, 0.0f, 45.0f);
  pr.number("tip", s.perturb.tip, 0.0f, 1.0f);
}

}  // namespace

namespace {

/// Parses `text` over `s`: keys that are present replace the values in `s`.
void parse_into(Scene& s, const std::string& text, const std::string& name,
                const std::string& base_dir) {
  ReadContext ctx;
  ctx.name = name;
  json root = parse_json(text, ctx);
  s.positions = ctx.positions;
  {
    ObjectReader r(ctx, &root, "");
    r.seed("seed", s.seed);
    read_camera(ctx, r.take("camera"), s.camera);
    read_lights(ctx, r.take("lights"), s.lights);
    read_head(ctx, r.take("head"), s.head);
    read_scalp(ctx, r.take("scalp"), s.scalp, base_dir);
    read_style(ctx, r.take("style"), s.style);
    {
      ObjectReader h(ctx, r.take("hair"), "/hair");
      h.integer("count", s.hair.count, 0, 20000000);
      h.number("root_radius", s.hair.root_radius, 0.0f, 1.0f, true);
      h.number("tip_radius", s.hair.tip_radius, 0.0f, 1.0f, true);
      std::string source = s.hair_file.path.empty() ? "generated" : "file";
      static const std::vector<std::string> sources{"generated", "file"};
      int which = source == "file";
      h.enumeration("source", which, sources);
      if (which == 1) {
        h.string("path", s.hair_file.path);
        if (h.ok() && s.hair_file.path.empty())
          ctx.problem("/hair/path", "is required when /hair/source is \"file\"");
        else if (!s.hair_file.path.empty() && s.hair_file.path[0] != '/')
          s.hair_file.path = base_dir + "/" + s.hair_file.path;
        ObjectReader t(ctx, h.take("transform"), "/hair/transform");
        t.number("scale", s.hair_file.transform.scale, 0.0f, 1e6f, true);
        t.vec3("rotation_deg", s.hair_file.transform.rotation_deg, -360.0f, 360.0f);
        t.vec3("translation", s.hair_file.transform.translation);
        h.boolean("use_colors", s.hair_file.use_colors);
      } else {
        s.hair_file.path.clear();
      }
    }
    read_material(ctx, r.take("material"), s.material);
    read_render(ctx, r.take("render"), s.render);
    {
      ObjectReader o(ctx, r.take("output"), "/output");
      o.string("path", s.output.path);
      o.boolean("preview", s.output.preview);
      if (const json* l = o.take("layers")) {
        // "all", or an array of layer names.
        s.output.layers.clear();
        std::string list;
        for (const auto& n : layer_names()) list += (list.empty() ? "\"" : ", \"") + n + "\"";
        if (l->is_string() && l->get<std::string>() == "all") {
          for (size_t k = 0; k < layer_names().size(); ++k) s.output.layers.push_back(Layer(k));
        } else if (!l->is_array()) {
          ctx.problem("/output/layers", "must be \"all\" or an array of layer names (" + list +
                                            "); got " + l->dump());
        } else {
          for (size_t i = 0; i < l->size(); ++i) {
            const json& v = (*l)[i];
            const auto& names = layer_names();
            auto it = v.is_string() ? std::find(names.begin(), names.end(), v.get<std::string>())
                                    : names.end();
            if (it == names.end())
              ctx.problem("/output/layers/" + std::to_string(i),
                          "must be one of " + list + " (got " + v.dump() + ")");
            else if (!s.output.has(Layer(it - names.begin())))
              s.output.layers.push_back(Layer(it - names.begin()));
          }
        }
      }
      if (o.ok() && s.output.path.empty()) ctx.problem("/output/path", "must not be empty");
      const std::string base = s.output.path.substr(s.output.path.find_last_of('/') + 1);
      if (o.ok() && (base == ".exr" || (!s.output.path.empty() && base.empty())))
        ctx.problem("/output/path",
                    "needs a file name before .exr (got \"" + s.output.path + "\")");
    }
  }
  if (!ctx.problems.empty()) throw InputError(ctx.problems);
}

}  // namespace

const std::vector<std::string>& layer_names() {
  static const std::vector<std::string> names{"diffuse", "specular", "ambient",  "background",
                                              "shadow",  "tangent",  "group_id", "cryptomatte"};
  return names;
}

std::vector<Layer> parse_layers(const std::string& text, const std::string& what) {
  std::vector<Layer> out;
  const auto& names = layer_names();
  if (text == "all") {
    for (size_t k = 0; k < names.size(); ++k) out.push_back(Layer(k));
    return out;
  }
  std::stringstream in(text);
  std::string name;
  while (std::getline(in, name, ',')) {
    auto it = std::find(names.begin(), names.end(), name);
    if (it == names.end()) {
      std::string list;
      for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
      throw InputError(what + ": unknown layer \"" + name + "\" (layers: all, or a list of " +
                       list + ")");
    }
    if (std::find(out.begin(), out.end(), Layer(it - names.begin())) == out.end())
      out.push_back(Layer(it - names.begin()));
  }
  if (out.empty()) throw InputError(what + ": give \"all\" or a list of layer names");
  return out;
}

Camera orbit_camera(const Camera& c, int frame) {
  if (c.orbit.frames <= 0) return c;
  const float angle = radians(c.orbit.degrees * float(frame) / float(c.orbit.frames));
  const Mat3 R = rotation_axis(glm::normalize(c.orbit.axis), angle);
  Camera out = c;
  out.position = c.orbit.center + R * (c.position - c.orbit.center);
  out.look_at = c.orbit.center + R * (c.look_at - c.orbit.center);
  out.up = R * c.up;
  return out;
}

std::string pixel_bounds_problem(const PixelBounds& b, int width, int height) {
  if (b.whole()) return "";
  auto str = [](int v) { return std::to_string(v); };
  if (b.x0 < 0 || b.y0 < 0 || b.x0 >= b.x1 || b.y0 >= b.y1)
    return "must be x0 < x1 and y0 < y1, none negative (got " + str(b.x0) + "," + str(b.x1) + "," +
           str(b.y0) + "," + str(b.y1) + ")";
  if (b.x1 > width || b.y1 > height)
    return "must lie within the " + str(width) + "x" + str(height) + " frame (got x1 " + str(b.x1) +
           ", y1 " + str(b.y1) + "; the ranges are half-open)";
  return "";
}

uint64_t sample_seed(uint64_t seed, int frame) {
  if (frame == 0) return seed;
  // SplitMix64 of (seed, frame): the frames' sample patterns are unrelated.
  uint64_t z = seed + 0x9e3779b97f4a7c15ull * (uint64_t(frame) + 1);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

Scene default_scene() {
  Scene s;
  parse_into(s, default_scene_json(), "<built-in default>", ".");
  return s;
}

Scene parse_scene(const std::string& text, const std::string& name, const std::string& base_dir) {
  Scene s = default_scene();
  parse_into(s, text, name, base_dir);
  s.source = name;
  s.base_dir = base_dir;
  return s;
}

namespace {
/// The shortest decimal that reads back as the same float (without an
/// exponent for the sizes a scene has).
std::string shortest(float x) {
  char buf[32];
  const bool plain = std::fabs(x) >= 1e-4f && std::fabs(x) < 1e9f;
  for (int digits = 1; digits <= 9; ++digits) {
    std::snprintf(buf, sizeof buf, "%.*g", digits, double(x));
    if (std::strtof(buf, nullptr) == x && !(plain && std::strchr(buf, 'e'))) break;
  }
  return buf;
}

std::string vec3_json(const Vec3& v) {
  return "[" + shortest(v.x) + ", " + shortest(v.y) + ", " + shortest(v.z) + "]";
}
}  // namespace

std::string frozen_head_json(const Scene& scene, const head::MeshTransform& xf) {
  // -0 reads back as 0 and looks like a mistake.
  Vec3 rot = xf.rotation_deg + Vec3(0.0f), tr = xf.translation + Vec3(0.0f);
  return "\"head\": { \"source\": \"obj\", \"path\": " + json(scene.head.path).dump() +
         ", \"transform\": { \"scale\": " + shortest(xf.scale) +
         ", \"rotation_deg\": " + vec3_json(rot) + ", \"translation\": " + vec3_json(tr) + " } }";
}

Scene load_scene(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open scene file");
  std::stringstream ss;
  ss << in.rdbuf();
  auto slash = path.find_last_of('/');
  std::string dir = slash == std::string::npos ? "." : path.substr(0, slash);
  return parse_scene(ss.str(), path, dir.empty() ? "/" : dir);
}

}  // namespace tressel::scene
