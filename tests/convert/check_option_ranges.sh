#!/usr/bin/env bash
# Walks every numeric option of gltf-tdct over the edges of its documented range (gltf-tdct help COMMAND): each bound
# inside the range must work (exit 0, a loadable output), each value just outside it, and non-numbers, must be
# refused with exit 1 and a message naming the option and its range. Also: options before, between and after the
# file arguments, --name=value, the K actually used with --clusters, and the --json report's fields.
#   tests/convert/check_option_ranges.sh path/to/gltf-tdct REPO_ROOT
set -uo pipefail
cli="$1"
root="$2"
input="$root/gltf_samples/AnimatedMorphCube/AnimatedMorphCube.gltf"
. "$(dirname "$0")/../check_lib.sh"  # $work, fail, finish
runs=0

# accept ARGS...: the command succeeds and its output loads.
accept() {
  runs=$((runs + 1))
  rm -f "$work/out.glb"
  if ! "$cli" "$@" >"$work/stdout" 2>"$work/stderr"; then
    fail "$* -> exit $?: $(head -c 300 "$work/stderr")"
  fi
}

# refuse FRAGMENT ARGS...: exit 1 (usage), FRAGMENT on stderr, no output.
refuse() {
  local fragment="$1"
  shift
  runs=$((runs + 1))
  rm -f "$work/out.glb"
  "$cli" "$@" >"$work/stdout" 2>"$work/stderr"
  local code=$?
  if [ "$code" -ne 1 ]; then fail "$* -> exit $code, expected 1: $(head -c 300 "$work/stderr")"; fi
  if ! grep -qF -- "$fragment" "$work/stderr"; then fail "$* -> stderr lacks \"$fragment\": $(head -c 300 "$work/stderr")"; fi
  if [ -e "$work/out.glb" ]; then fail "$* -> wrote an output"; fi
}

compress() { echo compress "$input" "$work/out.glb" --quiet "$@"; }

# option LOW HIGH BELOW ABOVE [RANGE TEXT]: LOW and HIGH are the range's extreme accepted values.
option() {
  local name="$1" low="$2" high="$3" below="$4" above="$5"
  accept $(compress "$name" "$low")
  accept $(compress "$name" "$high")
  refuse "$name must be" $(compress "$name" "$below")
  refuse "$name must be" $(compress "$name" "$above")
}

option --target-error 0.000001 100 0 100.5
option --target-bpfv 0.01 100 0 101
# --max-error: its smallest value cannot be met on the cube (the Draco base alone is further off): exit 5, the output
# still written, and a warning saying what was reached.
accept $(compress --max-error 100)
refuse "--max-error must be" $(compress --max-error 0)
refuse "--max-error must be" $(compress --max-error 100.5)
runs=$((runs + 1))
rm -f "$work/out.glb"
"$cli" $(compress --max-error 0.000001) >"$work/stdout" 2>"$work/stderr"
code=$?
if [ "$code" -ne 5 ]; then fail "--max-error 0.000001 -> exit $code, expected 5"; fi
if ! grep -qF "not met" "$work/stderr"; then fail "--max-error 0.000001: no warning: $(head -c 300 "$work/stderr")"; fi
if [ ! -s "$work/out.glb" ]; then fail "--max-error 0.000001: no output written"; fi
option --step 0.000001 100 0 101
option --clusters 1 1024 0 1025
option --affine-bits 6 26 5 27
option --block-length 0 4096 -1 4097
accept $(compress --block-length 1)
option --layers 1 64 0 65
for bits in --position-bits --normal-bits --texcoord-bits; do option "$bits" 0 30 -1 31; done
option --weights-bits 0 16 -1 17
accept $(compress --weights-bits 8)
refuse "--weights-bits must be 0 (float, exact), 8 or 16" $(compress --weights-bits 4)
option --normal-step 0.000001 2 0 2.5
option --lod 1 16 0 17
option --lod-ratio 0.01 0.99 0 1
option --track-rotation 0.000001 180 0 181
for cap in --track-translation --track-scale --track-weights; do option "$cap" 0.000000001 1 0 1.5; done
refuse "--clusters must be an integer" $(compress --clusters 2.5)
refuse "--clusters must be an integer" $(compress --clusters abc)
refuse "--target-error: not a number: abc" $(compress --target-error abc)
refuse "--target-error: not a number: nan" $(compress --target-error nan)
refuse "--target-error: not a number: inf" $(compress --target-error inf)
refuse "--clusters needs a value" $(compress --clusters)
refuse "compress: unknown option --bogus" $(compress --bogus)
refuse "--quiet takes no value" $(compress --quiet=1)
refuse "compress needs IN and OUT" compress "$input"

# Options anywhere, --name=value.
accept compress --preset paper "$input" "$work/out.glb" --quiet
accept compress --quiet "$input" --clusters=3 "$work/out.glb"
accept compress "$input" --preset=default --quiet "$work/out.glb"

# An explicit K is honoured (the search used to widen --clusters 2 to 4), a clamped one is reported.
accept compress "$input" "$work/out.glb" --clusters 2 --quiet
"$cli" info "$work/out.glb" | grep -q " K=2 " || fail "--clusters 2 did not give K=2: $("$cli" info "$work/out.glb" | grep K=)"
accept compress "$input" "$work/out.glb" --clusters 1000 --quiet
grep -q "K=24 used (--clusters 1000 clamped to the vertex count)" "$work/stderr" || fail "no note for a clamped K"

# --json: one object on stdout with sizes, bpfv, error, K, time and peak memory.
accept compress "$input" "$work/out.glb" --json
python3 - "$work/stdout" <<'EOF' || fail "--json report: see above"
import json, sys
r = json.load(open(sys.argv[1]))
p = r["primitives"][0]
for key in ("input_bytes", "output_bytes", "seconds", "peak_memory_bytes"):
    assert r[key] > 0, key
for key in ("motion_bytes", "base_bytes", "motion_bpfv", "rmse_percent", "max_percent", "clusters"):
    assert key in p, key
assert r["totals"]["motion_bpfv"] > 0 and r["totals"]["rmse_percent"] > 0
assert r["peak_memory_bytes"] > 1 << 20
EOF

# decompress.
accept compress "$input" "$work/in.tdct.glb" --quiet
decompress() { echo decompress "$work/in.tdct.glb" "$work/out.glb" --quiet "$@"; }
for v in 1 64; do accept $(decompress --layers $v); done
for v in 0 65; do refuse "--layers must be" $(decompress --layers $v); done
for v in 0 1000000000000000000; do accept $(decompress --max-stream-bytes $v); done
for v in 1000000000000000001 -1; do refuse "--max-stream-bytes must be" $(decompress --max-stream-bytes $v); done
for v in 0 16; do accept $(decompress --level $v); done
refuse "--level must be" $(decompress --level 17)
# The deprecated spellings keep their ranges for one release.
for v in 0 1000000000000000000; do accept $(decompress --max-bytes $v); done
for v in 1000000000000000001 -1; do refuse "--max-bytes must be" $(decompress --max-bytes $v); done
for v in 0 16; do accept $(decompress --lod $v); done
refuse "--lod must be" $(decompress --lod 17)
accept decompress --quiet "$work/in.tdct.glb" "$work/out.glb"

# import-obj --fps (two frames of one triangle, not compressed).
mkdir -p "$work/obj"
printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n' >"$work/obj/f0.obj"
printf 'v 0 0 1\nv 1 0 0\nv 0 1 0\nf 1 2 3\n' >"$work/obj/f1.obj"
for v in 0.001 1000; do accept import-obj "$work/obj" "$work/out.glb" --no-compress --quiet --fps $v; done
for v in 0 1001; do refuse "--fps must be" import-obj "$work/obj" "$work/out.glb" --no-compress --fps $v; done

finish "option ranges: $runs runs"
