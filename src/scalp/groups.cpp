#include "scalp/groups.h"

#include <algorithm>
#include <map>
#include <set>

#include "core/error.h"

namespace tressel::scalp {

namespace {

using Edge = std::pair<uint32_t, uint32_t>;
Edge edge_key(uint32_t a, uint32_t b) {
  return a < b ? Edge{a, b} : Edge{b, a};
}

/// A placed quad: its local vertex index at array corner (0,0) of its cell and
/// the direction (+1/-1) in which the cell's corners (0,0),(0,1),(1,1),(1,0) follow.
struct Frame {
  int o = 0, dir = 1;
  int local(int k) const { return ((o + dir * k) % 4 + 4) % 4; }
};

int index_of(const std::array<uint32_t, 4>& q, uint32_t v) {
  for (int i = 0; i < 4; ++i)
    if (q[i] == v) return i;
  return -1;
}

/// One group's quads and their adjacency, with the steps of METHOD §3 that turn them
/// into a rectangular array, each throwing a located InputError when the group is not
/// one.
struct GroupTopology {
  const std::vector<std::array<uint32_t, 4>>& quads;
  const std::vector<uint32_t>& ids;
  const Describe& describe;
  const std::string G;  ///< "group 'name'", for messages
  size_t n;
  std::map<uint32_t, std::vector<size_t>> at_vertex;  ///< the group's quads at each vertex
  std::map<Edge, std::vector<size_t>> at_edge;        ///< the quads on each edge

  /// Step 1: the quads of the group at each vertex, and the edges between quads.
  GroupTopology(const std::string& name, const std::vector<std::array<uint32_t, 4>>& q,
                const std::vector<uint32_t>& i, const Describe& d)
      : quads(q), ids(i), describe(d), G("group '" + name + "'"), n(q.size()) {
    for (size_t k = 0; k < n; ++k)
      for (int e = 0; e < 4; ++e) {
        at_vertex[quads[k][e]].push_back(k);
        at_edge[edge_key(quads[k][e], quads[k][(e + 1) % 4])].push_back(k);
      }
    for (const auto& [e, list] : at_edge) {
      if (list.size() > 2)
        throw InputError(G + ": the edge between " + describe.vertex(e.first) + " and " +
                         describe.vertex(e.second) + " is shared by " +
                         std::to_string(list.size()) + " of its quads");
      if (list.size() == 2 && list[0] == list[1])
        throw InputError(G + ": " + describe.quad(ids[list[0]]) + " uses an edge twice");
    }
    {
      std::map<std::array<uint32_t, 4>, size_t> seen;
      for (size_t k = 0; k < n; ++k) {
        auto s = quads[k];
        std::sort(s.begin(), s.end());
        auto [it, fresh] = seen.emplace(s, k);
        if (!fresh)
          throw InputError(G + ": " + describe.quad(ids[k]) + " and " +
                           describe.quad(ids[it->second]) + " have the same vertices");
      }
    }
  }

  /// The quad across edge (a, b) from quad k, or -1.
  long neighbour(size_t k, uint32_t a, uint32_t b) const {
    auto it = at_edge.find(edge_key(a, b));
    if (it == at_edge.end()) return -1;
    for (size_t other : it->second)
      if (other != k) return long(other);
    return -1;
  }

  /// Connectivity: one piece.
  void check_one_piece() const {
    std::vector<int> piece(n, -1);
    int pieces = 0;
    for (size_t s = 0; s < n; ++s) {
      if (piece[s] >= 0) continue;
      if (pieces == 1)
        throw InputError(G + " is in more than one piece: " + describe.quad(ids[0]) + " and " +
                         describe.quad(ids[s]) + " are not connected through its quads");
      std::vector<size_t> stack{s};
      piece[s] = pieces;
      while (!stack.empty()) {
        size_t k = stack.back();
        stack.pop_back();
        for (int e = 0; e < 4; ++e) {
          long m = neighbour(k, quads[k][e], quads[k][(e + 1) % 4]);
          if (m >= 0 && piece[m] < 0) piece[m] = pieces, stack.push_back(size_t(m));
        }
      }
      ++pieces;
    }
  }

  /// Holes: the boundary edges (used by one quad) must form a single loop.
  void check_no_hole() const {
    std::map<uint32_t, std::vector<uint32_t>> boundary;
    for (const auto& [e, list] : at_edge)
      if (list.size() == 1)
        boundary[e.first].push_back(e.second), boundary[e.second].push_back(e.first);
    std::set<uint32_t> reached;
    std::vector<uint32_t> stack{boundary.begin()->first};
    reached.insert(stack[0]);
    while (!stack.empty()) {
      uint32_t v = stack.back();
      stack.pop_back();
      for (uint32_t w : boundary.at(v))
        if (reached.insert(w).second) stack.push_back(w);
    }
    if (reached.size() != boundary.size()) {
      // Report a vertex of the loop that is not the outline: the outline holds a corner.
      uint32_t other = 0;
      for (const auto& [v, nb] : boundary)
        if (!reached.count(v)) {
          other = v;
          break;
        }
      bool reached_has_corner = false;
      for (uint32_t v : reached) reached_has_corner |= at_vertex.at(v).size() == 1;
      uint32_t inner = reached_has_corner ? other : *reached.begin();
      throw InputError(G + " has a hole: its boundary through " + describe.vertex(inner) +
                       " is not part of its outline");
    }
  }

  /// Steps 2-3: classify the group's vertices by how many of their quads are in it; the
  /// four corners.
  std::vector<uint32_t> corners() const {
    std::vector<uint32_t> corners;
    for (const auto& [v, list] : at_vertex) {
      size_t c = list.size();
      if (c == 3 || c > 4)
        throw InputError(G + " is not a rectangular array: " + describe.vertex(v) + " has " +
                         std::to_string(c) +
                         " of its quads in the group (1 = corner, 2 = border, 4 = interior)");
      if (c == 1) corners.push_back(v);
    }
    if (corners.size() != 4)
      throw InputError(G + " is not a rectangular array: it has " + std::to_string(corners.size()) +
                       " corners (vertices with one of its quads), a rectangle has 4");
    return corners;
  }

  /// Steps 4-5: from a corner quad walk along one direction to the next corner (the
  /// first row), then row by row, each as long as the first; every quad placed.
  std::vector<std::vector<std::pair<size_t, Frame>>> walk_rows(uint32_t corner) const {
    const uint32_t a = corner;
    const size_t q0 = at_vertex.at(a)[0];
    std::vector<std::vector<std::pair<size_t, Frame>>> rows;
    std::vector<int> visited(n, 0);
    Frame f0{index_of(quads[q0], a), 1};
    auto walk_row = [&](size_t start, Frame f) {
      std::vector<std::pair<size_t, Frame>> row{{start, f}};
      ++visited[start];
      for (;;) {
        auto [k, fr] = row.back();
        uint32_t x = quads[k][fr.local(1)], y = quads[k][fr.local(2)];  // the +column edge
        long m = neighbour(k, x, y);
        if (m < 0) break;
        int ix = index_of(quads[m], x), iy = index_of(quads[m], y);
        Frame fm{ix, iy == (ix + 3) % 4 ? 1 : -1};
        if (visited[m]++)
          throw InputError(G + " is not a rectangular array: walking its row " +
                           std::to_string(rows.size()) + " comes back to " + describe.quad(ids[m]));
        row.push_back({size_t(m), fm});
      }
      return row;
    };
    rows.push_back(walk_row(q0, f0));
    // Step 5: row by row, each as long as the first.
    for (;;) {
      auto [k, fr] = rows.back().front();
      uint32_t x = quads[k][fr.local(3)], y = quads[k][fr.local(2)];  // the +row edge, (1,0)-(1,1)
      long m = neighbour(k, x, y);
      if (m < 0) break;
      int ix = index_of(quads[m], x), iy = index_of(quads[m], y);
      Frame fm{ix, iy == (ix + 1) % 4 ? 1 : -1};
      if (visited[m])
        throw InputError(G + " is not a rectangular array: its rows wrap around to " +
                         describe.quad(ids[m]));
      rows.push_back(walk_row(size_t(m), fm));
      if (rows.back().size() != rows[0].size())
        throw InputError(G + " is not a rectangular array: row " + std::to_string(rows.size() - 1) +
                         " (from " + describe.quad(ids[m]) + ") has " +
                         std::to_string(rows.back().size()) + " quads, row 0 has " +
                         std::to_string(rows[0].size()));
    }
    size_t placed = 0;
    for (const auto& r : rows) placed += r.size();
    if (placed != n)
      for (size_t k = 0; k < n; ++k)
        if (!visited[k])
          throw InputError(G + " is not a rectangular array: " + describe.quad(ids[k]) +
                           " is not reached by walking its rows");
    return rows;
  }

  /// Step 6: the (rows+1) x (cols+1) vertex array; every quad must agree with its
  /// neighbours.
  GroupArray vertex_array(const std::string& name,
                          const std::vector<std::vector<std::pair<size_t, Frame>>>& rows) const {
    GroupArray g;
    g.name = name;
    g.rows = int(rows.size());
    g.cols = int(rows[0].size());
    const int C = g.cols + 1;
    g.vertices.assign(size_t(g.rows + 1) * C, UINT32_MAX);
    g.quads.resize(size_t(g.rows) * g.cols);
    static const int corner_r[4] = {0, 0, 1, 1}, corner_c[4] = {0, 1, 1, 0};
    for (int r = 0; r < g.rows; ++r)
      for (int c = 0; c < g.cols; ++c) {
        auto [k, fr] = rows[r][c];
        g.quads[size_t(r) * g.cols + c] = ids[k];
        for (int kk = 0; kk < 4; ++kk) {
          uint32_t& slot = g.vertices[size_t(r + corner_r[kk]) * C + c + corner_c[kk]];
          uint32_t v = quads[k][fr.local(kk)];
          if (slot != UINT32_MAX && slot != v)
            throw InputError(G + " is not a rectangular array: " + describe.quad(ids[k]) +
                             " at row " + std::to_string(r) + ", column " + std::to_string(c) +
                             " disagrees with its neighbours on a shared vertex (" +
                             describe.vertex(v) + " vs " + describe.vertex(slot) + ")");
          slot = v;
        }
      }
    return g;
  }
};

}  // namespace

GroupArray reorganize(const std::string& name, const std::vector<std::array<uint32_t, 4>>& quads,
                      const std::vector<uint32_t>& ids, const Describe& describe) {
  TRESSEL_CHECK(quads.size() == ids.size(), "quads and ids differ in size");
  const std::string G = "group '" + name + "'";
  if (quads.empty()) throw InputError(G + " has no quads");
  for (size_t k = 0; k < quads.size(); ++k) {
    std::set<uint32_t> distinct(quads[k].begin(), quads[k].end());
    if (distinct.size() != 4)
      throw InputError(G + ": " + describe.quad(ids[k]) + " repeats a vertex");
  }
  GroupTopology topo(name, quads, ids, describe);
  topo.check_one_piece();
  topo.check_no_hole();
  return topo.vertex_array(name, topo.walk_rows(topo.corners()[0]));
}

void orient(GroupArray& g, const std::vector<Vec3>& P, const Vec3& center) {
  const int R = g.rows, Cq = g.cols;
  auto V = [&](int r, int c) { return P[g.vertex(r, c)]; };
  Vec3 mid = 0.25f * (V(0, 0) + V(0, Cq) + V(R, 0) + V(R, Cq));
  Vec3 n = glm::normalize(mid - center);
  // "Down" on the head: toward -Y, leaning toward the back so it stays defined on top.
  Vec3 down = Vec3(0, -1, -0.5f);
  down -= n * glm::dot(down, n);
  down = glm::normalize(down);
  Vec3 right = glm::cross(n, down);  // seen from outside with down pointing down, this points right

  // The 8 symmetries: (transpose?, flip rows?, flip columns?).
  struct Candidate {
    bool t, fr, fc;
  };
  float best = -INFINITY;
  Candidate pick{false, false, false};
  std::pair<uint32_t, uint32_t> best_tie{UINT32_MAX, UINT32_MAX};
  for (int s = 0; s < 8; ++s) {
    Candidate cd{bool(s & 4), bool(s & 2), bool(s & 1)};
    int nr = cd.t ? Cq : R, nc = cd.t ? R : Cq;
    auto map = [&](int r, int c) {  // new (r, c) -> old vertex
      if (cd.fr) r = nr - r;
      if (cd.fc) c = nc - c;
      return cd.t ? V(c, r) : V(r, c);
    };
    auto map_id = [&](int r, int c) {
      if (cd.fr) r = nr - r;
      if (cd.fc) c = nc - c;
      return cd.t ? g.vertex(c, r) : g.vertex(r, c);
    };
    Vec3 row_dir = (map(nr, 0) + map(nr, nc)) - (map(0, 0) + map(0, nc));
    Vec3 col_dir = (map(0, nc) + map(nr, nc)) - (map(0, 0) + map(nr, 0));
    float score = 0;
    if (glm::length(row_dir) > 0) score += glm::dot(glm::normalize(row_dir), down);
    if (glm::length(col_dir) > 0) score += glm::dot(glm::normalize(col_dir), right);
    std::pair<uint32_t, uint32_t> tie{map_id(0, 0), map_id(0, nc)};
    if (score > best + 1e-5f || (std::fabs(score - best) <= 1e-5f && tie < best_tie)) {
      best = std::max(best, score);
      pick = cd;
      best_tie = tie;
    }
  }
  GroupArray out;
  out.name = g.name;
  out.rows = pick.t ? Cq : R;
  out.cols = pick.t ? R : Cq;
  out.quads.resize(size_t(out.rows) * out.cols);
  out.vertices.resize(size_t(out.rows + 1) * (out.cols + 1));
  for (int r = 0; r <= out.rows; ++r)
    for (int c = 0; c <= out.cols; ++c) {
      int rr = pick.fr ? out.rows - r : r, cc = pick.fc ? out.cols - c : c;
      out.vertices[size_t(r) * (out.cols + 1) + c] = pick.t ? g.vertex(cc, rr) : g.vertex(rr, cc);
    }
  for (int r = 0; r < out.rows; ++r)
    for (int c = 0; c < out.cols; ++c) {
      // Quad cell (r, c) spans vertices (r..r+1, c..c+1); under a flip the cell index mirrors.
      int rr = pick.fr ? out.rows - 1 - r : r, cc = pick.fc ? out.cols - 1 - c : c;
      out.quads[size_t(r) * out.cols + c] = pick.t ? g.quad(cc, rr) : g.quad(rr, cc);
    }
  g = std::move(out);
}

}  // namespace tressel::scalp
