#include <tiny_obj_loader.h>

#include <cmath>
#include <fstream>
#include <regex>
#include <sstream>

#include "core/error.h"
#include "head/head.h"

namespace tressel::head {

namespace {

/// tinyobjloader reads a malformed number as 0 and an out-of-range face index
/// without a word; check vertex and face lines first so such files fail with
/// their line.
void check_lines(const std::string& path, const std::string& text) {
  auto fail = [&](int lineno, const std::string& what) {
    throw InputError(path + ":" + std::to_string(lineno) + ": " + what);
  };
  long vertices_total = 0;
  {
    std::istringstream in(text);
    std::string line;
    while (std::getline(in, line))
      if (line.size() > 1 && line[0] == 'v' && (line[1] == ' ' || line[1] == '\t'))
        ++vertices_total;
  }
  std::istringstream in(text);
  std::string line;
  int lineno = 0;
  long vertices = 0;
  while (std::getline(in, line)) {
    ++lineno;
    if (line.size() < 2 || (line[1] != ' ' && line[1] != '\t')) continue;
    std::istringstream ss(line.substr(2));
    std::string tok;
    int n = 0;
    if (line[0] == 'v') {
      while (ss >> tok) {
        char* end = nullptr;
        double x = std::strtod(tok.c_str(), &end);
        if (end == tok.c_str() || *end != '\0' || !std::isfinite(x))
          fail(lineno, "vertex coordinate '" + tok + "' is not a finite number");
        ++n;
      }
      if (n < 3) fail(lineno, "vertex needs 3 coordinates (got " + std::to_string(n) + ")");
      ++vertices;
    } else if (line[0] == 'f') {
      while (ss >> tok) {
        std::string first = tok.substr(0, tok.find('/'));
        char* end = nullptr;
        long idx = std::strtol(first.c_str(), &end, 10);
        if (first.empty() || *end != '\0' || idx == 0)
          fail(lineno, "face index '" + tok + "' is not a vertex number");
        long resolved =
            idx > 0 ? idx : vertices + idx + 1;  // negative: relative to the vertices so far
        if (resolved < 1 || resolved > vertices_total)
          fail(lineno, "face uses vertex " + std::to_string(idx) + ", but the file has " +
                           std::to_string(vertices_total) + " vertices");
        ++n;
      }
      if (n < 3) fail(lineno, "face needs at least 3 vertices (got " + std::to_string(n) + ")");
    }
  }
}

}  // namespace

TriMesh load_obj(const std::string& path, const MeshTransform& xf) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open OBJ file");
  std::stringstream text;
  text << in.rdbuf();
  check_lines(path, text.str());
  tinyobj::ObjReaderConfig config;
  config.triangulate = true;
  config.vertex_color = false;
  config.mtl_search_path = "";
  tinyobj::ObjReader reader;
  // Materials are irrelevant for a head: parse from a string so mtllib lines are ignored.
  if (!reader.ParseFromString(text.str(), "", config)) {
    std::string err = reader.Error();
    // tinyobjloader writes "... (line N.)": turn it into file:N: reason.
    std::smatch m;
    std::string reason = err.substr(0, err.find('\n'));
    if (std::regex_search(err, m, std::regex(R"(line:? (\d+))")))
      throw InputError(path + ":" + m[1].str() + ": " + reason);
    throw InputError(path + ": " + (reason.empty() ? "not a valid OBJ file" : reason));
  }
  const auto& attrib = reader.GetAttrib();
  TriMesh mesh;
  Mat3 rot = rotation_xyz_degrees(xf.rotation_deg);
  for (size_t i = 0; i + 2 < attrib.vertices.size(); i += 3) {
    Vec3 p(attrib.vertices[i], attrib.vertices[i + 1], attrib.vertices[i + 2]);
    mesh.positions.push_back(xf.translation + rot * (p * xf.scale));
  }
  for (const auto& shape : reader.GetShapes()) {
    const auto& idx = shape.mesh.indices;
    for (size_t f = 0; f + 2 < idx.size(); f += 3) {
      std::array<uint32_t, 3> t;
      for (int k = 0; k < 3; ++k) {
        int vi = idx[f + k].vertex_index;
        if (vi < 0 || size_t(vi) >= mesh.positions.size())
          throw InputError(path + ": face in shape '" + shape.name + "' uses vertex " +
                           std::to_string(vi + 1) + " of " + std::to_string(mesh.positions.size()));
        t[k] = uint32_t(vi);
      }
      if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) continue;  // degenerate
      mesh.triangles.push_back(t);
    }
  }
  if (mesh.positions.empty()) throw InputError(path + ": OBJ file has no vertices");
  if (mesh.triangles.empty()) throw InputError(path + ": OBJ file has no faces");
  mesh.compute_normals();
  return mesh;
}

}  // namespace tressel::head
