# Sourced by the Mitsuba 3 tools (tools/mitsuba-chiang, tools/peer-bench); not in CI.
# Needs `tool` (the caller's name, for messages) and `root`. Sets `tressel` and `venv`
# and makes Mitsuba usable: libLLVM 19 for the llvm_ad_rgb variant (apt-get install
# libllvm19; DRJIT_LIBLLVM_PATH points at it) and, on first use, a virtual environment
# in build/mitsuba-venv with `pip install mitsuba numpy` (MITSUBA_VENV names another).
tressel="$root/build/tressel"
venv=${MITSUBA_VENV:-"$root/build/mitsuba-venv"}
[ -x "$tressel" ] || { echo "$tool: build Tressel first (tools/build)" >&2; exit 1; }
export DRJIT_LIBLLVM_PATH=${DRJIT_LIBLLVM_PATH:-/usr/lib/x86_64-linux-gnu/libLLVM-19.so}
if [ ! -e "$DRJIT_LIBLLVM_PATH" ]; then
  echo "$tool: $DRJIT_LIBLLVM_PATH missing: apt-get install -y libllvm19" >&2
  exit 1
fi
if [ ! -x "$venv/bin/python" ] || ! "$venv/bin/python" -c "import mitsuba" 2>/dev/null; then
  python3 -m venv "$venv"
  "$venv/bin/pip" install -q mitsuba numpy
fi
