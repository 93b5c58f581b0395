#include "hair/export.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iomanip>
#include <sstream>

#include "core/atomic_file.h"
#include "core/error.h"

namespace tressel::hair {

namespace {

bool ends_with(const std::string& s, const std::string& x) {
  return s.size() >= x.size() && s.compare(s.size() - x.size(), x.size(), x) == 0;
}

/// Shortest decimal that reads back as the same float.
std::string num(float x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", x);
  return buf;
}

constexpr uint32_t kSegments = 1, kPoints = 2, kThickness = 4, kTransparency = 8, kColors = 16;

}  // namespace

Format format_for(const std::string& path) {
  if (ends_with(path, ".volumes.obj")) return Format::volumes_obj;
  if (ends_with(path, ".texels.obj")) return Format::texels_obj;
  if (ends_with(path, ".head.obj")) return Format::head_obj;
  if (ends_with(path, ".hair")) return Format::cyhair;
  if (ends_with(path, ".usda")) return Format::usda;
  if (ends_with(path, ".ply")) return Format::ply;
  if (ends_with(path, ".txt")) return Format::mitsuba;
  if (ends_with(path, ".pbrt")) return Format::pbrt;
  throw InputError("export " + path +
                   ": unknown format; the extension must be one of .hair (cyHair), .usda (USD "
                   "BasisCurves), .ply, "
                   ".txt (Mitsuba 3 curves), .pbrt (pbrt-v4 curves), .volumes.obj, .texels.obj, "
                   ".head.obj");
}

Polylines to_polylines(const Strands& s, int per_segment) {
  Polylines p;
  per_segment = std::max(1, per_segment);
  for (size_t h = 0; h < s.size(); ++h) {
    BezierChain c = s.chain(h);
    const int n = c.segments() * per_segment;
    const float r0 = s.radius[s.offset[h]], r1 = s.radius[s.offset[h + 1] - 1];
    for (int k = 0; k <= n; ++k) {
      float t = float(k) / n;
      p.points.push_back(c.eval(t));
      p.thickness.push_back(2.0f * (r0 + (r1 - r0) * t));
      if (!s.color.empty()) p.colors.push_back(s.color[h].x >= 0 ? s.color[h] : p.default_color);
    }
    p.counts.push_back(uint32_t(n + 1));
  }
  bool any_color = false;
  for (size_t h = 0; h < s.color.size(); ++h) any_color |= s.color[h].x >= 0;
  if (!any_color) p.colors.clear();
  return p;
}

void write_cyhair(const std::string& path, const Polylines& p) {
  for (uint32_t c : p.counts)
    if (c < 1 || c > 65536)
      throw InputError(path + ": a hair with " + std::to_string(c) +
                       " points cannot be stored in cyHair");
  uint32_t flags = kSegments | kPoints;
  if (!p.thickness.empty()) flags |= kThickness;
  if (!p.transparency.empty()) flags |= kTransparency;
  if (!p.colors.empty()) flags |= kColors;
  char header[128] = {};
  auto put32 = [&](int off, uint32_t v) {
    std::memcpy(header + off, &v, 4);
  };  // little-endian hosts only
  auto putf = [&](int off, float v) { std::memcpy(header + off, &v, 4); };
  std::memcpy(header, "HAIR", 4);
  put32(4, uint32_t(p.counts.size()));
  put32(8, uint32_t(p.points.size()));
  put32(12, flags);
  put32(16, 0);
  putf(20, p.default_thickness);
  putf(24, p.default_transparency);
  putf(28, p.default_color.x), putf(32, p.default_color.y), putf(36, p.default_color.z);
  std::strncpy(header + 40, "Tressel: hair from curly volumetric textures", 87);
  write_file_atomically(path, true, [&](std::ostream& out) {
    out.write(header, 128);
    for (uint32_t c : p.counts) {
      uint16_t seg = uint16_t(c - 1);
      out.write(reinterpret_cast<const char*>(&seg), 2);
    }
    out.write(reinterpret_cast<const char*>(p.points.data()),
              std::streamsize(p.points.size() * 12));
    if (flags & kThickness)
      out.write(reinterpret_cast<const char*>(p.thickness.data()),
                std::streamsize(p.thickness.size() * 4));
    if (flags & kTransparency)
      out.write(reinterpret_cast<const char*>(p.transparency.data()),
                std::streamsize(p.transparency.size() * 4));
    if (flags & kColors)
      out.write(reinterpret_cast<const char*>(p.colors.data()),
                std::streamsize(p.colors.size() * 12));
  });
}

Polylines read_cyhair(const std::string& path) {
  const std::string data = read_input_file(path, "hair file");
  const std::string F = path + ": ";
  if (data.size() < 128)
    throw InputError(F + "truncated: a cyHair header is 128 bytes, the file has " +
                     std::to_string(data.size()));
  if (data.compare(0, 4, "HAIR") != 0)
    throw InputError(F + "not a cyHair file (its first 4 bytes are not \"HAIR\")");
  auto get32 = [&](size_t off) {
    uint32_t v;
    std::memcpy(&v, data.data() + off, 4);
    return v;
  };
  auto getf = [&](size_t off) {
    float v;
    std::memcpy(&v, data.data() + off, 4);
    return v;
  };
  const uint64_t hairs = get32(4), points = get32(8);
  const uint32_t flags = get32(12), dseg = get32(16);
  Polylines p;
  p.default_thickness = getf(20);
  p.default_transparency = getf(24);
  p.default_color = Vec3(getf(28), getf(32), getf(36));
  if (!(flags & kPoints))
    throw InputError(F + "has no points array (array flags " + std::to_string(flags) + ")");
  if (flags & ~uint32_t(31)) throw InputError(F + "unknown array flags " + std::to_string(flags));
  const uint64_t kMax = 1ull << 31;
  if (hairs > kMax / 2 || points > kMax / 16)
    throw InputError(F + "absurd counts: " + std::to_string(hairs) + " hairs, " +
                     std::to_string(points) + " points");
  if (hairs > points)
    throw InputError(F + "counts do not match: " + std::to_string(hairs) + " hairs need at least " +
                     "as many points, the header says " + std::to_string(points));
  if (!(flags & kThickness) && !(std::isfinite(p.default_thickness) && p.default_thickness > 0 &&
                                 p.default_thickness <= kMaxCoordinate))
    throw InputError(F + "offset 20: the default thickness (the file has no thickness array) " +
                     "must be in (0, " + num(kMaxCoordinate) + "] (got " +
                     num(p.default_thickness) + ")");
  uint64_t need = 128 + ((flags & kSegments) ? hairs * 2 : 0) + points * 12 +
                  ((flags & kThickness) ? points * 4 : 0) +
                  ((flags & kTransparency) ? points * 4 : 0) +
                  ((flags & kColors) ? points * 12 : 0);
  if (data.size() < need)
    throw InputError(F + "truncated: " + std::to_string(hairs) + " hairs and " +
                     std::to_string(points) + " points need " + std::to_string(need) +
                     " bytes, the file has " + std::to_string(data.size()));
  size_t off = 128;
  uint64_t total = 0;
  for (uint64_t h = 0; h < hairs; ++h) {
    uint32_t seg = dseg;
    if (flags & kSegments) {
      uint16_t s16;
      std::memcpy(&s16, data.data() + off + 2 * h, 2);
      seg = s16;
    }
    p.counts.push_back(seg + 1);
    total += seg + 1;
  }
  if (flags & kSegments) off += size_t(hairs) * 2;
  if (total != points)
    throw InputError(F + "counts do not match: the segments of " + std::to_string(hairs) +
                     " hairs make " + std::to_string(total) + " points, the header says " +
                     std::to_string(points));
  // Each array's values are checked with their byte offset, point and
  // component, so a bad value can be found in a hex dump.
  auto floats = [&](size_t per_point, const char* array, std::vector<float>& outv, float lo,
                    float hi) {
    const size_t start = off, count = size_t(points) * per_point;
    outv.resize(count);
    if (count) std::memcpy(outv.data(), data.data() + off, count * 4);
    off += count * 4;
    static const char* xyz_names[] = {"x", "y", "z"};
    for (size_t i = 0; i < count; ++i) {
      float x = outv[i];
      if (std::isfinite(x) && x >= lo && x <= hi) continue;
      std::string which = std::string(array) + " of point " + std::to_string(i / per_point) +
                          (per_point == 3 ? std::string(", ") + xyz_names[i % 3] : std::string());
      throw InputError(F + "offset " + std::to_string(start + 4 * i) + " (" + which + "): " +
                       (std::isfinite(x) ? "must be in [" + num(lo) + ", " + num(hi) + "]"
                                         : std::string("is not a finite number")) +
                       " (got " + num(x) + ")");
    }
  };
  std::vector<float> xyz;
  floats(3, "position", xyz, -kMaxCoordinate, kMaxCoordinate);
  for (size_t i = 0; i < points; ++i)
    p.points.push_back(Vec3(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]));
  if (flags & kThickness) floats(1, "thickness", p.thickness, 0.0f, kMaxCoordinate);
  if (flags & kTransparency) floats(1, "transparency", p.transparency, 0.0f, 1.0f);
  if (flags & kColors) {
    std::vector<float> rgb;
    floats(3, "colour", rgb, 0.0f, 1e6f);
    for (size_t i = 0; i < points; ++i)
      p.colors.push_back(Vec3(rgb[3 * i], rgb[3 * i + 1], rgb[3 * i + 2]));
  }
  return p;
}

Strands strands_from_polylines(const Polylines& p, bool use_colors) {
  Strands s;
  size_t first = 0;
  for (size_t h = 0; h < p.counts.size(); ++h) {
    const size_t n = p.counts[h];
    const size_t base = first;
    first += n;
    if (n < 2) continue;  // a single point is no curve
    auto P = [&](long i) { return p.points[base + size_t(std::clamp<long>(i, 0, long(n) - 1))]; };
    auto tangent = [&](long i) {
      return 0.5f * (P(i + 1) - P(i - 1)) * (i == 0 || i == long(n) - 1 ? 2.0f : 1.0f);
    };
    auto thick = [&](size_t i) {
      return p.thickness.empty() ? p.default_thickness : p.thickness[base + i];
    };
    s.points.push_back(P(0));
    s.radius.push_back(0.5f * thick(0));
    for (long i = 0; i + 1 < long(n); ++i) {
      // Catmull-Rom through the points, written exactly as cubic Bézier segments.
      Vec3 m0 = tangent(i), m1 = tangent(i + 1);
      float r0 = 0.5f * thick(size_t(i)), r1 = 0.5f * thick(size_t(i + 1));
      s.points.insert(s.points.end(), {P(i) + m0 / 3.0f, P(i + 1) - m1 / 3.0f, P(i + 1)});
      s.radius.insert(s.radius.end(), {r0 + (r1 - r0) / 3, r0 + 2 * (r1 - r0) / 3, r1});
    }
    s.offset.push_back(uint32_t(s.points.size()));
    s.volume.push_back(0);
    s.uv.push_back(Vec2(0));
    s.color.push_back(use_colors && !p.colors.empty() ? p.colors[base] : Vec3(-1));
  }
  return s;
}

void write_strands(const std::string& path, Format format, const Strands& s, int polyline_samples) {
  if (format == Format::cyhair) return write_cyhair(path, to_polylines(s, polyline_samples));
  write_file_atomically(path, false, [&](std::ostream& out) {
    switch (format) {
      case Format::usda: {
        Bounds3 b;
        float rmax = 0;
        for (const Vec3& p : s.points) b.extend(p);
        for (float r : s.radius) rmax = std::max(rmax, r);
        out << "#usda 1.0\n(\n    defaultPrim = \"Hair\"\n    metersPerUnit = 0.1\n    upAxis = "
               "\"Y\"\n"
            << "    doc = \"Tressel hair: cubic Bezier chains, exact\"\n)\n\n"
            << "def BasisCurves \"Hair\"\n{\n    uniform token type = \"cubic\"\n    uniform token "
               "basis = \"bezier\"\n"
            << "    uniform token wrap = \"nonperiodic\"\n    int[] curveVertexCounts = [";
        for (size_t h = 0; h < s.size(); ++h)
          out << (h ? ", " : "") << s.offset[h + 1] - s.offset[h];
        out << "]\n    point3f[] points = [";
        for (size_t i = 0; i < s.points.size(); ++i)
          out << (i ? ", " : "") << "(" << num(s.points[i].x) << ", " << num(s.points[i].y) << ", "
              << num(s.points[i].z) << ")";
        out << "]\n    float[] widths = [";
        for (size_t i = 0; i < s.radius.size(); ++i) out << (i ? ", " : "") << num(2 * s.radius[i]);
        out << "] (\n        interpolation = \"vertex\"\n    )\n";
        out << "    float3[] extent = [(" << num(b.lo.x - rmax) << ", " << num(b.lo.y - rmax)
            << ", " << num(b.lo.z - rmax) << "), (" << num(b.hi.x + rmax) << ", "
            << num(b.hi.y + rmax) << ", " << num(b.hi.z + rmax) << ")]\n}\n";
        break;
      }
      case Format::ply: {
        out << "ply\nformat ascii 1.0\n"
            << "comment Tressel hair: each strand is a chain of cubic Bezier segments; its 3n+1 "
               "control points\n"
            << "comment are consecutive vertices with the same strand id (segment k uses points "
               "3k..3k+3).\n"
            << "comment radius is the fibre radius at the control point (linear in the curve "
               "parameter).\n"
            << "element vertex " << s.points.size()
            << "\nproperty float x\nproperty float y\nproperty float z\n"
            << "property float radius\nproperty uint strand\nend_header\n";
        for (size_t h = 0; h < s.size(); ++h)
          for (uint32_t i = s.offset[h]; i < s.offset[h + 1]; ++i)
            out << num(s.points[i].x) << " " << num(s.points[i].y) << " " << num(s.points[i].z)
                << " " << num(s.radius[i]) << " " << h << "\n";
        break;
      }
      case Format::mitsuba: {
        // Mitsuba 3 bsplinecurve: "x y z radius" per control point, a blank line
        // between curves. Each Bézier segment becomes its own uniform cubic
        // B-spline of 4 control points, exactly (B = M^-1 P per segment).
        for (size_t h = 0; h < s.size(); ++h) {
          BezierChain c = s.chain(h);
          for (int k = 0; k < c.segments(); ++k) {
            const uint32_t o = s.offset[h] + 3 * uint32_t(k);
            const Vec4 P[4] = {
                Vec4(s.points[o], s.radius[o]), Vec4(s.points[o + 1], s.radius[o + 1]),
                Vec4(s.points[o + 2], s.radius[o + 2]), Vec4(s.points[o + 3], s.radius[o + 3])};
            const Vec4 B[4] = {6.0f * P[0] - 7.0f * P[1] + 2.0f * P[2], 2.0f * P[1] - P[2],
                               -P[1] + 2.0f * P[2], 2.0f * P[1] - 7.0f * P[2] + 6.0f * P[3]};
            for (const Vec4& q : B)
              out << num(q.x) << " " << num(q.y) << " " << num(q.z) << " "
                  << num(std::max(q.w, 0.0f)) << "\n";
            out << "\n";
          }
        }
        break;
      }
      case Format::pbrt: {
        out << "# Tressel hair for pbrt-v4: one Shape \"curve\" per cubic Bezier segment, so that "
               "the\n"
            << "# linear taper (pbrt varies width linearly along a shape) is exact per segment.\n";
        for (size_t h = 0; h < s.size(); ++h) {
          BezierChain c = s.chain(h);
          for (int k = 0; k < c.segments(); ++k) {
            const uint32_t o = s.offset[h] + 3 * uint32_t(k);
            out << "Shape \"curve\" \"string type\" \"cylinder\" \"string basis\" \"bezier\" "
                   "\"point3 P\" [";
            for (int j = 0; j < 4; ++j)
              out << " " << num(s.points[o + j].x) << " " << num(s.points[o + j].y) << " "
                  << num(s.points[o + j].z);
            out << " ] \"float width0\" [ " << num(2 * s.radius[o]) << " ] \"float width1\" [ "
                << num(2 * s.radius[o + 3]) << " ]\n";
          }
        }
        break;
      }
      default:
        throw InputError(path + ": this format needs the curly volumes, not strands");
    }
  });
}

void write_volumes_obj(const std::string& path, const style::Styled& st, int steps) {
  steps = std::max(1, steps);
  write_file_atomically(path, false, [&](std::ostream& out) {
    out << "# Tressel curly volumes: each a prism of " << steps
        << " sections along t, its corners on the four edge curves.\n";
    size_t base = 1;
    for (size_t v = 0; v < st.volumes.size(); ++v) {
      out << "g volume_" << v << "\n";
      for (int k = 0; k <= steps; ++k) {
        float t = float(k) / steps;
        for (int e : {0, 1, 3, 2}) {  // around the quad: (0,0), (1,0), (1,1), (0,1)
          Vec3 p = st.volumes[v].edge[e].eval(t);
          out << "v " << num(p.x) << " " << num(p.y) << " " << num(p.z) << "\n";
        }
      }
      for (int k = 0; k < steps; ++k)
        for (int i = 0; i < 4; ++i) {
          size_t a = base + 4 * k + i, b = base + 4 * k + (i + 1) % 4;
          out << "f " << a << " " << b << " " << b + 4 << " " << a + 4 << "\n";
        }
      out << "f " << base + 3 << " " << base + 2 << " " << base + 1 << " " << base << "\n";
      size_t top = base + 4 * steps;
      out << "f " << top << " " << top + 1 << " " << top + 2 << " " << top + 3 << "\n";
      base += 4 * (steps + 1);
    }
  });
}

void write_mesh_obj(const std::string& path, const TriMesh& mesh) {
  write_file_atomically(path, false, [&](std::ostream& out) {
    out << "# Tressel head mesh as placed in the scene: " << mesh.positions.size() << " vertices, "
        << mesh.triangles.size() << " triangles.\n";
    for (const Vec3& p : mesh.positions)
      out << "v " << num(p.x) << " " << num(p.y) << " " << num(p.z) << "\n";
    const bool normals = mesh.normals.size() == mesh.positions.size();
    if (normals)
      for (const Vec3& n : mesh.normals)
        out << "vn " << num(n.x) << " " << num(n.y) << " " << num(n.z) << "\n";
    for (const auto& t : mesh.triangles) {
      out << "f";
      for (uint32_t i : t) {
        out << " " << i + 1;
        if (normals) out << "//" << i + 1;
      }
      out << "\n";
    }
  });
}

void write_texels_obj(const std::string& path, const std::vector<StraightTexel>& texels) {
  write_file_atomically(path, false, [&](std::ostream& out) {
    out << "# Tressel straight texels: " << texels.size() << " prisms (8 corners, 6 faces each).\n";
    size_t base = 1;
    for (const StraightTexel& tx : texels) {
      out << "g volume_" << tx.volume << "\n";
      for (const Vec3& p : tx.corners)
        out << "v " << num(p.x) << " " << num(p.y) << " " << num(p.z) << "\n";
      // Corners 0..3 at t0 in (0,0),(1,0),(0,1),(1,1) order; 4..7 the same at t1.
      static const int faces[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                                      {1, 3, 7, 5}, {3, 2, 6, 7}, {2, 0, 4, 6}};
      for (const auto& f : faces)
        out << "f " << base + f[0] << " " << base + f[1] << " " << base + f[2] << " " << base + f[3]
            << "\n";
      base += 8;
    }
  });
}

}  // namespace tressel::hair
