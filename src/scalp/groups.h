// Scalp groups (METHOD §2.3-§2.4): named rectangular arrays of scalp quads,
// recovered from unordered quad lists by the six-step reorganization, oriented
// by a documented convention so that style operations can name corners.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "core/math.h"

namespace tressel::scalp {

/// A group as a rectangular array. quads[r * cols + c] is the quad in row r,
/// column c; vertices[r * (cols + 1) + c] the array vertex at (r, c).
///
/// Orientation (fixed for every group, whatever order its quads came in):
/// seen from outside the head with "down" pointing down the head (toward -Y;
/// on top of the head, toward the back, -Z), row 0 is the upper edge and rows
/// run downward, column 0 is on the viewer's left and columns run to the
/// viewer's right. So vertex (0,0) is the upper-left corner seen from
/// outside: on the forehead that is the head's right side (-X), on the back of
/// the head the head's left (+X).
struct GroupArray {
  std::string name;
  int rows = 0, cols = 0;
  std::vector<uint32_t> quads;
  std::vector<uint32_t> vertices;

  uint32_t quad(int r, int c) const { return quads[size_t(r) * cols + c]; }
  uint32_t vertex(int r, int c) const { return vertices[size_t(r) * (cols + 1) + c]; }
};

/// How to name quads and vertices in messages (e.g. "quad 12 (face +Y, cell 3,4)").
struct Describe {
  std::function<std::string(uint32_t)> quad = [](uint32_t q) {
    return "quad " + std::to_string(q);
  };
  std::function<std::string(uint32_t)> vertex = [](uint32_t v) {
    return "vertex " + std::to_string(v);
  };
};

/// METHOD §2.3: turns an unordered list of quads (4 vertex indices each, in
/// either winding) into a rectangular array, or throws InputError naming the
/// group and the offending vertex, quad or row: two pieces, a hole, a vertex
/// with 3 (or more than 4) of its quads in the group, a corner count other
/// than 4, rows of different length, or quads that disagree on a shared vertex.
/// `quad_ids` are the indices reported for the quads (and stored in the array).
GroupArray reorganize(const std::string& name, const std::vector<std::array<uint32_t, 4>>& quads,
                      const std::vector<uint32_t>& quad_ids, const Describe& describe = {});

/// Applies the documented orientation: of the 8 symmetries of the array, the
/// one whose rows best run "down" and whose columns best run "right" seen from
/// outside, judged at the group's centre relative to `center`. Ties are broken
/// by the smallest vertex index at (0,0), then at (0,cols).
void orient(GroupArray& g, const std::vector<Vec3>& positions, const Vec3& center);

}  // namespace tressel::scalp
