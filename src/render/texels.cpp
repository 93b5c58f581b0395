#include "render/texels.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <numeric>
#include <thread>

#include "core/clip.h"
#include "core/progress.h"
#include "render/internal.h"

namespace tressel::render {

namespace {

/// Corner c of a texel is (u, v, s) = (c & 1, c >> 1 & 1, c >> 2 & 1): the trilinear
/// blend of eight corner values.
template <class T>
inline T trilerp(const std::array<T, 8>& c, const Vec3& p) {
  const T a = c[0] + p.x * (c[1] - c[0]), b = c[2] + p.x * (c[3] - c[2]);
  const T d = c[4] + p.x * (c[5] - c[4]), e = c[6] + p.x * (c[7] - c[6]);
  const T f = a + p.y * (b - a), g = d + p.y * (e - d);
  return f + p.z * (g - f);
}

inline float sin_between(const Vec3& unit_dir, const Vec3& T) {
  float c = glm::dot(unit_dir, T);
  return std::sqrt(std::max(0.0f, 1.0f - c * c));
}

/// Curled hair's fibre directions (hair::TexelSet::spread): four unit vectors on the
/// cone about the unit tangent t whose half-angle has sine `spread`, 90 degrees apart.
inline std::array<Vec3, 4> cone_tangents(const Vec3& t, float spread) {
  const Vec3 a = std::fabs(t.x) < 0.9f ? Vec3(1, 0, 0) : Vec3(0, 1, 0);
  const Vec3 b1 = glm::normalize(glm::cross(t, a)), b2 = glm::cross(t, b1);
  const float s = 0.70710678f * spread, c = std::sqrt(std::max(0.0f, 1 - spread * spread));
  return {c * t + s * (b1 + b2), c * t + s * (b2 - b1), c * t - s * (b1 + b2),
          c * t + s * (b1 - b2)};
}

/// Kajiya-Kay averaged over the fibre directions of a curled texel (spread > 0).
inline Vec3 kajiya_kay_spread(const scene::KajiyaKay& m, const Vec3& t, float spread, const Vec3& L,
                              const Vec3& E) {
  if (!(spread > 0)) return kajiya_kay(m, t, L, E);
  Vec3 sum(0);
  for (const Vec3& ti : cone_tangents(t, spread)) sum += kajiya_kay(m, ti, L, E);
  return 0.25f * sum;
}

/// Knots (exact inverse maps, and the shading there) along a span are this many texel
/// widths apart; (u, v, s) is interpolated linearly between them. Measured on the
/// default scene at 1024^2, 16 spp: 2 widths instead of 1 renders the texels 5-7% faster
/// with the same faithfulness to the strands (10 and 11 tiles over 0.03 on the default
/// and long scenes, against 11 and 11; worst tiles 0.060 and 0.068 either way), an
/// image RMSE of 0.0008 between the two; half a width changes neither.
constexpr float kKnotSpacing = 2.0f;

/// The inverse map at p, warm-started from `guess`, clamped into the texel. A point
/// on the ray inside the exact clip is inside the texel, so a failure to converge
/// (rare, at a degenerate corner) keeps the guess.
Vec3 locate(const hair::StraightTexel& tx, const Vec3& p, const Vec3& guess) {
  Vec3 x = guess;
  if (!hair::texel_inverse(tx, p, &x)) {
    x = Vec3(0.5f);
    if (!hair::texel_inverse(tx, p, &x)) x = guess;
  }
  return glm::clamp(x, Vec3(0), Vec3(1));
}

}  // namespace

double shadow_extinction_per_fibre(float opacity) {
  return std::clamp(double(opacity), 0.0, 1.0);
}

TexelIntegrator::TexelIntegrator(const TexelInput& in, bool progress_enabled) : in_(in) {
  const hair::TexelSet& ts = *in.texels;
  const size_t n = ts.size();
  baked_.resize(n);
  for (size_t k = 0; k < n; ++k) {
    const hair::StraightTexel& tx = ts.texels[k];
    Baked& b = baked_[k];
    for (int c = 0; c < 8; ++c) {
      const Vec3 uvs(float(c & 1), float(c >> 1 & 1), float(c >> 2 & 1));
      const hair::TexelSet::FibreTerms f = ts.fibre_terms(uint32_t(k), uvs, &b.tangent[size_t(c)]);
      b.width[size_t(c)] = f.width, b.area[size_t(c)] = f.area;
    }
    auto J = hair::texel_jacobian(tx, Vec3(0.5f));
    const int m = std::max(1, ts.density[tx.volume].size);
    const Vec2 part = tx.hi - tx.lo;  // the texel's share of its volume's (u, v)
    b.cell = std::sqrt(glm::length(glm::cross(J[0], J[1])) / (part.x * part.y)) / float(m);
  }
  by_volume_.resize(n);
  std::iota(by_volume_.begin(), by_volume_.end(), 0u);
  std::sort(by_volume_.begin(), by_volume_.end(), [&](uint32_t a, uint32_t b) {
    const auto &x = ts.texels[a], &y = ts.texels[b];
    if (x.volume != y.volume) return x.volume < y.volume;
    if (x.t0 != y.t0) return x.t0 < y.t0;
    return x.lo.x != y.lo.x ? x.lo.x < y.lo.x : x.lo.y < y.lo.y;  // a fold's parts
  });
  volume_first_.assign(ts.volumes.size() + 1, 0);
  for (uint32_t k : by_volume_)
    if (ts.texels[k].volume < ts.volumes.size()) ++volume_first_[ts.texels[k].volume + 1];
  for (size_t v = 0; v < ts.volumes.size(); ++v) volume_first_[v + 1] += volume_first_[v];
  // Gather windows of eight median texel widths: a few texels deep along any ray.
  if (n) {
    std::vector<float> w(ts.width.begin(), ts.width.end());
    std::nth_element(w.begin(), w.begin() + w.size() / 2, w.end());
    window_ = 8.0f * w[w.size() / 2];
  }
  cone_ = camera_cone(*in.scene);
  if (in.camera_scene) {
    eye_ = PinholeCamera(in.scene->camera, 1, 1).eye;
    eye_faces_.resize(n);
    for (size_t k = 0; k < n; ++k) eye_faces_[k] = hair::texel_faces(ts.texels[k], eye_);
  }
  build_cache(progress_enabled);
}

size_t TexelIntegrator::bytes() const {
  return baked_.size() * sizeof(Baked) + eye_faces_.size() * sizeof(hair::TexelFaces) +
         by_volume_.size() * sizeof(uint32_t) + volume_first_.size() * sizeof(uint32_t) +
         cache_bytes();
}

float TexelIntegrator::level_for(uint32_t k, float footprint) const {
  const float cell = baked_[k].cell;
  return footprint > cell && cell > 0 ? std::log2(footprint / cell) : 0.0f;
}

float TexelIntegrator::extinction_scale(uint32_t k, const Vec3& uvs, const Vec3& unit_dir,
                                        Vec3* tangent) const {
  const Baked& b = baked_[k];
  Vec3 T = trilerp(b.tangent, uvs);
  const float len = glm::length(T);
  Vec3 t = len > 0 ? T / len : b.tangent[0];
  if (tangent) *tangent = t;
  const float scale = trilerp(b.width, uvs) / trilerp(b.area, uvs);
  const float spread = in_.texels->spread.empty() ? 0.0f : in_.texels->spread_at(k, uvs);
  if (!(spread > 0)) return scale * sin_between(unit_dir, t);
  // Curled fibres: the projected area averaged over their directions.
  float sum = 0;
  for (const Vec3& ti : cone_tangents(t, spread)) sum += sin_between(unit_dir, ti);
  return scale * 0.25f * sum;
}

template <class Knot>
bool TexelIntegrator::open_span(const accel::TexelInterval& box, const Vec3& org, const Vec3& dir,
                                Scratch& s, Scratch::Span* span, Knot&& knot) const {
  const hair::StraightTexel& tx = in_.texels->texels[box.texel];
  hair::TexelClip c;
  // A camera ray: the samples of a pixel mostly cross a texel through the same faces,
  // so the last one's are the hint. Other rays clip in full: the light cache's start on
  // their texel's boundary, where the hinted faces were not the ends for 1 in 60.
  if (!eye_faces_.empty() && org == eye_) {
    uint8_t faces = s.faces_hint(box.texel);
    const bool hit = hair::clip_texel(eye_faces_[box.texel], dir, box.t0, box.t1, &c, &faces);
    s.set_faces_hint(box.texel, faces);
    if (!hit) return false;
  } else if (!hair::clip_texel(tx, org, dir, box.t0, box.t1, &c)) {
    return false;
  }
  span->texel = box.texel;
  span->t0 = c.t0, span->t1 = c.t1;
  span->ta = c.t0;
  span->ua = c.exact0 ? c.uvs0 : locate(tx, org + c.t0 * dir, Vec3(0.5f));
  // The first knot: the far end if the span is short, else kKnotSpacing texel widths in.
  const float width = kKnotSpacing * in_.texels->width[box.texel] / glm::length(dir);
  if (c.t1 - c.t0 <= 1.5f * width) {
    span->tb = c.t1;
    span->ub = c.exact1 ? c.uvs1 : locate(tx, org + c.t1 * dir, span->ua);
  } else {
    span->tb = c.t0 + width;
    span->ub = locate(tx, org + span->tb * dir, span->ua);
  }
  knot(box.texel, 0, span->ua, span->ta, &span->fa, &span->Sa);
  knot(box.texel, 1, span->ub, span->tb, &span->fb, &span->Sb);
  span->knot = 1;
  return true;
}

template <class Knot>
void TexelIntegrator::advance_knot(Scratch::Span& s, const Vec3& org, const Vec3& dir, float t,
                                   Knot&& knot) const {
  const hair::StraightTexel& tx = in_.texels->texels[s.texel];
  const float width = kKnotSpacing * in_.texels->width[s.texel] / glm::length(dir);
  while (t > s.tb && s.tb < s.t1) {
    const Vec3 slope = (s.ub - s.ua) / std::max(s.tb - s.ta, 1e-30f);
    s.ta = s.tb, s.ua = s.ub, s.fa = s.fb, s.Sa = s.Sb;
    s.tb = s.t1 - s.ta <= 1.5f * width ? s.t1 : s.ta + width;
    s.ub = locate(tx, org + s.tb * dir, glm::clamp(s.ua + slope * (s.tb - s.ta), Vec3(0), Vec3(1)));
    knot(s.texel, ++s.knot, s.ub, s.tb, &s.fb, &s.Sb);
  }
}

/// Marches a ray through the texels of one window in depth order. `iv` are `count`
/// candidate stretches sorted by entry, each entry a lower bound of where the ray
/// itself meets the texel; `own(candidate, &stretch)` gives the ray's own box (and hull)
/// stretch, or false if it misses. A candidate is tested only when the march reaches its
/// entry, and a texel is clipped exactly only when the march reaches its own stretch, so
/// texels behind an opaque layer cost nothing. The clip gives the texel coordinates of
/// the span's ends; in between they are interpolated linearly between knots at most
/// kKnotSpacing texel widths apart (an exact inverse map at each knot): a straight texel's map is
/// close to affine. What varies smoothly (the fibre tangent, the extinction scale and
/// the shading) is evaluated at the knots by `knot(texel, uvs, t, &f, &S)` and
/// interpolated; the density map, which varies cell by cell, is read at every step.
/// Between consecutive ends of the exact spans the set of texels the ray is inside is
/// fixed; that stretch is cut into equal steps no longer than the smallest active
/// texel's width / steps, and at each step's midpoint `visit(sigma, S, texel)` is called
/// for every active texel, then `step_end(t, dl)` (dl the step's world length), which
/// returns false to stop (and so does this). The density level of a span is chosen at
/// its entry for a footprint footprint0 + footprint_slope * distance.
template <class Own, class Knot, class Visit, class StepEnd>
bool TexelIntegrator::march_texels(const accel::TexelInterval* iv, size_t count, Own&& own,
                                   const Vec3& org, const Vec3& dir, float steps, float footprint0,
                                   float footprint_slope, Scratch& s, Knot&& knot, Visit&& visit,
                                   StepEnd&& step_end) const {
  using Span = Scratch::Span;
  if (!count) return true;
  s.ready.clear();
  s.active.clear();
  s.pending.clear();
  const float dir_len = glm::length(dir);
  const hair::TexelSet& ts = *in_.texels;
  size_t next = 0;  // the first candidate not yet tested
  float a = iv[0].t0;
  auto open = [&](const accel::TexelInterval& box, Span* sp) {
    if (!open_span(box, org, dir, s, sp, knot)) return false;
    const hair::StraightTexel& tx = ts.texels[sp->texel];
    sp->density = ts.density[tx.volume].at(
        level_for(sp->texel, footprint0 + footprint_slope * sp->t0 * dir_len));
    sp->uv0 = tx.lo, sp->uv_size = tx.hi - tx.lo;
    return true;
  };
  // A span reached: into the active set, or ready until its exact entry.
  auto place = [&](const Span& sp, float* b) {
    if (sp.t0 <= a) {
      if (sp.t1 > a) s.active.push_back(sp), *b = std::min(*b, sp.t1);
    } else {
      s.ready.push_back(sp), *b = std::min(*b, sp.t0);
    }
  };
  for (;;) {
    // Reached: own stretches whose entry is here are clipped, spans whose exact entry
    // is here become active.
    float b = INFINITY;  // the next event: a span's entry or exit, or a stretch's entry
    for (size_t r = 0; r < s.ready.size();)
      if (s.ready[r].t0 <= a) {
        if (s.ready[r].t1 > a) s.active.push_back(s.ready[r]);
        s.ready[r] = s.ready.back();
        s.ready.pop_back();
      } else {
        b = std::min(b, s.ready[r].t0);
        ++r;
      }
    for (size_t r = 0; r < s.pending.size();)
      if (s.pending[r].t0 <= a) {
        Span sp;
        if (open(s.pending[r], &sp)) place(sp, &b);
        s.pending[r] = s.pending.back();
        s.pending.pop_back();
      } else {
        b = std::min(b, s.pending[r].t0);
        ++r;
      }
    for (const Span& l : s.active) b = std::min(b, l.t1);
    // Candidates that may start before that event are tested now (their entries are
    // lower bounds, so none that starts before b is missed); the rest wait.
    while (next < count && iv[next].t0 < b) {
      accel::TexelInterval box;
      if (own(iv[next], &box)) {
        if (box.t0 <= a) {
          Span sp;
          if (open(box, &sp)) place(sp, &b);
        } else {
          s.pending.push_back(box);
          b = std::min(b, box.t0);
        }
      }
      ++next;
    }
    if (!(b < INFINITY)) return true;  // nothing left on the ray
    if (!s.active.empty() && b > a) {
      float h = INFINITY;
      for (const Span& l : s.active) h = std::min(h, ts.width[l.texel] / steps);
      h /= dir_len;  // world length to ray parameter
      const int n = std::max(1, int(std::ceil((b - a) / h)));
      const float dt = (b - a) / float(n);
      for (int j = 0; j < n; ++j) {
        const float t = a + (j + 0.5f) * dt;
        for (Span& l : s.active) {
          if (t > l.tb) advance_knot(l, org, dir, t, knot);
          const float w = l.tb > l.ta ? std::clamp((t - l.ta) / (l.tb - l.ta), 0.0f, 1.0f) : 0.5f;
          const Vec3 uvs = l.ua + w * (l.ub - l.ua);
          const float f = l.fa + w * (l.fb - l.fa);
          const float d = l.density(l.uv0.x + l.uv_size.x * uvs.x, l.uv0.y + l.uv_size.y * uvs.y);
          visit(d * f, l.Sa + w * (l.Sb - l.Sa), l.texel);
        }
        if (!step_end(t, dt * dir_len)) return false;
      }
    }
    a = std::max(a, b);
    s.active.erase(
        std::remove_if(s.active.begin(), s.active.end(), [&](const Span& l) { return l.t1 <= a; }),
        s.active.end());
  }
}

/// For march_texels over stretches that are already the ray's own.
inline bool as_is(const accel::TexelInterval& c, accel::TexelInterval* out) {
  *out = c;
  return true;
}

bool TexelIntegrator::thin_stretch(uint32_t k, const Vec3& o, const Vec3& d, float tnear,
                                   float tfar, float* t0, float* t1) const {
  const hair::TexelSet& ts = *in_.texels;
  float a0 = tnear, a1 = tfar;
  if (!clip_to_box(ts.bounds[k], o, d, &a0, &a1)) return false;
  if (k < ts.hulls.size() && !clip_to_planes(ts.hulls[k], 0.0f, o, d, &a0, &a1)) return false;
  *t0 = a0, *t1 = a1;
  return true;
}

template <class Knot, class Visit, class StepEnd>
void TexelIntegrator::march_pixel(const Vec3& eye, const Vec3& centre, const Vec3& dir, float tfar,
                                  float steps, float footprint_slope, Scratch& s, Knot&& knot,
                                  Visit&& visit, StepEnd&& step_end) const {
  const float window = window_;  // unit directions: t is distance
  for (size_t i = 0;; ++i) {
    if (i == s.windows.size()) {
      // The pixel's next window: from the cone's next entry, one window long.
      if (s.windows_done) return;
      const float start = s.windows.empty() ? 0.0f : s.windows.back().w1;
      const float w0 = in_.camera_scene->gather_window(eye, centre, start, INFINITY, window,
                                                       &s.intervals, cone_);
      if (!(w0 < INFINITY)) {
        s.windows_done = true;
        return;
      }
      s.windows.push_back({w0, w0 + window, s.cone_boxes.size(), s.intervals.size()});
      s.cone_boxes.insert(s.cone_boxes.end(), s.intervals.begin(), s.intervals.end());
    }
    const Scratch::Window w = s.windows[i];
    s.window = int(i);  // knots are shared between samples within one window
    if (w.w0 >= tfar) return;
    // The cone's stretches along the centre ray, in depth order, start no later than
    // this sample's own (the cone holds the sample's ray; see camera_margin): each is
    // tested against the sample's own ray when the march gets there.
    const float t_end = std::min(w.w1, tfar);
    auto own = [&](const accel::TexelInterval& c, accel::TexelInterval* out) {
      out->texel = c.texel;
      return thin_stretch(c.texel, eye, dir, w.w0, t_end, &out->t0, &out->t1);
    };
    if (!march_texels(s.cone_boxes.data() + w.first, w.count, own, eye, dir, steps, 0.0f,
                      footprint_slope, s, knot, visit, step_end))
      return;
  }
}

/// march_texels over a whole ray: from the first texel entry, the texels are gathered
/// one window (window_ long) at a time, so a ray that stops early (opaque hair, a
/// shadow ray past its last useful depth) never collects the texels behind.
template <class Knot, class Visit, class StepEnd>
void TexelIntegrator::march_ray(const Vec3& org, const Vec3& dir, float tnear, float tfar,
                                float steps, float footprint0, float footprint_slope, Scratch& s,
                                Knot&& knot, Visit&& visit, StepEnd&& step_end) const {
  const float window = window_ / glm::length(dir);
  float w0 = tnear;
  while (w0 < tfar) {
    w0 = in_.texel_scene->gather_window(org, dir, w0, tfar, window, &s.intervals);
    if (!(w0 < tfar)) return;
    const float w1 = std::min(tfar, w0 + window);
    if (!march_texels(s.intervals.data(), s.intervals.size(), as_is, org, dir, steps, footprint0,
                      footprint_slope, s, knot, visit, step_end))
      return;
    w0 = w1;
  }
}

void TexelIntegrator::build_cache(bool progress_enabled) {
  const scene::Scene& sc = *in_.scene;
  const hair::TexelSet& ts = *in_.texels;
  grid_ = std::max(1, sc.render.texel.light_samples);
  grid_s_ = std::max(1, sc.render.texel.light_samples_along);
  cache_slot_.assign(sc.lights.size(), -1);
  if (sc.render.shadows)
    for (size_t l = 0; l < sc.lights.size(); ++l)
      if (sc.lights[l].shadows) cache_slot_[l] = slots_++;
  const size_t points = size_t(grid_) * grid_ * grid_s_;
  const size_t n = ts.size();
  cache_.assign(n * size_t(slots_) * points * kCacheValues, 0.0f);
  filled_ = std::make_unique<std::atomic<uint8_t>[]>(n);
  for (size_t k = 0; k < n; ++k) filled_[k].store(kEmpty, std::memory_order_relaxed);
  per_fibre_ = shadow_extinction_per_fibre(sc.material.hair.opacity);
  if (!slots_ || !n) return;
  // The texels' own points are filled when a ray first reads them (fill_texel): on the
  // default scene at 1024^2 a quarter of the texels are ever read (the rest lie under
  // other hair or face away), fewer at higher hair counts. The skin's cache is made here.
  if (!in_.skin_cache) return;
  auto t0 = std::chrono::steady_clock::now();
  build_skin_cache(progress_enabled);
  check_cancel(in_.cancel);
  cache_seconds_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

void TexelIntegrator::fill_texel(uint32_t k) const {
  for (;;) {
    uint8_t state = kEmpty;
    if (filled_[k].compare_exchange_strong(state, kFilling, std::memory_order_acquire)) break;
    // Another thread is filling it (for a few dozen shadow rays): wait for its values,
    // or, should it fail, fill it here.
    while (state == kFilling) {
      std::this_thread::yield();
      state = filled_[k].load(std::memory_order_acquire);
    }
    if (state == kFilled) return;
  }
  try {
    compute_texel(k);
  } catch (...) {
    filled_[k].store(kEmpty, std::memory_order_release);  // no thread waits on it forever
    throw;
  }
  filled_count_.fetch_add(1, std::memory_order_relaxed);
  filled_[k].store(kFilled, std::memory_order_release);
}

void TexelIntegrator::compute_texel(uint32_t k) const {
  const scene::Scene& sc = *in_.scene;
  const hair::TexelSet& ts = *in_.texels;
  const hair::StraightTexel& tx = ts.texels[k];
  const size_t g = size_t(grid_), gs = size_t(grid_s_), layer = g * g, points = layer * gs;
  // Like the strand shadow rays, stop once less than 1e-3 gets through.
  const double max_tau = -std::log(1e-3);
  auto coord = [&](size_t j) { return grid_ > 1 ? float(j) / float(grid_ - 1) : 0.5f; };
  // The faces' points at exactly t0 and t1: a texel that starts where the previous one
  // of its volume ends shares that face's points with it, the same world points and so
  // the same values, whichever of the two computes them (no seams, and the image does not
  // depend on which texel a ray reads first). A neighbour already filled lends them.
  auto t_at = [&](size_t j) {
    if (gs == 1) return tx.t0 + 0.5f * (tx.t1 - tx.t0);
    return j == 0        ? tx.t0
           : j == gs - 1 ? tx.t1
                         : tx.t0 + float(j) / float(gs - 1) * (tx.t1 - tx.t0);
  };
  const uint32_t v = tx.volume;
  // The texel of the same part of the volume's (u, v) that ends where this one starts
  // (step -1), or starts where it ends (+1), if filled.
  auto neighbour = [&](int step) -> const float* {
    if (gs == 1 || v + 1 >= volume_first_.size()) return nullptr;
    for (uint32_t i = volume_first_[v]; i < volume_first_[v + 1]; ++i) {
      const uint32_t m = by_volume_[i];
      const hair::StraightTexel& o = ts.texels[m];
      const bool touches = step < 0 ? o.t1 == tx.t0 : o.t0 == tx.t1;
      if (!touches || o.lo != tx.lo || o.hi != tx.hi) continue;
      if (filled_[m].load(std::memory_order_acquire) != kFilled) return nullptr;
      return &cache_[size_t(m) * size_t(slots_) * points * kCacheValues];
    }
    return nullptr;
  };
  const float* prev = neighbour(-1);
  const float* next = neighbour(+1);
  Scratch scratch;
  for (size_t l = 0; l < sc.lights.size(); ++l) {
    if (cache_slot_[l] < 0) continue;
    const size_t slot_offset = size_t(cache_slot_[l]) * points * kCacheValues;
    float* slot = &cache_[size_t(k) * size_t(slots_) * points * kCacheValues + slot_offset];
    for (size_t i = 0; i < points; ++i) {
      float* p = slot + i * kCacheValues;
      const size_t js = i / layer;
      if (prev && js == 0) {  // its s = 1 face is this texel's s = 0 face
        const float* q = prev + slot_offset + ((gs - 1) * layer + i % layer) * kCacheValues;
        p[0] = q[0], p[1] = q[1];
        continue;
      }
      if (next && js == gs - 1) {  // its s = 0 face is this texel's s = 1 face
        const float* q = next + slot_offset + (i % layer) * kCacheValues;
        p[0] = q[0], p[1] = q[1];
        continue;
      }
      // Points on a grid that includes the faces, so neighbours along a volume share
      // their face points (no seams), and the texel's outer layer, where a camera ray
      // sees most, has its own value. Each point is where the curly volume puts
      // (u, v, t), where the fibres are, not the straight texel's point there: on a
      // convex head the chord lies below the arc, and its points saw the hair above them
      // (0.58 expected crossings toward the key light at the crown against the fibres'
      // 0.32; 0.42 at the volume's points).
      const Vec2 uv = tx.volume_uv(coord(i % g), coord(i / g % g));
      const Vec3 x = ts.volumes[v].eval(uv.x, uv.y, t_at(js));
      const detail::LightSample ls = detail::sample_light(sc.lights[l], x);
      float tnear = 0.0f, tfar = ls.tfar, head = 1.0f;
      if (auto h = in_.head_scene->intersect(x, ls.L, 0.0f, ls.tfar)) {
        if (glm::dot(h->ng, ls.L) > 0) {
          // The point is inside the head, where the head's surface bulges past the
          // bilinear scalp quads at the roots: no camera sees it, but its value is
          // interpolated into the visible hair around it, and a false shadow here
          // darkened the roots along the partings. It is given what the point where its
          // ray leaves the head sees.
          tnear = h->t * (1 + 1e-5f) + 1e-6f;
          if (auto h2 = in_.head_scene->intersect(x, ls.L, tnear, ls.tfar)) tfar = h2->t, head = 0;
        } else {
          tfar = h->t, head = 0;
        }
      }
      const double tau = per_fibre_ > 0 ? ray_optical_depth(x, ls.L, tnear, tfar, 0.0f, scratch,
                                                            max_tau / per_fibre_)
                                        : 0.0;
      p[0] = float(std::min(per_fibre_ * tau, max_tau));
      p[1] = head;
    }
  }
}

void TexelIntegrator::warm_cache(int stride) const {
  const scene::Scene& sc = *in_.scene;
  if (!slots_ || !in_.texels->size()) return;
  const int W = sc.render.width, H = sc.render.height;
  const PinholeCamera cam(sc.camera, W, H);
  const float pixel_angle = 2.0f * std::tan(radians(sc.camera.fov_y) * 0.5f) / float(H);
  detail::for_each_sparse_pixel<Scratch>(sc, stride, in_.cancel, [&](int px, int py, Scratch& s) {
    const Vec3 dir = cam.direction(px + 0.5f, py + 0.5f);
    const auto h = in_.head_scene->intersect(cam.eye, dir, 0.0f, INFINITY);
    march(cam.eye, dir, h ? h->t : INFINITY, pixel_angle, sc.render.texel.steps, s, false,
          kCameraCoverage);
  });
}

size_t TexelIntegrator::cache_filled() const {
  return filled_count_.load(std::memory_order_relaxed);
}

void TexelIntegrator::build_skin_cache(bool progress_enabled) {
  // The hair's shadow on the skin, per head vertex and shadowed light: one shadow march
  // per vertex instead of one per camera sample on the skin. The texels' shadow is soft
  // at the scale of a curly volume, but the scan's triangles on the shoulders and the
  // forehead are wider than that: where a triangle's corners disagree, the skin's
  // shadow is marched per pixel (skin_hair_visibility). The head's own sharp shadow is
  // still traced per sample.
  const scene::Scene& sc = *in_.scene;
  if (!in_.head || !slots_) return;
  const TriMesh& mesh = *in_.head;
  const size_t nv = mesh.positions.size();
  std::vector<Vec3> normals = mesh.normals;
  if (normals.size() != nv) {
    TriMesh copy = mesh;
    copy.compute_normals();
    normals = copy.normals;
  }
  skin_.assign(nv * size_t(slots_), 1.0f);
  Progress progress("skin shadow cache", int64_t((nv + 255) / 256), progress_enabled);
  tbb::task_arena arena(sc.render.threads > 0 ? sc.render.threads : tbb::task_arena::automatic);
  arena.execute([&] {
    tbb::parallel_for(size_t(0), (nv + 255) / 256, [&](size_t c) {
      if (is_cancelled(in_.cancel)) return;
      Scratch scratch;
      for (size_t v = c * 256; v < std::min(nv, (c + 1) * 256); ++v) {
        const Vec3& p = mesh.positions[v];
        const Vec3 x = p + normals[v] * (1e-4f * (1.0f + glm::length(p)));
        for (size_t l = 0; l < sc.lights.size(); ++l) {
          if (cache_slot_[l] < 0) continue;
          const detail::LightSample ls = detail::sample_light(sc.lights[l], x);
          skin_[v * size_t(slots_) + size_t(cache_slot_[l])] =
              hair_transmittance(x, ls.L, 0.0f, ls.tfar, scratch, 0.0f);
        }
      }
      progress.advance();
    });
  });
  progress.finish();
}

float TexelIntegrator::skin_hair_visibility(size_t light, const accel::Hit& h, const Vec3& x,
                                            Scratch& s, PixelSkin* pixel) const {
  const int slot = cache_slot_[light];
  if (skin_.empty() || !in_.head || h.prim >= in_.head->triangles.size()) return 1.0f;
  const auto& tri = in_.head->triangles[h.prim];
  const size_t S = size_t(slots_);
  const float a = skin_[tri[0] * S + size_t(slot)], b = skin_[tri[1] * S + size_t(slot)],
              c = skin_[tri[2] * S + size_t(slot)];
  // Where the triangle's corners disagree, the hair's shadow edge crosses it: a
  // triangle of the scan is wider than the shadow of a fringe's tips, so interpolating
  // would smear a thin shadow over it. March the shadow ray there instead, once per
  // pixel, from where the pixel's centre ray meets the skin (the texels' shadow does not
  // change within a pixel's footprint; the centre makes the value the same at any spp).
  if (std::max({a, b, c}) - std::min({a, b, c}) <= kSkinEdge)
    return (1 - h.u - h.v) * a + h.u * b + h.v * c;
  const bool shared = pixel && size_t(slot) < pixel->value.size();
  if (shared && pixel->value[size_t(slot)] >= 0) return pixel->value[size_t(slot)];
  Vec3 org = x;
  if (pixel) {
    if (!pixel->centre_done) {
      pixel->centre_done = true;
      if (auto hc = in_.head_scene->intersect(pixel->eye, pixel->centre, 0.0f, INFINITY)) {
        const Vec3 p = pixel->eye + hc->t * pixel->centre;
        Vec3 ng = glm::normalize(hc->ng);
        if (glm::dot(ng, pixel->centre) > 0) ng = -ng;
        pixel->centre_org = p + ng * (1e-4f * (1.0f + glm::length(p)));
        pixel->centre_hit = true;
      }
    }
    if (pixel->centre_hit) org = pixel->centre_org;
  }
  const detail::LightSample ls = detail::sample_light(in_.scene->lights[light], org);
  const float T = hair_transmittance(org, ls.L, 0.0f, ls.tfar, s, 0.0f);
  if (shared) pixel->value[size_t(slot)] = T;
  return T;
}

Vec2 TexelIntegrator::cache_lookup(uint32_t texel, int slot, const Vec3& uvs,
                                   Vec2* head_range) const {
  if (filled_[texel].load(std::memory_order_acquire) != kFilled) fill_texel(texel);
  const int g = grid_, gs = grid_s_;
  const float* c = &cache_[((size_t(texel) * slots_ + size_t(slot)) * g * g * gs) * kCacheValues];
  if (g == 1 && gs == 1) {
    if (head_range) *head_range = Vec2(c[1]);
    return Vec2(c[0], c[1]);
  }
  // Trilinear on the grid of points i / (g - 1), which includes the faces. Optical depth
  // is interpolated, not transmittance: through a homogeneous slab it is linear in depth.
  float f[3];
  int i0[3];
  const int n[3] = {g, g, gs};
  for (int a = 0; a < 3; ++a) {
    if (n[a] == 1) {
      i0[a] = 0, f[a] = 0;
      continue;
    }
    float x = std::clamp(uvs[a], 0.0f, 1.0f) * float(n[a] - 1);
    i0[a] = std::min(int(x), n[a] - 2);
    f[a] = x - float(i0[a]);
  }
  Vec2 r(0);
  Vec2 range(1, 0);
  for (int corner = 0; corner < 8; ++corner) {
    int x = std::min(i0[0] + (corner & 1), g - 1), y = std::min(i0[1] + (corner >> 1 & 1), g - 1),
        z = std::min(i0[2] + (corner >> 2 & 1), gs - 1);
    float w = (corner & 1 ? f[0] : 1 - f[0]) * (corner & 2 ? f[1] : 1 - f[1]) *
              (corner & 4 ? f[2] : 1 - f[2]);
    const float* p = c + kCacheValues * size_t((z * g + y) * g + x);
    r += w * Vec2(p[0], p[1]);
    range = Vec2(std::min(range.x, p[1]), std::max(range.y, p[1]));
  }
  if (head_range) *head_range = range;
  return r;
}

float TexelIntegrator::strand_visibility(size_t light, uint32_t volume, const Vec2& uv, float t,
                                         const Vec3& x, const Vec3& L, float tfar) const {
  if (!cached(light) || volume + 1 >= volume_first_.size())
    return in_.head_scene->occluded(x, L, 0.0f, tfar) ? 0.0f : 1.0f;
  const hair::TexelSet& ts = *in_.texels;
  // The volume's texels tile [0, 1] in t in order: find the one holding t.
  auto first = by_volume_.begin() + volume_first_[volume],
       last = by_volume_.begin() + volume_first_[volume + 1];
  if (first == last) return in_.head_scene->occluded(x, L, 0.0f, tfar) ? 0.0f : 1.0f;
  auto it =
      std::upper_bound(first, last, t, [&](float x, uint32_t k) { return x < ts.texels[k].t0; });
  if (it != first) --it;
  const Vec2 tuv = ts.texel_uv(volume, uv);  // a curled volume's texels are widened
  // Where the volume folds, texels of the same t each hold a part of its (u, v).
  for (auto j = it; ts.texels[*j].t0 == ts.texels[*it].t0; --j) {
    if (ts.texels[*j].contains_uv(tuv)) {
      it = j;
      break;
    }
    if (j == first) break;
  }
  const hair::StraightTexel& tx = ts.texels[*it];
  const float s = tx.t1 > tx.t0 ? std::clamp((t - tx.t0) / (tx.t1 - tx.t0), 0.0f, 1.0f) : 0.5f;
  // The depth through all hair, the strand's own volume included, as a strand's shadow
  // ray crosses the other hairs of its volume (it skips only its own hair, 1 / N of the
  // volume's depth).
  Vec2 head;
  const Vec2 local = tx.local_uv(tuv);
  const Vec2 c = cache_lookup(*it, cache_slot_[light], Vec3(local.x, local.y, s), &head);
  // The head's shadow is traced where its edge crosses the cache cell (its corners
  // disagree); where all eight see the light, or none does, the cache answers.
  if (head.y <= 0) return 0.0f;
  if (head.x < 1 && in_.head_scene->occluded(x, L, 0.0f, tfar)) return 0.0f;
  return std::exp(-c.x);
}

template <class Marcher>
double TexelIntegrator::depth_march(const Vec3& dir, double max_depth, Marcher&& marcher) const {
  const Vec3 unit = glm::normalize(dir);
  double tau = 0, sigma = 0;
  marcher([&](uint32_t k, int, const Vec3& uvs, float, float* f,
              Vec3*) { *f = extinction_scale(k, uvs, unit); },
          [&](float sk, const Vec3&, uint32_t) { sigma += sk; },
          [&](float, float dl) {
            tau += sigma * dl;
            sigma = 0;
            return tau < max_depth;
          });
  return tau;
}

double TexelIntegrator::optical_depth(const std::vector<accel::TexelInterval>& iv, const Vec3& org,
                                      const Vec3& dir, float steps, float footprint, Scratch& s,
                                      double max_depth) const {
  return depth_march(dir, max_depth, [&](auto&& knot, auto&& visit, auto&& step_end) {
    march_texels(iv.data(), iv.size(), as_is, org, dir, steps, footprint, 0.0f, s, knot, visit,
                 step_end);
  });
}

double TexelIntegrator::ray_optical_depth(const Vec3& org, const Vec3& dir, float tnear, float tfar,
                                          float footprint, Scratch& s, double max_depth) const {
  return depth_march(dir, max_depth, [&](auto&& knot, auto&& visit, auto&& step_end) {
    march_ray(org, dir, tnear, tfar, in_.scene->render.texel.steps, footprint, 0.0f, s, knot, visit,
              step_end);
  });
}

float TexelIntegrator::hair_transmittance(const Vec3& org, const Vec3& dir, float tnear, float tfar,
                                          Scratch& s, float footprint) const {
  // See shadow_extinction_per_fibre. Like the strand shadow rays, stop once less than
  // 1e-3 gets through (the result is then 0).
  const double per_fibre = shadow_extinction_per_fibre(in_.scene->material.hair.opacity);
  if (per_fibre <= 0) return 1.0f;
  const double max_depth = -std::log(1e-3) / per_fibre;
  const double tau = ray_optical_depth(org, dir, tnear, tfar, footprint, s, max_depth);
  return tau >= max_depth ? 0.0f : float(std::exp(-per_fibre * tau));
}

float TexelIntegrator::transmittance(const Vec3& org, const Vec3& dir, float tnear, float tfar,
                                     Scratch& s, float footprint) const {
  if (in_.head_scene->occluded(org, dir, tnear, tfar)) return 0.0f;
  return hair_transmittance(org, dir, tnear, tfar, s, footprint);
}

template <class Marcher>
TexelIntegrator::Radiance TexelIntegrator::radiance(const Vec3& org, const Vec3& dir, Scratch& s,
                                                    bool share, float coverage,
                                                    Marcher&& marcher) const {
  const hair::TexelSet& ts = *in_.texels;
  const scene::Scene& sc = *in_.scene;
  Radiance r;
  const Vec3 unit = glm::normalize(dir);
  double T = 1;
  float sigma = 0;
  Vec3 emitted(0);
  // At each knot: the extinction scale across the ray and the radiance the fibres there
  // scatter toward it per unit extinction (ambient + Kajiya-Kay for each light, times the
  // light's cached visibility).
  auto knot = [&](uint32_t k, int j, const Vec3& uvs, float t, float* f, Vec3* S) {
    const uint64_t key = share ? Scratch::SharedKnots::key(k, s.window, j) : UINT64_MAX;
    if (key != UINT64_MAX)
      if (const Scratch::SharedKnots::Entry* e = s.shared.find(key)) {
        *f = e->f, *S = e->S;
        return;
      }
    Vec3 tangent;
    *f = coverage * extinction_scale(k, uvs, unit, &tangent);
    scene::KajiyaKay m = sc.material.hair;
    const uint32_t vi = ts.texels[k].volume;
    if (ts.color[vi].x >= 0) m.color = ts.color[vi];
    Vec3 L = sc.render.ambient * m.color;
    const Vec3 x = org + t * dir;
    const float spread = ts.spread.empty() ? 0.0f : ts.spread_at(k, uvs);
    for (size_t l = 0; l < sc.lights.size(); ++l) {
      const detail::LightSample ls = detail::sample_light(sc.lights[l], x);
      const Vec3 fr = kajiya_kay_spread(m, tangent, spread, ls.L, unit);
      if (fr.x + fr.y + fr.z <= 0) continue;
      float v = 1.0f;
      if (cache_slot_[l] >= 0) {
        const Vec2 c = cache_lookup(k, cache_slot_[l], uvs);
        v = c.y * std::exp(-c.x);
      }
      L += v * ls.intensity * fr;
    }
    *S = L;
    if (key != UINT64_MAX) s.shared.insert(key, *f, L);
  };
  marcher(
      knot,
      [&](float sk, const Vec3& S, uint32_t) {
        sigma += sk;
        emitted += sk * S;
      },
      [&](float t, float dl) {
        if (sigma > 0) {
          const double a = 1.0 - double(std::exp(-sigma * dl));  // float exp: 6e-8 is plenty
          const Vec3 S = emitted / sigma;
          r.L += float(T * a) * S;
          T *= 1.0 - a;
          if (r.depth == 0 && T < 0.5) r.depth = t;
          if (T < kOpaque) {
            // Nearly opaque: what little light is left would meet more of the same hair.
            // It is given the radiance of the last step rather than marched (the hair
            // behind a layer this dense is lit and coloured like it), and the ray stops.
            r.L += float(T) * S;
            T = 0;
          }
        }
        sigma = 0;
        emitted = Vec3(0);
        return T > 0;
      });
  r.transmittance = float(T);
  return r;
}

TexelIntegrator::Radiance TexelIntegrator::march(const Vec3& org, const Vec3& dir, float tfar,
                                                 float pixel_angle, float steps, Scratch& s,
                                                 bool share, float coverage) const {
  return radiance(org, dir, s, share, coverage, [&](auto& knot, auto&& visit, auto&& step_end) {
    march_ray(org, dir, 0.0f, tfar, steps, 0.0f, pixel_angle, s, knot, visit, step_end);
  });
}

TexelIntegrator::Radiance TexelIntegrator::march_sample(const Vec3& eye, const Vec3& centre,
                                                        const Vec3& dir, float tfar,
                                                        float pixel_angle, float steps,
                                                        Scratch& s) const {
  return radiance(
      eye, dir, s, true, kCameraCoverage, [&](auto& knot, auto&& visit, auto&& step_end) {
        march_pixel(eye, centre, dir, tfar, steps, pixel_angle, s, knot, visit, step_end);
      });
}

float camera_cone(const scene::Scene& sc) {
  // Samples lie within filter_radius pixels of the pixel's centre in x and y (the tent
  // filter's support), so within sqrt(2) times that of the centre ray in angle; a pixel
  // subtends at most pixel_angle (at the image centre). 2% slack for rounding.
  const float pixel_angle =
      2.0f * std::tan(radians(sc.camera.fov_y) * 0.5f) / float(sc.render.height);
  return pixel_angle * (1.02f * std::sqrt(2.0f) * sc.render.filter_radius + 1e-3f);
}

float camera_margin(const scene::Scene& sc, const hair::TexelSet& ts) {
  // The cone gather grows a box by cone x (distance from the eye to its centre + half
  // its diagonal); the BVH's boxes must be grown by the largest such amount.
  float grow = 0;
  for (const Bounds3& b : ts.bounds) {
    const Vec3 half = 0.5f * (b.hi - b.lo);
    grow = std::max(grow, glm::length(b.lo + half - sc.camera.position) + glm::length(half));
  }
  return 1.01f * camera_cone(sc) * grow;
}

Image TexelIntegrator::render(RenderStats* stats, bool progress_enabled) const {
  const scene::Scene& sc = *in_.scene;
  const int W = sc.render.width, H = sc.render.height, N = sc.render.spp;
  PinholeCamera cam(sc.camera, W, H);
  detail::PixelSampler sampler(N, sc.render.filter_radius);
  const float pixel_angle = 2.0f * std::tan(radians(sc.camera.fov_y) * 0.5f) / float(H);
  const scene::PixelBounds region = sc.render.region();
  Image img = detail::region_image(region, W, H, {"R", "G", "B", "A", "Z", "coverage"});
  std::atomic<uint64_t> camera_rays{0}, shadow_rays{0};
  Progress progress("rendering texels", detail::tile_count(region), progress_enabled);
  auto t0 = std::chrono::steady_clock::now();
  const int threads = sc.render.threads;
  const CancelFlag* cancel = in_.cancel;
  detail::for_each_tile(region, threads, &progress, cancel, [&](int x0, int y0, int x1, int y1) {
    Scratch scratch, skin_scratch;
    PixelSkin skin_pixel;
    std::vector<Vec2> samples(N);
    std::vector<Vec3> dirs(N);
    std::vector<std::optional<accel::Hit>> heads(N);
    uint64_t rays = 0, shadows = 0;
    for (int py = y0; py < y1; ++py)
      for (int px = x0; px < x1; ++px) {
        sampler.generate(sc.seed, px, py, W, samples.data());
        for (int k = 0; k < N; ++k) dirs[size_t(k)] = cam.direction(samples[k].x, samples[k].y);
        for (int k = 0; k < N; k += 16)
          in_.head_scene->intersect_packet(cam.eye, &dirs[size_t(k)], std::min(16, N - k),
                                           &heads[size_t(k)]);
        scratch.new_pixel();
        const Vec3 centre = cam.direction(px + 0.5f, py + 0.5f);
        skin_pixel = PixelSkin{cam.eye, centre};
        Vec3 sum(0);
        float alpha = 0, coverage = 0, zmin = INFINITY;
        for (int k = 0; k < N; ++k) {
          const Vec3 dir = dirs[size_t(k)];
          ++rays;
          const std::optional<accel::Hit>& h = heads[size_t(k)];
          const float tfar = h ? h->t : INFINITY;
          Radiance rad = in_.camera_scene
                             ? march_sample(cam.eye, centre, dir, tfar, pixel_angle,
                                            sc.render.texel.steps, scratch)
                             : march(cam.eye, dir, tfar, pixel_angle, sc.render.texel.steps,
                                     scratch, false, kCameraCoverage);
          sum += rad.L;
          coverage += 1 - rad.transmittance;
          float depth = rad.depth > 0 ? rad.depth : h ? h->t : 0.0f;
          if (depth > 0) zmin = std::min(zmin, depth * glm::dot(dir, cam.forward));
          if (h) {
            alpha += 1;
            if (rad.transmittance > 0)
              sum += rad.transmittance *
                     detail::shade_skin(
                         *in_.head, sc, *h, cam.eye, dir,
                         [&](const scene::Light& l, const Vec3& x, const detail::LightSample& ls) {
                           const size_t li = size_t(&l - sc.lights.data());
                           if (cache_slot_[li] < 0) return 1.0f;
                           ++shadows;  // the head's own shadow; the hair's from the skin cache
                           if (in_.head_scene->occluded(x, ls.L, 0.0f, ls.tfar)) return 0.0f;
                           return skin_hair_visibility(li, *h, x, skin_scratch, &skin_pixel);
                         });
          } else {
            alpha += 1 - rad.transmittance;
            sum += rad.transmittance * sc.render.background;
          }
        }
        float* p = img.pixel(px - region.x0, py - region.y0);
        Vec3 c = sum / float(N);
        p[0] = c.x, p[1] = c.y, p[2] = c.z;
        p[3] = alpha / N;
        p[4] = std::isfinite(zmin) ? zmin : 0.0f;
        p[5] = coverage / N;
      }
    camera_rays += rays;
    shadow_rays += shadows;
  });
  progress.finish();
  detail::finish_stats(stats, t0, camera_rays, shadow_rays);
  return img;
}

}  // namespace tressel::render
