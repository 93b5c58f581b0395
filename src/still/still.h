// One still from a modeled scene, in the scene's render.mode: the ray tracer on
// strands, the ray tracer on straight texels, or the OpenGL raster reference.
// The one place that knows all three renderers (render and raster never include
// each other); the CLI, the golden tests and the benchmarks call it.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "accel/accel.h"
#include "core/image.h"
#include "scene/model.h"

namespace tressel::still {

struct Result {
  Image image;
  double render_seconds = 0;   ///< the renderer alone (no modeling, no BVH or light cache)
  double prepare_seconds = 0;  ///< BVH builds, light cache, tessellation, GL context
  uint64_t camera_rays = 0, shadow_rays = 0;
  /// Labelled figures for the stats block, in print order.
  std::vector<std::pair<std::string, std::string>> stats;
};

/// Renders `model` (built from `scene`) with the renderer `scene.render.mode` names.
/// Throws InputError where the mode cannot draw this scene (texels need curly volumes).
Result render(const scene::Scene& scene, const scene::Model& model, accel::Device& device,
              bool progress);

/// A picture of the scalp's grouping from the scene's camera (no shadows): each
/// group's quads in its colour with a checkerboard showing its array, NoHair
/// quads dark, quads outside the groups pale.
Image scalp_picture(const scene::Scene& scene, const scalp::Scalp& scalp, accel::Device& device);

}  // namespace tressel::still
