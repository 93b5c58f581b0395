// GLM aliases and small geometric helpers shared by every module.
#pragma once

#include <cmath>
#include <glm/glm.hpp>
#include <glm/gtc/constants.hpp>

namespace tressel {

using Vec2 = glm::vec2;
using Vec3 = glm::vec3;
using Vec4 = glm::vec4;
using Mat3 = glm::mat3;
using DVec3 = glm::dvec3;

constexpr float kPi = 3.14159265358979323846f;

/// The sanity bound on every coordinate that reaches the ray tracer (world
/// units, 1 = 10 cm, so 10 km): readers reject anything beyond it, with its
/// location, so Embree never sees a box it cannot handle.
constexpr float kMaxCoordinate = 1e5f;

inline float radians(float deg) {
  return deg * (kPi / 180.0f);
}
inline float degrees(float rad) {
  return rad * (180.0f / kPi);
}

/// Axis-aligned bounding box.
struct Bounds3 {
  Vec3 lo{INFINITY};
  Vec3 hi{-INFINITY};
  void extend(const Vec3& p) {
    lo = glm::min(lo, p);
    hi = glm::max(hi, p);
  }
  void extend(const Bounds3& b) {
    lo = glm::min(lo, b.lo);
    hi = glm::max(hi, b.hi);
  }
  bool empty() const { return lo.x > hi.x; }
  Vec3 center() const { return 0.5f * (lo + hi); }
  Vec3 extent() const { return hi - lo; }
  bool contains(const Vec3& p, float eps = 0.0f) const {
    return glm::all(glm::greaterThanEqual(p, lo - eps)) &&
           glm::all(glm::lessThanEqual(p, hi + eps));
  }
};

/// True if every coordinate of p is finite and within kMaxCoordinate.
inline bool within_coordinate_bound(const Vec3& p) {
  return std::fabs(p.x) <= kMaxCoordinate && std::fabs(p.y) <= kMaxCoordinate &&
         std::fabs(p.z) <= kMaxCoordinate;
}

/// Sine of the angle between two unit vectors, sqrt(1 - cos^2), never NaN.
inline float sin_between(const Vec3& a, const Vec3& b) {
  float c = glm::dot(a, b);
  return std::sqrt(std::fmax(0.0f, 1.0f - c * c));
}

/// Rotation matrix from Euler angles in degrees, applied X, then Y, then Z.
Mat3 rotation_xyz_degrees(const Vec3& deg);

/// Rotation by `angle_rad` about unit `axis` (Rodrigues).
Mat3 rotation_axis(const Vec3& axis, float angle_rad);

/// Closest point to p on triangle (a, b, c) (Ericson, Real-Time Collision Detection 5.1.5).
Vec3 closest_point_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c);

}  // namespace tressel
