# Sourced by the shell checks (tests/convert/check_*.sh, tests/fuzz/check_must_fail_gltf.sh): a scratch folder
# removed on exit ($work), a failure counter with fail(), and finish() printing the summary line whose exit status
# is the check's result.
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
failures=0

fail() {
  echo "FAIL: $*"
  failures=$((failures + 1))
}

# finish "NAME: N runs": prints it with the failure count; succeeds only without failures.
finish() {
  echo "$1, $failures failures"
  [ "$failures" -eq 0 ]
}
