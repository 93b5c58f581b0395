#include "hair/hair.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "core/error.h"
#include "core/rng.h"

namespace tressel::hair {

size_t Strands::segments() const {
  size_t s = 0;
  for (size_t h = 0; h < size(); ++h) s += (offset[h + 1] - offset[h] - 1) / 3;
  return s;
}

BezierChain Strands::chain(size_t h) const {
  BezierChain c;
  c.points.assign(points.begin() + offset[h], points.begin() + offset[h + 1]);
  return c;
}

std::vector<uint32_t> allocate_by_area(const std::vector<float>& area, int count) {
  std::vector<uint32_t> n(area.size(), 0);
  double total = 0;
  for (float a : area) total += std::max(0.0f, a);
  if (area.empty() || total <= 0 || count <= 0) return n;
  std::vector<std::pair<double, size_t>> rem;
  long assigned = 0;
  for (size_t i = 0; i < area.size(); ++i) {
    double exact = count * std::max(0.0f, area[i]) / total;
    n[i] = uint32_t(std::floor(exact));
    assigned += n[i];
    rem.push_back({exact - n[i], i});
  }
  std::sort(rem.begin(), rem.end(), [](auto& a, auto& b) {
    return a.first != b.first ? a.first > b.first : a.second < b.second;
  });
  for (long k = 0; k < count - assigned; ++k) n[rem[size_t(k) % rem.size()].second]++;
  return n;
}

Strands make_strands(const style::Styled& styled, const HairParams& params, uint64_t seed,
                     float tip) {
  Strands s;
  std::vector<float> weight = styled.volume_area;
  for (size_t v = 0; v < weight.size() && v < styled.volume_density.size(); ++v)
    weight[v] *= styled.volume_density[v];
  auto per_volume = allocate_by_area(weight, params.count);
  // R2 sequence (Roberts 2018): the plastic-number lattice, well spread in 2D.
  const double g = 1.32471795724474602596;
  const double a1 = 1.0 / g, a2 = 1.0 / (g * g);
  for (size_t vi = 0; vi < styled.volumes.size(); ++vi) {
    const CurlyVolume& vol = styled.volumes[vi];
    Rng rng(seed, 0x68616972ull /* "hair" */, vi);
    double su = rng.uniform(), sv = rng.uniform();
    for (uint32_t k = 0; k < per_volume[vi]; ++k) {
      float u = float(std::fmod(su + a1 * (k + 1), 1.0)),
            v = float(std::fmod(sv + a2 * (k + 1), 1.0));
      BezierChain c = vol.hair(u, v);
      const size_t np = c.points.size();
      float t_end = 1.0f;
      if (tip > 0) {
        // Uneven tips (METHOD §4): each hair ends a seeded fraction of its last
        // segment early, its end point slid back along the curve, so the hair
        // stays exactly on its volume's curve and keeps its clearance.
        Rng trng(seed, 0x746970ull /* "tip" */, vi, k);
        t_end = 1.0f - tip * trng.uniform() / float(c.segments());
        c = style::cut_chain(c, t_end);
      }
      for (size_t i = 0; i < np; ++i) {
        float t =
            float(i) / float(np - 1);  // control points are equally spaced in the chain parameter
        s.points.push_back(c.points[i]);
        // A radius linear in t is exact as Bézier control radii at t = i/(3n).
        s.radius.push_back(params.root_radius + (params.tip_radius - params.root_radius) * t);
      }
      s.offset.push_back(uint32_t(s.points.size()));
      s.volume.push_back(uint32_t(vi));
      s.uv.push_back(Vec2(u, v));
      s.t_end.push_back(t_end);
      s.color.push_back(vi < styled.volume_color.size() ? styled.volume_color[vi] : Vec3(-1));
    }
  }
  return s;
}

}  // namespace tressel::hair
