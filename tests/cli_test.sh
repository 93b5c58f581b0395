#!/usr/bin/env bash
# CLI behaviour: exit codes, messages, and never a partial output file.
# Usage: cli_test.sh path/to/tressel
set -u
tressel=$1
src=$(cd "$(dirname "$0")/.." && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
. "$(dirname "$0")/harness.sh"

"$tressel" --version | grep -q '^tressel [0-9]'; check "--version prints the version" $?
"$tressel" --help | grep -q 'render'; check "--help lists render" $?

"$tressel" render --spp 0 -o "$work/a.exr" 2>"$work/err"; rc=$?
[ $rc -ne 0 ] && grep -q 'spp' "$work/err"; check "--spp 0 is rejected naming the option" $?
[ ! -e "$work/a.exr" ]; check "no output after a bad option" $?

"$tressel" render "$src/tests/bad_input/fov_out_of_range.json" -o "$work/b.exr" 2>"$work/err"; rc=$?
[ $rc -eq 1 ] && grep -q 'fov_out_of_range.json:4:14: /camera/fov_y' "$work/err"; check "bad scene: exit 1 with file:line:col and key path" $?
[ -z "$(ls -A "$work" | grep -v err)" ]; check "bad scene leaves no file" $?

"$tressel" render -o "$work/missing/dir/c.exr" 2>"$work/err"; rc=$?
[ $rc -eq 1 ] && grep -q 'does not exist' "$work/err"; check "missing output directory is reported before rendering" $?

"$tressel" render -o "$work/c.png" 2>"$work/err"; rc=$?
[ $rc -eq 1 ] && grep -q 'must end in .exr' "$work/err"; check "non-EXR output is rejected" $?

"$tressel" render "$work/nonexistent.json" 2>"$work/err"; rc=$?
[ $rc -ne 0 ] && grep -q 'nonexistent.json' "$work/err"; check "missing scene file is reported" $?

cat >"$work/obj.json" <<JSON
{ "head": { "source": "obj", "path": "$src/tests/bad_input/obj_bad_number.obj" } }
JSON
"$tressel" render "$work/obj.json" -o "$work/d.exr" 2>"$work/err"; rc=$?
[ $rc -eq 1 ] && grep -q 'obj_bad_number.obj:4:' "$work/err"; check "bad OBJ head: exit 1 with file:line" $?

"$tressel" default-scene >"$work/default.json"; check "default-scene prints" $?
"$tressel" render "$work/default.json" --width 48 --height 40 --spp 1 --threads 2 -o "$work/out.exr" >"$work/stats" 2>"$work/progress"; rc=$?
check "render of the printed default scene succeeds" $rc
[ -s "$work/out.exr" ] && [ -s "$work/out.png" ]; check "EXR and PNG preview written" $?
grep -q 'rendering: 100%' "$work/progress"; check "progress line on stderr" $?
grep -q 'Mrays/s' "$work/stats" && grep -q 'BVH build' "$work/stats" && grep -q 'hairs' "$work/stats"; check "stats block" $?
[ -z "$(ls -A "$work" | grep '\.tmp')" ]; check "no temporary files left" $?

"$tressel" render "$work/default.json" --width 40 --height 40 --spp 2 --threads 1 -q --no-preview -o "$work/t1.exr" &&
  "$tressel" render "$work/default.json" --width 40 --height 40 --spp 2 --threads 2 -q --no-preview -o "$work/t2.exr" &&
  cmp -s "$work/t1.exr" "$work/t2.exr"; check "the same scene gives byte-identical EXR files on 1 and 2 threads" $?
"$tressel" info | grep -q 'curly volumes'; check "info prints counts" $?
cat >"$work/fit.json" <<JSON
{ "head": { "source": "obj", "path": "$src/data/heads/lee_perry_smith.obj", "fit": "auto" }, "hair": { "count": 200 } }
JSON
"$tressel" info "$work/fit.json" >"$work/fit.txt" 2>"$work/err"; rc=$?
[ $rc -eq 0 ] && grep -q 'head fit        up +Y (inferred), forward +Z (inferred), 0.1 mesh units per scene unit (inferred: metres)' "$work/fit.txt"; check "info prints what head.fit found" $?
echo "{ $(grep -A1 'to freeze it' "$work/fit.txt" | tail -1), \"hair\": { \"count\": 200 } }" >"$work/frozen.json"
"$tressel" info "$work/frozen.json" >"$work/frozen.txt" 2>"$work/err"; rc=$?
[ $rc -eq 0 ] && diff <(grep -v -e '^scene' -e '^head fit' -e '^  cranium' -e 'to freeze' -e '"head"' "$work/fit.txt") <(grep -v '^scene' "$work/frozen.txt") >/dev/null; check "the head object info prints freezes the fit" $?

"$tressel" info | grep -qE 'top_front_left +10 x 10'; check "info prints rows x cols per group" $?

# The scalp round trip a user makes through a modeling tool.
"$tressel" scalp -o "$work/scalp.obj" >/dev/null; check "scalp writes an OBJ" $?
grep -q '^g crown_left$' "$work/scalp.obj" && grep -q '^g NoHair$' "$work/scalp.obj"; check "scalp OBJ has groups and NoHair" $?
cat >"$work/edited.json" <<JSON
{ "scalp": { "obj": "scalp.obj" }, "render": { "width": 32, "height": 32, "spp": 1 } }
JSON
"$tressel" render "$work/edited.json" -q -o "$work/edited.exr"; check "render with groups read from the scalp OBJ" $?
# Break a group: move one of crown_left's faces to crown_right.
awk 'BEGIN{n=0} /^g crown_left$/ && n==0 {print; getline; print "g crown_right"; print; print "g crown_left"; n=1; next} {print}' \
  "$work/scalp.obj" >"$work/broken.obj"
cat >"$work/broken.json" <<JSON
{ "scalp": { "obj": "broken.obj" } }
JSON
"$tressel" render "$work/broken.json" -q -o "$work/broken.exr" 2>"$work/err"; rc=$?
[ $rc -eq 1 ] && grep -q "group 'crown_left'" "$work/err" && grep -q "group 'crown_right'" "$work/err"; check "a regrouped OBJ that breaks two arrays names both groups" $?
[ ! -e "$work/broken.exr" ]; check "no output after a bad scalp OBJ" $?

# Interchange: export, then render the exported cyHair file as hair made elsewhere.
echo '{ "hair": { "count": 2000 } }' >"$work/small.json"
"$tressel" export "$work/small.json" -o "$work/h.hair" >/dev/null; check "export .hair" $?
for ext in usda ply txt pbrt volumes.obj texels.obj head.obj; do
  "$tressel" export "$work/small.json" -o "$work/h.$ext" >/dev/null && [ -s "$work/h.$ext" ]; check "export .$ext" $?
done
cat >"$work/fromfile.json" <<JSON
{ "hair": { "source": "file", "path": "h.hair" }, "render": { "width": 32, "height": 32, "spp": 1, "curve_splits": 1 } }
JSON
"$tressel" render "$work/fromfile.json" -o "$work/fromfile.exr" >"$work/stats" 2>/dev/null; check "render hair read from a .hair file" $?
grep -q 'hairs           2000' "$work/stats"; check "all 2000 hairs read back" $?
"$tressel" export "$work/small.json" -o "$work/h.abc" 2>"$work/err"; rc=$?
[ $rc -eq 1 ] && grep -q 'unknown format' "$work/err"; check "unknown export format is rejected" $?
head -c 100 "$work/h.hair" >"$work/short.hair"
sed 's/h.hair/short.hair/' "$work/fromfile.json" >"$work/short.json"
"$tressel" render "$work/short.json" -o "$work/short.exr" 2>"$work/err"; rc=$?
[ $rc -eq 1 ] && grep -q 'short.hair: truncated' "$work/err" && [ ! -e "$work/short.exr" ]; check "a truncated .hair file fails with its message" $?

# Render modes: texels and the raster reference, and what they refuse.
"$tressel" render --mode texels --width 40 --height 40 --spp 1 -o "$work/tx.exr" >"$work/stats" 2>"$work/progress"; rc=$?
[ $rc -eq 0 ] && [ -s "$work/tx.exr" ] && grep -q 'straight texels' "$work/stats" && grep -q 'mode texels' "$work/stats" &&
  grep -q 'light cache .* texels read, so filled' "$work/stats" && grep -q 'skin cache' "$work/stats" &&
  grep -q 'skin shadow cache: 100%' "$work/progress" && grep -q 'rendering texels: 100%' "$work/progress"; check "--mode texels renders with progress and texel stats" $?
"$tressel" render --mode raster --width 40 --height 40 --spp 16 -o "$work/ra.exr" >"$work/stats" 2>"$work/progress"; rc=$?
[ $rc -eq 0 ] && [ -s "$work/ra.exr" ] && grep -q '16 samples = 4x multisampling x 4 jittered passes' "$work/stats" &&
  grep -q 'rasterizing: 100%' "$work/progress"; check "--mode raster renders 16 samples as 4x MSAA x 4 passes" $?
grep -q 'raster reference draws no shadows' "$work/progress"; check "raster with shadows on says they are not drawn" $?
"$tressel" render --mode paint -o "$work/p.exr" 2>"$work/err"; rc=$?
[ $rc -eq 1 ] && grep -q 'must be strands, texels, raster or auto' "$work/err" && [ ! -e "$work/p.exr" ]; check "unknown --mode is rejected" $?
sed 's/"spp": 1,/"spp": 1, "mode": "texels",/' "$work/fromfile.json" >"$work/fromfile_texels.json"
"$tressel" render "$work/fromfile_texels.json" -o "$work/ft.exr" 2>"$work/err"; rc=$?
[ $rc -eq 1 ] && grep -q '/render/mode: "texels" needs curly volumes' "$work/err" && [ ! -e "$work/ft.exr" ]; check "texels of a hair file: clear error, no output" $?
__EGL_VENDOR_LIBRARY_FILENAMES=/nonexistent.json "$tressel" render --mode raster --width 16 --height 16 -o "$work/nogl.exr" 2>"$work/err"; rc=$?
[ $rc -eq 3 ] && grep -q 'OpenGL: EGL' "$work/err" && [ ! -e "$work/nogl.exr" ]; check "no EGL: exit 3 with the reason, no output" $?
LIBGL_DRIVERS_PATH=/nonexistent EGL_LOG_LEVEL=fatal "$tressel" render --mode raster --width 16 --height 16 -o "$work/nodrv.exr" 2>"$work/err"; rc=$?
[ $rc -eq 3 ] && grep -q 'OpenGL: eglInitialize failed' "$work/err" && [ ! -e "$work/nodrv.exr" ]; check "no GL driver: exit 3 with the reason, no output" $?

# Image comparison for scripts: equal images pass, different ones fail the given limits.
g=$src/tests/golden
"$tressel" diff "$g/short_hair_small/reference.exr" "$g/short_hair_small/reference.exr" --fail-rmse 0 >/dev/null; check "diff of an image with itself passes" $?
"$tressel" diff "$g/short_hair_small/reference.exr" "$g/long_hair_small/reference.exr" --fail-rmse 0.01 -o "$work/d.exr" >"$work/out"; rc=$?
[ $rc -eq 4 ] && grep -q 'RMSE' "$work/out" && grep -q 'FAIL' "$work/out" && [ -s "$work/d.exr" ]; check "diff beyond the limit exits 4 and writes the difference" $?
"$tressel" diff "$g/short_hair_small/reference.exr" "$work/small.json" 2>"$work/err"; rc=$?
[ $rc -ne 0 ] && [ $rc -ne 4 ]; check "diff of a non-image is an error" $?

# Issue 13: outputs are checked before any work, never overwrite an input, and
# are all or nothing.
noleft() {  # no file matching $1 under $work
  [ -z "$(find "$work" -name "$1" -print -quit)" ]
}
"$tressel" export "$work/small.json" -o "$work/nodir/out.ply" 2>"$work/err"; rc=$?
[ $rc -eq 1 ] && grep -q "output $work/nodir/out.ply: directory $work/nodir does not exist" "$work/err" &&
  ! grep -q modeling "$work/err"; check "export into a missing directory: exit 1 before modeling" $?
"$tressel" scalp -o "$work/nodir/s.obj" 2>"$work/err"; rc=$?
[ $rc -eq 1 ] && grep -q 'does not exist' "$work/err"; check "scalp into a missing directory: exit 1" $?
"$tressel" diff "$g/short_hair_small/reference.exr" "$g/short_hair_small/reference.exr" -o "$work/nodir/d.exr" 2>"$work/err"; rc=$?
[ $rc -eq 1 ] && grep -q 'does not exist' "$work/err"; check "diff -o into a missing directory: exit 1" $?
"$tressel" export "$work/small.json" -o "$work" 2>"$work/err"; rc=$?
[ $rc -ne 0 ] && [ $rc -ne 3 ]; check "export onto a directory is refused" $?

mkdir "$work/pngdir" "$work/pngdir/out.png"
"$tressel" render --width 16 --height 16 --spp 1 -q -o "$work/pngdir/out.exr" 2>"$work/err"; rc=$?
[ $rc -eq 1 ] && grep -q "output $work/pngdir/out.png: is a directory" "$work/err" && [ ! -e "$work/pngdir/out.exr" ] &&
  [ -z "$(ls -A "$work/pngdir" | grep -v '^out.png$')" ]; check "render whose PNG path is a directory: exit 1, no EXR left" $?
"$tressel" render --width 16 --height 16 --spp 1 -q -o "$work/.exr" 2>"$work/err"; rc=$?
[ $rc -eq 1 ] && grep -q 'needs a file name before .exr' "$work/err" && [ ! -e "$work/.exr" ] && [ ! -e "$work/.png" ]; check "-o .exr (a hidden file) is refused" $?
echo '{ "output": { "path": ".exr" } }' >"$work/hidden.json"
"$tressel" render "$work/hidden.json" 2>"$work/err"; rc=$?
[ $rc -eq 1 ] && grep -q 'hidden.json:1:23: /output/path: needs a file name before .exr (got ".exr")' "$work/err"; check "output.path .exr is refused with its location" $?

cp "$g/short_hair_small/reference.exr" "$work/a.exr"
cp "$work/a.exr" "$work/a_copy.exr"
"$tressel" diff "$work/a.exr" "$work/a.exr" -o "$work/a.exr" 2>"$work/err"; rc=$?
[ $rc -eq 1 ] && grep -q 'is the first image' "$work/err" && cmp -s "$work/a.exr" "$work/a_copy.exr"; check "diff -o onto its input is refused, the input unchanged" $?
"$tressel" diff "$work/a.exr" "$work/a.exr" -o "$work/./../$(basename "$work")/a.exr" 2>"$work/err"; rc=$?
[ $rc -eq 1 ] && grep -q 'refusing to overwrite an input' "$work/err"; check "the same through ./ and .. is refused" $?
ln -s "$work/a.exr" "$work/link.exr"
"$tressel" diff "$work/a.exr" "$work/a_copy.exr" -o "$work/link.exr" 2>"$work/err"; rc=$?
[ $rc -eq 1 ] && grep -q 'refusing to overwrite an input' "$work/err" && cmp -s "$work/a.exr" "$work/a_copy.exr"; check "the same through a link is refused" $?
echo '{ "render": { "width": 16, "height": 16, "spp": 1 } }' >"$work/s.exr"
cp "$work/s.exr" "$work/s_copy"
"$tressel" render "$work/s.exr" -q -o "$work/s.exr" 2>"$work/err"; rc=$?
[ $rc -eq 1 ] && grep -q 'is the scene file' "$work/err" && cmp -s "$work/s.exr" "$work/s_copy"; check "render -o onto its scene file is refused" $?
cp "$work/s.exr" "$work/s.hair"
"$tressel" export "$work/s.hair" -o "$work/s.hair" 2>"$work/err"; rc=$?
[ $rc -eq 1 ] && grep -q 'is the scene file' "$work/err" && cmp -s "$work/s.hair" "$work/s_copy"; check "export -o onto its scene file is refused" $?
cp "$work/s.exr" "$work/s.obj"
"$tressel" scalp "$work/s.obj" -o "$work/s.obj" 2>"$work/err"; rc=$?
[ $rc -eq 1 ] && grep -q 'is the scene file' "$work/err" && cmp -s "$work/s.obj" "$work/s_copy"; check "scalp -o onto its scene file is refused" $?
cat >"$work/uses_hair.json" <<JSON
{ "hair": { "source": "file", "path": "h.hair" } }
JSON
"$tressel" export "$work/uses_hair.json" -o "$work/h.hair" 2>"$work/err"; rc=$?
[ $rc -eq 1 ] && grep -q 'is the hair file (/hair/path)' "$work/err"; check "export -o onto the scene's hair file is refused" $?

# diff fails by default beyond its default threshold (no pixel over 0.02).
"$tressel" render "$work/default.json" --width 24 --height 24 --spp 1 -q --no-preview -o "$work/full.exr" 2>/dev/null
"$tressel" diff "$work/full.exr" "$work/full.exr" >/dev/null; check "diff of an image with itself passes by default" $?
"$tressel" diff "$g/short_hair_small/reference.exr" "$g/long_hair_small/reference.exr" >"$work/out"; rc=$?
[ $rc -eq 4 ] && grep -q 'differ by more than 0.02 (the default limit: none may' "$work/out"; check "diff of different images fails by default" $?
"$tressel" diff "$g/short_hair_small/reference.exr" "$g/long_hair_small/reference.exr" --fail-fraction 1 >/dev/null; check "--fail-fraction loosens the default" $?
# diff --tiles: issue 12's criterion (blurred, tile by tile); with --tiles the default limit is no tile over 0.03.
"$tressel" diff "$g/short_hair_small/reference.exr" "$g/short_hair_small/reference.exr" --blur 1.5 --tiles 8 >"$work/out"; rc=$?
[ $rc -eq 0 ] && grep -q 'tiles 8 x 8 px  0 of [1-9][0-9]* with a mean |a - b| over 0.03; worst 0.0000' "$work/out"; check "diff --tiles of an image with itself: no tile over" $?
"$tressel" diff "$g/short_hair_small/reference.exr" "$g/long_hair_small/reference.exr" --blur 1.5 --tiles 8 >"$work/out"; rc=$?
[ $rc -eq 4 ] && grep -q 'tiles differ by more than 0.03 (at most 0 may' "$work/out"; check "diff --tiles of different images fails by default" $?
"$tressel" diff "$g/short_hair_small/reference.exr" "$g/long_hair_small/reference.exr" --tiles 8 --fail-rmse 1 >"$work/out"; rc=$?
[ $rc -eq 4 ] && grep -q 'tiles differ by more than 0.03' "$work/out"; check "diff --tiles keeps its limit beside --fail-rmse" $?
"$tressel" diff "$g/short_hair_small/reference.exr" "$g/long_hair_small/reference.exr" --tiles 8 --fail-tiles 100000 >/dev/null; check "--fail-tiles loosens the default (and the pixel limit is not applied)" $?
"$tressel" diff "$g/short_hair_small/reference.exr" "$g/long_hair_small/reference.exr" --tiles 8 --tile-threshold 1e6 >/dev/null; check "--tile-threshold loosens the default" $?
"$tressel" diff "$g/short_hair_small/reference.exr" "$g/short_hair_small/reference.exr" --tiles 16384 2>"$work/err"; rc=$?
[ $rc -eq 1 ] && grep -q 'diff --tiles 16384: larger than the images' "$work/err"; check "diff --tiles larger than the images is an error" $?
"$tressel" diff "$g/short_hair_small/reference.exr" "$g/short_hair_small/reference.exr" --fail-tiles 1 2>"$work/err"; rc=$?
[ $rc -ge 2 ] && [ $rc -ne 4 ] && grep -q -- '--fail-tiles requires --tiles' "$work/err"; check "diff --fail-tiles without --tiles is rejected" $?
"$tressel" diff "$g/short_hair_small/reference.exr" "$g/short_hair_small/reference.exr" --tiles 7 >"$work/out"; rc=$?
[ $rc -eq 0 ] && grep -q 'tiles 7 x 7 px  0 of 529 ' "$work/out"; check "diff --tiles counts the clipped tiles at the edges (160 px in 7 px tiles: 23 x 23)" $?
"$tressel" diff "$g/short_hair_small/reference.exr" "$g/long_hair_small/reference.exr" --blur 1.5 --tiles 8 --list-tiles >"$work/out"; rc=$?
over=$(sed -n 's/.*tiles 8 x 8 px  \([0-9]*\) of .*/\1/p' "$work/out")
[ $rc -eq 4 ] && [ "${over:-0}" -gt 0 ] && [ "$(grep -c '^    tile at (' "$work/out")" -eq "$over" ]; check "diff --list-tiles prints every tile over the threshold" $?
"$tressel" diff "$g/short_hair_small/reference.exr" "$g/short_hair_small/reference.exr" --list-tiles 2>"$work/err"; rc=$?
[ $rc -ge 2 ] && [ $rc -ne 4 ] && grep -q -- '--list-tiles requires --tiles' "$work/err"; check "diff --list-tiles without --tiles is rejected" $?
oiiotool --create 16x16 1 -o "$work/grey.exr" && "$tressel" diff "$work/grey.exr" "$work/grey.exr" --tiles 8 2>"$work/err"; rc=$?
[ $rc -eq 1 ] && grep -q 'diff --tiles compares R, G and B: .*grey.exr has 1 channel(s)' "$work/err"; check "diff --tiles of one-channel images says why not" $?

# Arguments: empty and NaN values, unknown commands.
"$tressel" render --mode "" -o "$work/m.exr" 2>"$work/err"; rc=$?
[ $rc -eq 1 ] && grep -q -- '--mode "": must be strands, texels, raster or auto' "$work/err" && [ ! -e "$work/m.exr" ]; check "--mode \"\" is rejected" $?
"$tressel" diff "$work/a.exr" "$work/a.exr" --blur nan 2>"$work/err"; rc=$?
[ $rc -ge 2 ] && [ $rc -ne 4 ] && grep -q 'must be a finite number (got nan)' "$work/err"; check "diff --blur nan is rejected" $?
"$tressel" paint 2>"$work/err"; rc=$?
[ $rc -eq 2 ] && grep -q "unknown command 'paint' (commands: render, default-scene, scalp, export, diff, info" "$work/err"; check "an unknown command is named, with the commands" $?
"$tressel" --frobnicate 2>"$work/err"; rc=$?
[ $rc -eq 2 ] && grep -q "unknown option '--frobnicate'" "$work/err"; check "an unknown option is named" $?

# Interrupts: SIGINT or SIGTERM leaves no temporary file and exits 130 / 143.
# (A background job of a script starts with SIGINT ignored; tressel installs
# its own handler, so the signal still arrives.)
for sig in INT TERM; do
  mkdir -p "$work/sig$sig"
  "$tressel" render --width 1024 --height 1024 --spp 64 --threads 1 -q -o "$work/sig$sig/long.exr" 2>/dev/null &
  pid=$!
  sleep 4
  kill -$sig $pid
  wait $pid; rc=$?
  want=$([ $sig = INT ] && echo 130 || echo 143)
  [ $rc -eq $want ] && [ -z "$(ls -A "$work/sig$sig")" ]; check "SIG$sig during a render: exit $want, nothing left (got $rc: $(ls -A "$work/sig$sig"))" $?
done
# While writing: a large export, interrupted after its temporary file appears.
echo '{ "hair": { "count": 200000 } }' >"$work/big.json"
# The image module is loaded only when an image is: without it, commands that
# write none still work, and a render fails with where it looked, writing nothing.
mkdir -p "$work/noplugin"
TRESSEL_IMAGE_PLUGIN="$work/noplugin/none.so" "$tressel" info "$work/small.json" >/dev/null 2>"$work/err"
check "info needs no image module" $?
TRESSEL_IMAGE_PLUGIN="$work/noplugin/none.so" "$tressel" render "$work/small.json" -q -o "$work/noplugin/p.exr" 2>"$work/err"; rc=$?
[ $rc -ne 0 ] && grep -q "cannot load Tressel's OpenImageIO module libtressel_oiio.so (looked for $work/noplugin/none.so)" "$work/err" &&
  [ -z "$(ls -A "$work/noplugin")" ]; check "render without the image module: a clear error, no file (rc $rc: $(head -c 300 "$work/err"))" $?

mkdir -p "$work/sigexp"
"$tressel" export "$work/big.json" --samples 64 -o "$work/sigexp/big.txt" >/dev/null 2>&1 &
pid=$!
for i in $(seq 1 3000); do
  [ -n "$(ls -A "$work/sigexp")" ] && break
  kill -0 $pid 2>/dev/null || break
  sleep 0.1
done
seen=$(ls -A "$work/sigexp")
kill -TERM $pid 2>/dev/null
wait $pid; rc=$?
[ $rc -eq 143 ] && [ -n "$seen" ] && [ -z "$(ls -A "$work/sigexp")" ]; check "SIGTERM while an export writes: exit 143, its temporary file removed (saw: $seen)" $?
noleft '*.tmp*'; check "no temporary file anywhere" $?

finish cli
