// Hair strands sampled in curly volumes (METHOD §5): exact cubic Bézier chains
// with a radius tapering from root to tip.
#pragma once

#include <cstdint>
#include <vector>

#include "core/bezier.h"
#include "style/style.h"

namespace tressel::hair {

/// Strand sampling. Radii in world units (1 = 10 cm, so 0.0008 = 80 µm).
struct HairParams {
  int count = 40600;  ///< total hairs, shared among volumes by scalp area (the paper's count)
  float root_radius = 0.0009f;
  float tip_radius = 0.0003f;
};

/// All strands, flat. Hair h has control points [offset[h], offset[h+1]) (3n+1 of
/// them for n segments) and one radius per control point.
struct Strands {
  std::vector<Vec3> points;
  std::vector<float> radius;
  std::vector<uint32_t> offset{0};  ///< size hairs()+1
  std::vector<uint32_t> volume;     ///< per hair: the curly volume it grew in
  std::vector<Vec2> uv;             ///< per hair: its (u, v) in that volume
  std::vector<Vec3> color;          ///< per hair; negative: the material's colour
  std::vector<float> t_end;         ///< per hair: the volume parameter t where it ends (1 uncut)

  size_t size() const { return volume.size(); }
  size_t segments() const;
  BezierChain chain(size_t h) const;
};

/// Number of hairs per volume: proportional to area, summing to `count` exactly
/// (largest remainder, ties broken by volume index).
std::vector<uint32_t> allocate_by_area(const std::vector<float>& area, int count);

/// Samples `params.count` hairs, shared among volumes by scalp area times their
/// group's density: (u, v) from an R2 low-discrepancy sequence with a
/// per-volume random shift keyed by (seed, volume), so the result is the same
/// on any thread count. `tip` (METHOD §4 perturbation) ends each hair up to
/// `tip` of its last segment early (seeded), so tips are uneven.
Strands make_strands(const style::Styled& styled, const HairParams& params, uint64_t seed,
                     float tip = 0);

}  // namespace tressel::hair
