// Curly, wavy and frizzy strands (style::Curl, style::Frizz; hair::make_strands):
// amplitude 0 changes nothing, the strands stay inside their volume inflated by the
// offset, the chains are C1, the configured frequency and amplitude are what the
// output curves show, and the texels see the curl (density, stretch, spread).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>

#include "accel/accel.h"
#include "hair/export.h"
#include "hair/hair.h"
#include "hair/texel.h"
#include "scene/model.h"
#include "scene/scene.h"

using namespace tressel;

namespace {

/// A tube of square cross-section `width` whose axis is a C1 chain of two cubics
/// bending from straight down toward +z, `length` long; `taper` scales the tip's
/// cross-section.
CurlyVolume tube(const Vec3& root, float width, float length, float taper = 1.0f) {
  const float a = length / 2;
  const std::array<Vec3, 7> axis{Vec3(0, 0, 0),
                                 Vec3(0, -a / 3, 0),
                                 Vec3(0, -2 * a / 3, 0),
                                 Vec3(0, -a, 0),
                                 Vec3(0, -4 * a / 3, 0),
                                 Vec3(0, -1.6f * a, 0.25f * a),
                                 Vec3(0, -1.8f * a, 0.6f * a)};
  CurlyVolume v;
  for (int e = 0; e < 4; ++e) {
    const Vec3 corner(e & 1 ? width / 2 : -width / 2, 0, e & 2 ? width / 2 : -width / 2);
    for (size_t i = 0; i < axis.size(); ++i) {
      const float s = 1 + (taper - 1) * float(i) / 6.0f;
      v.edge[size_t(e)].points.push_back(root + axis[i] + s * corner);
    }
  }
  return v;
}

style::Styled tubes(const style::Curl& curl, const style::Frizz& frizz) {
  style::Styled s;
  s.volumes = {tube(Vec3(0), 0.1f, 1.2f), tube(Vec3(0.3f, 0, 0), 0.08f, 0.9f, 1.5f),
               tube(Vec3(-0.3f, 0, 0), 0.12f, 1.5f, 0.7f)};
  s.volume_area = {1, 1, 1};
  s.volume_density = {1, 1, 1};
  s.volume_color = {Vec3(-1), Vec3(-1), Vec3(-1)};
  s.volume_curl = {curl, curl, curl};
  s.volume_frizz = {frizz, frizz, frizz};
  return s;
}

template <class T>
bool same_bits(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() &&
         (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

void expect_bit_identical(const hair::Strands& a, const hair::Strands& b) {
  EXPECT_TRUE(same_bits(a.points, b.points));
  EXPECT_TRUE(same_bits(a.radius, b.radius));
  EXPECT_TRUE(same_bits(a.offset, b.offset));
  EXPECT_TRUE(same_bits(a.volume, b.volume));
  EXPECT_TRUE(same_bits(a.uv, b.uv));
  EXPECT_TRUE(same_bits(a.t_end, b.t_end));
  EXPECT_TRUE(same_bits(a.color, b.color));
  EXPECT_TRUE(a.curled.empty() && b.curled.empty() && a.knot_uv.empty() && b.knot_uv.empty());
}

/// The offset of p from the straight hair at uv0 at volume parameter t, in units of
/// the root cross-section w0, in the frame across the fibre (n1 along d/du made
/// perpendicular to the fibre, n2 = tangent x n1); the along-fibre part to *along.
Vec2 frame_offset(const CurlyVolume& vol, Vec2 uv0, float t, const Vec3& p, float w0,
                  float* along) {
  const BezierChain h = vol.hair(uv0.x, uv0.y);
  const Vec3 tau = glm::normalize(h.derivative(t));
  const Vec3 eu = vol.eval(1, uv0.y, t) - vol.eval(0, uv0.y, t);
  const Vec3 n1 = glm::normalize(eu - glm::dot(eu, tau) * tau), n2 = glm::cross(tau, n1);
  const Vec3 off = p - h.eval(t);
  *along = glm::dot(off, tau) / w0;
  return Vec2(glm::dot(off, n1), glm::dot(off, n2)) / w0;
}

/// Arc length of the straight hair at uv from its root to volume parameter t.
float straight_length(const CurlyVolume& vol, Vec2 uv, float t) {
  const BezierChain c = vol.hair(uv.x, uv.y);
  const int n = 2000;
  float L = 0;
  Vec3 prev = c.eval(0);
  for (int i = 1; i <= n; ++i) {
    const Vec3 p = c.eval(t * float(i) / n);
    L += glm::length(p - prev);
    prev = p;
  }
  return L;
}

hair::HairParams few(int count) {
  hair::HairParams p;
  p.count = count;
  return p;
}

}  // namespace

TEST(Curl, AmplitudeZeroLeavesTheStrandsBitIdentical) {
  style::Curl zero;
  zero.frequency = 5;  // a frequency without amplitude is no curl
  const hair::Strands a = hair::make_strands(tubes({}, {}), few(300), 7, 0.25f);
  const hair::Strands b = hair::make_strands(tubes(zero, {}), few(300), 7, 0.25f);
  expect_bit_identical(a, b);
}

TEST(Curl, AmplitudeZeroInTheSceneLeavesTheModelBitIdentical) {
  // (A "groups" object replaces the default's named groups: both scenes give one.)
  scene::Scene plain = scene::parse_scene(
      R"({ "style": { "groups": { "default": {}, "crown_left": { "length": 0.8 } } } })",
      "plain.json");
  scene::Scene zero = scene::parse_scene(
      R"({ "style": { "groups": { "default": { "curl": { "amplitude": 0, "frequency": 3 },
                                               "frizz": { "amount": 0 } },
                                  "crown_left": { "length": 0.8 } } } })",
      "zero_curl.json");
  plain.hair.count = zero.hair.count = 4000;
  accel::Device device;
  const scene::Model a = scene::build_model(plain, device), b = scene::build_model(zero, device);
  expect_bit_identical(a.strands, b.strands);
  // ...while an amplitude does curl them.
  scene::Scene curly = zero;
  curly.style.base.curl.amplitude = 0.3f;
  for (auto& [name, g] : curly.style.groups) g.curl.amplitude = 0.3f;
  const scene::Model c = scene::build_model(curly, device);
  ASSERT_EQ(c.strands.size(), a.strands.size());
  EXPECT_TRUE(c.strands.is_curled(0));
  EXPECT_GT(c.strands.segments(), 10 * a.strands.segments());
}

TEST(Curl, StrandsStayInsideTheirVolumeInflatedByTheAmplitude) {
  style::Curl curl;
  curl.amplitude = 0.6f, curl.frequency = 4, curl.ramp = 0.2f, curl.phase_spread = 1;
  style::Frizz frizz;
  frizz.amount = 0.3f, frizz.frequency = 3;
  const style::Styled st = tubes(curl, frizz);
  const hair::Strands s = hair::make_strands(st, few(240), 3, 0.25f);
  ASSERT_EQ(s.size(), 240u);
  const float bound = curl.amplitude + frizz.amount;  // |helix| + |frizz| (B-spline hull)
  float worst = 0, worst_along = 0, worst_box = 0;
  for (size_t h = 0; h < s.size(); ++h) {
    ASSERT_TRUE(s.is_curled(h));
    const CurlyVolume& vol = st.volumes[s.volume[h]];
    const float w0 = hair::curl_width(vol);
    Bounds3 hull = vol.bounds();  // the control points' box
    const BezierChain c = s.chain(h);
    const int n = c.segments();
    for (int i = 0; i <= 8 * n; ++i) {
      const float pos = float(i) / float(8 * n);
      const Vec3 p = c.eval(pos);
      float along;
      // The distance from the straight hair (inside the volume) across the fibre.
      const Vec2 d = frame_offset(vol, s.uv[h], s.volume_t(h, pos * float(n)), p, w0, &along);
      worst = std::max(worst, glm::length(d));
      worst_along = std::max(worst_along, std::fabs(along));
      const Vec3 out = glm::max(hull.lo - p, p - hull.hi);
      worst_box = std::max({worst_box, out.x / w0, out.y / w0, out.z / w0});
    }
  }
  EXPECT_LE(worst, bound + 1e-3f) << "beyond the volume inflated by amplitude + frizz";
  EXPECT_LE(worst_box, bound + 1e-3f) << "beyond the volume's hull inflated likewise";
  EXPECT_GT(worst, 0.7f * bound) << "the offset should reach near its bound";
  // The offset lies across the fibre: what is left along it is the fit's parametric
  // error (a point of the Bézier at a slightly different t), under 1% of the width.
  EXPECT_LT(worst_along, 1e-2f);
}

TEST(Curl, ChainsAreC1AtEveryKnot) {
  style::Curl curl;
  curl.amplitude = 0.8f, curl.frequency = 5, curl.ramp = 0.3f;
  style::Frizz frizz;
  frizz.amount = 0.4f, frizz.frequency = 4;
  const hair::Strands s = hair::make_strands(tubes(curl, frizz), few(90), 11, 0.25f);
  float worst = 0;
  for (size_t h = 0; h < s.size(); ++h) {
    const BezierChain c = s.chain(h);
    for (int k = 1; k < c.segments(); ++k) {
      const Vec3 in = c.points[size_t(3 * k)] - c.points[size_t(3 * k - 1)];
      const Vec3 out = c.points[size_t(3 * k + 1)] - c.points[size_t(3 * k)];
      worst = std::max(worst, glm::length(in - out) / std::max(glm::length(in), 1e-9f));
    }
  }
  EXPECT_LT(worst, 1e-3f) << "handles on both sides of a knot must be equal (C1)";
}

TEST(Curl, FrequencyAndAmplitudeAreMeasurableFromTheCurve) {
  style::Curl curl;
  curl.amplitude = 0.5f, curl.frequency = 6, curl.ramp = 0.2f, curl.phase_spread = 1;
  const style::Styled st = tubes(curl, {});
  const hair::Strands s = hair::make_strands(st, few(60), 5, 0.0f);
  for (size_t h = 0; h < s.size(); ++h) {
    const CurlyVolume& vol = st.volumes[s.volume[h]];
    const Vec2 uv0 = s.uv[h];
    const BezierChain c = s.chain(h);
    const int n = c.segments();
    const float total = straight_length(vol, uv0, 1.0f);
    const float w0 = hair::curl_width(vol);
    // Sample the output curve, measure its offset from the straight hair across the
    // fibre, and fit the unwrapped angle against the straight hair's arc length where
    // the ramp is done.
    double sl = 0, sa = 0, sll = 0, sla = 0, rsum = 0, rmax_dev = 0;
    int cnt = 0;
    float prev_angle = 0, unwrap = 0;
    bool first = true;
    for (int i = 0; i <= 6 * n; ++i) {
      const float pos = float(i) / float(6 * n), t = s.volume_t(h, pos * float(n));
      const float L = straight_length(vol, uv0, t);
      if (L < 1.05f * curl.ramp * total) continue;
      float along;
      const Vec2 d = frame_offset(vol, uv0, t, c.eval(pos), w0, &along);
      const float angle = std::atan2(d.y, d.x);
      if (!first) {
        float step = angle - prev_angle;
        step -= 2 * kPi * std::round(step / (2 * kPi));
        unwrap += step;
      }
      first = false;
      prev_angle = angle;
      sl += L, sa += unwrap, sll += double(L) * L, sla += double(L) * unwrap, ++cnt;
      const float r = glm::length(d);
      rsum += r;
      rmax_dev = std::max(rmax_dev, std::fabs(double(r) - curl.amplitude));
    }
    ASSERT_GT(cnt, 50);
    const double slope = (cnt * sla - sl * sa) / (cnt * sll - sl * sl);
    const double measured_f = slope / (2 * kPi);
    // Stated tolerances: frequency within 0.5%, mean radius within 1% and every
    // sample within 2% of the amplitude.
    EXPECT_NEAR(measured_f, curl.frequency, 0.005 * curl.frequency) << "hair " << h;
    EXPECT_NEAR(rsum / cnt, curl.amplitude, 0.01 * curl.amplitude) << "hair " << h;
    EXPECT_LT(rmax_dev, 0.02 * curl.amplitude) << "hair " << h;
    // The root stays where the straight hair's root is (the ramp starts at 0).
    EXPECT_LT(glm::length(c.points[0] - vol.hair(uv0.x, uv0.y).points[0]), 1e-6f);
  }
}

TEST(Curl, SeededPerHairAndBounded) {
  style::Curl curl;
  curl.amplitude = 0.5f, curl.frequency = 6;
  style::Frizz frizz;
  frizz.amount = 0.2f;
  const style::Styled st = tubes(curl, frizz);
  const hair::Strands a = hair::make_strands(st, few(50), 5),
                      b = hair::make_strands(st, few(50), 5);
  EXPECT_TRUE(same_bits(a.points, b.points));
  const hair::Strands c = hair::make_strands(st, few(50), 6);
  EXPECT_FALSE(same_bits(a.points, c.points));
  // A frequency beyond what kMaxCurlSegments allows stays bounded.
  curl.frequency = 50;
  const hair::Strands d = hair::make_strands(tubes(curl, {}), few(6), 5);
  for (size_t h = 0; h < d.size(); ++h)
    EXPECT_LE((d.offset[h + 1] - d.offset[h] - 1) / 3, uint32_t(hair::kMaxCurlSegments));
}

TEST(Curl, TexelsSeeTheCurl) {
  // A straight tube (one segment): the helix's fibres make a constant angle with
  // the axis, tan a = 2 pi f A w, so stretch = 1 / cos a and spread = sin a.
  CurlyVolume vol;
  const float w = 0.1f, len = 1.0f;
  for (int e = 0; e < 4; ++e)
    for (int k = 0; k < 4; ++k)
      vol.edge[size_t(e)].points.push_back(Vec3(e & 1 ? w : 0, -len * float(k) / 3, e & 2 ? w : 0));
  style::Styled st;
  st.volumes = {vol};
  st.volume_area = {1}, st.volume_density = {1}, st.volume_color = {Vec3(-1)};
  style::Curl curl;
  curl.amplitude = 0.3f, curl.frequency = 3, curl.ramp = 0.0f, curl.phase_spread = 1;
  st.volume_curl = {curl};
  st.volume_frizz = {style::Frizz{}};
  const hair::Strands straight = hair::make_strands(
      [&] {
        style::Styled s = st;
        s.volume_curl = {style::Curl{}};
        return s;
      }(),
      few(400), 2);
  const hair::Strands curled = hair::make_strands(st, few(400), 2);
  hair::TexelParams tp;
  const hair::TexelSet a = hair::make_texel_set(st, straight, few(400), tp);
  const hair::TexelSet b = hair::make_texel_set(st, curled, few(400), tp);
  EXPECT_TRUE(a.stretch.empty() && a.spread.empty());
  ASSERT_EQ(b.stretch.size(), 1u);
  const float ta = 2 * kPi * curl.frequency * curl.amplitude * w;
  for (int i = 0; i <= 16; ++i) {
    EXPECT_NEAR(b.stretch[0][size_t(i)], std::sqrt(1 + ta * ta), 0.01f) << i;
    EXPECT_NEAR(b.spread[0][size_t(i)], ta / std::sqrt(1 + ta * ta), 0.01f) << i;
  }
  // The extinction grows by the stretch; the density map keeps its total and is
  // spread toward (and past) the borders by the offset.
  Vec3 tan;
  hair::TexelSet b_straight = b;
  b_straight.stretch.clear();
  const auto fc = b.fibre_terms(0, Vec3(0.5f), &tan),
             fs = b_straight.fibre_terms(0, Vec3(0.5f), &tan);
  EXPECT_NEAR((fc.width / fc.area) / (fs.width / fs.area), std::sqrt(1 + ta * ta), 0.01f);
  double sa = 0, sb = 0;
  for (float x : a.density[0].levels[0]) sa += x;
  for (float x : b.density[0].levels[0]) sb += x;
  EXPECT_NEAR(sb, sa, 1e-3 * sa);
  // The curled volume's texels are widened by 1 + 2 amplitude (the tube keeps its
  // root's width), exactly enough to hold every knot of every curled hair.
  EXPECT_TRUE(a.inflation.empty());
  ASSERT_EQ(b.inflation.size(), 1u);
  EXPECT_NEAR(b.inflation[0], 1 + 2 * curl.amplitude, 1e-4f);
  EXPECT_NEAR(glm::length(b.texels[0].corners[1] - b.texels[0].corners[0]),
              (1 + 2 * curl.amplitude) * w, 1e-5f);
  float outside = 0;
  for (const Vec2& uv : curled.knot_uv) {
    const Vec2 tu = b.texel_uv(0, uv);
    outside = std::max({outside, -tu.x, -tu.y, tu.x - 1, tu.y - 1});
  }
  EXPECT_LT(outside, 1e-3f);
  EXPECT_GT(outside, -0.02f) << "the widening should be tight";
  // The straight hairs fill the middle 1 / (1 + 2 amplitude) of the widened map; the
  // curled ones reach its border cells.
  const auto& lb = b.density[0].levels[0];
  const int m = b.density[0].size;
  double border = 0;
  for (int x = 0; x < m; ++x) border += lb[size_t(x)] + lb[size_t((m - 1) * m + x)];
  EXPECT_GT(border, 0.02 * sb);
}

TEST(Curl, EveryExportTakesTheLongerChains) {
  style::Curl curl;
  curl.amplitude = 0.5f, curl.frequency = 5;
  const hair::Strands s = hair::make_strands(tubes(curl, {}), few(12), 4, 0.25f);
  ASSERT_GT(s.segments(), 12u * 40u);
  const std::string dir = ::testing::TempDir();
  auto read = [](const std::string& p) {
    std::ifstream f(p);
    return std::string(std::istreambuf_iterator<char>(f), {});
  };
  auto count = [](const std::string& text, const std::string& what) {
    size_t n = 0;
    for (size_t i = text.find(what); i != std::string::npos; i = text.find(what, i + 1)) ++n;
    return n;
  };
  const std::string ply = dir + "/curl.ply", pbrt = dir + "/curl.pbrt", txt = dir + "/curl.txt",
                    usd = dir + "/curl.usda", cy = dir + "/curl.hair";
  for (const std::string& p : {ply, pbrt, txt, usd, cy})
    hair::write_strands(p, hair::format_for(p), s, 4);
  EXPECT_NE(read(ply).find("element vertex " + std::to_string(s.points.size()) + "\n"),
            std::string::npos);
  EXPECT_EQ(count(read(pbrt), "\nShape \"curve\""), s.segments());
  EXPECT_EQ(count(read(txt), "\n\n"), s.segments());
  EXPECT_NE(read(usd).find("curveVertexCounts = [" + std::to_string(s.offset[1] - s.offset[0])),
            std::string::npos);
  const hair::Polylines p = hair::read_cyhair(cy);
  ASSERT_EQ(p.counts.size(), s.size());
  size_t first = 0;
  for (size_t h = 0; h < s.size(); ++h) {
    const uint32_t n = (s.offset[h + 1] - s.offset[h] - 1) / 3;
    EXPECT_EQ(p.counts[h], 4 * n + 1);
    EXPECT_LT(glm::length(p.points[first] - s.points[s.offset[h]]), 1e-6f);
    EXPECT_LT(glm::length(p.points[first + p.counts[h] - 1] - s.points[s.offset[h + 1] - 1]),
              1e-5f);
    first += p.counts[h];
  }
}

TEST(Curl, CurlyHairSceneStaysOutsideTheHead) {
  // The curl moves strands off their volumes after the clearance passes; the scene's
  // wider clearance (0.05) must keep every curled strand out of the head.
  scene::Scene sc = scene::load_scene(std::string(TRESSEL_SOURCE_DIR) + "/scenes/curly_hair.json");
  sc.hair.count = 4000;
  accel::Device device;
  const scene::Model m = scene::build_model(sc, device);
  accel::MeshQuery q(device, m.head);
  size_t inside = 0, n = 0;
  float worst = INFINITY, kink = 0;
  for (size_t h = 0; h < m.strands.size(); ++h) {
    ASSERT_TRUE(m.strands.is_curled(h));
    const BezierChain c = m.strands.chain(h);
    for (int k = 1; k < c.segments(); ++k) {  // the push keeps the chain C1
      const Vec3 in = c.points[size_t(3 * k)] - c.points[size_t(3 * k - 1)];
      const Vec3 out = c.points[size_t(3 * k + 1)] - c.points[size_t(3 * k)];
      kink = std::max(kink, glm::length(in - out) / std::max(glm::length(in), 1e-9f));
    }
    for (int k = 0; k <= 4 * c.segments(); ++k) {
      const Vec3 x = c.eval(float(k) / float(4 * c.segments()));
      if (glm::length(x - c.points[0]) < 0.1f) continue;  // the root ramp
      const float d = q.signed_distance(x);
      worst = std::min(worst, d);
      inside += d < 0;
      ++n;
    }
  }
  EXPECT_EQ(inside, 0u) << inside << " of " << n << " samples inside the head; deepest " << worst;
  EXPECT_LT(kink, 1e-3f);
}
