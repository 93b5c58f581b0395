#include "scalp/scalp.h"

#include <cmath>
#include <map>
#include <string>
#include <tuple>

#include "core/error.h"

namespace tressel::scalp {

namespace {
/// Face frames: normal, then the two in-face axes with cross(a, b) = normal, so
/// that (i, j) -> (i+1, j) -> (i+1, j+1) -> (i, j+1) is counter-clockwise from outside.
struct FaceFrame {
  Vec3 n, a, b;
};
const FaceFrame kFaces[6] = {
    {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}},   // +X
    {{-1, 0, 0}, {0, 0, 1}, {0, 1, 0}},  // -X
    {{0, 1, 0}, {0, 0, 1}, {1, 0, 0}},   // +Y (top; METHOD's p_ij with i along Z here, j along X)
    {{0, -1, 0}, {1, 0, 0}, {0, 0, 1}},  // -Y
    {{0, 0, 1}, {1, 0, 0}, {0, 1, 0}},   // +Z
    {{0, 0, -1}, {0, 1, 0}, {1, 0, 0}},  // -Z
};
}  // namespace

CubeSphere make_cube_sphere(int n, float radius) {
  TRESSEL_CHECK(n >= 1, "n = " << n);
  CubeSphere cs;
  cs.n = n;
  // Weld vertices on cube edges by their exact integer position on the cube
  // surface: (face, i, j) -> cube lattice point with coordinates in [-n, n] of
  // the doubled grid, identical for every face that shares it.
  std::map<std::tuple<int, int, int>, uint32_t> lattice;
  std::vector<uint32_t> local((n + 1) * (n + 1));
  for (int f = 0; f < 6; ++f) {
    const FaceFrame& F = kFaces[f];
    for (int i = 0; i <= n; ++i)
      for (int j = 0; j <= n; ++j) {
        // Integer lattice key: in-face coordinates 2i-n, 2j-n in [-n, n]; the normal coordinate n.
        glm::ivec3 key =
            glm::ivec3(F.n) * n + glm::ivec3(F.a) * (2 * i - n) + glm::ivec3(F.b) * (2 * j - n);
        auto [it, inserted] =
            lattice.emplace(std::make_tuple(key.x, key.y, key.z), uint32_t(cs.positions.size()));
        if (inserted) {
          double alpha = -M_PI / 4 + (double(i) / n) * (M_PI / 2);
          double beta = -M_PI / 4 + (double(j) / n) * (M_PI / 2);
          double ta = std::tan(alpha), tb = std::tan(beta);
          double k = std::sqrt(ta * ta + tb * tb + 1.0);  // METHOD §2.1: divide by k
          DVec3 p = (DVec3(F.n) + ta * DVec3(F.a) + tb * DVec3(F.b)) * (double(radius) / k);
          cs.positions.push_back(Vec3(p));
        }
        local[i * (n + 1) + j] = it->second;
      }
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) {
        cs.quads.push_back({local[i * (n + 1) + j], local[(i + 1) * (n + 1) + j],
                            local[(i + 1) * (n + 1) + j + 1], local[i * (n + 1) + j + 1]});
        cs.coords.push_back({f, i, j});
      }
  }
  return cs;
}

bool in_hair_region(const HairRegion& r, const Vec3& d) {
  float horiz = std::sqrt(d.x * d.x + d.z * d.z);
  float c = horiz > 1e-6f ? d.z / horiz : 0.0f;  // cos(azimuth), 1 at the face
  float boundary = c > 0 ? r.side + (r.hairline - r.side) * std::pow(c, 1.5f)
                         : r.side + (r.nape - r.side) * (-c);
  return d.y > boundary;
}

float Scalp::quad_area(uint32_t q) const {
  const auto& v = sphere.quads[q];
  const Vec3 &a = positions[v[0]], &b = positions[v[1]], &c = positions[v[2]], &d = positions[v[3]];
  return 0.5f * (glm::length(glm::cross(b - a, c - a)) + glm::length(glm::cross(c - a, d - a)));
}

Scalp build_scalp(const ScalpParams& params, const accel::MeshQuery& head) {
  if (params.subdivisions < 1 || params.subdivisions > 256)
    throw InputError("scalp subdivisions must be in [1, 256] (got " +
                     std::to_string(params.subdivisions) + ")");
  Scalp s;
  s.sphere = make_cube_sphere(params.subdivisions);
  s.center = params.center;
  Mat3 rot = rotation_xyz_degrees(params.rotation_deg);
  size_t nv = s.sphere.positions.size();
  s.directions.resize(nv);
  s.positions.resize(nv);
  s.normals.resize(nv);
  s.projected.assign(nv, 0);
  for (size_t i = 0; i < nv; ++i) {
    Vec3 d = glm::normalize(s.sphere.positions[i]);
    s.directions[i] = d;
    Vec3 world_dir = glm::normalize(rot * (d * params.scale));
    auto hit = head.outermost_hit(params.center, world_dir);
    if (hit) {
      s.positions[i] = *hit;
      head.closest_point(*hit, nullptr, &s.normals[i]);
      s.projected[i] = 1;
    } else {
      s.positions[i] = params.center + world_dir;
      s.normals[i] = world_dir;
    }
  }
  std::vector<std::string> problems;
  for (uint32_t q = 0; q < s.sphere.quads.size(); ++q) {
    Vec3 c(0);
    for (uint32_t v : s.sphere.quads[q]) c += s.directions[v];
    if (!in_hair_region(params.region, glm::normalize(c))) continue;
    bool ok = true;
    for (uint32_t v : s.sphere.quads[q])
      if (!s.projected[v]) {
        const QuadCoord& qc = s.sphere.coords[q];
        problems.push_back("scalp: hair quad " + std::to_string(q) + " (face " +
                           std::to_string(qc.face) + ", cell " + std::to_string(qc.i) + "," +
                           std::to_string(qc.j) + "): vertex " + std::to_string(v) +
                           " projects past the head (its ray from the centre misses the mesh)");
        ok = false;
      }
    if (ok) s.hair_quads.push_back(q);
  }
  if (!problems.empty()) throw InputError(problems);
  return s;
}

}  // namespace tressel::scalp
