// Straight-texel counts of the two paper styles under several straightness criteria
// (issue 15: is there one criterion and setting that comes within 10% of the paper's
// 19,116 and 35,856?). Prints, per criterion and setting, both counts, their distance
// from the paper's and the long / short ratio (the paper's: 1.876). Asserts nothing.
//
// Every criterion splits a curly volume along t, as hair::straight_texels does, until
// each piece passes; the first is hair::straight_texels' own, checked against it.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <string>

#include "hair/texel.h"
#include "scene/model.h"
#include "scene/scene.h"

using namespace tressel;

namespace {

/// True where the piece [a, b] of the volume is straight enough.
using Criterion = std::function<bool(const CurlyVolume&, float a, float b)>;

size_t count_pieces(const std::vector<CurlyVolume>& volumes, const Criterion& straight) {
  size_t n = 0;
  for (const CurlyVolume& v : volumes) {
    std::vector<std::pair<float, float>> stack{{0.0f, 1.0f}};
    while (!stack.empty()) {
      auto [a, b] = stack.back();
      stack.pop_back();
      if (straight(v, a, b) || b - a < 1.0f / 4096) {
        ++n;
        continue;
      }
      const float m = 0.5f * (a + b);
      stack.push_back({m, b});
      stack.push_back({a, m});
    }
  }
  return n;
}

/// Largest distance of edge e over [a, b] from its chord (7 interior samples, as
/// hair::straight_texels measures it).
float chord_deviation(const CurlyVolume& v, int e, float a, float b) {
  const Vec3 p0 = v.edge[e].eval(a), p1 = v.edge[e].eval(b);
  float d = 0;
  for (int k = 1; k < 8; ++k) {
    const float s = k / 8.0f;
    d = std::max(d, glm::length(v.edge[e].eval(a + s * (b - a)) - glm::mix(p0, p1, s)));
  }
  return d;
}

float max_deviation(const CurlyVolume& v, float a, float b) {
  float d = 0;
  for (int e = 0; e < 4; ++e) d = std::max(d, chord_deviation(v, e, a, b));
  return d;
}

/// hair::straight_texels' size: the mean of the two cross-section diagonals at both ends.
float diagonal_size(const CurlyVolume& v, float a, float b) {
  auto p = [&](float t, int e) { return v.edge[e].eval(t); };
  return 0.25f * (glm::length(p(a, 3) - p(a, 0)) + glm::length(p(a, 2) - p(a, 1)) +
                  glm::length(p(b, 3) - p(b, 0)) + glm::length(p(b, 2) - p(b, 1)));
}

float thinnest_side(const CurlyVolume& v, float t) {
  const Vec3 c0 = v.edge[0].eval(t), c1 = v.edge[1].eval(t), c2 = v.edge[2].eval(t),
             c3 = v.edge[3].eval(t);
  return std::min(
      {glm::length(c1 - c0), glm::length(c3 - c2), glm::length(c2 - c0), glm::length(c3 - c1)});
}

struct Styles {
  std::vector<CurlyVolume> volume[2];  ///< short, long
  size_t library[2] = {0, 0};          ///< hair::straight_texels at 0.1, for the check
  size_t with_folds[2] = {0, 0};       ///< the same with the parts of folded pieces
};

void sweep(const Styles& s, const char* name, const std::vector<float>& settings,
           const std::function<Criterion(float)>& make) {
  std::printf("%s\n", name);
  for (float p : settings) {
    const Criterion c = make(p);
    const size_t a = count_pieces(s.volume[0], c), b = count_pieces(s.volume[1], c);
    std::printf("  %-8g short %7zu (%+6.1f%%)  long %7zu (%+6.1f%%)  long/short %.3f\n", p, a,
                100.0 * (double(a) / 19116 - 1), b, 100.0 * (double(b) / 35856 - 1),
                double(b) / double(a));
  }
}

}  // namespace

int main() {
  const std::string dir = std::string(TRESSEL_SOURCE_DIR) + "/scenes/";
  Styles s;
  const char* names[2] = {"short_hair.json", "long_hair.json"};
  for (int i = 0; i < 2; ++i) {
    scene::Scene sc = scene::load_scene(dir + names[i]);
    accel::Device device;
    scene::Model m = scene::build_model(sc, device);
    s.volume[i] = m.styled.volumes;
    // Pieces along t: a piece cut across at a fold (StraightTexel::lo, hi) counts once,
    // by its part at (u, v) = (0, 0); the criteria below cut along t only.
    const auto texels = hair::straight_texels(m.styled, 0.1f);
    s.library[i] = size_t(std::count_if(texels.begin(), texels.end(),
                                        [](const auto& tx) { return tx.lo == Vec2(0.0f); }));
    s.with_folds[i] = texels.size();
  }
  std::printf("paper: short 19116, long 35856, long/short 1.876\n\n");
  sweep(s, "chord deviation / mean cross-section diagonal (hair::straight_texels)",
        {0.2f, 0.1f, 0.05f, 0.03f, 0.02f, 0.015f, 0.01f}, [](float tol) -> Criterion {
          return [tol](const CurlyVolume& v, float a, float b) {
            return max_deviation(v, a, b) <= tol * std::max(diagonal_size(v, a, b), 1e-6f);
          };
        });
  std::printf(
      "  (hair::straight_texels at 0.1: short %zu, long %zu pieces along t; %zu and %zu texels "
      "with the parts of the pieces cut across where the volume folds)\n",
      s.library[0], s.library[1], s.with_folds[0], s.with_folds[1]);
  sweep(s, "chord deviation / thinnest cross-section side", {0.1f, 0.05f, 0.03f, 0.02f},
        [](float tol) -> Criterion {
          return [tol](const CurlyVolume& v, float a, float b) {
            const float side = std::min(thinnest_side(v, a), thinnest_side(v, b));
            return max_deviation(v, a, b) <= tol * std::max(side, 1e-6f);
          };
        });
  sweep(s, "chord deviation / chord length (relative sag)", {0.02f, 0.01f, 0.005f, 0.003f},
        [](float tol) -> Criterion {
          return [tol](const CurlyVolume& v, float a, float b) {
            for (int e = 0; e < 4; ++e)
              if (chord_deviation(v, e, a, b) >
                  tol * glm::length(v.edge[e].eval(b) - v.edge[e].eval(a)))
                return false;
            return true;
          };
        });
  sweep(s, "tangent turn within a texel, degrees (a curvature bound per piece)",
        {20.0f, 10.0f, 6.0f, 4.0f, 3.0f}, [](float deg) -> Criterion {
          const float c = std::cos(deg * 3.14159265f / 180.0f);
          return [c](const CurlyVolume& v, float a, float b) {
            for (int e = 0; e < 4; ++e) {
              const Vec3 t0 = glm::normalize(v.edge[e].derivative(a)),
                         t1 = glm::normalize(v.edge[e].derivative(b)),
                         tm = glm::normalize(v.edge[e].derivative(0.5f * (a + b)));
              if (glm::dot(t0, t1) < c || glm::dot(t0, tm) < c || glm::dot(tm, t1) < c)
                return false;
            }
            return true;
          };
        });
  sweep(s, "absolute chord deviation, scene units (1 = 10 cm)", {0.004f, 0.002f, 0.001f, 0.0005f},
        [](float tol) -> Criterion {
          return [tol](const CurlyVolume& v, float a, float b) {
            return max_deviation(v, a, b) <= tol;
          };
        });
  return 0;
}
