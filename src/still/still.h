// One still from a modeled scene, in the scene's render.mode: the ray tracer on
// strands, the ray tracer on straight texels, or the OpenGL raster reference.
// The one place that knows all three renderers (render and raster never include
// each other); the CLI, the golden tests and the benchmarks call it.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "accel/accel.h"
#include "core/cancel.h"
#include "core/image.h"
#include "scene/model.h"

namespace tressel::still {

struct Result {
  Image image;
  scene::RenderMode mode = scene::RenderMode::strands;  ///< the renderer that ran
  double render_seconds = 0;   ///< the renderer alone (no modeling, no BVH or light cache)
  double prepare_seconds = 0;  ///< BVH builds, light cache, tessellation, GL context
  uint64_t camera_rays = 0, shadow_rays = 0;
  uint64_t bounce_rays = 0;  ///< strands with the chiang model and render.bounces > 0
  /// What the renderer held for this still besides the model: its geometry arrays
  /// (curves, or texels, hulls, density maps and caches) and Embree's BVH memory.
  size_t geometry_bytes = 0;
  /// Labelled figures for the stats block, in print order.
  std::vector<std::pair<std::string, std::string>> stats;
  /// What the render could not do as asked (e.g. layers in a mode without them).
  std::vector<std::string> warnings;
};

/// render.mode "auto" draws texels where the mean fibre diameter on screen is below
/// this many pixels: a fibre then covers under a tenth of a pixel, single fibres no
/// longer show, and the strands converge to what the texels' density draws.
constexpr float kTexelFibrePixels = 0.1f;

/// The mean diameter of a fibre on screen, in pixels: over every hair, at its middle
/// control point, 2 r / (depth * pixel angle).
float fibre_pixels(const scene::Scene& scene, const hair::Strands& strands);

struct ModeChoice {
  scene::RenderMode mode;  ///< never automatic
  float fibre_pixels = 0;  ///< measured for "auto" only
  std::string reason;      ///< for "auto": what was chosen and why
};
/// The renderer for the scene: render.mode, or for "auto" strands or texels from
/// fibre_pixels against kTexelFibrePixels (strands for hair from a file).
ModeChoice choose_mode(const scene::Scene& scene, const scene::Model& model);

/// The scene as frame render.frame draws it: the camera turned along its orbit,
/// and the pixel samples seeded by (seed, frame) (scene::sample_seed).
scene::Scene frame_view(const scene::Scene& scene);

/// Renders `model` (built from `scene`) with the renderer `scene.render.mode` names,
/// frame scene.render.frame (frame_view), the pixels of scene.render.pixel_bounds.
/// Throws InputError where the mode cannot draw this scene (texels need curly volumes).
/// With `cancel` given, the renderer checks it between units of work (tiles, light
/// cache chunks, raster passes) and throws Cancelled once it is set.
Result render(const scene::Scene& scene, const scene::Model& model, accel::Device& device,
              bool progress, const CancelFlag* cancel = nullptr);

/// A picture of the scalp's grouping from the scene's camera (no shadows): each
/// group's quads in its colour with a checkerboard showing its array, NoHair
/// quads dark, quads outside the groups pale.
Image scalp_picture(const scene::Scene& scene, const scalp::Scalp& scalp, accel::Device& device);

}  // namespace tressel::still
