#!/usr/bin/env bash
# tressel render --watch: a picture at once and one per edit (two edits, two new
# PNGs), a bad edit reported with its location while the last PNG stays, a
# newer edit abandoning the render in flight, the preview settings, and the two
# ways to stop (--watch-count: exit 0; SIGINT: exit 130), never leaving a
# temporary file. Every wait has a deadline and every watcher runs under
# timeout, so the test cannot hang.
# Usage: watch_test.sh path/to/tressel
set -u
tressel=$1
work=$(mktemp -d)
pid=
cleanup() {
  [ -n "$pid" ] && kill "$pid" 2>/dev/null
  rm -rf "$work"
}
trap cleanup EXIT
. "$(dirname "$0")/harness.sh"
# wait_for N PATTERN: until $log holds N lines matching PATTERN (ERE), 30 s at most.
log=
wait_for() {
  for _ in $(seq 600); do
    [ "$(grep -cE -- "$2" "$log")" -ge "$1" ] && return 0
    sleep 0.05
  done
  echo "timed out waiting for $1 x '$2'; the log:"
  cat "$log"
  return 1
}
# scene COLOUR FOV: the test's scene, written as an editor does (a new file renamed over it).
scene() {
  cat >"$work/.scene.json.new" <<JSON
{
  "camera": { "fov_y": $2 },
  "hair": { "count": 2000 },
  "material": { "hair": { "color": [$1, 0.2, 0.1] } },
  "render": { "width": 48, "height": 40, "spp": 1 }
}
JSON
  mv "$work/.scene.json.new" "$work/scene.json"
}

# 1. Three pictures: at once, then after two good edits; a bad edit in between.
scene 0.3 30
log=$work/log1
: >"$log"
timeout 60 "$tressel" render --watch "$work/scene.json" -o "$work/out.exr" --threads 2 \
  --watch-count 3 >"$log" 2>&1 &
pid=$!
wait_for 1 '^watch: rendered '; check "a picture at once" $?
[ -s "$work/out.png" ] && [ -s "$work/out.exr" ]; check "the PNG and the EXR are written" $?
grep -q '(48 x 40, 1 spp, strands)' "$log"; check "the scene's size and samples below the preview caps" $?
cp "$work/out.png" "$work/first.png"

scene 0.3 500  # out of range
wait_for 1 '^watch: not rendered'; check "a bad edit is not rendered" $?
grep -qE 'scene\.json:2:[0-9]+: /camera/fov_y' "$log"; check "a bad edit prints its located error" $?
printf '{ "render": { "width": 48 "height": 40 } }\n' >"$work/scene.json"  # a syntax error, in place
wait_for 2 '^watch: not rendered'; check "a syntax error is not rendered" $?
grep -q 'parse error at line 1' "$log"; check "a syntax error prints its place" $?
cmp -s "$work/out.png" "$work/first.png"; check "the last good PNG stays after bad edits" $?

scene 0.9 30
wait_for 2 '^watch: rendered '; check "the first good edit renders" $?
! cmp -s "$work/out.png" "$work/first.png"; check "the first edit gives a new PNG" $?
cp "$work/out.png" "$work/second.png"
scene 0.05 30
wait_for 3 '^watch: rendered '; check "the second edit renders" $?
! cmp -s "$work/out.png" "$work/second.png" && ! cmp -s "$work/out.png" "$work/first.png"
check "the second edit gives a new PNG" $?
wait "$pid"; rc=$?
pid=
[ $rc -eq 0 ]; check "--watch-count 3 exits 0 after three pictures (rc $rc)" $?
[ "$(grep -c '^watch: rendered ' "$log")" -eq 3 ]; check "one picture per change" $?
[ -z "$(ls -A "$work" | grep '\.tmp')" ]; check "no temporary files left" $?

# 2. Preview settings, and SIGINT while waiting.
cat >"$work/big.json" <<JSON
{ "hair": { "count": 2000 }, "render": { "width": 1024, "height": 768, "spp": 16 } }
JSON
log=$work/log2
: >"$log"
timeout 60 "$tressel" render --watch "$work/big.json" -o "$work/big.exr" --threads 2 \
  >"$log" 2>&1 &
pid=$!
wait_for 1 '^watch: rendered '; check "a picture of the large scene" $?
grep -q '(512 x 384, 4 spp, strands)' "$log"; check "preview: 4 spp, 512 pixels on the long side" $?
"$tressel" diff "$work/big.png" "$work/big.png" | grep -q ': 512 x 384,'; check "the preview PNG is 512 x 384" $?
kill -INT "$pid"
wait "$pid"; rc=$?
pid=
[ $rc -eq 130 ]; check "SIGINT stops the watcher with 130 (rc $rc)" $?
[ -s "$work/big.png" ] && [ -s "$work/big.exr" ]; check "SIGINT leaves the pictures" $?
[ -z "$(ls -A "$work" | grep '\.tmp')" ]; check "no temporary files after SIGINT" $?

# A region keeps the frame's size (its pixel bounds are the frame's).
timeout 60 "$tressel" render --watch "$work/big.json" -o "$work/tile.exr" --threads 2 \
  --pixel-bounds 0,64,0,32 --watch-count 1 >"$work/log_tile" 2>&1
rc=$?
[ $rc -eq 0 ] && grep -q '(pixels \[0, 64) x \[0, 32) of 1024 x 768, 4 spp' "$work/log_tile"
check "--pixel-bounds: the frame keeps its size, the samples the preview's" $?

# 3. A newer edit abandons the render in flight (256 spp at 512 x 384: tens of
# seconds on two threads, cancelled within a 16 x 16 tile), and SIGINT during a render.
echo '{ "hair": { "count": 2000 }, "render": { "width": 512, "height": 384 } }' >"$work/slow.json"
log=$work/log3
: >"$log"
timeout 60 "$tressel" render --watch "$work/slow.json" -o "$work/slow.exr" --threads 2 \
  --spp 256 >"$log" 2>&1 &
pid=$!
wait_for 1 '^watch: watching '
sleep 0.5
echo '{ "hair": { "count": 2001 }, "render": { "width": 512, "height": 384 } }' >"$work/.s" &&
  mv "$work/.s" "$work/slow.json"
wait_for 1 '^watch: abandoned the render in flight'; check "a newer edit abandons the render in flight" $?
[ ! -e "$work/slow.png" ] && [ ! -e "$work/slow.exr" ]; check "an abandoned render writes nothing" $?
kill -INT "$pid"
wait "$pid"; rc=$?
pid=
[ $rc -eq 130 ]; check "SIGINT during a render exits 130 (rc $rc)" $?
[ -z "$(ls -A "$work" | grep '\.tmp')" ]; check "no temporary files after SIGINT during a render" $?

# 4. Usage.
"$tressel" render --watch 2>"$work/err"; rc=$?
[ $rc -eq 1 ] && grep -q 'give the scene file to watch' "$work/err"; check "--watch without a scene file is an error" $?
"$tressel" render "$work/scene.json" --watch-count 2 >/dev/null 2>&1; rc=$?
[ $rc -ne 0 ]; check "--watch-count needs --watch" $?

finish watch
