#include "scene/validate.h"

#include <sys/stat.h>

#include <algorithm>
#include <fstream>
#include <set>
#include <sstream>
#include <tuple>

#include "core/error.h"
#include "scene/json_reader.h"
#include "scene/model.h"

namespace tressel::scene {

namespace {

/// The `g` names of an OBJ, in order of first appearance (NoHair and ungrouped left out).
std::vector<std::string> obj_groups(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::string> names;
  std::string line;
  while (std::getline(in, line)) {
    if (line.size() < 2 || line[0] != 'g' || (line[1] != ' ' && line[1] != '\t')) continue;
    std::istringstream ss(line.substr(1));
    std::string name;
    ss >> name;
    if (name.empty() || name == "NoHair" || name == "ungrouped") continue;
    if (std::find(names.begin(), names.end(), name) == names.end()) names.push_back(name);
  }
  return names;
}

/// "" if the layout fits an n x n grid per face without overlaps, else the first problem.
std::string layout_problem(const std::vector<scalp::LayoutGroup>& layout, int n) {
  std::set<std::tuple<int, int, int>> taken;
  for (const auto& g : layout)
    for (const auto& r : g.rects) {
      if (r.i0 > r.i1 || r.j0 > r.j1 || r.i0 < 0 || r.j0 < 0 || r.i1 >= n || r.j1 >= n)
        return "group '" + g.name + "' does not fit the grid";
      for (int i = r.i0; i <= r.i1; ++i)
        for (int j = r.j0; j <= r.j1; ++j)
          if (!taken.insert({r.face, i, j}).second)
            return "group '" + g.name + "' overlaps another";
    }
  return "";
}

/// Checks that a file the scene names exists and is a regular file.
void check_file(ReadContext& ctx, const std::string& key, const std::string& path,
                const std::string& what) {
  struct stat st;
  if (stat(path.c_str(), &st) != 0)
    ctx.problem(key, what + " " + path + " does not exist");
  else if (!S_ISREG(st.st_mode))
    ctx.problem(key, what + " " + path + " is not a file");
}

/// Reports `path` if `name` is not one of `names`.
void check_name(ReadContext& ctx, const std::vector<std::string>& names, const std::string& path,
                const std::string& name) {
  if (std::find(names.begin(), names.end(), name) != names.end()) return;
  std::string list;
  for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
  ctx.problem(path, "names group '" + name + "', which does not exist (groups: " + list + ")");
}

/// Checks every group name the style uses against the scalp's groups.
void check_style_names(ReadContext& ctx, const style::StyleParams& st,
                       const std::vector<std::string>& names) {
  auto check = [&](const std::string& path, const std::string& name) {
    check_name(ctx, names, path, name);
  };
  auto check_list = [&](const std::string& path, const std::vector<std::string>& groups) {
    for (size_t i = 0; i < groups.size(); ++i)
      check(path + "/groups/" + std::to_string(i), groups[i]);
  };
  for (const auto& [name, gs] : st.groups) check("/style/groups/" + name, name);
  for (size_t k = 0; k < st.whorls.size(); ++k)
    check_list("/style/whorls/" + std::to_string(k), st.whorls[k].groups);
  for (size_t k = 0; k < st.cuts.size(); ++k)
    check_list("/style/cuts/" + std::to_string(k), st.cuts[k].groups);
  for (size_t k = 0; k < st.sideburns.size(); ++k)
    check_list("/style/sideburns/" + std::to_string(k), st.sideburns[k].groups);
  for (size_t k = 0; k < st.tip_curls.size(); ++k)
    check_list("/style/tip_curls/" + std::to_string(k), st.tip_curls[k].groups);
  for (const char* kind : {"partings", "lifts"}) {
    const auto& pairs = std::string(kind) == "partings" ? st.partings : st.lifts;
    for (size_t k = 0; k < pairs.size(); ++k) {
      std::string p = std::string("/style/") + kind + "/" + std::to_string(k);
      check(p + "/left", pairs[k].left);
      check(p + "/right", pairs[k].right);
    }
  }
}

/// A scalp OBJ without `g` lines has no groups at all: say so once.
void check_obj_groups(ReadContext& ctx, const Scene& sc) {
  if (!obj_groups(sc.scalp.obj).empty()) return;
  ctx.problem("/scalp/obj", "the scalp OBJ " + sc.scalp.obj +
                                " has no groups (no `g` lines), so no style group exists: write "
                                "one with `tressel scalp -o` and regroup it there");
}

/// Checks the layout's rectangles against the subdivision.
void check_layout(ReadContext& ctx, const Scene& sc) {
  const int n = sc.scalp.subdivisions;
  if (sc.scalp.default_groups) {
    if (!layout_problem(scalp::default_layout(n), n).empty())
      ctx.problem("/scalp/subdivisions",
                  "the default layout of 20 groups needs at least n = " +
                      std::to_string(default_layout_min_subdivisions(n)) + " (got " +
                      std::to_string(n) + "); give /scalp/groups of your own for a coarser scalp");
    return;
  }
  for (size_t g = 0; g < sc.scalp.groups.size(); ++g)
    for (size_t k = 0; k < sc.scalp.groups[g].rects.size(); ++k) {
      const scalp::LayoutRect& r = sc.scalp.groups[g].rects[k];
      std::string p = "/scalp/groups/" + std::to_string(g) + "/rects/" + std::to_string(k);
      for (auto [key, hi] : {std::pair<const char*, int>{"i", r.i1}, {"j", r.j1}})
        if (hi >= n)
          ctx.problem(p + "/" + key,
                      "cell " + std::to_string(hi) +
                          " is outside the grid of /scalp/subdivisions n = " + std::to_string(n) +
                          " (cells 0.." + std::to_string(n - 1) + ")");
    }
}

}  // namespace

int default_layout_min_subdivisions(int n) {
  n = std::max(n, 1);
  while (n < 256 && !layout_problem(scalp::default_layout(n), n).empty()) ++n;
  return n;
}

std::vector<std::string> validation_problems(const Scene& sc) {
  ReadContext ctx;
  ctx.name = sc.source;
  ctx.positions = sc.positions;
  const std::string bounds =
      pixel_bounds_problem(sc.render.pixel_bounds, sc.render.width, sc.render.height);
  if (!bounds.empty()) ctx.problem("/render/pixel_bounds", bounds);
  if (sc.head.source == HeadSource::obj)
    check_file(ctx, "/head/path", resolve_path(sc, sc.head.path), "head OBJ");
  if (!sc.hair_file.path.empty()) check_file(ctx, "/hair/path", sc.hair_file.path, "hair file");
  if (!sc.hair_file.path.empty()) return ctx.problems;  // no scalp, no style
  if (!sc.scalp.obj.empty()) {
    check_file(ctx, "/scalp/obj", sc.scalp.obj, "scalp OBJ");
    if (ctx.problems.empty()) check_obj_groups(ctx, sc);
    return ctx.problems;
  }
  check_layout(ctx, sc);
  if (!ctx.problems.empty()) return ctx.problems;
  std::vector<std::string> names;
  const auto layout =
      sc.scalp.default_groups ? scalp::default_layout(sc.scalp.subdivisions) : sc.scalp.groups;
  for (const auto& g : layout) names.push_back(g.name);
  for (size_t i = 0; i < sc.scalp.no_hair.groups.size(); ++i)
    check_name(ctx, names, "/scalp/no_hair/groups/" + std::to_string(i),
               sc.scalp.no_hair.groups[i]);
  return ctx.problems;
}

void validate(const Scene& sc) {
  auto problems = validation_problems(sc);
  if (!problems.empty()) throw InputError(problems);
}

void validate_style_names(const Scene& sc, const std::vector<std::string>& groups) {
  ReadContext ctx;
  ctx.name = sc.source;
  ctx.positions = sc.positions;
  check_style_names(ctx, sc.style, groups);
  if (!ctx.problems.empty()) throw InputError(ctx.problems);
}

std::vector<std::string> locate(const Scene& sc, const std::vector<std::string>& problems) {
  ReadContext ctx;
  ctx.name = sc.source;
  ctx.positions = sc.positions;
  std::vector<std::string> out;
  for (const std::string& p : problems) {
    // "style: /style/cuts/0: ..." -> "file:line:col: /style/cuts/0: ..."
    auto slash = p.find(": /");
    if (slash == std::string::npos || slash > 16) {
      out.push_back(p);
      continue;
    }
    std::string rest = p.substr(slash + 2);
    std::string path = rest.substr(0, rest.find_first_of(": "));
    out.push_back(ctx.where(path) + ": " + rest);
  }
  return out;
}

}  // namespace tressel::scene
