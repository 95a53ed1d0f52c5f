#!/usr/bin/env bash
# Output bytes are part of the contract: the same input and options give the same file. This compresses the
# bundled samples and a few corpus files with the preset and option sets people use (default, --preset paper,
# --lod 3, --bake-skin) and compares each output's sha256 with the one committed in same_bytes.sha256.
# A refactor must leave them all unchanged; a change that means to alter the output (a better search, a new
# stream layout) regenerates the list with --update and says so in its commit message.
#   tests/convert/check_same_bytes.sh path/to/gltf-tdct REPO_ROOT [--update] [--quick]
# Also import-obj and import-pc2 on a generated wave. --quick: only the bundled samples and the imports (a few
# seconds); without it the corpus files too (about 20 s on 2 cores).
# Corpus files are skipped with a message when ../shared/corpus is absent, and fail when CI is set.
set -uo pipefail
cli="$1"
root="$2"
shift 2
update=0
quick=0
for a in "$@"; do
  case "$a" in
    --update) update=1 ;;
    --quick) quick=1 ;;
    *) echo "unknown argument $a" >&2; exit 1 ;;
  esac
done
list="$root/tests/convert/same_bytes.sha256"
corpus="$root/../shared/corpus"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT

# name|input (relative to the repo root)|options
cases=()
for s in AnimatedMorphCube/AnimatedMorphCube.gltf AnimatedMorphSphere/AnimatedMorphSphere.gltf SimpleMorph/SimpleMorph.gltf; do
  n="$(basename "$s" .gltf)"
  cases+=("$n.default|gltf_samples/$s|" "$n.paper|gltf_samples/$s|--preset paper" "$n.lod3|gltf_samples/$s|--lod 3")
done
if [ "$quick" -eq 0 ]; then
  cases+=("cow.default|../shared/corpus/classic/cow.glb|" "cow.paper|../shared/corpus/classic/cow.glb|--preset paper"
          "cow.lod3|../shared/corpus/classic/cow.glb|--lod 3")
  for c in RobotExpressive Fox CesiumMan; do
    cases+=("$c.default|../shared/corpus/$c/$c.glb|" "$c.paper|../shared/corpus/$c/$c.glb|--preset paper"
            "$c.bake-skin|../shared/corpus/$c/$c.glb|--bake-skin")
  done
  cases+=("Fox.lod3|../shared/corpus/Fox/Fox.glb|--lod 3")
fi

# import-obj and import-pc2 build their document in memory: a generated wave on a 12 x 12 grid, 24 frames, as an
# OBJ folder and as a PC2 cache with a base OBJ (deterministic text and bytes).
python3 - "$work" <<'PY'
import math, os, struct, sys
work = sys.argv[1]
n, frames = 12, 24
faces = []
for j in range(n - 1):
    for i in range(n - 1):
        a = j * n + i + 1
        faces.append((a, a + 1, a + n + 1))
        faces.append((a, a + n + 1, a + n))
def frame(f):
    return [(i / (n - 1), j / (n - 1), 0.1 * math.sin(2 * math.pi * (i / (n - 1) + f / frames)))
            for j in range(n) for i in range(n)]
def obj(path, pts):
    with open(path, "w") as out:
        out.writelines("v %.6f %.6f %.6f\n" % p for p in pts)
        out.writelines("f %d %d %d\n" % t for t in faces)
os.makedirs(os.path.join(work, "objseq"))
for f in range(frames):
    obj(os.path.join(work, "objseq", "frame%03d.obj" % f), frame(f))
obj(os.path.join(work, "base.obj"), frame(0))
with open(os.path.join(work, "wave.pc2"), "wb") as out:
    out.write(b"POINTCACHE2\0" + struct.pack("<iiffi", 1, n * n, 0.0, 1.0, frames))
    for f in range(frames):
        for p in frame(f):
            out.write(struct.pack("<fff", *p))
PY
# The whole-file rule's paths: a .gltf output (with its .bin), and a .glb input that does not get smaller (its own
# bytes are written), made from SimpleMorph by decompress.
cases+=("SimpleMorph.gltf-out|gltf_samples/SimpleMorph/SimpleMorph.gltf||gltf"
        "AnimatedMorphCube.gltf-out|gltf_samples/AnimatedMorphCube/AnimatedMorphCube.gltf||gltf"
        "SimpleMorph.glb-in|@glb-in||")
cases+=("import-obj.default|@import-obj|" "import-obj.paper|@import-obj|--preset paper"
        "import-pc2.default|@import-pc2|" "import-pc2.lod3|@import-pc2|--lod 3")

failures=0
checked=0
new_list="$work/list"
: >"$new_list"
for c in "${cases[@]}"; do
  IFS='|' read -r name input options ext <<<"$c"
  ext="${ext:-glb}"
  case "$input" in
    @glb-in)
      (cd "$root" && "$cli" decompress gltf_samples/SimpleMorph/SimpleMorph.gltf "$work/simple-in.glb" --quiet)
      command=(compress "$work/simple-in.glb") ;;
    @import-obj) command=(import-obj "$work/objseq") ;;
    @import-pc2) command=(import-pc2 "$work/wave.pc2" "$work/base.obj") ;;
    *) command=(compress "$input") ;;
  esac
  if [ "${input:0:1}" != "@" ] && [ ! -e "$root/$input" ]; then
    if [ -n "${CI:-}" ]; then echo "FAIL: $input missing (CI is set)"; failures=$((failures + 1)); continue; fi
    echo "skip: $input absent"
    grep " $name\$" "$list" >>"$new_list" 2>/dev/null || true
    continue
  fi
  # shellcheck disable=SC2086
  if ! (cd "$root" && "$cli" "${command[@]}" "$work/$name.$ext" $options --quiet 2>"$work/stderr"); then
    echo "FAIL: $name: ${command[*]} $options -> exit $?: $(head -c 300 "$work/stderr")"
    failures=$((failures + 1))
    continue
  fi
  # A .gltf output is its JSON and its .bin.
  sum="$(cat "$work/$name.$ext" $([ "$ext" = gltf ] && [ -e "$work/$name.bin" ] && echo "$work/$name.bin") | sha256sum | cut -d' ' -f1)"
  echo "$sum  $name" >>"$new_list"
  checked=$((checked + 1))
  if [ "$update" -eq 0 ]; then
    want="$(grep " $name\$" "$list" | cut -d' ' -f1)"
    if [ -z "$want" ]; then echo "FAIL: $name has no committed sha256 (run with --update)"; failures=$((failures + 1))
    elif [ "$want" != "$sum" ]; then echo "FAIL: $name: output changed ($sum, committed $want)"; failures=$((failures + 1))
    else echo "ok: $name"; fi
  fi
done
if [ "$update" -eq 1 ]; then
  # Keep the entries this run did not produce (e.g. corpus cases under --quick).
  if [ -f "$list" ]; then
    while read -r sum name; do grep -q " $name\$" "$new_list" || echo "$sum  $name" >>"$new_list"; done <"$list"
  fi
  sort -k2 "$new_list" >"$list"
  echo "wrote $list ($checked outputs)"
  exit 0
fi
echo "$checked outputs checked, $failures failures"
[ "$failures" -eq 0 ]
