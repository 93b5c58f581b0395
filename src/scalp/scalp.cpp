#include "scalp/scalp.h"

#include <tbb/parallel_for.h>
#include <tiny_obj_loader.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <tuple>

#include "core/atomic_file.h"
#include "core/error.h"
#include "head/head.h"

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

const std::vector<std::string>& cube_face_names() {
  static const std::vector<std::string> names{"+X", "-X", "+Y", "-Y", "+Z", "-Z"};
  return names;
}

std::vector<LayoutGroup> default_layout(int n) {
  // Designed at n = 20 (see the face axes on CubeSphere); fractions of n scale it.
  auto at = [n](float f) { return std::clamp(int(std::lround(f * n)), 0, n); };
  auto rect = [&](int face, float i0, float i1, float j0, float j1) {
    // Half-open fractions [i0, i1) -> inclusive cell ranges; never empty.
    int a = at(i0), b = std::max(at(i1), a + 1) - 1, c = at(j0), d = std::max(at(j1), c + 1) - 1;
    return LayoutRect{face, a, std::min(b, n - 1), c, std::min(d, n - 1)};
  };
  enum { PX, NX, PY, NY, PZ, NZ };
  return {
      {"top_front_left", {rect(PY, 0.5f, 1, 0.5f, 1)}},  // +Y: i toward the face, j toward +X
      {"top_front_right", {rect(PY, 0.5f, 1, 0, 0.5f)}},
      {"crown_left", {rect(PY, 0, 0.5f, 0.5f, 1)}},
      {"crown_right", {rect(PY, 0, 0.5f, 0, 0.5f)}},
      {"temple_right", {rect(PZ, 0, 0.25f, 0.8f, 1)}},  // +Z: i toward +X, j up
      {"forehead_right", {rect(PZ, 0.25f, 0.5f, 0.8f, 1)}},
      {"forehead_left", {rect(PZ, 0.5f, 0.75f, 0.8f, 1)}},
      {"temple_left", {rect(PZ, 0.75f, 1, 0.8f, 1)}},
      {"side_left_front", {rect(PX, 0.65f, 1, 0.5f, 1)}},  // +X: i up, j toward the face
      {"side_left_back", {rect(PX, 0.65f, 1, 0, 0.5f)}},
      {"sideburn_left", {rect(PX, 0.35f, 0.65f, 0.65f, 0.8f)}},
      {"nape_left", {rect(PX, 0.35f, 0.6f, 0, 0.3f)}},
      {"side_right_front", {rect(NX, 0.5f, 1, 0.65f, 1)}},  // -X: i toward the face, j up
      {"side_right_back", {rect(NX, 0, 0.5f, 0.65f, 1)}},
      {"sideburn_right", {rect(NX, 0.65f, 0.8f, 0.35f, 0.65f)}},
      {"nape_right", {rect(NX, 0, 0.3f, 0.35f, 0.6f)}},
      {"back_upper_left", {rect(NZ, 0.6f, 1, 0.5f, 1)}},  // -Z: i up, j toward +X
      {"back_upper_right", {rect(NZ, 0.6f, 1, 0, 0.5f)}},
      {"back_lower_left", {rect(NZ, 0.35f, 0.6f, 0.5f, 1)}},
      {"back_lower_right", {rect(NZ, 0.35f, 0.6f, 0, 0.5f)}},
  };
}

float Scalp::quad_area(uint32_t q) const {
  const auto& v = sphere.quads[q];
  const Vec3 &a = positions[v[0]], &b = positions[v[1]], &c = positions[v[2]], &d = positions[v[3]];
  return 0.5f * (glm::length(glm::cross(b - a, c - a)) + glm::length(glm::cross(c - a, d - a)));
}

float Scalp::quad_aspect(uint32_t q) const {
  const auto& v = sphere.quads[q];
  float lo = INFINITY, hi = 0;
  for (int k = 0; k < 4; ++k) {
    float l = glm::length(positions[v[(k + 1) % 4]] - positions[v[k]]);
    lo = std::min(lo, l), hi = std::max(hi, l);
  }
  return lo > 0 ? hi / lo : INFINITY;
}

std::string Scalp::describe_quad(uint32_t q) const {
  std::string s = "quad " + std::to_string(q);
  std::string parts;
  if (q < quad_group.size() && quad_group[q] >= 0 && size_t(quad_group[q]) < groups.size()) {
    const GroupArray& g = groups[quad_group[q]];
    for (int r = 0; r < g.rows; ++r)
      for (int c = 0; c < g.cols; ++c)
        if (g.quad(r, c) == q)
          parts =
              "group " + g.name + ", row " + std::to_string(r) + ", column " + std::to_string(c);
  }
  const QuadCoord& qc = sphere.coords[q];
  if (qc.face >= 0) {
    parts += (parts.empty() ? "" : "; ") + std::string("face ") + cube_face_names()[qc.face] +
             ", cell " + std::to_string(qc.i) + "," + std::to_string(qc.j);
  } else {
    parts += (parts.empty() ? "" : "; ") + std::string("OBJ face ") + std::to_string(q + 1);
  }
  return s + " (" + parts + ")";
}

namespace {

/// Groups and NoHair read from a scalp OBJ.
struct ObjScalp {
  std::vector<Vec3> positions;
  std::vector<std::array<uint32_t, 4>> quads;
  std::vector<std::pair<std::string, std::vector<uint32_t>>> groups;  // in file order
  std::vector<uint32_t> no_hair_vertices;
};

ObjScalp read_scalp_obj(const std::string& path) {
  const std::string text = read_input_file(path, "scalp OBJ");
  // Indices, coordinates (finite, within kMaxCoordinate) and NUL bytes, each
  // located: tinyobjloader accepts a point index past the vertices silently.
  head::check_obj_text(path, text);
  tinyobj::ObjReaderConfig config;
  config.triangulate = false;
  tinyobj::ObjReader reader;
  if (!reader.ParseFromString(text, "", config)) {
    std::string err = reader.Error();
    throw InputError(path + ": " + err.substr(0, err.find('\n')));
  }
  ObjScalp o;
  const auto& v = reader.GetAttrib().vertices;
  for (size_t i = 0; i + 2 < v.size(); i += 3)
    o.positions.push_back(Vec3(v[i], v[i + 1], v[i + 2]));
  std::map<std::string, size_t> index;
  for (const auto& shape : reader.GetShapes()) {
    const auto& m = shape.mesh;
    size_t offset = 0;
    for (size_t f = 0; f < m.num_face_vertices.size(); ++f) {
      size_t nfv = m.num_face_vertices[f];
      if (nfv != 4)
        throw InputError(path + ": group '" + shape.name + "': face " +
                         std::to_string(o.quads.size() + 1) + " has " + std::to_string(nfv) +
                         " vertices; a scalp is made of quads");
      std::array<uint32_t, 4> q;
      for (int k = 0; k < 4; ++k) {
        int vi = m.indices[offset + k].vertex_index;
        if (vi < 0 || size_t(vi) >= o.positions.size())
          throw InputError(path + ": group '" + shape.name + "': face " +
                           std::to_string(o.quads.size() + 1) +
                           " uses a vertex that does not exist");
        q[k] = uint32_t(vi);
      }
      offset += nfv;
      uint32_t id = uint32_t(o.quads.size());
      o.quads.push_back(q);
      if (shape.name == "NoHair") {
        for (uint32_t x : q) o.no_hair_vertices.push_back(x);
      } else if (shape.name != "ungrouped" && !shape.name.empty()) {
        auto [it, fresh] = index.emplace(shape.name, o.groups.size());
        if (fresh) o.groups.push_back({shape.name, {}});
        o.groups[it->second].second.push_back(id);
      }
    }
    if (shape.name == "NoHair")
      for (const auto& p : shape.points.indices)
        if (p.vertex_index >= 0 && size_t(p.vertex_index) < o.positions.size())
          o.no_hair_vertices.push_back(uint32_t(p.vertex_index));
  }
  if (o.quads.empty()) throw InputError(path + ": scalp OBJ has no faces");
  // Restore the group order written by write_scalp_obj; other groups keep file order after them.
  std::string line, order;
  std::istringstream lines(text);
  while (std::getline(lines, line))
    if (line.rfind("# tressel groups:", 0) == 0) {
      order = line.substr(17);
      break;
    }
  std::map<std::string, size_t> rank;
  std::istringstream names(order);
  for (std::string n; names >> n;) rank.emplace(n, rank.size());
  std::stable_sort(o.groups.begin(), o.groups.end(), [&](const auto& a, const auto& b) {
    size_t ra = rank.count(a.first) ? rank[a.first] : rank.size(),
           rb = rank.count(b.first) ? rank[b.first] : rank.size();
    return ra < rb;
  });
  return o;
}

/// The scalp's vertices: the OBJ's own, or the cube-sphere's projected onto the head
/// (METHOD §2.2), with their directions from the centre and the head's normals.
void place_vertices(Scalp& s, const ScalpParams& params, const accel::MeshQuery& head,
                    const ObjScalp* obj) {
  if (obj) {
    s.sphere.n = 0;
    s.sphere.positions = obj->positions;
    s.sphere.quads = obj->quads;
    s.sphere.coords.assign(obj->quads.size(), QuadCoord{-1, 0, 0});
    const size_t nv = obj->positions.size();
    s.positions = obj->positions;
    s.directions.resize(nv);
    s.normals.resize(nv);
    s.projected.assign(nv, 1);
    tbb::parallel_for(size_t(0), nv, [&](size_t i) {
      Vec3 d = s.positions[i] - s.center;
      s.directions[i] = glm::length(d) > 0 ? glm::normalize(d) : Vec3(0, 1, 0);
      head.closest_point(s.positions[i], nullptr, &s.normals[i]);
    });
  } else {
    s.sphere = make_cube_sphere(params.subdivisions);
    Mat3 rot = rotation_xyz_degrees(params.rotation_deg);
    const size_t nv = s.sphere.positions.size();
    s.directions.resize(nv);
    s.positions.resize(nv);
    s.normals.resize(nv);
    s.projected.assign(nv, 0);
    // Each vertex on its own (one ray and one closest point), in parallel.
    tbb::parallel_for(size_t(0), nv, [&](size_t i) {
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
    });
  }
}

using QuadLists = std::vector<std::pair<std::string, std::vector<uint32_t>>>;

/// Each group's quads: the OBJ's groups, or the layout's rectangles of cells.
QuadLists group_lists(const Scalp& s, const ScalpParams& params, const ObjScalp* obj) {
  const size_t nq = s.sphere.quads.size();
  QuadLists lists;
  std::vector<std::string> problems;
  if (obj) {
    lists = obj->groups;
  } else {
    const int n = s.sphere.n;
    std::map<std::tuple<int, int, int>, uint32_t> cell;
    for (uint32_t q = 0; q < nq; ++q)
      cell[{s.sphere.coords[q].face, s.sphere.coords[q].i, s.sphere.coords[q].j}] = q;
    const auto layout = params.default_groups ? default_layout(n) : params.groups;
    for (const LayoutGroup& lg : layout) {
      std::vector<uint32_t> qs;
      for (const LayoutRect& r : lg.rects) {
        if (r.i0 > r.i1 || r.j0 > r.j1 || r.i0 < 0 || r.j0 < 0 || r.i1 >= n || r.j1 >= n) {
          problems.push_back("scalp: group '" + lg.name + "': cells i " + std::to_string(r.i0) +
                             ".." + std::to_string(r.i1) + ", j " + std::to_string(r.j0) + ".." +
                             std::to_string(r.j1) + " are not a range inside the " +
                             std::to_string(n) + "x" + std::to_string(n) + " grid of a face (0.." +
                             std::to_string(n - 1) + ")");
          continue;
        }
        for (int i = r.i0; i <= r.i1; ++i)
          for (int j = r.j0; j <= r.j1; ++j) qs.push_back(cell[{r.face, i, j}]);
      }
      lists.push_back({lg.name, qs});
    }
  }
  if (!problems.empty()) throw InputError(problems);
  return lists;
}

/// The groups as rectangular arrays (METHOD §3): no quad in two groups, each group
/// reorganized and oriented.
void make_groups(Scalp& s, const QuadLists& lists) {
  const size_t nq = s.sphere.quads.size();
  std::vector<std::string> problems;
  s.quad_group.assign(nq, -1);
  Describe describe;
  describe.quad = [&](uint32_t q) { return s.describe_quad(q); };
  {
    std::vector<int> owner(nq, -1);
    for (size_t gi = 0; gi < lists.size(); ++gi) {
      const auto& [name, qs] = lists[gi];
      for (uint32_t q : qs) {
        if (owner[q] >= 0) {
          problems.push_back("scalp: groups '" + lists[owner[q]].first + "' and '" + name +
                             "' overlap: both hold " + s.describe_quad(q));
          break;
        }
        owner[q] = int(gi);
      }
    }
  }
  if (!problems.empty()) throw InputError(problems);
  for (size_t gi = 0; gi < lists.size(); ++gi) {
    const auto& [name, qs] = lists[gi];
    std::vector<std::array<uint32_t, 4>> quads;
    for (uint32_t q : qs) quads.push_back(s.sphere.quads[q]);
    try {
      GroupArray g = reorganize(name, quads, qs, describe);
      orient(g, s.positions, s.center);
      for (uint32_t q : g.quads) s.quad_group[q] = int(s.groups.size());
      s.groups.push_back(std::move(g));
    } catch (const InputError& e) {
      problems.push_back(std::string("scalp: ") + e.what());
    }
  }
  if (!problems.empty()) throw InputError(problems);
}

/// NoHair (METHOD §2.4): listed vertices, spheres, groups and the OBJ's NoHair group.
void mark_no_hair(Scalp& s, const ScalpParams& params, const std::vector<uint32_t>& obj_no_hair) {
  const size_t nv = s.positions.size();
  std::vector<std::string> problems;
  s.no_hair.assign(nv, 0);
  for (int64_t v : params.no_hair.vertices) {
    if (v < 0 || size_t(v) >= nv)
      problems.push_back("scalp: no_hair vertex " + std::to_string(v) +
                         " is out of range (the scalp has " + std::to_string(nv) +
                         " vertices, 0.." + std::to_string(nv - 1) + ")");
    else
      s.no_hair[size_t(v)] = 1;
  }
  for (const NoHairSphere& sp : params.no_hair.spheres)
    for (size_t v = 0; v < nv; ++v)
      if (glm::length(s.positions[v] - sp.center) <= sp.radius) s.no_hair[v] = 1;
  for (const std::string& name : params.no_hair.groups) {
    auto it = std::find_if(s.groups.begin(), s.groups.end(),
                           [&](const GroupArray& g) { return g.name == name; });
    if (it == s.groups.end()) {
      std::string list;
      for (const auto& g : s.groups) list += (list.empty() ? "" : ", ") + g.name;
      problems.push_back("scalp: no_hair names group '" + name +
                         "', which does not exist (groups: " + list + ")");
      continue;
    }
    for (uint32_t v : it->vertices) s.no_hair[v] = 1;
  }
  for (uint32_t v : obj_no_hair) s.no_hair[v] = 1;
  if (!problems.empty()) throw InputError(problems);
}

/// The quads that grow hair, with the checks a real head needs (rays that miss it,
/// quads that fold over, badly shaped quads).
void choose_hair_quads(Scalp& s, const ScalpParams& params) {
  const size_t nq = s.sphere.quads.size(), nv = s.positions.size();
  std::vector<std::string> problems;
  constexpr size_t kListedMisses = 5;
  size_t missed_vertices = 0, missed_listed = 0, missed_quads = 0, folded_quads = 0;
  std::vector<uint8_t> missed(nv, 0);
  for (uint32_t q = 0; q < nq; ++q) {
    if (s.quad_group[q] < 0) continue;
    const auto& quad = s.sphere.quads[q];
    bool bald = false;
    for (uint32_t v : quad) bald |= s.no_hair[v] != 0;
    if (bald) continue;
    bool ok = true;
    for (uint32_t v : quad)
      if (!s.projected[v]) {
        // A head far from the sphere makes thousands of these: the first few
        // are listed, the rest counted, with what to change (below).
        if (!missed[v]) ++missed_vertices, missed[v] = 1;
        if (++missed_listed <= kListedMisses)
          problems.push_back("scalp: " + s.describe_quad(q) + ": vertex " + std::to_string(v) +
                             " projects past the head (its ray from the centre misses the mesh)");
        ok = false;
      }
    if (!ok) {
      ++missed_quads;
      continue;
    }
    const Vec3 &a = s.positions[quad[0]], &b = s.positions[quad[1]], &c = s.positions[quad[2]],
               &d = s.positions[quad[3]];
    Vec3 outward = 0.25f * (a + b + c + d) - s.center;
    Vec3 n1 = glm::cross(b - a, c - a), n2 = glm::cross(c - a, d - a);
    if (glm::dot(n1, outward) <= 0 || glm::dot(n2, outward) <= 0) {
      if (++folded_quads <= kListedMisses)
        problems.push_back("scalp: " + s.describe_quad(q) +
                           " folds over on the head (its normal points inward): move the scalp "
                           "centre or regroup");
      continue;
    }
    float aspect = s.quad_aspect(q);
    if (aspect > params.max_aspect) {
      char buf[64];
      std::snprintf(buf, sizeof buf, "%.1f", aspect);
      s.warnings.push_back("scalp: " + s.describe_quad(q) + " is badly shaped (sides " + buf +
                           ":1, more than max_aspect)");
    }
    s.hair_quads.push_back(q);
  }
  char center[96];
  std::snprintf(center, sizeof center, "[%g, %g, %g]", s.center.x, s.center.y, s.center.z);
  if (missed_vertices > 0)
    problems.push_back("scalp: in all, " + std::to_string(missed_vertices) + " vertices of " +
                       std::to_string(missed_quads) + " hair quads project past the head" +
                       (missed_listed > kListedMisses
                            ? " (the first " + std::to_string(kListedMisses) + " are listed)"
                            : std::string()) +
                       ": the sphere's rays from /scalp/center " + center +
                       " miss the head; move /scalp/center inside the head, or move the head "
                       "(/head/transform) around it");
  if (folded_quads > kListedMisses)
    problems.push_back("scalp: in all, " + std::to_string(folded_quads) +
                       " hair quads fold over (the first " + std::to_string(kListedMisses) +
                       " are listed): is /scalp/center " + center + " inside the head?");
  if (!problems.empty()) throw InputError(problems);
}

}  // namespace

Scalp build_scalp(const ScalpParams& params, const accel::MeshQuery& head) {
  if (params.subdivisions < 1 || params.subdivisions > 256)
    throw InputError("scalp subdivisions must be in [1, 256] (got " +
                     std::to_string(params.subdivisions) + ")");
  Scalp s;
  s.center = params.center;
  const bool from_obj = !params.obj.empty();
  ObjScalp obj;
  if (from_obj) obj = read_scalp_obj(params.obj);
  place_vertices(s, params, head, from_obj ? &obj : nullptr);
  make_groups(s, group_lists(s, params, from_obj ? &obj : nullptr));
  mark_no_hair(s, params, obj.no_hair_vertices);
  choose_hair_quads(s, params);
  return s;
}

void write_scalp_obj(const std::string& path, const Scalp& s, AtomicOutputs* outputs) {
  write_file_atomically(
      path, false,
      [&](std::ostream& out) {
        out << "# Tressel scalp: " << s.positions.size() << " vertices, " << s.sphere.quads.size()
            << " quads, " << s.groups.size() << " groups.\n"
            << "# Edit the groups (g) in a modeling tool and read it back with \"scalp\": { "
               "\"obj\": "
               "... }.\n"
            << "# Each group must stay a rectangular array. NoHair: bald quads outside groups, "
               "and\n"
            << "# bald vertices inside groups as points (p). Quads in no group are under "
               "'ungrouped'.\n";
        // Group order is the layout's; OBJ has no way to say it, so a comment does
        // (our reader uses it, other tools ignore it).
        out << "# tressel groups:";
        for (const auto& g : s.groups) out << " " << g.name;
        out << "\n";
        char buf[128];
        for (const Vec3& p : s.positions) {
          std::snprintf(buf, sizeof buf, "v %.9g %.9g %.9g\n", p.x, p.y, p.z);
          out << buf;
        }
        auto face = [&](uint32_t q) {
          const auto& v = s.sphere.quads[q];
          out << "f " << v[0] + 1 << " " << v[1] + 1 << " " << v[2] + 1 << " " << v[3] + 1 << "\n";
        };
        // Faces in quad order, so quad indices survive the round trip; a `g` line
        // starts wherever the group changes (readers merge repeated names).
        std::vector<uint8_t> covered(s.positions.size(), 0);
        std::string current;
        for (uint32_t q = 0; q < s.sphere.quads.size(); ++q) {
          std::string name;
          if (s.quad_group[q] >= 0) {
            name = s.groups[s.quad_group[q]].name;
          } else {
            // Only a quad whose four vertices are all NoHair can stand for them as a
            // face: reading a NoHair face back makes all its vertices NoHair.
            bool all_bald = true;
            for (uint32_t v : s.sphere.quads[q]) all_bald &= s.no_hair[v] != 0;
            name = all_bald ? "NoHair" : "ungrouped";
            if (all_bald)
              for (uint32_t v : s.sphere.quads[q]) covered[v] = 1;
          }
          if (name != current) out << "g " << name << "\n";
          current = name;
          face(q);
        }
        out << "g NoHair\n";
        for (size_t v = 0; v < s.positions.size(); ++v)
          if (s.no_hair[v] && !covered[v]) out << "p " << v + 1 << "\n";
      },
      outputs);
}

}  // namespace tressel::scalp
