// The texel integrator (Kajiya & Kay 1989): camera rays march through the straight
// texels they cross, composited nearest first, with transparency exp(-sum sigma ds)
// and brightness sum_s T(s) (1 - exp(-sigma ds)) sum_i I_i Psi V_i; shadows are the
// transmittance of texel density and the head along the shadow ray, cached per texel
// as optical depth (the light cache), which strands can read too (render.shadows
// "texels").
#pragma once

#include <algorithm>
#include <array>
#include <atomic>
#include <memory>
#include <vector>

#include "accel/accel.h"
#include "core/cancel.h"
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
  /// Optional: the same texels with boxes grown by camera_margin(), so that the camera
  /// samples of one pixel share their gathers (one traversal per pixel, not per sample).
  const accel::TexelScene* camera_scene = nullptr;
  /// Cache the hair's shadow on the skin per head vertex (the texel renderer's skin);
  /// texel-shadowed strands trace the skin's shadow through fibres and need none.
  bool skin_cache = true;
  /// Optional: set from another thread to abandon the light cache or the render
  /// (between chunks and tiles; it throws Cancelled).
  const CancelFlag* cancel = nullptr;
};

/// The cone around a pixel's centre ray that holds all its camera samples (radians per
/// unit distance), and the BVH margin a camera TexelScene needs for it: the cone's
/// radius at the farthest texel corner from the eye.
float camera_cone(const scene::Scene& scene);
float camera_margin(const scene::Scene& scene, const hair::TexelSet& texels);

/// Shadow extinction per unit of fibre optical depth (expected fibres crossed). Each
/// fibre crossed passes 1 - opacity of the light, as in the strand renderer; for a
/// Poisson number N of crossings with mean mu, E[(1 - a)^N] = exp(-a mu), so the
/// continuum attenuates by the opacity a per expected crossing. (-log(1 - a), right
/// for exactly mu crossings, underestimates the expected transmittance by Jensen's
/// inequality: it made texel shadows too dark.)
double shadow_extinction_per_fibre(float opacity);

class TexelIntegrator {
 public:
  /// Bakes each texel's fields (tangent and extinction scale at its corners) and sets up
  /// the light cache: per texel and shadowed light, the optical depth of the hair toward
  /// the light and the head's visibility at light_samples^2 x light_samples_along points
  /// on a grid that includes the texel's faces (Kajiya-Kay's shadow pass), filled for a
  /// texel when a ray first reads it; the skin's cache (input.skin_cache) is made here.
  TexelIntegrator(const TexelInput& in, bool progress);

  /// Per-thread working memory.
  struct Scratch {
    /// A texel the ray is inside over [t0, t1]: (u, v, s) is interpolated linearly
    /// between knots (ta, ua) and (tb, ub), exact points of the inverse map.
    struct Span {
      uint32_t texel;
      float t0, t1;
      float ta, tb;
      Vec3 ua, ub;
      hair::DensityMap::Level density;  ///< the volume's density map at this span's footprint
      Vec2 uv0, uv_size;                ///< the texel's part of the volume's (u, v): lo, hi - lo
      float fa, fb;  ///< at the knots: extinction per unit (u, v) density along the ray
      Vec3 Sa, Sb;   ///< at the knots: radiance scattered toward the ray per unit extinction
      int knot;      ///< the number of knot b along the span (0 is its entry)
    };
    /// Knot values shared by the samples of one pixel (coarse pixel shading): the
    /// shading at knot j of texel k in gather window w is evaluated by the first sample
    /// that reaches it. An open-addressing table keyed by (k, w, j), emptied per pixel
    /// by a generation count (a pixel meets tens of knots; a list scan per lookup cost
    /// ten comparisons per knot).
    struct SharedKnots {
      struct Entry {
        uint64_t key;
        uint32_t generation = 0;
        float f;
        Vec3 S;
      };
      std::vector<Entry> slots = std::vector<Entry>(256);
      uint32_t generation = 1;
      size_t used = 0;
      /// The key of (texel, window, knot), or none (UINT64_MAX) past 16 bits of window or
      /// knot: such knots are not shared.
      static uint64_t key(uint32_t texel, int window, int knot) {
        if (window < 0 || window > 0xFFFF || knot < 0 || knot > 0xFFFF) return UINT64_MAX;
        return uint64_t(texel) << 32 | uint64_t(window) << 16 | uint64_t(knot);
      }
      const Entry* find(uint64_t k) const {
        const size_t mask = slots.size() - 1;
        for (size_t i = hash(k) & mask;; i = (i + 1) & mask) {
          const Entry& e = slots[i];
          if (e.generation != generation) return nullptr;
          if (e.key == k) return &e;
        }
      }
      void insert(uint64_t k, float f, const Vec3& S) {
        if (2 * (used + 1) > slots.size()) grow();
        const size_t mask = slots.size() - 1;
        size_t i = hash(k) & mask;
        while (slots[i].generation == generation) i = (i + 1) & mask;
        slots[i] = {k, generation, f, S};
        ++used;
      }
      void clear() {
        used = 0;
        if (++generation == 0) {  // wrapped: forget every slot for real
          for (Entry& e : slots) e.generation = 0;
          generation = 1;
        }
      }

     private:
      static size_t hash(uint64_t k) { return size_t((k * 0x9E3779B97F4A7C15ull) >> 40); }
      void grow() {
        std::vector<Entry> old;
        old.swap(slots);
        slots.assign(old.size() * 2, Entry{});
        const uint32_t g = generation;
        used = 0;
        for (const Entry& e : old)
          if (e.generation == g) insert(e.key, e.f, e.S);
      }
    };
    SharedKnots shared;
    int window = 0;  ///< the pixel window being marched
    /// The gather windows of one pixel's cone, made as its samples need them: window i
    /// covers [w0, w1] and holds boxes[first, first + count).
    struct Window {
      float w0, w1;
      size_t first, count;
    };
    std::vector<Window> windows;
    std::vector<accel::TexelInterval> cone_boxes;
    bool windows_done = false;
    /// Per texel: the faces the pixel's last exact clip of it crossed, a hint for the
    /// next sample's clip (hair::clip_texel), stamped in the upper 24 bits with the
    /// pixel's generation, so that a new pixel forgets them all at once: a pixel's
    /// image depends on its own samples only, not on the order of the pixels.
    std::vector<uint32_t> face_hints;
    uint32_t hint_generation = 1;
    uint8_t faces_hint(uint32_t k) const {
      return k < face_hints.size() && face_hints[k] >> 8 == hint_generation
                 ? uint8_t(face_hints[k] & 0xFF)
                 : hair::kNoFaces;
    }
    void set_faces_hint(uint32_t k, uint8_t faces) {
      if (k >= face_hints.size()) face_hints.resize(std::max<size_t>(k + 1, 2 * face_hints.size()));
      face_hints[k] = hint_generation << 8 | faces;
    }
    /// Starts a new pixel: forgets its windows, shared knots and face hints.
    void new_pixel() {
      if (++hint_generation == 1u << 24) {
        std::fill(face_hints.begin(), face_hints.end(), 0u);
        hint_generation = 1;
      }
      shared.clear();
      windows.clear();
      cone_boxes.clear();
      windows_done = false;
    }
    std::vector<accel::TexelInterval> intervals;
    std::vector<Span> ready, active;
    std::vector<accel::TexelInterval> pending;  ///< own stretches not yet reached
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
  /// A camera ray's extinction is the fibres' expected crossings times this. The
  /// continuum's coverage, 1 - exp(-crossings), is that of fibres placed at random; the
  /// hairs of a volume are spread evenly across it (a low-discrepancy set) and overlap
  /// less, so a thin layer of them covers more. Measured against the strands over every
  /// partly covered pixel of the default and long scenes (1024^2, 16 spp,
  /// docs/TEXELS.md): the strands' coverage is that of 1.12 and 1.10 times the texels'
  /// optical depth, from 10% to 90% coverage alike. Shadows keep the crossings as they are:
  /// the texel-lit strands match the fibre-lit ones with them.
  static constexpr float kCameraCoverage = 1.12f;
  /// Marches a camera ray through the texels over (0, tfar). `pixel_angle`: the
  /// footprint per unit distance, for the density level. With `share`, the shading at
  /// each texel knot is taken from scratch.shared where an earlier ray of the same pixel
  /// evaluated it (clear it per pixel), else evaluated and added there. `coverage`
  /// scales the extinction (the renderer's camera rays: kCameraCoverage).
  Radiance march(const Vec3& org, const Vec3& dir, float tfar, float pixel_angle, float steps,
                 Scratch& scratch, bool share = false, float coverage = 1) const;
  /// march for a camera sample of the pixel whose centre ray is `centre` (unit), sharing
  /// the pixel's gathers and knot shading (input.camera_scene must be set; call
  /// scratch.new_pixel() per pixel), with kCameraCoverage.
  Radiance march_sample(const Vec3& eye, const Vec3& centre, const Vec3& dir, float tfar,
                        float pixel_angle, float steps, Scratch& scratch) const;

  /// The full image: channels as render::render.
  Image render(RenderStats* stats, bool progress) const;

  /// Whether light `light` (index into scene.lights) has cached shadows.
  bool cached(size_t light) const { return light < cache_slot_.size() && cache_slot_[light] >= 0; }
  /// The visibility of light `light` (direction L, shadow ray extent tfar) from the
  /// strand point x at (u, v, t) of curly volume `volume`: the hair's transmittance read
  /// from the light cache in O(1) (no ray through hair), times the head's visibility,
  /// traced against the head alone where the cache cell holds the head's shadow edge.
  float strand_visibility(size_t light, uint32_t volume, const Vec2& uv, float t, const Vec3& x,
                          const Vec3& L, float tfar) const;

  /// Seconds spent on the caches before the render: the skin's (the texels' own points
  /// are filled during the render, when first read: cache_filled()).
  double cache_seconds() const { return cache_seconds_; }
  bool has_skin_cache() const { return !skin_.empty(); }
  /// Fills, before the render, the light cache of the texels the camera sees: the
  /// centre rays of the pixels `stride` apart are marched (their radiance discarded),
  /// in parallel, and fill each texel they read. The render fills any other texel when
  /// it first reads it. (The eager alternative, every texel's points before the render,
  /// cost 4 times as long on the default scene: most texels lie under other hair.)
  void warm_cache(int stride = kWarmStride) const;
  /// The pixel spacing of the sparse passes that fill the light cache before a render.
  static constexpr int kWarmStride = 4;
  /// How many texels' light cache points have been filled so far (of texels.size()).
  size_t cache_filled() const;
  size_t cache_bytes() const { return (cache_.size() + skin_.size()) * sizeof(float); }
  size_t bytes() const;

 private:
  /// Per texel, what the march reads besides the density map.
  struct Baked {
    std::array<Vec3, 8> tangent;  ///< unit fibre direction dT/dt at the corners
    std::array<float, 8> width;   ///< 2 r(t) alive(t) at the corners
    std::array<float, 8> area;    ///< the volume's |(Pu x Pv) . T| at the corners
    float cell;                   ///< world size of a finest density cell (for the level)
  };
  /// What multiplies the density map into the extinction across the ray at uvs of texel
  /// k: the fibre width over the cross-section element, each interpolated from the
  /// corners (the area, not its reciprocal: where a volume narrows toward one corner,
  /// 1 / area is far from linear), times sin(ray, fibre); the unit tangent to *tangent
  /// if given.
  float extinction_scale(uint32_t k, const Vec3& uvs, const Vec3& unit_dir,
                         Vec3* tangent = nullptr) const;
  float level_for(uint32_t k, float footprint) const;
  /// The camera march's shading and compositing over whatever `marcher` walks.
  template <class Marcher>
  Radiance radiance(const Vec3& org, const Vec3& dir, Scratch& s, bool share, float coverage,
                    Marcher&& marcher) const;
  template <class Own, class Knot, class Visit, class StepEnd>
  bool march_texels(const accel::TexelInterval* iv, size_t count, Own&& own, const Vec3& org,
                    const Vec3& dir, float steps, float footprint0, float footprint_slope,
                    Scratch& s, Knot&& knot, Visit&& visit, StepEnd&& step_end) const;
  template <class Knot, class Visit, class StepEnd>
  void march_ray(const Vec3& org, const Vec3& dir, float tnear, float tfar, float steps,
                 float footprint0, float footprint_slope, Scratch& s, Knot&& knot, Visit&& visit,
                 StepEnd&& step_end) const;
  template <class Knot>
  bool open_span(const accel::TexelInterval& box, const Vec3& org, const Vec3& dir, Scratch& s,
                 Scratch::Span* span, Knot&& knot) const;
  template <class Knot>
  void advance_knot(Scratch::Span& span, const Vec3& org, const Vec3& dir, float t,
                    Knot&& knot) const;
  /// march_ray for a camera sample, from the gather windows of its pixel's cone.
  template <class Knot, class Visit, class StepEnd>
  void march_pixel(const Vec3& eye, const Vec3& centre, const Vec3& dir, float tfar, float steps,
                   float footprint_slope, Scratch& s, Knot&& knot, Visit&& visit,
                   StepEnd&& step_end) const;
  /// A thin ray's stretch through texel k's box and hull within [tnear, tfar].
  bool thin_stretch(uint32_t k, const Vec3& org, const Vec3& dir, float tnear, float tfar,
                    float* t0, float* t1) const;
  /// The optical-depth accumulation over whatever `marcher` walks, to max_depth.
  template <class Marcher>
  double depth_march(const Vec3& dir, double max_depth, Marcher&& marcher) const;
  /// The hair's part of transmittance(): exp(-opacity x optical depth), 0 once less
  /// than 1e-3 gets through; the head is not traced.
  float hair_transmittance(const Vec3& org, const Vec3& dir, float tnear, float tfar, Scratch& s,
                           float footprint) const;
  /// Optical depth over a ray, gathering texels window by window from the first entry.
  double ray_optical_depth(const Vec3& org, const Vec3& dir, float tnear, float tfar,
                           float footprint, Scratch& s, double max_depth) const;
  /// Trilinear interpolation in texel k's cache grid for `slot`: (optical depth of all
  /// hair, head visibility); the head visibility's least
  /// and greatest value over the cell's corners to *head_range.
  Vec2 cache_lookup(uint32_t texel, int slot, const Vec3& uvs, Vec2* head_range = nullptr) const;
  static constexpr size_t kCacheValues = 2;
  /// A camera ray stops once less than this much of what lies behind still shows; the
  /// rest is given the last step's radiance. Measured on the default and long scenes at
  /// 1024^2, 16 spp (docs/TEXELS.md): 0.05 instead of 0.02 renders 15% faster (the last
  /// optical depths, 3.0 to 3.9, cross new texels that each need a clip) and changes the
  /// image by an RMSE of 0.0003-0.0005, a tenth of the texels' own 16-spp noise, with
  /// the same tiles against the strands; 0.1 is 12% faster again but changes it by 0.001.
  static constexpr double kOpaque = 0.05;
  void build_cache(bool progress);
  void build_skin_cache(bool progress);
  /// Fills texel k's light cache points for every shadowed light, unless another thread
  /// has (then waits for it): cache_lookup calls it on a texel's first read. Each value
  /// is a function of its world point alone, so the image is the same on any thread
  /// count and in any order of reads.
  void fill_texel(uint32_t k) const;
  /// fill_texel's work: texel k's points, for every shadowed light, into cache_.
  void compute_texel(uint32_t k) const;
  static constexpr uint8_t kEmpty = 0, kFilling = 1, kFilled = 2;
  /// What the texel render's samples of one pixel share about the skin's shadow: the
  /// pixel's centre ray, where it meets the skin (found when first needed), and per
  /// light slot the hair's shadow marched there (negative: not yet).
  struct PixelSkin {
    Vec3 eye{0}, centre{0};
    bool centre_done = false, centre_hit = false;
    Vec3 centre_org{0};
    std::array<float, 8> value{-1, -1, -1, -1, -1, -1, -1, -1};
  };
  /// The hair's transmittance toward light `light` at the head hit h (shading point x),
  /// interpolated from the head's vertices (the skin cache) where they agree within
  /// kSkinEdge, else marched once per pixel (with `pixel`) from the pixel centre's skin
  /// point (or x, where the centre ray misses the head). The head's own shadow is traced
  /// apart.
  float skin_hair_visibility(size_t light, const accel::Hit& h, const Vec3& x, Scratch& s,
                             PixelSkin* pixel) const;
  /// The largest difference between a triangle's corners in the skin cache that is
  /// still interpolated.
  static constexpr float kSkinEdge = 0.05f;

  TexelInput in_;
  std::vector<Baked> baked_;
  /// Per texel, its faces prepared for rays from the camera's eye (eye_), which every
  /// camera ray starts from: the clip of a camera sample then needs no cross products.
  std::vector<hair::TexelFaces> eye_faces_;
  Vec3 eye_{0};
  std::vector<uint32_t> by_volume_;     ///< texel ids sorted by (volume, t0)
  std::vector<uint32_t> volume_first_;  ///< volume v's texels: by_volume_[first[v], first[v+1])
  float window_ = 0;                    ///< world length of one gather window along a ray
  float cone_ = 0;                      ///< camera_cone(scene)
  int grid_ = 0;                        ///< light cache points along u and along v
  int grid_s_ = 0;                      ///< light cache points along s (the fibres)
  std::vector<int> cache_slot_;         ///< per light: its slot in the cache, or -1 (no shadows)
  int slots_ = 0;
  /// [texel][slot][s][v][u][2]: cache_lookup's two values, filled texel by texel when
  /// first read (filled_).
  mutable std::vector<float> cache_;
  mutable std::unique_ptr<std::atomic<uint8_t>[]>
      filled_;  ///< per texel: kEmpty, kFilling, kFilled
  mutable std::atomic<size_t> filled_count_{0};
  double per_fibre_ = 0;     ///< shadow_extinction_per_fibre(material opacity)
  std::vector<float> skin_;  ///< [head vertex][slot]: the hair's transmittance there
  double cache_seconds_ = 0;
};

}  // namespace tressel::render
