// The rasterized reference path (METHOD §6, the paper's own renderer): every hair
// a four-sided prism, the head as triangles, Kajiya-Kay per fragment, drawn with
// OpenGL through EGL without a window (Mesa's llvmpipe where there is no GPU).
// Antialiasing: the context's multisampling times jittered passes accumulated in
// a float buffer (the accumulation-buffer method), e.g. 4 x 4 = 16 samples.
// Independent of the ray tracer on purpose: it shares only the scene and strands.
#pragma once

#include <string>
#include <vector>

#include "core/cancel.h"
#include "core/image.h"
#include "core/mesh.h"
#include "hair/hair.h"
#include "scene/scene.h"

namespace tressel::raster {

struct RasterStats {
  std::string renderer;   ///< GL_RENDERER, e.g. "llvmpipe (LLVM 15.0.6, 256 bits)"
  std::string version;    ///< GL_VERSION
  int msaa_samples = 0;   ///< per pass, from the context
  int passes = 0;         ///< jittered passes accumulated
  size_t hair_rings = 0;  ///< cross-sections of the tessellated prisms
  size_t triangles = 0;   ///< hair and head
  double context_seconds = 0, tessellate_seconds = 0, draw_seconds = 0;
};

/// What the rasterizer draws: the scene's camera, lights and materials, the head
/// and the strands. Shadows are not drawn (no shadow map); compare with the ray
/// tracer with render.shadows off.
struct RasterInput {
  const scene::Scene* scene;
  const TriMesh* head;
  const hair::Strands* strands;
  /// Optional: set from another thread to abandon the render (between passes; it
  /// throws Cancelled).
  const CancelFlag* cancel = nullptr;
};

/// A square prism along a strand (exposed for tests): rings of 4 corners at
/// adaptively chosen chain parameters, framed by a rotation-minimizing frame.
struct Prism {
  std::vector<Vec3> corners;   ///< 4 per ring
  std::vector<Vec3> tangents;  ///< 1 per ring, unit
  std::vector<float> params;   ///< chain parameter t in [0,1] of each ring
};
/// Tessellates hair h: each Bézier segment is cut into n pieces, n chosen so the
/// chord error stays under `tolerance`; the square's half side is pi/4 of the
/// radius, which gives the round fibre's mean projected width (perimeter / pi).
Prism tessellate(const hair::Strands& strands, size_t h, float tolerance);

/// Renders channels R G B A coverage (A: fraction of samples covered by anything,
/// coverage: by hair). Throws ExternalError with the EGL/GL reason if no OpenGL
/// 3.3 core context can be made.
Image render(const RasterInput& in, RasterStats* stats, bool progress);

}  // namespace tressel::raster
