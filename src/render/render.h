// The ray tracer: pinhole camera, Kajiya-Kay or chiang hair (render/chiang.h) and
// Lambert skin, shadows with per-fibre opacity, stratified samples with a tent
// filter, TBB over tiles.
#pragma once

#include <cstdint>

#include "accel/accel.h"
#include "core/cancel.h"
#include "core/image.h"
#include "hair/hair.h"
#include "scene/scene.h"

namespace tressel::render {

/// Camera rays: origin at the eye, direction through film point (x, y) in pixels
/// (x right, y down from the top-left corner).
struct PinholeCamera {
  PinholeCamera(const scene::Camera& c, int width, int height);
  Vec3 eye, forward, right, up;  ///< right/up scaled to the film's half extents at distance 1
  int width, height;
  /// Unit direction through film point (x, y).
  Vec3 direction(float x, float y) const;
};

/// Kajiya-Kay (1989) reflected radiance scale for fibre tangent T, unit direction
/// to the light L and eye-ray direction E (from the eye toward the point):
/// diffuse kd sin(T,L) color + specular ks max(0, (T.L)(T.E) + sin(T,L) sin(T,E))^p.
/// With E the incoming ray direction the highlight lies on Kajiya-Kay's mirror cone.
Vec3 kajiya_kay(const scene::KajiyaKay& m, const Vec3& T, const Vec3& L, const Vec3& E);

/// render.curve_splits "auto": 4 pieces a segment below a million segments, 3 from there
/// on (for flat ribbons a straight one gets 1: auto_segment_splits). Splitting tightens the
/// curves' boxes (faster rays) but the BVH build and its memory grow with the pieces;
/// past a million segments (500,000 hairs of the default style) 3 pieces render 20%
/// slower and build 30% faster, 11% less time in all and a fifth less memory
/// (docs/PERFORMANCE.md).
int auto_curve_splits(size_t segments);
/// The pieces "auto" cuts a segment (control points p[0..3], radius at p[0]) into for
/// flat ribbons: `splits`, or 1 where the segment is straight to within a quarter of its
/// radius, as about 28% of the default style's are: splitting those would not tighten
/// their boxes, and Embree's ribbon test is exact on a straight piece of any length.
/// Not for round tubes: Embree's tube test blurs a long piece's edge (rays passing at
/// 0.95 to 1.01 radii hit or miss: 96% and 7% of them at one piece a segment, 100% and
/// 0% at four; docs/PERFORMANCE.md).
int auto_segment_splits(const Vec3* p, float radius, int splits);
/// Converts strands to Embree curves, each segment split exactly into `splits`
/// de Casteljau pieces (same curve; smaller boxes trace faster); 0 ("auto"):
/// auto_curve_splits(segments) pieces, or for `flat` ribbons auto_segment_splits of it.
accel::CurveSet make_curve_set(const hair::Strands& strands, float opacity, int splits,
                               bool flat = false);
/// The render scene's options that the scene chooses (render.curve_shape, and for
/// linear curves render.curve_splits, render.curve_tolerance and the camera: the
/// tolerance is in pixels of the full frame at each piece's distance from the eye).
accel::RenderScene::Options render_scene_options(const scene::Scene& sc);
/// The strands' curve set for the settings: make_curve_set with render.curve_splits, or
/// for linear curves one exact piece a segment (the cones are cut from it by
/// accel::RenderScene, render.curve_splits of them or as the tolerance asks).
accel::CurveSet make_curve_set(const hair::Strands& strands, float opacity,
                               const scene::RenderSettings& settings);

struct RenderStats {
  double seconds = 0;
  uint64_t camera_rays = 0, shadow_rays = 0;
  uint64_t bounce_rays = 0;  ///< the chiang model's render.bounces rays (strands)
};

class TexelIntegrator;

/// Everything the integrator reads: scene settings and the traced geometry.
struct RenderInput {
  const scene::Scene* scene;
  const TriMesh* head;
  const accel::CurveSet* curves;
  const accel::RenderScene* accel;
  /// render.shadows "texels": hair shadows on strands come from this light cache,
  /// looked up at each hit's (volume, u, v, t) from `strands` (the strands the curves
  /// were made from; CurveSet::along places a hit on its hair); the head's shadow is traced.
  const TexelIntegrator* texel_shadows = nullptr;
  const hair::Strands* strands = nullptr;
  /// For the group_id layer: per hair, its group's id (1 + the group's index in the
  /// scalp), 0 for none; empty: 0 everywhere.
  std::vector<uint32_t> hair_group = {};
  /// For the cryptomatte layer: per group id, the Cryptomatte id (MurmurHash3 of the
  /// group's name as a float); entry 0 is the head's, the last one that of hair
  /// without a group (from a file).
  std::vector<float> crypto_id = {};
  /// Optional: set from another thread to abandon the render (between tiles; it
  /// throws Cancelled).
  const CancelFlag* cancel = nullptr;
};

/// The Cryptomatte layer's name (its channels are CryptoHair00.R .. CryptoHair02.A).
constexpr const char* kCryptoLayer = "CryptoHair";
constexpr int kCryptoRanks = 6;

/// The channels render() writes: R G B A Z coverage, then the layers of
/// scene.output.layers (diffuse.R/G/B, specular.R/G/B, ambient.R/G/B,
/// background.R/G/B, shadow.light0 .. per light, tangent.X/Y/Z, group_id,
/// CryptoHair00.R/G/B/A .. CryptoHair02.R/G/B/A).
std::vector<std::string> render_channels(const scene::Scene& scene);

/// Renders channels R G B A Z coverage, and the layers scene.output.layers asks
/// for (render_channels). A: fraction of samples that hit anything; coverage:
/// fraction that hit hair; Z: camera-axis depth of the nearest hit (0 where nothing
/// was hit). Layers, each a mean over the pixel's samples: diffuse (Kajiya-Kay's
/// diffuse term and the skin's Lambert term; chiang's TT, TRT, residual and bounces),
/// specular (Kajiya-Kay's highlight; chiang's R lobe), ambient and background
/// radiance, which sum to R G B; shadow.lightK: the fraction of light K arriving
/// (0 on skin facing away from it, 1 where a sample misses); tangent: the mean
/// root-to-tip unit tangent over the samples that hit hair; group_id: the id of
/// the group most of the pixel's hair samples hit (ties: the lower id), 0 for none;
/// cryptomatte: the pixel's (id, coverage) pairs of hair groups and the head, most
/// coverage first (Cryptomatte's ranks).
/// With material.hair_model chiang the hair is shaded by chiang_f in the fibre frame
/// of each hit (tangent from the curve, h from Embree's surface normal), plus
/// render.bounces path-traced bounces keyed by (seed, pixel, sample).
/// Deterministic for any thread count.
Image render(const RenderInput& in, RenderStats* stats, bool progress);

/// With input.texel_shadows, fills before the render the light cache of the texels
/// whose strands the camera sees: the centre ray of the pixels `stride` apart
/// (kTexelShadowWarmStride) reads the shadow at its strand hit. The render fills any
/// other texel when it first reads it; the image is the same either way.
void warm_texel_shadows(const RenderInput& in, int stride);
/// The pixel spacing of warm_texel_shadows's pass. A strand hit reads one texel (its
/// own t), a texel march several, so the strands' pass is denser than the texels'
/// (TexelIntegrator::kWarmStride): on the default scene at 1024^2 every other pixel
/// finds 1,619 of the 2,337 texels the render reads, every 4th 1,211 (1,747 of 2,609
/// every other pixel since folds are cut across); the camera ray of a strand costs
/// little beside the fills it saves the render.
constexpr int kTexelShadowWarmStride = 2;

/// The bench's baseline: the same camera samples traced with bare Embree (a
/// primary ray, in the renderer's packets of a pixel's samples, and at each hit one
/// occlusion ray toward the first light), no shading. Returns rays traced; `seconds` receives the
/// wall time.
uint64_t trace_bare(const scene::Scene& scene, const accel::RenderScene& bare, double* seconds);

}  // namespace tressel::render
