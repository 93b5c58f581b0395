// libFuzzer target: the whole `tressel info` pipeline on a small scene: the
// scene text is read over the built-in default, its sizes are capped so one
// run stays short (at most 400 hairs, head resolution 16, scalp subdivisions 4), then the
// model is built (head, scalp, style, hair) and the straight texels counted,
// as `info` does. Relative paths resolve into tests/fuzz/files (a small head
// OBJ, scalp OBJ and .hair file). Only InputError may come out.
#include <algorithm>
#include <cstdint>
#include <string>

#include "accel/accel.h"
#include "core/error.h"
#include "hair/texel.h"
#include "scene/model.h"
#include "scene/scene.h"

using namespace tressel;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static accel::Device device(1);
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    scene::Scene sc = scene::parse_scene(text, "fuzz.json", TRESSEL_FUZZ_FILES);
    sc.hair.count = std::min(sc.hair.count, 400);
    sc.head.resolution = std::min(sc.head.resolution, 16);
    sc.scalp.subdivisions = std::min(sc.scalp.subdivisions, 4);
    sc.render.texel.tolerance = std::max(sc.render.texel.tolerance, 0.05f);
    sc.render.texel.tip_tolerance = std::max(sc.render.texel.tip_tolerance, 0.01f);
    sc.render.texel.root_tolerance = std::max(sc.render.texel.root_tolerance, 0.005f);
    scene::Model model = scene::build_model(sc, device);
    size_t texels =
        hair::straight_texels(model.styled, model.strands, scene::texel_params(sc)).size();
    (void)texels;
  } catch (const InputError&) {
  }
  return 0;
}
