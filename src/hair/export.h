// Interchange: strands and volumes in the formats other tools read, and
// cyHair (.hair) files read back as strands.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "hair/hair.h"
#include "hair/texel.h"
#include "style/style.h"

namespace tressel::hair {

/// The formats `tressel export` writes, chosen by the output's extension.
enum class Format { cyhair, usda, ply, mitsuba, pbrt, volumes_obj, texels_obj, head_obj };

/// The format for a path: .hair, .usda, .ply, .txt (Mitsuba 3 curve text),
/// .pbrt, .volumes.obj (curly volumes), .texels.obj (straight texels). Throws
/// InputError listing them for anything else.
Format format_for(const std::string& path);

/// A polyline hair model as cyHair stores it.
struct Polylines {
  std::vector<uint32_t> counts;  ///< points per hair
  std::vector<Vec3> points;
  std::vector<float> thickness;     ///< per point (diameter), or empty
  std::vector<float> transparency;  ///< per point, or empty
  std::vector<Vec3> colors;         ///< per point, or empty
  float default_thickness = 0.002f, default_transparency = 0.0f;
  Vec3 default_color{0.3f, 0.2f, 0.1f};
};

/// Samples every Bézier chain at `per_segment` points per segment (plus the
/// root): the polyline cyHair stores. Thickness is the diameter.
Polylines to_polylines(const Strands& s, int per_segment);

/// cyHair file (Cem Yuksel): 128-byte header "HAIR", hair count, point count,
/// array flags (segments 1, points 2, thickness 4, transparency 8, colors 16),
/// defaults, 88-byte info; then the arrays in that order, little-endian.
void write_cyhair(const std::string& path, const Polylines& p);
/// Reads a cyHair file; truncated files, a wrong signature, counts that do not
/// match the data and absurd sizes throw InputError naming the file.
Polylines read_cyhair(const std::string& path);

/// Polylines to strands: each polyline becomes a C1 chain of cubic Bézier
/// segments through all its points (Catmull-Rom tangents, converted exactly to
/// Bézier form), radius half the thickness, colour from the first point.
Strands strands_from_polylines(const Polylines& p, bool use_colors);

/// Writes strands (and, for the OBJ formats, volumes and texels) in `format`.
/// Every file is written to a temporary name and renamed.
void write_strands(const std::string& path, Format format, const Strands& s, int polyline_samples);
void write_volumes_obj(const std::string& path, const style::Styled& styled, int steps);

void write_texels_obj(const std::string& path, const std::vector<StraightTexel>& texels);

/// The head mesh as the scene places it (`.head.obj`): positions, normals and
/// triangles, for another renderer to draw the same head (tools/peer-bench).
void write_mesh_obj(const std::string& path, const TriMesh& mesh);

}  // namespace tressel::hair
