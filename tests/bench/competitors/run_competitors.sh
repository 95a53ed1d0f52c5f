#!/bin/sh
# Competitor measurements on the morph-target corpus: our `gltf-tdct compress` (default preset and a sweep of
# --target-error), npm gltfpack 1.3.0 (`-cc -af 0`, keeping every keyframe, at its default and -vp 10/12/14)
# and `gltf-transform meshopt`. Every output is measured with `gltf-tdct compare IN OUT --json` (animated and
# key-frame form) and gzip -9 (zlib level 9); make_table.mjs writes the markdown table.
#
# usage: run_competitors.sh GLTF_TDCT [OUT.md] [WORK_DIR]
#   GLTF_TDCT  the built converter, e.g. build/converter/gltf-tdct
#   OUT.md     default tests/bench/results/competitors.md
#   WORK_DIR   outputs and JSON reports, default /tmp/gltf-tdct-competitors
# Needs ./install.sh first (node_modules/) and the shared corpus at ../shared/corpus beside the repository.
set -eu
here=$(cd "$(dirname "$0")" && pwd)
repo=$(cd "$here/../../.." && pwd)
tdct=$(cd "$(dirname "$1")" && pwd)/$(basename "$1")
out_md=${2:-$repo/tests/bench/results/competitors.md}
work=${3:-/tmp/gltf-tdct-competitors}
corpus=$repo/../shared/corpus
gltfpack=$here/node_modules/.bin/gltfpack
gltf_transform=$here/node_modules/.bin/gltf-transform
[ -x "$gltfpack" ] && [ -x "$gltf_transform" ] || { echo "run $here/install.sh first" >&2; exit 1; }
[ -d "$corpus" ] || { echo "no corpus at $corpus" >&2; exit 1; }

assets="AnimatedMorphCube/glTF/AnimatedMorphCube.gltf AnimatedMorphSphere/glTF/AnimatedMorphSphere.gltf
MorphPrimitivesTest/glTF/MorphPrimitivesTest.gltf MorphStressTest/glTF/MorphStressTest.gltf
SimpleMorph/glTF/SimpleMorph.gltf RobotExpressive/RobotExpressive.glb classic/cow.glb classic/horse-gallop.glb"
target_errors="0.2 0.1 0.05 0.02 0.01 0.005"

rm -rf "$work"
mkdir -p "$work"

# measure ASSET TOOL SETTING IN OUT: appends {asset, tool, setting, gzipBytes, compare} to results.jsonl
# (gzipBytes: the output and its external files, see asset_gzip_size.mjs).
measure() {
  "$tdct" compare "$4" "$5" --json > "$5.compare.json"
  gzip_bytes=$(node "$here/asset_gzip_size.mjs" "$5")
  node -e 'const [asset, tool, setting, gz, report] = process.argv.slice(1);
    const compare = JSON.parse(require("fs").readFileSync(report, "utf8"));
    console.log(JSON.stringify({asset, tool, setting, gzipBytes: Number(gz), compare}));' \
    "$1" "$2" "$3" "$gzip_bytes" "$5.compare.json" >> "$work/results.jsonl"
}

for asset in $assets; do
  in=$corpus/$asset
  name=$(basename "$asset" | sed 's/\.[^.]*$//')
  echo "== $name" >&2
  measure "$name" input - "$in" "$in"
  "$tdct" compress "$in" "$work/$name.tdct.glb" --quiet
  measure "$name" gltf-tdct default "$in" "$work/$name.tdct.glb"
  for e in $target_errors; do
    "$tdct" compress "$in" "$work/$name.tdct-$e.glb" --quiet --target-error "$e"
    measure "$name" gltf-tdct "--target-error $e" "$in" "$work/$name.tdct-$e.glb"
  done
  "$gltfpack" -i "$in" -o "$work/$name.gltfpack.glb" -cc -af 0 > /dev/null
  measure "$name" gltfpack "-cc -af 0" "$in" "$work/$name.gltfpack.glb"
  for vp in 10 12 14; do
    "$gltfpack" -i "$in" -o "$work/$name.gltfpack-vp$vp.glb" -cc -af 0 -vp "$vp" > /dev/null
    measure "$name" gltfpack "-cc -af 0 -vp $vp" "$in" "$work/$name.gltfpack-vp$vp.glb"
  done
  "$gltf_transform" meshopt "$in" "$work/$name.gltf-transform.glb" > /dev/null
  measure "$name" gltf-transform meshopt "$in" "$work/$name.gltf-transform.glb"
done

node "$here/make_table.mjs" "$work/results.jsonl" \
  "$(git -C "$repo" rev-parse --short HEAD) ($(uname -m), $(nproc) cores, $(date -u +%Y-%m-%d))" > "$out_md"
echo "wrote $out_md" >&2
