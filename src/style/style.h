// The basic hairstyle (METHOD §3): the combed-down edge-line model, start
// directions from scalp normals, one curly volume per hair quad.
#pragma once

#include <vector>

#include "accel/accel.h"
#include "core/volume.h"
#include "scalp/scalp.h"

namespace tressel::style {

/// The head's vertical cross-section as an ellipse revolved about the vertical
/// axis through `axis` (x, z used): centre height yc, horizontal semi-axis a,
/// vertical semi-axis b (METHOD §3, paper Fig. 2). World units.
struct Ellipse {
  Vec3 axis{0};
  float yc = 0, a = 1, b = 1;
};

/// Fits the ellipse to the head as seen from the projection centre: yc at the
/// centre, a the mean horizontal reach at that height, b the reach straight up.
Ellipse fit_ellipse(const accel::MeshQuery& head, const Vec3& center);

/// Parameters of the combed-down style. Lengths are arc lengths in world units.
struct StyleParams {
  float length_back = 1.6f;   ///< hair length at the back of the head
  float length_front = 0.6f;  ///< at the face; in between it blends with azimuth
  float clearance = 0.03f;    ///< the edge curves keep at least this distance from the head
};

/// The combed-down model curve for start direction `dir` (METHOD §3): two cubic
/// segments, C1 at the join, in the frame of the ellipse (root on the ellipse).
BezierChain model_curve(const Ellipse& e, const Vec3& dir, float length, float clearance);

/// Result of styling: one curly volume per hair quad of the scalp.
struct Styled {
  Ellipse ellipse;
  std::vector<CurlyVolume> volumes;
  std::vector<uint32_t> volume_quad;  ///< scalp quad of each volume
  std::vector<float> volume_area;     ///< scalp area of each volume's quad
};

/// Grows the combed-down style on every hair quad: the model curve at each
/// vertex, placed at the vertex and corrected so it stays outside the head.
Styled comb_down(const scalp::Scalp& scalp, const accel::MeshQuery& head,
                 const StyleParams& params);

}  // namespace tressel::style
