#!/bin/sh
# Competitor measurements on every animated corpus asset (morph-target and skinned) and gltf_samples/: our plain
# `gltf-tdct compress` (no flags: static and skinned meshes Draco-coded too, precisions from the error budget, as a
# user comparing whole files with gltfpack runs it) and a sweep of --target-error; our `--preset paper` at its
# default step and three --step values (assets with morph targets only: the paper's codec is for vertex
# animations), npm gltfpack 1.3.0 (`-cc -af 0`, keeping every keyframe, at its default and -vp 10/12/14),
# `gltf-transform meshopt` and `gltf-transform draco`. Every output is measured with `gltf-tdct compare IN OUT
# --json` (animated and key-frame form), gzip -9 (zlib level 9) and file_parts.py (bytes and gzip bytes by part:
# JSON, geometry, motion, tracks, images), and every encode and decode is timed (wall time, median of 3 runs):
#   encode  the command that wrote the output (gltf-tdct compress / gltfpack / gltf-transform meshopt|draco)
#   decode  ours: `gltf-tdct decompress OUT DEC.glb`; the others: `node decode_gltf_transform.mjs OUT DEC.glb`
#           (glTF-Transform reader + npm meshoptimizer / draco3dgltf decoders, writes a .glb without
#           EXT_meshopt_compression / KHR_draco_mesh_compression), which also reports its in-process read time.
# make_table.mjs writes the markdown table, rd_<asset>.svg plots beside it, and the headline (printed last):
# ours / gltfpack size at equal or lower rmse, and our rmse / the paper preset's at equal bpfv_file.
#
# usage: run_competitors.sh GLTF_TDCT [OUT.md] [WORK_DIR] [EXTRA_PATHS...]
#   GLTF_TDCT    the built converter, e.g. build/converter/gltf-tdct (copy it first if others rebuild)
#   OUT.md       default tests/bench/results/competitors.md; the SVG plots go to its folder
#   WORK_DIR     outputs, JSON reports and logs, default /tmp/gltf-tdct-competitors (emptied first)
#   EXTRA_PATHS  more .gltf/.glb files, or folders searched for them (*.tdct.glb skipped), measured after the
#                corpus and gltf_samples/*/*.gltf; an asset whose content (file + external files) was already
#                measured is listed once
#   ANIMGEN      (environment) tdct-animgen, for the generated kinds (default: beside GLTF_TDCT, or its build tree)
#   GENERATED    (environment) the generated kinds measured (default: all six; "" for none)
#   ONLY="A B"   (environment) measure only the assets with these names, e.g. ONLY="Fox SimpleSkin", while iterating
# Needs ./install.sh first (node_modules/) and the shared corpus at ../shared/corpus beside the repository.
set -eu
here=$(cd "$(dirname "$0")" && pwd)
repo=$(cd "$here/../../.." && pwd)
[ $# -ge 1 ] || { sed -n '/^# usage/,/^# Needs/p' "$0" >&2; exit 1; }
tdct=$(cd "$(dirname "$1")" && pwd)/$(basename "$1")
out_md=${2:-$repo/tests/bench/results/competitors.md}
work=${3:-/tmp/gltf-tdct-competitors}
[ $# -ge 3 ] && shift 3 || shift $#
corpus=$(cd "$repo/../shared/corpus" 2>/dev/null && pwd || echo "$repo/../shared/corpus")
gltfpack=$here/node_modules/.bin/gltfpack
gltf_transform=$here/node_modules/.bin/gltf-transform
decoder=$here/decode_gltf_transform.mjs
[ -x "$gltfpack" ] && [ -x "$gltf_transform" ] || { echo "run $here/install.sh first" >&2; exit 1; }
[ -d "$corpus" ] || { echo "no corpus at $corpus" >&2; exit 1; }

target_errors="0.2 0.1 0.05 0.02 0.01 0.005 0.002"
# paper preset: its default step ((max - min) / 255 of the coefficients) and these fixed steps, % of the diagonal
paper_steps="0.2 0.05 0.01"
# our reference row: plain compress, no flags (the setting label in the results)
ours_label="(no flags)"

rm -rf "$work"
mkdir -p "$work/dec"
: > "$work/results.jsonl"
: > "$work/assets.tsv"
: > "$work/seen.txt"
: > "$work/duplicates.tsv"
log=$work/tools.log

# ---- asset list: corpus, gltf_samples/*/*.gltf, extra paths; one line "name<TAB>path"; duplicates by content
add_asset() {
  [ -f "$1" ] || { echo "skipping $1: not a file" >&2; return 0; }
  set -- "$(readlink -f "$1")"
  case $1 in *.tdct.glb) return 0 ;; esac
  id=$(node "$here/asset_id.mjs" "$1") || { echo "skipping $1: not readable as glTF" >&2; return 0; }
  first=$(awk -v id="$id" '$1 == id { print $2; exit }' "$work/seen.txt")
  if [ -n "$first" ]; then
    awk -F "\t" -v p="$1" '$2 == p || $1 == p { f = 1 } END { exit !f }' "$work/assets.tsv" "$work/duplicates.tsv" && return 0
    printf '%s\t%s\n' "$1" "$first" >> "$work/duplicates.tsv"
    return 0
  fi
  base=$(basename "$1" | sed 's/\.[^.]*$//')
  name=$base; n=1
  while awk -F "\t" -v n="$name" '$1 == n { f = 1 } END { exit !f }' "$work/assets.tsv"; do n=$((n + 1)); name=$base-$n; done
  printf '%s %s\n' "$id" "$name" >> "$work/seen.txt"
  printf '%s\t%s\n' "$name" "$1" >> "$work/assets.tsv"
}
for asset in AnimatedMorphCube/glTF/AnimatedMorphCube.gltf AnimatedMorphSphere/glTF/AnimatedMorphSphere.gltf \
  MorphPrimitivesTest/glTF/MorphPrimitivesTest.gltf MorphStressTest/glTF/MorphStressTest.gltf \
  SimpleMorph/glTF/SimpleMorph.gltf RobotExpressive/RobotExpressive.glb Fox/Fox.glb CesiumMan/CesiumMan.glb \
  SimpleSkin/SimpleSkin.gltf classic/cow.glb classic/horse-gallop.glb; do
  add_asset "$corpus/$asset"
done
for f in "$repo"/gltf_samples/*/*.gltf; do add_asset "$f"; done
# The generated kinds (src/testgen), issue 11's vertex-cache set beside the classic corpus: 3000 vertices x 120
# frames, seed 1, as tdct_bench_quantiser; written by tdct-animgen (ANIMGEN, else beside GLTF_TDCT or in its build
# tree). GENERATED="" leaves them out.
animgen=${ANIMGEN:-}
for a in "$(dirname "$tdct")/tdct-animgen" "$(dirname "$tdct")/../src/testgen/tdct-animgen"; do
  [ -z "$animgen" ] && [ -x "$a" ] && animgen=$a
done
generated=${GENERATED-articulated-limbs cloth-wave rigid-parts twisting-bar facial-blend-shapes piecewise-affine}
if [ -n "$generated" ] && [ -z "$animgen" ]; then
  echo "no tdct-animgen beside $tdct (set ANIMGEN): the generated kinds are left out" >&2
elif [ -n "$generated" ]; then
  mkdir -p "$work/generated"
  for k in $generated; do
    "$animgen" --kind "$k" --vertices 3000 --frames 120 --seed 1 --out "$work/generated/generated-$k.glb" >> "$log"
    add_asset "$work/generated/generated-$k.glb"
  done
fi
for p in "$@"; do
  if [ -d "$p" ]; then
    find "$p" -type f \( -name '*.gltf' -o -name '*.glb' \) ! -name '*.tdct.glb' | sort > "$work/found.txt"
    while IFS= read -r f; do add_asset "$f"; done < "$work/found.txt"
  else
    add_asset "$p"
  fi
done

if [ -n "${ONLY:-}" ]; then
  awk -F "\t" -v only=" $ONLY " 'index(only, " " $1 " ")' "$work/assets.tsv" > "$work/only.tsv"
  mv "$work/only.tsv" "$work/assets.tsv"
fi

# ---- timing: timed3 STDOUT_FILE CMD...: runs CMD 3 times (stdout to STDOUT_FILE, stderr to the log), prints the
# median wall time in microseconds; returns CMD's status if a run fails.
now_us() { echo $(( $(date +%s%N) / 1000 )); }
timed3() {
  o=$1; shift; ts=""
  for i in 1 2 3; do
    s=$(now_us)
    "$@" > "$o" 2>> "$log" || return $?
    ts="$ts $(( $(now_us) - s ))"
  done
  echo $ts | tr ' ' '\n' | sort -n | sed -n 2p
}

# row ASSET TOOL SETTING JSON_FIELDS: appends {asset, tool, setting, ...fields} to results.jsonl
row() {
  printf '{"asset":"%s","tool":"%s","setting":"%s",%s}\n' "$1" "$2" "$3" "$4" >> "$work/results.jsonl"
}

# measure ASSET TOOL SETTING IN OUT ENCODE_US: compare, gzip size, decode timing; appends one row
# (gzipBytes: the output and its external files, see asset_gzip_size.mjs).
measure() {
  rep=$work/$(basename "$5").compare.json
  if ! "$tdct" compare "$4" "$5" --json > "$rep" 2>> "$log"; then
    echo "  $2 $3: compare failed (see $log)" >&2
    row "$1" "$2" "$3" "\"failed\":\"compare\",\"encodeUs\":${6:-null}"
    return 0
  fi
  gzip_bytes=$(node "$here/asset_gzip_size.mjs" "$5")
  dec=$work/dec/$(basename "$5" | sed 's/\.[^.]*$//').glb
  if [ "$2" = input ]; then
    decode='"decodeUs":null'
  elif [ "$2" = gltf-tdct ] || [ "$2" = gltf-tdct-paper ]; then
    us=$(timed3 /dev/null "$tdct" decompress "$5" "$dec") && decode="\"decodeUs\":$us" || decode='"decodeUs":null,"decodeFailed":true'
  else
    if us=$(timed3 "$dec.json" node "$decoder" "$5" "$dec"); then
      decode="\"decodeUs\":$us,\"decodeInProcess\":$(cat "$dec.json")"
    else
      decode='"decodeUs":null,"decodeFailed":true'
    fi
  fi
  rm -f "$dec"
  parts=$(python3 "$here/file_parts.py" --json "$5" 2>> "$log") || parts=null
  row "$1" "$2" "$3" "\"source\":\"$(printf '%s' "$4" | sed 's/\\/\\\\/g; s/"/\\"/g')\",\"gzipBytes\":$gzip_bytes,\"parts\":$parts,\"encodeUs\":${6:-null},$decode,\"compare\":$(tr -d "\n" < "$rep")"
}

# encode ASSET TOOL SETTING IN OUT CMD...: times CMD (3 runs), then measures OUT; a failing tool gets a row
# with "failed" instead of stopping the suite.
encode() {
  a=$1; t=$2; st=$3; i=$4; o=$5; shift 5
  if us=$(timed3 /dev/null "$@"); then
    measure "$a" "$t" "$st" "$i" "$o" "$us"
  else
    echo "  $t $st failed (see $log)" >&2
    row "$a" "$t" "$st" '"failed":true'
  fi
}

node "$decoder" --load-only  # warm the file cache once
startup=$(timed3 /dev/null node "$decoder" --load-only)
node_startup="\"decoderStartupUs\":$startup,\"nodeVersion\":\"$(node --version)\""

while IFS='	' read -r name in; do
  echo "== $name ($in)" >&2
  echo "== $name" >> "$log"
  measure "$name" input - "$in" "$in"
  kind=$(node "$here/asset_kind.mjs" "$in")
  row "$name" kind - "\"kind\":\"$kind\""
  encode "$name" gltf-tdct "$ours_label" "$in" "$work/$name.tdct.glb" "$tdct" compress "$in" "$work/$name.tdct.glb" --quiet
  for e in $target_errors; do
    encode "$name" gltf-tdct "--target-error $e" "$in" "$work/$name.tdct-$e.glb" \
      "$tdct" compress "$in" "$work/$name.tdct-$e.glb" --quiet --target-error "$e"
  done
  case $kind in *morph=1*)
    encode "$name" gltf-tdct-paper "--preset paper" "$in" "$work/$name.paper.glb" \
      "$tdct" compress "$in" "$work/$name.paper.glb" --quiet --preset paper
    for st in $paper_steps; do
      encode "$name" gltf-tdct-paper "--preset paper --step $st" "$in" "$work/$name.paper-$st.glb" \
        "$tdct" compress "$in" "$work/$name.paper-$st.glb" --quiet --preset paper --step "$st"
    done ;;
  esac
  encode "$name" gltfpack "-cc -af 0" "$in" "$work/$name.gltfpack.glb" \
    "$gltfpack" -i "$in" -o "$work/$name.gltfpack.glb" -cc -af 0
  for vp in 10 12 14; do
    encode "$name" gltfpack "-cc -af 0 -vp $vp" "$in" "$work/$name.gltfpack-vp$vp.glb" \
      "$gltfpack" -i "$in" -o "$work/$name.gltfpack-vp$vp.glb" -cc -af 0 -vp "$vp"
  done
  encode "$name" gltf-transform meshopt "$in" "$work/$name.meshopt.glb" \
    "$gltf_transform" meshopt "$in" "$work/$name.meshopt.glb"
  encode "$name" gltf-transform draco "$in" "$work/$name.draco.glb" \
    "$gltf_transform" draco "$in" "$work/$name.draco.glb"
done < "$work/assets.tsv"

printf '{%s,"duplicates":%s}\n' "$node_startup" \
  "$(node -e 'const l = require("fs").readFileSync(process.argv[1], "utf8").trim();
    console.log(JSON.stringify(l ? l.split("\n").map((x) => x.split("\t")) : []));' "$work/duplicates.tsv")" > "$work/run.json"
node "$here/make_table.mjs" "$work/results.jsonl" \
  "$(git -C "$repo" rev-parse --short HEAD) ($(uname -m), $(nproc) cores, $(date -u +%Y-%m-%d))" \
  "$work/run.json" "$(dirname "$out_md")" "$work/headline.txt" "$repo" "$work/readme_table.md" > "$out_md"
echo "wrote $out_md, $(dirname "$out_md")/rd_*.svg and $work/readme_table.md (the README's Results table)" >&2
cat "$work/headline.txt"
