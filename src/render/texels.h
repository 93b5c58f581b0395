// The texel integrator (Kajiya & Kay 1989): camera rays march through the straight
// texels they cross, composited nearest first, with transparency exp(-sum sigma ds)
// and brightness sum_s T(s) (1 - exp(-sigma ds)) sum_i I_i Psi V_i; shadows are the
// transmittance of texel density and the head along the shadow ray.
#pragma once

#include <vector>

#include "accel/accel.h"
#include "core/image.h"
#include "hair/texel.h"
#include "render/render.h"
#include "scene/scene.h"

namespace tressel::render {

/// Everything the texel integrator reads.
struct TexelInput {
  const scene::Scene* scene;
  const TriMesh* head;
  const hair::TexelSet* texels;
  const accel::RenderScene* head_scene;  ///< the head alone (no curves)
  const accel::TexelScene* texel_scene;
};

class TexelIntegrator {
 public:
  /// Precomputes the light cache: per texel, light_samples^3 points per shadowed light
  /// hold the transmittance toward it (Kajiya-Kay's shadow pass).
  TexelIntegrator(const TexelInput& in, bool progress);

  /// Per-thread working memory.
  struct Scratch {
    struct Span {
      int index;     ///< into the gathered box intervals
      float t0, t1;  ///< the exact stretch inside the texel
    };
    std::vector<accel::TexelInterval> intervals;
    std::vector<Vec3> uvs;  ///< per interval: the last inverse-map solution (warm start)
    std::vector<Span> ready, active;
  };

  /// Optical depth (with fibre opacity 1) over the texels of one ray (box intervals as
  /// TexelScene::gather returns them, sorted by t0), marched
  /// with `steps` samples per texel width; density mip level from `footprint` (world).
  /// The march stops once the depth passes `max_depth` (nothing more would get through).
  double optical_depth(const std::vector<accel::TexelInterval>& intervals, const Vec3& org,
                       const Vec3& dir, float steps, float footprint, Scratch& scratch,
                       double max_depth = 12) const;
  /// Fraction of light passing from org along dir over (tnear, tfar): 0 if the head
  /// blocks, else exp(-opacity * optical depth of the texels).
  float transmittance(const Vec3& org, const Vec3& dir, float tnear, float tfar, Scratch& scratch,
                      float footprint = 0) const;

  struct Radiance {
    Vec3 L{0};                ///< what the texels send back toward org
    float transmittance = 1;  ///< what is left for whatever lies behind
    float depth = 0;          ///< ray parameter where the opacity passed 1/2 (0: never)
  };
  /// Marches a camera ray through the texels over (0, tfar). `pixel_angle`: the
  /// footprint per unit distance, for the density level.
  Radiance march(const Vec3& org, const Vec3& dir, float tfar, float pixel_angle, float steps,
                 Scratch& scratch) const;

  /// The full image: channels as render::render.
  Image render(RenderStats* stats, bool progress) const;

  double cache_seconds() const { return cache_seconds_; }
  size_t cache_bytes() const { return cache_.size() * sizeof(float); }

 private:
  float cached_visibility(uint32_t texel, int light, const Vec3& uvs) const;

  TexelInput in_;
  int grid_ = 0;
  std::vector<int> cache_slot_;  ///< per light: its slot in the cache, or -1 (no shadows)
  int slots_ = 0;
  std::vector<float> cache_;  ///< [texel][slot][grid^3]
  double cache_seconds_ = 0;
};

}  // namespace tressel::render
