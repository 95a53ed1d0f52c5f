#!/usr/bin/env bash
# Runs every file of must_fail_gltf/expected.tsv through each command that loads a glTF file (compress, decompress,
# info, compare as A and as B) and checks: the expected exit code, the expected message fragment on stderr, no
# output file, the input byte-identical afterwards, and no crash (a signal is an exit code >= 128). The valid base
# documents the cases derive from must compress, decompress and compare cleanly.
#   tests/fuzz/check_must_fail_gltf.sh path/to/gltf-tdct [tests/fuzz/must_fail_gltf]
set -uo pipefail
cli="$1"
dir="${2:-$(dirname "$0")/must_fail_gltf}"
. "$(dirname "$0")/../check_lib.sh"  # $work, fail, finish
checked=0

# run NAME EXPECTED_EXIT FRAGMENT INPUT OUTPUT -- command...
run() {
  local name="$1" expected="$2" fragment="$3" input="$4" output="$5"
  shift 6
  local before after code
  before="$(sha256sum "$input" | cut -d' ' -f1)"
  rm -f "$output"
  "$@" >"$work/stdout" 2>"$work/stderr"
  code=$?
  after="$(sha256sum "$input" | cut -d' ' -f1)"
  checked=$((checked + 1))
  if [ "$code" -ne "$expected" ]; then
    fail "$name: exit $code, expected $expected: $(head -c 400 "$work/stderr")"
  elif [ -n "$fragment" ] && ! grep -qF -- "$fragment" "$work/stderr"; then
    fail "$name: stderr lacks \"$fragment\": $(head -c 400 "$work/stderr")"
  fi
  if [ "$expected" -ne 0 ] && [ -n "$output" ] && [ -e "$output" ]; then fail "$name: wrote $output"; fi
  if [ "$before" != "$after" ]; then fail "$name: the input changed"; fi
  if ls -A "$(dirname "$input")" | grep -q '^\..*\.glb\.'; then fail "$name: left a temp file next to the input"; fi
}

valid="$dir/valid/base.gltf"
for base in "$dir"/valid/*; do
  run "$base compress" 0 "" "$base" "$work/base.tdct.glb" -- "$cli" compress "$base" "$work/base.tdct.glb" --quiet
  run "$base decompress" 0 "" "$work/base.tdct.glb" "" -- "$cli" decompress "$work/base.tdct.glb" "$work/base.plain.glb"
  run "$base compare" 0 "" "$base" "" -- "$cli" compare "$base" "$work/base.tdct.glb"
done

while IFS=$'\t' read -r file code fragment commands; do
  case "$file" in '#'*|'') continue ;; esac
  input="$dir/$file"
  if [ ! -f "$input" ]; then fail "$file is listed but missing"; continue; fi
  run "$file compress" "$code" "$fragment" "$input" "$work/out.glb" -- "$cli" compress "$input" "$work/out.glb"
  [ "$commands" = all ] || continue
  run "$file decompress" "$code" "$fragment" "$input" "$work/out.glb" -- "$cli" decompress "$input" "$work/out.glb"
  run "$file info" "$code" "$fragment" "$input" "" -- "$cli" info "$input"
  run "$file compare A" "$code" "$fragment" "$input" "" -- "$cli" compare "$input" "$valid"
  run "$file compare B" "$code" "$fragment" "$input" "" -- "$cli" compare "$valid" "$input"
done <"$dir/expected.tsv"

finish "must_fail_gltf: $checked runs"
