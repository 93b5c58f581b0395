// One source of defaults: every value the built-in default scene text sets
// outside its lists (lights, groups, style operations) must equal the default
// of the struct field it fills, so code that builds a Scene{} and a user who
// omits a key get the same value as `tressel default-scene` shows.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "scene/scene.h"

using namespace tressel;
using json = nlohmann::json;

namespace {

json vec(const Vec3& v) {
  return json::array({v.x, v.y, v.z});
}

/// The struct defaults, keyed by the scene file's key paths.
std::map<std::string, json> struct_defaults() {
  const scene::Scene s;
  const head::MeshTransform xf;
  std::map<std::string, json> d{
      {"/seed", s.seed},
      {"/camera/position", vec(s.camera.position)},
      {"/camera/look_at", vec(s.camera.look_at)},
      {"/camera/up", vec(s.camera.up)},
      {"/camera/fov_y", s.camera.fov_y},
      {"/head/source", scene::head_source_names()[size_t(s.head.source)]},
      {"/head/resolution", s.head.resolution},
      {"/head/transform/scale", xf.scale},
      {"/head/transform/rotation_deg", vec(xf.rotation_deg)},
      {"/head/transform/translation", vec(xf.translation)},
      {"/scalp/subdivisions", s.scalp.subdivisions},
      {"/scalp/center", vec(s.scalp.center)},
      {"/scalp/rotation_deg", vec(s.scalp.rotation_deg)},
      {"/scalp/scale", vec(s.scalp.scale)},
      {"/scalp/groups", s.scalp.default_groups ? json("default") : json()},
      {"/scalp/max_aspect", s.scalp.max_aspect},
      {"/style/clearance", s.style.clearance},
      {"/style/groups/default/length", s.style.base.length},
      {"/style/groups/default/length_variation", s.style.base.length_variation},
      {"/style/groups/default/density", s.style.base.density},
      {"/style/groups/default/curl/amplitude", s.style.base.curl.amplitude},
      {"/style/groups/default/curl/frequency", s.style.base.curl.frequency},
      {"/style/groups/default/curl/ramp", s.style.base.curl.ramp},
      {"/style/groups/default/curl/phase_spread", s.style.base.curl.phase_spread},
      {"/style/groups/default/frizz/amount", s.style.base.frizz.amount},
      {"/style/groups/default/frizz/frequency", s.style.base.frizz.frequency},
      {"/style/perturb/direction_deg", s.style.perturb.direction_deg},
      {"/style/perturb/tip", s.style.perturb.tip},
      {"/hair/count", s.hair.count},
      {"/hair/root_radius", s.hair.root_radius},
      {"/hair/tip_radius", s.hair.tip_radius},
      {"/material/hair/color", vec(s.material.hair.color)},
      {"/material/hair/specular_color", vec(s.material.hair.specular_color)},
      {"/material/hair/kd", s.material.hair.kd},
      {"/material/hair/ks", s.material.hair.ks},
      {"/material/hair/exponent", s.material.hair.exponent},
      {"/material/hair/opacity", s.material.hair.opacity},
      {"/material/hair/model", scene::hair_model_names()[size_t(s.material.hair_model)]},
      {"/material/hair/eta", s.material.chiang.eta},
      {"/material/hair/beta_m", s.material.chiang.beta_m},
      {"/material/hair/beta_n", s.material.chiang.beta_n},
      {"/material/hair/alpha", s.material.chiang.alpha},
      {"/material/hair/eumelanin", s.material.chiang.eumelanin},
      {"/material/hair/pheomelanin", s.material.chiang.pheomelanin},
      {"/material/skin/color", vec(s.material.skin.color)},
      {"/render/mode", scene::render_mode_names()[size_t(s.render.mode)]},
      {"/render/width", s.render.width},
      {"/render/height", s.render.height},
      {"/render/spp", s.render.spp},
      {"/render/threads", s.render.threads},
      {"/render/filter_radius", s.render.filter_radius},
      {"/render/shadows", s.render.shadows},
      {"/render/background", vec(s.render.background)},
      {"/render/ambient", vec(s.render.ambient)},
      {"/render/exposure", s.render.exposure},
      {"/render/curve_splits",
       s.render.curve_splits > 0 ? json(s.render.curve_splits) : json("auto")},
      {"/render/curve_shape", scene::curve_shape_names()[size_t(s.render.curve_shape)]},
      {"/render/curve_tolerance", s.render.curve_tolerance},
      {"/render/bounces", s.render.bounces},
      {"/render/texel/tolerance", s.render.texel.tolerance},
      {"/render/texel/tip_tolerance", s.render.texel.tip_tolerance},
      {"/render/texel/root_tolerance", s.render.texel.root_tolerance},
      {"/render/texel/density_resolution", s.render.texel.density_resolution},
      {"/render/texel/steps", s.render.texel.steps},
      {"/render/texel/light_samples", s.render.texel.light_samples},
      {"/render/texel/light_samples_along", s.render.texel.light_samples_along},
      {"/output/path", s.output.path},
      {"/output/preview", s.output.preview},
  };
  return d;
}

/// The lists whose elements are the default scene's content, not defaults.
bool is_content(const std::string& path) {
  for (const char* p : {"/lights", "/scalp/no_hair", "/style/whorls", "/style/partings",
                        "/style/lifts", "/style/cuts", "/style/sideburns", "/style/tip_curls"})
    if (path == p) return true;
  // Named groups' own settings are content; "default" is the base of all groups.
  return path.rfind("/style/groups/", 0) == 0 && path.rfind("/style/groups/default", 0) != 0;
}

/// Every leaf of `j` outside the content lists, with its key path.
void leaves(const json& j, const std::string& path, std::map<std::string, json>& out) {
  if (is_content(path)) return;
  if (j.is_object()) {
    for (auto it = j.begin(); it != j.end(); ++it) leaves(it.value(), path + "/" + it.key(), out);
    return;
  }
  out[path] = j;
}

bool same(const json& a, const json& b) {
  if (a.is_number() && b.is_number()) return std::fabs(a.get<double>() - b.get<double>()) < 1e-6;
  if (a.is_array() && b.is_array() && a.size() == b.size()) {
    for (size_t i = 0; i < a.size(); ++i)
      if (!same(a[i], b[i])) return false;
    return true;
  }
  return a == b;
}

}  // namespace

TEST(SceneDefaults, DefaultSceneTextAgreesWithTheStructDefaults) {
  json text = json::parse(scene::default_scene_json(), nullptr, true, /*ignore_comments=*/true);
  std::map<std::string, json> shown;
  leaves(text, "", shown);
  auto defaults = struct_defaults();
  ASSERT_GT(shown.size(), 40u);
  for (const auto& [path, value] : shown) {
    auto it = defaults.find(path);
    if (it == defaults.end()) {
      ADD_FAILURE() << path << " is in the default scene text but not checked here: add it";
      continue;
    }
    EXPECT_TRUE(same(value, it->second)) << path << ": the default scene text says " << value.dump()
                                         << ", the struct default is " << it->second.dump();
  }
}

TEST(SceneDefaults, ParsedDefaultKeepsTheStructDefaultsItShows) {
  // Parsing the text over Scene{} changes nothing outside the content lists.
  scene::Scene d = scene::default_scene();
  scene::Scene s;
  EXPECT_EQ(d.camera.position, s.camera.position);
  EXPECT_EQ(d.hair.count, s.hair.count);
  EXPECT_EQ(d.style.base.length, s.style.base.length);
  EXPECT_EQ(d.material.hair.color, s.material.hair.color);
  EXPECT_EQ(d.render.background, s.render.background);
}
