#!/usr/bin/env bash
# The command line as people use it (issue 14): help per command with examples, several inputs with --out-dir
# (a line each, a total, the worst exit status, never over an input, no shared output names), the --json report's
# keys (stage times included), the progress line (only on a terminal, only after a second, never with --quiet),
# and the clearer decompress names with the deprecated spellings still working and warning.
#   tests/convert/check_cli.sh path/to/gltf-tdct REPO_ROOT
set -uo pipefail
cli="$1"
root="$2"
cube="$root/gltf_samples/AnimatedMorphCube/AnimatedMorphCube.gltf"
sphere="$root/gltf_samples/AnimatedMorphSphere/AnimatedMorphSphere.gltf"
simple="$root/gltf_samples/SimpleMorph/SimpleMorph.gltf"
cow="$root/../shared/corpus/classic/cow.glb"
. "$(dirname "$0")/../check_lib.sh"  # $work, fail, finish
checks=0

# expect CODE ARGS...: runs the CLI, stdout/stderr in $work/stdout, $work/stderr; the exit code must be CODE.
expect() {
  local want="$1"
  shift
  checks=$((checks + 1))
  "$cli" "$@" >"$work/stdout" 2>"$work/stderr"
  local code=$?
  [ "$code" -eq "$want" ] || fail "$* -> exit $code, expected $want: $(head -c 300 "$work/stderr")"
}
has() {  # has FILE TEXT
  checks=$((checks + 1))
  grep -qF -- "$2" "$1" || fail "$(basename "$1") lacks \"$2\": $(head -c 400 "$1")"
}

# --- help: the overview, and every command's own help two ways, with examples.
expect 0 --help
for c in compress decompress info compare import-obj import-pc2; do has "$work/stdout" "gltf-tdct $c"; done
has "$work/stdout" "gltf-tdct help COMMAND"
expect 1
for c in compress decompress info compare import-obj import-pc2; do
  expect 0 help "$c"
  cp "$work/stdout" "$work/help1"
  has "$work/help1" "usage: gltf-tdct $c"
  has "$work/help1" "example"
  expect 0 "$c" --help
  cmp -s "$work/stdout" "$work/help1" || fail "gltf-tdct $c --help differs from gltf-tdct help $c"
done
expect 0 help compress
has "$work/stdout" "--out-dir DIR"
has "$work/stdout" "by default their base is Draco-coded too"
has "$work/stdout" "--target-error PCT"
expect 0 help decompress
has "$work/stdout" "--level L"
has "$work/stdout" "--max-stream-bytes N"
expect 0 compress "$cube" --help  # --help wins wherever it is, and writes nothing
expect 1 help nosuchcommand
has "$work/stderr" "unknown command nosuchcommand"

# --- several inputs: a line each and a total; the worst exit status; the others still written.
mkdir -p "$work/out"
expect 2 compress "$cube" "$work/missing.glb" "$sphere" --out-dir "$work/out"
[ -s "$work/out/AnimatedMorphCube.glb" ] && [ -s "$work/out/AnimatedMorphSphere.glb" ] || fail "--out-dir outputs missing"
[ -e "$work/out/missing.glb" ] && fail "an output for a missing input"
has "$work/stdout" "AnimatedMorphCube.gltf -> $work/out/AnimatedMorphCube.glb: "
has "$work/stdout" "missing.glb: failed (exit 2)"
has "$work/stdout" "total: 2 of 3 files"
has "$work/stderr" "missing.glb: cannot open"
"$cli" compress "$sphere" "$work/single.glb" --quiet
cmp -s "$work/single.glb" "$work/out/AnimatedMorphSphere.glb" || fail "--out-dir output differs from compress IN OUT"
expect 0 compress "$cube" "$sphere" --out-dir "$work/out" --quiet
[ -s "$work/stdout" ] && fail "--quiet printed: $(head -c 200 "$work/stdout")"
# Two inputs with one name: refused before anything is written.
mkdir -p "$work/a" "$work/b" "$work/out2"
cp "$root/gltf_samples/SimpleMorph/"* "$work/a/" && cp "$root/gltf_samples/SimpleMorph/"* "$work/b/"
expect 1 compress "$work/a/SimpleMorph.gltf" "$work/b/SimpleMorph.gltf" --out-dir "$work/out2"
has "$work/stderr" "would both be written to"
[ -z "$(ls "$work/out2")" ] || fail "an output was written despite the name clash"
# Never over an input: an input already in the output folder under its output name.
"$cli" compress "$cube" "$work/out2/cube.glb" --quiet
cp "$work/out2/cube.glb" "$work/cube.before"
"$cli" decompress "$work/out2/cube.glb" "$work/out2/plain.glb" --quiet
expect 4 compress "$work/out2/plain.glb" "$sphere" --out-dir "$work/out2"
has "$work/stderr" "refusing to overwrite the input"
[ -s "$work/out2/AnimatedMorphSphere.glb" ] || fail "the other input was not written"
expect 1 compress "$cube" --out-dir "$work/nosuchdir"
has "$work/stderr" "is not a directory"
expect 1 compress "$cube" "$sphere" "$work/x.glb"
has "$work/stderr" "compress needs IN and OUT (or IN... --out-dir DIR)"

# --- --json: one input (per-part sizes, bpfv, error, stage times), several inputs (files + total).
expect 0 compress "$sphere" "$work/j.glb" --json
python3 - "$work/stdout" <<'EOF' || fail "single --json report: see above"
import json, sys
r = json.load(open(sys.argv[1]))
for key in ("input_bytes", "output_bytes", "ratio", "primitives", "tracks", "totals", "seconds", "stages", "warnings"):
    assert key in r, key
for key in ("load", "tracks", "draco", "read_primitive", "levels", "sequence", "encoder", "measure", "write"):
    assert key in r["stages"], key
for key in ("features", "segmentation", "prediction", "search", "rate_control", "measure"):
    assert key in r["stages"]["encoder"], key
assert r["stages"]["load"] > 0 and r["stages"]["write"] > 0
p = r["primitives"][0]
for key in ("motion_bytes", "base_bytes", "motion_bpfv", "rmse_percent", "max_percent", "stages"):
    assert key in p, key
parts = p["motion_parts"]  # each side part coded alone; the coefficients are the rest of the stream (at least 0)
side = sum(parts[k] for k in ("header", "labels", "affine_maps", "end_of_block", "basis"))
assert p["transform"] in ("dct", "basis") and (parts["basis"] > 0) == (p["transform"] == "basis"), (p["transform"], parts)
assert parts["coefficients"] == max(0, p["motion_bytes"] - side) and parts["header"] > 0, parts
assert 6 <= p["affine_bits"] <= 26 and p["block_length"] >= 1, p
t = r["totals"]
for key in ("motion_bpfv", "with_base_bpfv", "file_bpfv", "rmse_percent", "max_percent"):
    assert t[key] > 0, key
EOF
# --transform: a coded temporal basis (format 2.1) when asked for; a value it does not know is refused.
expect 0 compress "$sphere" "$work/basis.glb" --transform basis --json
python3 - "$work/stdout" <<'EOF' || fail "--transform basis: see above"
import json, sys
p = json.load(open(sys.argv[1]))["primitives"][0]
assert p["transform"] == "basis" and p["motion_parts"]["basis"] > 0, p
EOF
expect 0 info "$work/basis.glb"
has "$work/stdout" "TDCT v2.1"
has "$work/stdout" "coded-basis channel 0"
expect 1 compress "$sphere" "$work/bad.glb" --transform bogus
has "$work/stderr" "--transform takes dct, basis or auto"
expect 2 compress "$cube" "$work/missing.glb" --out-dir "$work/out" --json
python3 - "$work/stdout" <<'EOF' || fail "several-input --json report: see above"
import json, sys
r = json.load(open(sys.argv[1]))
assert [f["exit_status"] for f in r["files"]] == [0, 2], r["files"]
assert "stages" in r["files"][0] and "error" in r["files"][1]
assert r["total"]["files"] == 2 and r["total"]["compressed"] == 1 and r["total"]["exit_status"] == 2
assert r["total"]["output_bytes"] == r["files"][0]["output_bytes"]
EOF

# --- progress: never when stderr is not a terminal; on a terminal only once the work took more than a second.
expect 0 compress "$sphere" "$work/p.glb"
[ -s "$work/stderr" ] && fail "progress or noise on a non-terminal stderr: $(head -c 200 "$work/stderr")"
# info names a 2.0 stream's vertex ranges (the sphere's 1896 vertices: one).
expect 0 info "$work/p.glb"
has "$work/stdout" "TDCT v2.0"
has "$work/stdout" "ranges=1 (first vertices 0)"
if command -v script >/dev/null; then
  # `script` gives the command a terminal; stdout goes to a file, so what the terminal shows is stderr.
  script -qec "'$cli' compress '$sphere' '$work/p.glb' >/dev/null" /dev/null >"$work/tty" 2>&1
  checks=$((checks + 1))
  grep -q "primitives\[" "$work/tty" && fail "a progress line for work under a second: $(head -c 200 "$work/tty")"
  if [ -e "$cow" ]; then  # cow at 256 clusters on one thread: about 6 s (the default now takes under one)
    script -qec "'$cli' compress '$cow' '$work/cow.glb' -j 1 --clusters 256 >/dev/null" /dev/null >"$work/tty" 2>&1
    has "$work/tty" "cow.glb: [1/1] meshes[0].primitives[0]"
    script -qec "'$cli' compress '$cow' '$work/cow.glb' -j 1 --clusters 256 --quiet" /dev/null >"$work/tty" 2>&1
    checks=$((checks + 1))
    [ -s "$work/tty" ] && fail "--quiet still drew on the terminal: $(head -c 200 "$work/tty")"
  elif [ -n "${CI:-}" ]; then
    fail "$cow missing (CI is set)"
  else
    echo "skip: the >1 s progress check needs $cow"
  fi
fi

# --- decompress: --level (spec numbering), --max-stream-bytes; the old spellings work and warn.
"$cli" compress "$sphere" "$work/lod.glb" --lod 3 --quiet
expect 0 decompress "$work/lod.glb" "$work/level0.glb" --level 0 --quiet
[ -s "$work/stderr" ] && fail "--level warned: $(cat "$work/stderr")"
expect 0 decompress "$work/lod.glb" "$work/lod2.glb" --lod 2 --quiet
has "$work/stderr" "--lod N (N levels coarser than full detail) is deprecated"
cmp -s "$work/level0.glb" "$work/lod2.glb" || fail "--level 0 differs from the deprecated --lod 2 on a 3-level file"
expect 0 decompress "$work/lod.glb" "$work/level1.glb" --level 1 --quiet
expect 0 decompress "$work/lod.glb" "$work/lod1.glb" --lod 1 --quiet
cmp -s "$work/level1.glb" "$work/lod1.glb" || fail "--level 1 differs from --lod 1 on a 3-level file"
expect 1 decompress "$work/lod.glb" "$work/x.glb" --level 1 --lod 1
expect 0 decompress "$work/single.glb" "$work/prefix.glb" --max-stream-bytes 20000 --quiet
[ -s "$work/stderr" ] && fail "--max-stream-bytes warned: $(cat "$work/stderr")"
expect 0 decompress "$work/single.glb" "$work/prefix-old.glb" --max-bytes 20000 --quiet
has "$work/stderr" "--max-bytes is deprecated"
cmp -s "$work/prefix.glb" "$work/prefix-old.glb" || fail "--max-bytes differs from --max-stream-bytes"

finish "cli: $checks checks"
