// Interchange: round trips, an independent cyHair reader, structure checks of
// every format, and rejected bad files.
#include "hair/export.h"

#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/error.h"
#include "core/rng.h"
#include "head/head.h"
#include "scene/model.h"

using namespace tressel;
namespace fs = std::filesystem;

namespace {

fs::path tmp(const std::string& name) {
  return fs::path(TRESSEL_BUILD_DIR) / ("export_test_" + name);
}

const scene::Model& model() {
  static scene::Model m = [] {
    scene::Scene sc = scene::default_scene();
    sc.hair.count = 300;
    sc.style.groups["crown_left"].color = Vec3(0.5f, 0.1f, 0.05f);
    accel::Device device;
    return scene::build_model(sc, device);
  }();
  return m;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), {});
}

void spit(const fs::path& p, const std::string& s) {
  std::ofstream(p, std::ios::binary) << s;
}

std::string error_of(const fs::path& p) {
  try {
    hair::read_cyhair(p.string());
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(Export, CyHairRoundTripIsIdentical) {
  hair::Polylines p = hair::to_polylines(model().strands, 6);
  ASSERT_FALSE(p.colors.empty());
  hair::write_cyhair(tmp("a.hair").string(), p);
  hair::Polylines q = hair::read_cyhair(tmp("a.hair").string());
  EXPECT_EQ(q.counts, p.counts);
  EXPECT_EQ(q.points, p.points);
  EXPECT_EQ(q.thickness, p.thickness);
  EXPECT_EQ(q.colors, p.colors);
  EXPECT_TRUE(q.transparency.empty());
}

TEST(Export, CyHairMatchesAnIndependentReader) {
  // Written from the format's description, not from the exporter's code.
  hair::Polylines p = hair::to_polylines(model().strands, 3);
  hair::write_cyhair(tmp("b.hair").string(), p);
  std::string d = slurp(tmp("b.hair"));
  ASSERT_GE(d.size(), 128u);
  EXPECT_EQ(d.substr(0, 4), "HAIR");
  auto u32 = [&](size_t o) {
    return uint32_t(uint8_t(d[o])) | uint32_t(uint8_t(d[o + 1])) << 8 |
           uint32_t(uint8_t(d[o + 2])) << 16 | uint32_t(uint8_t(d[o + 3])) << 24;
  };
  auto f32 = [&](size_t o) {
    uint32_t b = u32(o);
    float f;
    std::memcpy(&f, &b, 4);
    return f;
  };
  const uint32_t hairs = u32(4), points = u32(8), flags = u32(12);
  EXPECT_EQ(hairs, p.counts.size());
  EXPECT_EQ(points, p.points.size());
  EXPECT_EQ(flags, 1u | 2u | 4u | 16u);  // segments, points, thickness, colours
  size_t o = 128;
  uint32_t sum = 0;
  for (uint32_t h = 0; h < hairs; ++h, o += 2) {
    uint32_t seg = uint32_t(uint8_t(d[o])) | uint32_t(uint8_t(d[o + 1])) << 8;
    EXPECT_EQ(seg + 1, p.counts[h]);
    sum += seg + 1;
  }
  EXPECT_EQ(sum, points);
  for (uint32_t i = 0; i < points; ++i, o += 12) {
    EXPECT_EQ(f32(o), p.points[i].x);
    EXPECT_EQ(f32(o + 4), p.points[i].y);
    EXPECT_EQ(f32(o + 8), p.points[i].z);
  }
  for (uint32_t i = 0; i < points; ++i, o += 4) EXPECT_EQ(f32(o), p.thickness[i]);
  o += size_t(points) * 12;  // colours
  EXPECT_EQ(o, d.size());
  // The polyline lies on the Bézier chain: its first points are the chain's samples.
  BezierChain c = model().strands.chain(0);
  EXPECT_EQ(p.points[0], c.eval(0));
  EXPECT_LT(glm::length(p.points[p.counts[0] - 1] - c.points.back()), 1e-6f);
}

TEST(Export, BadCyHairFilesAreRejected) {
  hair::Polylines p = hair::to_polylines(model().strands, 2);
  hair::write_cyhair(tmp("good.hair").string(), p);
  const std::string good = slurp(tmp("good.hair"));
  auto with = [&](const std::string& name, const std::string& data) {
    spit(tmp(name), data);
    return error_of(tmp(name));
  };
  EXPECT_NE(with("short.hair", good.substr(0, 60)).find("truncated: a cyHair header is 128 bytes"),
            std::string::npos);
  std::string sig = good;
  sig[0] = 'X';
  EXPECT_NE(with("sig.hair", sig).find("not a cyHair file"), std::string::npos);
  EXPECT_NE(with("cut.hair", good.substr(0, good.size() - 7)).find("truncated:"),
            std::string::npos);
  std::string counts = good;
  uint32_t more = uint32_t(p.points.size() - 1);
  std::memcpy(&counts[8], &more, 4);
  EXPECT_NE(with("counts.hair", counts).find("counts do not match"), std::string::npos);
  std::string absurd = good;
  uint32_t huge = 0xFFFFFFF0u;
  std::memcpy(&absurd[4], &huge, 4);
  EXPECT_NE(with("absurd.hair", absurd).find("absurd counts"), std::string::npos);
  std::string nan = good;
  float q = NAN;
  std::memcpy(&nan[128 + 2 * p.counts.size() + 4], &q, 4);
  EXPECT_NE(with("nan.hair", nan).find("not a finite number"), std::string::npos);
  std::string flags = good;
  uint32_t f = 1;  // segments only, no points
  std::memcpy(&flags[12], &f, 4);
  EXPECT_NE(with("flags.hair", flags).find("no points array"), std::string::npos);
}

TEST(Export, UsdHoldsTheBezierChainsExactly) {
  const hair::Strands& s = model().strands;
  hair::write_strands(tmp("c.usda").string(), hair::Format::usda, s, 0);
  std::string text = slurp(tmp("c.usda"));
  ASSERT_EQ(text.rfind("#usda 1.0", 0), 0u);
  for (const char* key :
       {"def BasisCurves", "uniform token type = \"cubic\"", "uniform token basis = \"bezier\"",
        "int[] curveVertexCounts", "point3f[] points", "float[] widths",
        "interpolation = \"vertex\"", "float3[] extent"})
    EXPECT_NE(text.find(key), std::string::npos) << key;
  auto array_of = [&](const std::string& key) {
    auto a = text.find(key);
    auto open = text.find("= [", a) + 2, close = text.find(']', open);
    std::string body = text.substr(open + 1, close - open - 1);
    for (char& ch : body)
      if (ch == '(' || ch == ')' || ch == ',') ch = ' ';
    std::istringstream in(body);
    std::vector<std::string> tokens;
    for (std::string t; in >> t;) tokens.push_back(t);
    return tokens;
  };
  auto counts = array_of("curveVertexCounts");
  auto points = array_of("point3f[] points");
  auto widths = array_of("float[] widths");
  ASSERT_EQ(counts.size(), s.size());
  ASSERT_EQ(points.size(), 3 * s.points.size());
  ASSERT_EQ(widths.size(), s.radius.size());
  for (size_t h = 0; h < s.size(); ++h)
    EXPECT_EQ(std::stoul(counts[h]), s.offset[h + 1] - s.offset[h]);
  for (size_t i = 0; i < s.points.size(); ++i)
    for (int k = 0; k < 3; ++k)
      EXPECT_EQ(std::strtof(points[3 * i + k].c_str(), nullptr), s.points[i][k]);
  for (size_t i = 0; i < s.radius.size(); ++i)
    EXPECT_EQ(std::strtof(widths[i].c_str(), nullptr), 2 * s.radius[i]);
}

TEST(Export, PlyMitsubaAndPbrtFilesHaveTheirStructure) {
  const hair::Strands& s = model().strands;
  hair::write_strands(tmp("d.ply").string(), hair::Format::ply, s, 0);
  {
    std::istringstream in(slurp(tmp("d.ply")));
    std::string line;
    std::getline(in, line);
    EXPECT_EQ(line, "ply");
    size_t declared = 0, body = 0;
    bool header = true;
    while (std::getline(in, line)) {
      if (header) {
        if (line.rfind("element vertex ", 0) == 0) declared = std::stoul(line.substr(15));
        if (line == "end_header") header = false;
        continue;
      }
      std::istringstream f(line);
      float x, y, z, r;
      unsigned strand;
      ASSERT_TRUE(bool(f >> x >> y >> z >> r >> strand)) << line;
      EXPECT_EQ(Vec3(x, y, z), s.points[body]);
      ++body;
    }
    EXPECT_EQ(declared, s.points.size());
    EXPECT_EQ(body, s.points.size());
  }
  hair::write_strands(tmp("e.txt").string(), hair::Format::mitsuba, s, 0);
  {
    // Every curve is 4 uniform cubic B-spline control points; evaluated, it must
    // reproduce its Bézier segment.
    std::istringstream in(slurp(tmp("e.txt")));
    std::vector<Vec4> cur;
    size_t curves = 0, seg_h = 0, seg_k = 0;
    std::string line;
    auto finish = [&] {
      ASSERT_EQ(cur.size(), 4u);
      BezierChain c = s.chain(seg_h);
      CubicBezier bez = c.segment(int(seg_k));
      for (int i = 0; i <= 8; ++i) {
        float u = i / 8.0f, v = 1 - u;
        Vec3 b =
            (v * v * v * Vec3(cur[0]) + (3 * u * u * u - 6 * u * u + 4) * Vec3(cur[1]) +
             (-3 * u * u * u + 3 * u * u + 3 * u + 1) * Vec3(cur[2]) + u * u * u * Vec3(cur[3])) /
            6.0f;
        EXPECT_LT(glm::length(b - bez.eval(u)), 2e-5f) << "curve " << curves;
      }
      ++curves;
      if (int(++seg_k) == c.segments()) seg_k = 0, ++seg_h;
      cur.clear();
    };
    while (std::getline(in, line)) {
      if (line.empty()) {
        finish();
        continue;
      }
      std::istringstream f(line);
      Vec4 q;
      ASSERT_TRUE(bool(f >> q.x >> q.y >> q.z >> q.w)) << line;
      cur.push_back(q);
    }
    EXPECT_EQ(curves, s.segments());
  }
  hair::write_strands(tmp("f.pbrt").string(), hair::Format::pbrt, s, 0);
  {
    std::istringstream in(slurp(tmp("f.pbrt")));
    size_t shapes = 0;
    std::string line;
    while (std::getline(in, line)) {
      if (line.rfind("Shape \"curve\"", 0) != 0) continue;
      ++shapes;
      EXPECT_NE(line.find("\"string basis\" \"bezier\""), std::string::npos);
      EXPECT_NE(line.find("\"float width0\""), std::string::npos);
      EXPECT_NE(line.find("\"float width1\""), std::string::npos);
    }
    EXPECT_EQ(shapes, s.segments());
  }
}

TEST(Export, PolylinesBecomeC1CurvesThroughEveryPoint) {
  hair::Polylines p;
  Rng rng(4);
  for (int h = 0; h < 20; ++h) {
    uint32_t n = 2 + rng.next_u64() % 10;
    for (uint32_t i = 0; i < n; ++i)
      p.points.push_back(Vec3(rng.uniform(), rng.uniform(), float(i)));
    p.counts.push_back(n);
  }
  hair::Strands s = hair::strands_from_polylines(p, false);
  ASSERT_EQ(s.size(), 20u);
  size_t base = 0;
  for (size_t h = 0; h < s.size(); ++h) {
    BezierChain c = s.chain(h);
    ASSERT_EQ(c.segments(), int(p.counts[h]) - 1);
    for (int k = 0; k <= c.segments(); ++k) EXPECT_EQ(c.points[3 * k], p.points[base + k]);
    for (int k = 1; k < c.segments(); ++k) {
      Vec3 a = c.segment(k - 1).derivative(1), b = c.segment(k).derivative(0);
      EXPECT_LT(glm::length(a - b), 1e-5f);
    }
    base += p.counts[h];
  }
}

TEST(Export, VolumesAndTexelsAsObj) {
  const auto& st = model().styled;
  hair::write_volumes_obj(tmp("g.volumes.obj").string(), st, 4);
  auto texels = hair::straight_texels(st);
  EXPECT_GT(texels.size(), st.volumes.size());
  hair::write_texels_obj(tmp("h.texels.obj").string(), texels);
  auto count = [](const std::string& text, const char* prefix) {
    std::istringstream in(text);
    size_t n = 0;
    for (std::string line; std::getline(in, line);) n += line.rfind(prefix, 0) == 0;
    return n;
  };
  std::string vol = slurp(tmp("g.volumes.obj")), tex = slurp(tmp("h.texels.obj"));
  EXPECT_EQ(count(vol, "v "), st.volumes.size() * 4 * 5);
  EXPECT_EQ(count(vol, "f "), st.volumes.size() * (4 * 4 + 2));
  EXPECT_EQ(count(tex, "v "), texels.size() * 8);
  EXPECT_EQ(count(tex, "f "), texels.size() * 6);
  // Texels tile each volume's t range without gaps (the parts of a fold, cut across,
  // share theirs), and their corners are on the volume (a whole texel's on its edges).
  for (size_t i = 0; i < texels.size(); ++i) {
    const auto& t = texels[i];
    if (i == 0 || texels[i - 1].volume != t.volume) {
      EXPECT_EQ(t.t0, 0.0f);
    } else if (t.t0 != texels[i - 1].t0) {
      EXPECT_EQ(t.t0, texels[i - 1].t1);
    } else {
      EXPECT_EQ(t.t1, texels[i - 1].t1) << "parts of one piece";
    }
    EXPECT_LT(glm::length(t.corners[4] - st.volumes[t.volume].eval(t.lo.x, t.lo.y, t.t1)), 1e-5f);
    if (t.lo == Vec2(0.0f)) {
      EXPECT_LT(glm::length(t.corners[4] - st.volumes[t.volume].edge[0].eval(t.t1)), 1e-6f);
    }
  }
}

TEST(Export, HeadObjIsTheMeshAsPlaced) {
  const TriMesh& head = model().head;
  const std::string path = tmp("placed.head.obj").string();
  EXPECT_EQ(hair::format_for(path), hair::Format::head_obj);
  hair::write_mesh_obj(path, head);
  // Read back with no transform: the same vertices (to the printed precision), triangles
  // and normals.
  TriMesh back = head::load_obj(path);
  ASSERT_EQ(back.positions.size(), head.positions.size());
  ASSERT_EQ(back.triangles.size(), head.triangles.size());
  float worst = 0;
  for (size_t i = 0; i < head.positions.size(); ++i)
    worst = std::max(worst, glm::length(back.positions[i] - head.positions[i]));
  EXPECT_LT(worst, 1e-5f);
  for (size_t i = 0; i < head.triangles.size(); ++i)
    ASSERT_EQ(back.triangles[i], head.triangles[i]);
  ASSERT_EQ(back.normals.size(), head.normals.size());
  for (size_t i = 0; i < head.normals.size(); i += 97)
    EXPECT_GT(glm::dot(back.normals[i], head.normals[i]), 0.9999f);
}
