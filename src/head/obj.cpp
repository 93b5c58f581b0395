#include <tbb/parallel_invoke.h>
#include <tiny_obj_loader.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <exception>
#include <fstream>
#include <regex>
#include <sstream>

#include "core/atomic_file.h"
#include "core/error.h"
#include "head/head.h"

namespace tressel::head {

namespace {

std::string format_number(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", x);
  return buf;
}

}  // namespace

void check_obj_text(const std::string& path, const std::string& text) {
  auto fail = [&](long lineno, size_t col, const std::string& what) {
    throw InputError(path + ":" + std::to_string(lineno) + ":" + std::to_string(col) + ": " + what);
  };
  // A NUL byte makes the C parsers below and tinyobjloader stop early and
  // read a different line than the one in the file.
  // NULs that only pad the end of the file (the scanned head has one) are harmless.
  auto nul = text.find('\0');
  if (nul != std::string::npos &&
      text.find_first_not_of(std::string("\0 \t\r\n", 5), nul) != std::string::npos) {
    long lineno = 1 + long(std::count(text.begin(), text.begin() + long(nul), '\n'));
    size_t bol = text.rfind('\n', nul);
    fail(lineno, nul - (bol == std::string::npos ? 0 : bol + 1) + 1,
         "NUL byte (an OBJ file is text)");
  }
  // Lines as [begin, end) spans of the text (no copies: a scan has 10^5 lines).
  auto for_each_line = [&](auto&& f) {
    const char* p = text.data();
    const char* const end = p + text.size();
    long lineno = 0;
    while (p < end) {
      const char* eol = static_cast<const char*>(std::memchr(p, '\n', size_t(end - p)));
      if (!eol) eol = end;
      f(++lineno, p, eol);
      p = eol + 1;
    }
  };
  auto is_space = [](char c) { return std::isspace((unsigned char)c) != 0; };
  long vertices_total = 0;
  for_each_line([&](long, const char* b, const char* e) {
    if (e - b > 1 && b[0] == 'v' && (b[1] == ' ' || b[1] == '\t')) ++vertices_total;
  });
  long vertices = 0;
  std::string tok;  // one token, NUL-terminated for strtod and strtol
  for_each_line([&](long lineno, const char* b, const char* e) {
    if (e - b < 2 || (b[1] != ' ' && b[1] != '\t')) return;
    const char kind = b[0];
    if (kind != 'v' && kind != 'f' && kind != 'p' && kind != 'l') return;
    const size_t length = size_t(e - b);
    auto next_token = [&](size_t& i, size_t& col) {  // false at the end of the line
      while (i < length && is_space(b[i])) ++i;
      const size_t start = i;
      while (i < length && !is_space(b[i])) ++i;
      if (i == start) return false;
      tok.assign(b + start, i - start);
      col = start + 1;
      return true;
    };
    size_t i = 1, col = 0, count = 0;
    if (kind == 'v') {
      while (next_token(i, col)) {
        char* end = nullptr;
        double x = std::strtod(tok.c_str(), &end);
        if (end == tok.c_str() || *end != '\0' || !std::isfinite(x))
          fail(lineno, col, "vertex coordinate '" + tok + "' is not a finite number");
        if (count < 3 && std::fabs(x) > kMaxCoordinate)
          fail(lineno, col,
               "vertex coordinate " + tok + " is beyond the coordinate bound (|x| <= " +
                   format_number(kMaxCoordinate) + ")");
        ++count;
      }
      if (count < 3)
        fail(lineno, 1, "vertex needs 3 coordinates (got " + std::to_string(count) + ")");
      ++vertices;
      return;
    }
    const char* what = kind == 'f' ? "face" : kind == 'p' ? "point" : "line";
    while (next_token(i, col)) {
      ++count;
      const std::string first = tok.substr(0, tok.find('/'));
      char* end = nullptr;
      errno = 0;
      long idx = std::strtol(first.c_str(), &end, 10);
      if (first.empty() || *end != '\0' || idx == 0 || errno == ERANGE)
        fail(lineno, col,
             std::string(what) + " index '" + tok + "' is not a vertex number (1.." +
                 std::to_string(vertices_total) + ", or negative: relative to the last)");
      long resolved =
          idx > 0 ? idx : vertices + idx + 1;  // negative: relative to the vertices so far
      if (resolved < 1 || resolved > vertices_total)
        fail(lineno, col,
             std::string(what) + " uses vertex " + std::to_string(idx) + ", but the file has " +
                 std::to_string(vertices_total) + " vertices");
    }
    const size_t need = kind == 'f' ? 3 : kind == 'l' ? 2 : 1;
    if (count < need)
      fail(lineno, 1,
           std::string(what) + " needs at least " + std::to_string(need) + " vertices (got " +
               std::to_string(count) + ")");
  });
}

TriMesh load_obj(const std::string& path, const MeshTransform& xf) {
  return load_obj_text(read_input_file(path, "OBJ file"), path, xf);
}

TriMesh load_obj_text(const std::string& text, const std::string& path, const MeshTransform& xf) {
  tinyobj::ObjReaderConfig config;
  config.triangulate = true;
  config.vertex_color = false;
  config.mtl_search_path = "";
  tinyobj::ObjReader reader;
  // The check and the parse read the text side by side; the check's located error
  // comes first, as if it had run alone before the parse.
  std::exception_ptr check_problem, parse_problem;
  bool parsed = false;
  tbb::parallel_invoke(
      [&] {
        try {
          check_obj_text(path, text);
        } catch (...) {
          check_problem = std::current_exception();
        }
      },
      [&] {
        try {
          // Materials are irrelevant for a head: parse from a string so mtllib lines are
          // ignored.
          parsed = reader.ParseFromString(text, "", config);
        } catch (...) {
          parse_problem = std::current_exception();
        }
      });
  if (check_problem) std::rethrow_exception(check_problem);
  if (parse_problem) std::rethrow_exception(parse_problem);
  if (!parsed) {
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
  for (size_t i = 0; i + 2 < attrib.vertices.size(); i += 3)
    mesh.positions.push_back(
        Vec3(attrib.vertices[i], attrib.vertices[i + 1], attrib.vertices[i + 2]));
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
  place_mesh(mesh, xf, path, "/head/transform");
  return mesh;
}

void place_mesh(TriMesh& mesh, const MeshTransform& xf, const std::string& path,
                const std::string& key) {
  const Mat3 rot = rotation_xyz_degrees(xf.rotation_deg);
  for (size_t i = 0; i < mesh.positions.size(); ++i) {
    const Vec3 p = mesh.positions[i];
    const Vec3 q = xf.translation + rot * (p * xf.scale);
    if (!within_coordinate_bound(q))
      throw InputError(path + ": vertex " + std::to_string(i + 1) + " (" + format_number(p.x) +
                       " " + format_number(p.y) + " " + format_number(p.z) +
                       ") lies beyond the coordinate bound (|x| <= " +
                       format_number(kMaxCoordinate) + ") after " + key);
    mesh.positions[i] = q;
  }
  mesh.compute_normals();
}

}  // namespace tressel::head
