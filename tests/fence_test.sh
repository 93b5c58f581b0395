#!/usr/bin/env bash
# The module fences: every #include in src/ must stay inside the edges that
# CMakeLists.txt declares (written by CMake to fences.txt), each external
# library may be included only by a module that links it, and the table in
# docs/ARCHITECTURE.md must name the same direct dependencies.
# Usage: fence_test.sh BUILD_DIR/fences.txt SOURCE_DIR
set -uo pipefail
fences=$1
root=$2
[ -r "$fences" ] || { echo "fence_test: no $fences (configure with CMake first)"; exit 2; }

# 1. #include "module/..." and #include <library/...> in every file of src/.
includes=$(
  for dir in "$root"/src/*/; do
    m=$(basename "$dir")
    for f in "$dir"*.h "$dir"*.cpp "$dir"*.in; do
      [ -e "$f" ] || continue
      awk -v m="$m" -v f="${f#"$root"/}" '
        /^[ \t]*#[ \t]*include[ \t]*[<"]/ {
          s = $0; sub(/^[^<"]*[<"]/, "", s); sub(/[>"].*$/, "", s)
          print m, f ":" FNR, s
        }' "$f"
    done
  done
)
problems=$(awk -v table="$fences" '
  BEGIN {
    # External headers and the CMake target a module must link to include them.
    lib["embree3"] = "embree"; lib["epoxy"] = "PkgConfig::EPOXY"
    lib["OpenImageIO"] = "PkgConfig::OIIO"; lib["OpenEXR"] = "PkgConfig::OIIO"
    lib["Imath"] = "PkgConfig::OIIO"; lib["nlohmann"] = "nlohmann_json::nlohmann_json"
    lib["tiny_obj_loader.h"] = "tinyobjloader::tinyobjloader"; lib["CLI"] = "CLI11::CLI11"
    lib["tbb"] = "TBB::tbb"
    while ((getline line < table) > 0) {
      split(line, part, "|")
      split(part[1], head, ":")
      m = head[1]; module[m] = 1
      n = split(head[2], a, " ")
      for (i = 1; i <= n; ++i) allowed[m, a[i]] = 1
      list[m] = head[2]
      n = split(part[4], a, " ")
      for (i = 1; i <= n; ++i) links[m, a[i]] = 1
    }
  }
  {
    m = $1; where = $2; inc = $3
    split(inc, p, "/"); top = p[1]
    if (top in module) {
      if (!((m, top) in allowed))
        print where ": includes " inc ", but " m " may include only:" list[m] " (CMakeLists.txt)"
    } else if (top in lib) {
      if (!((m, lib[top]) in links))
        print where ": includes " inc ", but only modules linking " lib[top] " may"
    }
  }' <<<"$includes")

# 2. docs/ARCHITECTURE.md: one row per module whose second column names exactly
# the modules it declares (DEPENDS and PRIVATE).
doc="$root/docs/ARCHITECTURE.md"
problems+=$(awk -v table="$fences" '
  BEGIN {
    while ((getline line < table) > 0) {
      split(line, part, "|"); split(part[1], head, ":"); m = head[1]
      want[m] = " " part[2] " " part[3] " "; gsub(/ +/, " ", want[m])
    }
  }
  /^\| `[a-z]+` \|/ {
    m = $0; sub(/^\| `/, "", m); sub(/`.*$/, "", m)
    if (!(m in want)) { print FILENAME ":" FNR ": module `" m "` is not in CMakeLists.txt"; next }
    seen[m] = 1
    split($0, col, "|"); deps = col[3]
    got = " "
    n = split(want[m], w, " ")
    for (i = 1; i <= n; ++i) if (deps !~ ("(^|[^a-z])" w[i] "([^a-z]|$)"))
      print FILENAME ":" FNR ": `" m "` depends on " w[i] " (CMakeLists.txt), the table does not say so"
    gsub(/\([^)]*\)/, "", deps)
    n = split(deps, d, /[^a-z]+/)
    for (i = 1; i <= n; ++i) if ((d[i] in want) && index(want[m], " " d[i] " ") == 0)
      print FILENAME ":" FNR ": the table says `" m "` depends on " d[i] ", CMakeLists.txt does not"
  }
  END { for (m in want) if (!(m in seen)) print FILENAME ": no row for module `" m "`" }
' "$doc")

if [ -n "$problems" ]; then
  echo "$problems"
  echo "fence_test: FAILED ($(grep -c . <<<"$problems") problems)"
  exit 1
fi
echo "fence_test: $(grep -c . <<<"$includes") includes in src/ keep to the fences in $fences"
