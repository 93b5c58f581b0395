# Shared by the shell tests (sourced): `check NAME STATUS` counts a check that
# passed (STATUS 0) or failed, printing the failures; `finish NAME` prints the
# tally and exits non-zero if any check failed.
pass=0 fail=0
check() {  # name, condition result
  if [ "$2" = 0 ]; then pass=$((pass + 1)); else fail=$((fail + 1)); echo "FAIL: $1"; fi
}
finish() {
  echo "$1: $pass passed, $fail failed"
  [ "$fail" -eq 0 ]
}
