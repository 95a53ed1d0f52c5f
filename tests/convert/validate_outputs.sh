#!/usr/bin/env bash
# Compresses and decompresses every asset of gltf_samples/ and ../shared/corpus/ and runs the Khronos
# glTF-Validator on each output. An output may not have more errors or warnings than its input (three corpus
# files carry skinning warnings of their own); outputs of clean inputs must be clean.
set -u
tool=$1
root=$2
validator="$root/tests/validator/validate.mjs"
if [ ! -d "$root/tests/validator/node_modules/gltf-validator" ]; then
  echo "glTF-Validator not installed: run tests/validator/install.sh" >&2
  exit 1
fi
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
counts() {  # prints "errors warnings" for one file
  node "$validator" "$1" 2>/dev/null | sed -n 's/.*: \([0-9]*\) errors, \([0-9]*\) warnings.*/\1 \2/p' | head -1
}
status=0
checked=0
for dir in "$root/gltf_samples" "$root/../shared/corpus"; do
  if [ ! -d "$dir" ]; then
    # CI must not pass silently without the shared corpus.
    if [ -n "${CI:-}" ]; then echo "FAIL: $dir not found and CI is set (the shared corpus is required)"; status=1; continue; fi
    echo "skipping $dir: not found"
    continue
  fi
  while IFS= read -r input; do
    name=$(basename "$input"); name=${name%.*}
    "$tool" compress "$input" "$out/$name.tdct.glb" --quiet || { echo "FAIL compress $input"; status=1; continue; }
    "$tool" decompress "$out/$name.tdct.glb" "$out/$name.plain.glb" > /dev/null || { echo "FAIL decompress $input"; status=1; continue; }
    # Also with the static and skinned meshes kept as they are (the default Draco-codes them).
    "$tool" compress "$input" "$out/$name.static.tdct.glb" --keep-static --quiet || { echo "FAIL compress --keep-static $input"; status=1; continue; }
    "$tool" decompress "$out/$name.static.tdct.glb" "$out/$name.static.plain.glb" > /dev/null || { echo "FAIL decompress $input (static)"; status=1; continue; }
    outputs=("$out/$name.tdct.glb" "$out/$name.plain.glb" "$out/$name.static.tdct.glb" "$out/$name.static.plain.glb")
    # Skinned assets also with the skins baked into morph-target key frames (compress --bake-skin).
    if grep -aq '"skins"' "$input"; then
      "$tool" compress "$input" "$out/$name.bake.tdct.glb" --bake-skin --quiet || { echo "FAIL compress --bake-skin $input"; status=1; continue; }
      "$tool" decompress "$out/$name.bake.tdct.glb" "$out/$name.bake.plain.glb" > /dev/null || { echo "FAIL decompress $input (baked)"; status=1; continue; }
      outputs+=("$out/$name.bake.tdct.glb" "$out/$name.bake.plain.glb")
    fi
    # Morph-target assets also with levels of detail (MSFT_lod nodes over shared accessors), with and without
    # Draco, decoded in full and as one level.
    if grep -aq '"targets"' "$input"; then
      "$tool" compress "$input" "$out/$name.lod.tdct.glb" --lod 3 --quiet || { echo "FAIL compress --lod 3 $input"; status=1; continue; }
      "$tool" decompress "$out/$name.lod.tdct.glb" "$out/$name.lod.plain.glb" > /dev/null || { echo "FAIL decompress $input (lod)"; status=1; continue; }
      "$tool" decompress "$out/$name.lod.tdct.glb" "$out/$name.lod1.plain.glb" --lod 1 > /dev/null || { echo "FAIL decompress --lod 1 $input"; status=1; continue; }
      "$tool" compress "$input" "$out/$name.lod.nodraco.tdct.glb" --lod 3 --no-draco --quiet || { echo "FAIL compress --lod 3 --no-draco $input"; status=1; continue; }
      outputs+=("$out/$name.lod.tdct.glb" "$out/$name.lod.plain.glb" "$out/$name.lod1.plain.glb" "$out/$name.lod.nodraco.tdct.glb")
    fi
    read -r in_e in_w <<< "$(counts "$input")"
    for output in "${outputs[@]}"; do
      read -r e w <<< "$(counts "$output")"
      checked=$((checked + 1))
      if [ -z "$e" ] || [ "$e" -gt 0 ] || [ "$w" -gt "${in_w:-0}" ]; then
        echo "FAIL $output: $e errors, $w warnings (input: $in_e errors, $in_w warnings)"
        node "$validator" "$output" | head -20
        status=1
      else
        echo "ok   $(basename "$output"): $e errors, $w warnings (input had $in_w warnings)"
      fi
    done
  done < <(find "$dir" \( -name '*.gltf' -o -name '*.glb' \) ! -name '*.tdct.*' | sort)
done
echo "$checked outputs validated"
[ "$checked" -gt 0 ] || status=1
exit $status
