#!/usr/bin/env bash
# Tiles and frames for a render farm: for strands, texels and raster, 4 tiles
# rendered with --pixel-bounds (by tools/render-tiles, GNU parallel) and merged
# with oiiotool equal the full render exactly (tressel diff at zero tolerance on
# RGB, oiiotool --diff on every channel); each tile's EXR has the tile as its
# data window and the frame as its display window; camera.orbit frames are named
# by the frame number, differ from frame 0, and are tiled as well.
# Usage: tiles_test.sh path/to/tressel
set -u
tressel=$1
src=$(cd "$(dirname "$0")/.." && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
. "$(dirname "$0")/harness.sh"
export TRESSEL=$tressel
size=(--width 90 --height 70 --spp 4)
# A small, quick scene: fewer hairs, the default style.
"$tressel" default-scene | sed 's/"count": 40600/"count": 6000/' >"$work/scene.json"

for mode in strands texels raster; do
  "$tressel" render "$work/scene.json" -q "${size[@]}" --mode "$mode" -o "$work/full_$mode.exr"
  check "$mode: full render" $?
  "$src/tools/render-tiles" "$work/scene.json" 4 "$work/tiled_$mode.exr" -j 2 "${size[@]}" \
    --mode "$mode" --keep "$work/tiles_$mode" 2>"$work/err"
  check "$mode: render-tiles 4 tiles ($(tail -1 "$work/err"))" $?
  "$tressel" diff "$work/full_$mode.exr" "$work/tiled_$mode.exr" --threshold 0 >"$work/diff"
  check "$mode: merged tiles equal the full render (tressel diff, threshold 0)" $?
  oiiotool "$work/full_$mode.exr" "$work/tiled_$mode.exr" --fail 0 --failpercent 0 --diff \
    >"$work/odiff" 2>&1
  check "$mode: every channel equal (oiiotool --diff --fail 0)" $?
  ls "$work/tiles_$mode"/tile_*.exr 2>/dev/null | wc -l | grep -qx 4
  check "$mode: four tile files" $?
done

# The frame size from the scene file (no --width/--height), and every layer tiled.
sed 's/"width": 768/"width": 64/; s/"height": 768/"height": 48/; s/"spp": 16/"spp": 2/' \
  "$work/scene.json" >"$work/small.json"
"$tressel" render "$work/small.json" -q --layers all -o "$work/full_layers.exr" &&
  "$src/tools/render-tiles" "$work/small.json" 3 "$work/tiled_layers.exr" --layers all 2>"$work/err"
check "render-tiles takes the frame size from the scene ($(tail -1 "$work/err"))" $?
oiiotool "$work/full_layers.exr" "$work/tiled_layers.exr" --fail 0 --failpercent 0 --diff \
  >"$work/odiff" 2>&1
check "tiles with every layer (Cryptomatte too) merge to the full render" $?
oiiotool --info -v "$work/tiled_layers.exr" | grep -q 'cryptomatte/.*/manifest'
check "the merged EXR keeps the Cryptomatte manifest" $?

# A tile's windows: the data window is the region, the display window the frame.
"$tressel" render "$work/scene.json" -q "${size[@]}" --pixel-bounds 10,40,20,35 -o "$work/tile.exr"
check "--pixel-bounds renders" $?
info=$(oiiotool --info -v "$work/tile.exr")
echo "$info" | grep -q '30 x   15' && echo "$info" | grep -q 'pixel data origin: x=10, y=20' &&
  echo "$info" | grep -q 'full/display size: 90 x 70'
check "tile EXR: data window 30x15 at 10,20 in a 90x70 display window" $?

"$tressel" render "$work/scene.json" -q "${size[@]}" --pixel-bounds 10,100,0,5 -o "$work/bad.exr" 2>"$work/err"
[ $? -eq 1 ] && grep -q 'within the 90x70 frame' "$work/err" && [ ! -e "$work/bad.exr" ]
check "--pixel-bounds beyond the frame: located error, no file" $?
"$tressel" render "$work/scene.json" -q "${size[@]}" --pixel-bounds 5,5,0,5 -o "$work/bad.exr" 2>"$work/err"
[ $? -eq 1 ] && grep -q 'x0 < x1' "$work/err"
check "--pixel-bounds empty range rejected" $?

# Frames of a camera orbit.
sed 's|"fov_y": 29.0|"fov_y": 29.0, "orbit": { "axis": [0, 1, 0], "degrees": 360, "frames": 8, "center": [0, 0, 0] }|' \
  "$work/scene.json" >"$work/orbit.json"
"$tressel" render "$work/orbit.json" -q "${size[@]}" --frame 0 -o "$work/orbit.####.exr" &&
  "$tressel" render "$work/orbit.json" -q "${size[@]}" --frame 3 -o "$work/orbit.####.exr" &&
  "$tressel" render "$work/orbit.json" -q "${size[@]}" --frame 3 -o "$work/pct_%03d.exr" &&
  "$tressel" render "$work/orbit.json" -q "${size[@]}" --frame 5 -o "$work/plain.exr"
check "--frame renders" $?
[ -f "$work/orbit.0000.exr" ] && [ -f "$work/orbit.0003.exr" ] && [ -f "$work/orbit.0003.png" ] &&
  [ -f "$work/pct_003.exr" ] && [ -f "$work/plain.0005.exr" ]
check "frame names: ####, %03d, and .NNNN before .exr" $?
"$tressel" diff "$work/orbit.0000.exr" "$work/full_strands.exr" --threshold 0 >/dev/null
check "frame 0 of the orbit is the scene's own camera and seed" $?
"$tressel" diff "$work/orbit.0000.exr" "$work/orbit.0003.exr" --fail-rmse 0.01 >/dev/null
[ $? -eq 4 ]
check "frame 3 sees the head from elsewhere" $?
"$src/tools/render-tiles" "$work/orbit.json" 2 "$work/torbit.####.exr" "${size[@]}" --frame 3 2>/dev/null &&
  "$tressel" diff "$work/orbit.0003.exr" "$work/torbit.0003.exr" --threshold 0 >/dev/null
check "render-tiles --frame 3 equals the full frame 3" $?
"$tressel" render "$work/orbit.json" -q "${size[@]}" --frame 8 -o "$work/x.exr" 2>"$work/err"
[ $? -eq 1 ] && grep -q 'the orbit has 8 frames' "$work/err"
check "--frame beyond the orbit rejected" $?
"$tressel" render "$work/scene.json" -q "${size[@]}" --frame 1 -o "$work/x.exr" 2>"$work/err"
[ $? -eq 1 ] && grep -q 'has no camera.orbit' "$work/err"
check "--frame without an orbit rejected" $?
# Frame patterns apply only to frames: without an orbit, # and % are literal.
"$tressel" render "$work/scene.json" "${size[@]}" -o "$work/100%_##.exr" --dry-run | grep -qx "output $work/100%_##.exr"
check "no orbit: # and % stay in the name" $?
"$tressel" render "$work/orbit.json" "${size[@]}" --frame 7 -o "$work/a%%_%03d_##.exr" --dry-run |
  grep -qx "output $work/a%_007_##.exr"
check "orbit: %% is a %, the first pattern takes the frame" $?

finish tiles
