#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "head/head.h"

namespace tressel::head {

namespace {

float gauss(float x, float mu, float sigma) {
  float d = (x - mu) / sigma;
  return std::exp(-0.5f * d * d);
}

float wrap_angle(float a) {
  while (a > kPi) a -= 2 * kPi;
  while (a < -kPi) a += 2 * kPi;
  return a;
}

float smoothstep(float e0, float e1, float x) {
  float t = std::clamp((x - e0) / (e1 - e0), 0.0f, 1.0f);
  return t * t * (3 - 2 * t);
}

/// Polynomial smooth maximum with blend width k.
float smax(float a, float b, float k) {
  float h = std::max(k - std::fabs(a - b), 0.0f) / k;
  return std::max(a, b) + h * h * k * 0.25f;
}

/// Skull and face: an ellipsoid whose axes vary by octant, plus features placed
/// in (azimuth, elevation) around the centre. Azimuth 0 is the face (+Z).
float skull_radius(const Vec3& d) {
  float az = std::atan2(d.x, d.z);
  float el = std::asin(std::clamp(d.y, -1.0f, 1.0f));
  float front = std::max(0.0f, std::cos(az));  // 1 at the face, 0 at the sides and back
  float lower = std::max(0.0f, -d.y);
  float ax = 0.78f - 0.16f * smoothstep(0.0f, 0.8f, lower) * (0.4f + 0.6f * front);  // jaw narrower
  float ay = d.y >= 0 ? 1.0f : 0.72f + 0.46f * front * front;  // chin low, nape high
  float az_ = d.z >= 0 ? 0.93f : 1.03f;
  float q = (d.x / ax) * (d.x / ax) + (d.y / ay) * (d.y / ay) + (d.z / az_) * (d.z / az_);
  float r = 1.0f / std::sqrt(q);

  float left = wrap_angle(az - 0.33f), right = wrap_angle(az + 0.33f);
  r += 0.035f * gauss(el, 0.24f, 0.06f) * gauss(az, 0, 0.38f);  // brow ridge
  r -= 0.055f * gauss(el, 0.10f, 0.08f) *
       (gauss(left, 0, 0.10f) + gauss(right, 0, 0.10f));  // eye sockets
  r += 0.020f * gauss(el, 0.09f, 0.04f) *
       (gauss(left, 0, 0.07f) + gauss(right, 0, 0.07f));  // eyeballs
  // Nose: a ridge that grows from the bridge to the tip, then tucks under.
  float ridge = 0.19f * smoothstep(0.16f, -0.20f, el) * smoothstep(-0.34f, -0.22f, el);
  r += ridge * gauss(az, 0, 0.05f + 0.06f * smoothstep(0.1f, -0.25f, el));
  r += 0.030f * gauss(el, -0.43f, 0.035f) * gauss(az, 0, 0.20f);  // lips
  r += 0.045f * gauss(el, -0.72f, 0.09f) * gauss(az, 0, 0.26f);   // chin
  r += 0.030f * gauss(el, -0.12f, 0.18f) *
       (gauss(wrap_angle(az - 0.65f), 0, 0.2f) + gauss(wrap_angle(az + 0.65f), 0, 0.2f));  // cheeks
  // Ears, slightly behind the side.
  r += 0.13f * gauss(el, 0.02f, 0.13f) *
       (gauss(wrap_angle(az - 1.68f), 0, 0.06f) + gauss(wrap_angle(az + 1.68f), 0, 0.06f));
  return r;
}

/// The neck: a vertical cylinder behind the chin, closed at the bottom.
float neck_radius(const Vec3& d) {
  const float rn = 0.48f, zc = -0.12f, bottom = -2.1f;
  if (d.y > -0.05f) return 0.0f;
  // Solve |s*(dx, dz) - (0, zc)| = rn for s > 0.
  float a = d.x * d.x + d.z * d.z, b = -2 * d.z * zc, c = zc * zc - rn * rn;
  float s = a > 1e-12f ? (-b + std::sqrt(b * b - 4 * a * c)) / (2 * a) : INFINITY;
  float cap = bottom / d.y;
  return std::min(s, cap);
}

}  // namespace

float procedural_head_radius(const Vec3& dir) {
  Vec3 d = glm::normalize(dir);
  float head = skull_radius(d);
  float neck = neck_radius(d);
  return neck > 0 ? smax(head, neck, 0.12f) : head;
}

TriMesh make_procedural_head(const ProceduralHead& params) {
  if (params.resolution < 8 || params.resolution > 2048)
    throw InputError("procedural head resolution must be in [8, 2048] (got " +
                     std::to_string(params.resolution) + ")");
  const int nlat = params.resolution, nlon = 2 * params.resolution;
  TriMesh m;
  // Vertex 0: north pole; then rings 1..nlat-1; last: south pole.
  auto add = [&](const Vec3& d) { m.positions.push_back(procedural_head_radius(d) * d); };
  add(Vec3(0, 1, 0));
  for (int i = 1; i < nlat; ++i) {
    float theta = kPi * float(i) / nlat;
    for (int j = 0; j < nlon; ++j) {
      float phi = 2 * kPi * float(j) / nlon;
      add(Vec3(std::sin(theta) * std::sin(phi), std::cos(theta), std::sin(theta) * std::cos(phi)));
    }
  }
  add(Vec3(0, -1, 0));
  const uint32_t south = uint32_t(m.positions.size() - 1);
  auto ring = [&](int i, int j) { return uint32_t(1 + (i - 1) * nlon + (j % nlon)); };
  for (int j = 0; j < nlon; ++j) m.triangles.push_back({0, ring(1, j), ring(1, j + 1)});
  for (int i = 1; i < nlat - 1; ++i)
    for (int j = 0; j < nlon; ++j) {
      uint32_t a = ring(i, j), b = ring(i + 1, j), c = ring(i + 1, j + 1), d = ring(i, j + 1);
      m.triangles.push_back({a, b, c});
      m.triangles.push_back({a, c, d});
    }
  for (int j = 0; j < nlon; ++j)
    m.triangles.push_back({ring(nlat - 1, j), south, ring(nlat - 1, j + 1)});
  m.compute_normals();
  return m;
}

}  // namespace tressel::head
