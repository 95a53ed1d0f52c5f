#!/usr/bin/env bash
# Rate-control accuracy on the corpus (issue 11): for each asset and request, what `gltf-tdct compress` reached,
# measured as a user would with `gltf-tdct compare IN OUT --json`:
#   --target-error T   the animated rmse (at the animation's key times, as a loader shows it) and the key-frame
#                      form's rmse (each morph target alone); rate control keeps the larger within [0.95 T, T]
#                      unless compress warned that T is out of reach (below the base mesh's own error, or above
#                      what the smallest stream gives), so the check is: larger / T in [0.95, 1.0 + 0.05]
#                      (the tracks' and the static meshes' own errors add a little), or a warning
#   --target-bpfv B    the motion streams' bits per frame and vertex (from compress --json), within [0.9 B, B] or
#                      a warning
# Prints one table row per run and exits 1 if a check failed.
#   usage: tests/bench/rate_control_accuracy.sh GLTF_TDCT [ASSET...]
#   ASSET: names under ../shared/corpus (default: every corpus asset with animations, about a minute)
# Without the corpus it skips with a message (exit 0), and fails when the CI environment variable is set.
set -uo pipefail
cli=$(cd "$(dirname "$1")" && pwd)/$(basename "$1")
shift
here=$(cd "$(dirname "$0")" && pwd)
corpus=$(cd "$here/../../../shared/corpus" 2>/dev/null && pwd) || corpus=""
if [ -z "$corpus" ]; then
  if [ -n "${CI:-}" ]; then echo "FAIL: no corpus at ../shared/corpus (CI is set)"; exit 1; fi
  echo "SKIP: no corpus at ../shared/corpus"
  exit 0
fi
assets=("$@")
[ ${#assets[@]} -gt 0 ] || assets=(AnimatedMorphSphere/glTF/AnimatedMorphSphere.gltf AnimatedMorphCube/glTF/AnimatedMorphCube.gltf
                                   MorphStressTest/glTF/MorphStressTest.gltf MorphPrimitivesTest/glTF/MorphPrimitivesTest.gltf
                                   SimpleMorph/glTF/SimpleMorph.gltf RobotExpressive/RobotExpressive.glb Fox/Fox.glb
                                   CesiumMan/CesiumMan.glb SimpleSkin/SimpleSkin.gltf classic/cow.glb classic/horse-gallop.glb)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
failures=0 runs=0

printf '| asset | request | reached (animated) | key-frame form | reached / requested | warning |\n|---|---|---|---|---|---|\n'
for asset in "${assets[@]}"; do
  in="$corpus/$asset"
  if [ ! -f "$in" ]; then
    if [ -n "${CI:-}" ]; then echo "FAIL: $in missing"; failures=$((failures + 1)); fi
    echo "SKIP: $in missing"
    continue
  fi
  name=$(basename "$asset" | sed 's/\.[^.]*$//')
  for request in "--target-error 0.05" "--target-error 0.01" "--target-error 0.002" "--target-bpfv 1" "--target-bpfv 4"; do
    runs=$((runs + 1))
    # shellcheck disable=SC2086
    "$cli" compress "$in" "$work/out.glb" $request --json > "$work/report.json" 2> "$work/stderr"
    code=$?
    warning=$(grep -v "kept as it was\|nothing was coded" "$work/stderr" | grep "warning" | sed 's/^warning: //' | tr '\n' ' ' | cut -c1-160)
    if [ $code -ne 0 ]; then
      echo "FAIL: $name $request: exit $code: $(head -c 300 "$work/stderr")"
      failures=$((failures + 1))
      continue
    fi
    value=${request#* }
    if [ "${request%% *}" = "--target-error" ]; then
      "$cli" compare "$in" "$work/out.glb" --json > "$work/compare.json" 2>/dev/null
      read -r animated keyframes ratio < <(python3 - "$work/compare.json" "$value" <<'EOF'
import json, sys
j = json.load(open(sys.argv[1]))
a = j["animated"]["overall"]["rmsePercent"]
k = j["keyframes"]["overall"]["rmsePercent"] if "keyframes" in j else a
print(f"{a:.5f} {k:.5f} {max(a, k) / float(sys.argv[2]):.3f}")
EOF
)
      ok=$(python3 -c "print(int(0.95 <= $ratio <= 1.05))")
      printf '| %s | %s | %s %% | %s %% | %s | %s |\n' "$name" "$request" "$animated" "$keyframes" "$ratio" "${warning:--}"
    else
      read -r reached ratio < <(python3 - "$work/report.json" "$value" <<'EOF'
import json, sys
j = json.load(open(sys.argv[1]))
prims = [p for p in j.get("primitives", []) if p.get("compressed")]
bits = sum(8.0 * p["motion_bytes"] for p in prims)
vf = sum(p["vertices"] * p["frames"] for p in prims)
bpfv = bits / vf if vf else 0.0
print(f"{bpfv:.4f} {bpfv / float(sys.argv[2]):.3f}")
EOF
)
      ok=$(python3 -c "print(int(0.90 <= $ratio <= 1.0))")
      printf '| %s | %s | %s bpfv | - | %s | %s |\n' "$name" "$request" "$reached" "$ratio" "${warning:--}"
    fi
    if [ "$ok" != 1 ] && [ -z "$warning" ]; then
      echo "FAIL: $name $request: reached/requested $ratio and no warning"
      failures=$((failures + 1))
    fi
  done
done
echo "rate control accuracy: $runs runs, $failures failures"
[ $failures -eq 0 ]
