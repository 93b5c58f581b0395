#!/usr/bin/env bash
# The fence test must fail on a crossing include: a copy of src/ in which
# hair includes render (the trial include of issue 18), and one in which style
# includes Embree, must each be rejected with the file and line.
# Usage: fence_selftest.sh BUILD_DIR/fences.txt SOURCE_DIR
set -uo pipefail
fences=$1
root=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail=0
try() {  # try FILE LINE EXPECTED
  rm -rf "$work/copy" && mkdir -p "$work/copy/docs" && cp -r "$root/src" "$work/copy/" &&
    cp "$root/docs/ARCHITECTURE.md" "$work/copy/docs/"
  sed -i "1a $2" "$work/copy/$1"
  out=$("$(dirname "$0")/fence_test.sh" "$fences" "$work/copy")
  if [ $? -eq 1 ] && grep -q "$1:2: includes $3" <<<"$out"; then
    echo "ok: $1 including $3 is rejected"
  else
    echo "FAIL: $1 including $3 was not rejected: $out"
    fail=1
  fi
}
try src/hair/hair.cpp '#include "render/render.h"' render/render.h
try src/style/cut.cpp '#include <embree3/rtcore.h>' embree3/rtcore.h
try src/scene/scene.h '#include "still/still.h"' still/still.h
exit $fail
