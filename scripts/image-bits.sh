#!/usr/bin/env bash
# Image bits of every test and example scene: renders each one small (24x24, 2 spp, frame 0) with pt,
# rc, rc with every cached component on (planner=0, direct_lights=0: the ss_lights cache too) and pm,
# and prints one line per render, "SCENE CONFIG SHA256" of the EXR (or "FAILED: message").
# A refactor must leave this output unchanged:
#
#   scripts/image-bits.sh > before.txt       # on the base commit
#   scripts/image-bits.sh --compare before.txt  # after the change: exit status 1 on any difference
#
# A change that is allowed to change bits must agree within noise instead: keep the images of the
# base with two seeds and those of the change, and compare them (scripts/within-noise.py):
#
#   VRC_BITS_SEED=1 scripts/image-bits.sh --keep a > /dev/null   # base
#   VRC_BITS_SEED=2 scripts/image-bits.sh --keep b > /dev/null   # base, another seed
#   VRC_BITS_SEED=1 scripts/image-bits.sh --keep c > /dev/null   # the change
#   scripts/within-noise.py a b c
#
# VRC_RENDER (default build/vrc-render) is the renderer to run; VRC_BITS_SIZE (24), VRC_BITS_SPP (2)
# and VRC_BITS_SEED (the renderer's default) set the renders, VRC_BITS_CONFIGS (e.g. "rc rc-all")
# which of the four configurations run.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

compare="" keep=""
while [[ $# -gt 0 ]]; do
  case "$1" in
    --compare) compare="${2:?--compare needs the file of a previous run}"; shift 2 ;;
    --keep) keep="${2:?--keep needs a folder}"; mkdir -p "$keep"; keep="$(cd "$keep" && pwd)"; shift 2 ;;
    *) echo "image-bits.sh: unknown argument $1" >&2; exit 2 ;;
  esac
done
size="${VRC_BITS_SIZE:-24}"
spp="${VRC_BITS_SPP:-2}"
seed_flags=()
[[ -n "${VRC_BITS_SEED:-}" ]] && seed_flags=(--seed "$VRC_BITS_SEED")
render="${VRC_RENDER:-build/vrc-render}"
[[ -x "$render" ]] || { echo "image-bits.sh: $render is not built" >&2; exit 1; }

work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT

# A copy of the scene at size x size with its relative file names made absolute (the copy lives elsewhere).
shrink() {
  python3 - "$1" "$2" "$size" <<'EOF'
import json, os, sys
src, dst, size = sys.argv[1], sys.argv[2], int(sys.argv[3])
base = os.path.dirname(os.path.abspath(src))
scene = json.load(open(src))
# The scene format's file names (docs/scene-format.md): obj shapes, a medium's obj shape, its grid.
def absolute(item, *keys):
    for key in keys:
        if isinstance(item, dict) and isinstance(item.get(key), str) and not os.path.isabs(item[key]):
            item[key] = os.path.join(base, item[key])
for shape in scene.get("shapes", []):
    absolute(shape, "file")
for medium in scene.get("media", []):
    absolute(medium.get("shape"), "file")
    absolute(medium.get("density"), "file", "frames")
scene["camera"]["width"] = size
scene["camera"]["height"] = size
json.dump(scene, open(dst, "w"))
EOF
}

configs=("pt|--integrator pt" "rc|--integrator rc" "rc-all|--integrator rc --option planner=0 --option direct_lights=0"
         "pm|--integrator pm")
out="$work/bits.txt"
: > "$out"
# VRC_BITS_CONFIGS: the names of the configurations to render (default: all four).
if [[ -n "${VRC_BITS_CONFIGS:-}" ]]; then
  chosen=()
  for config in "${configs[@]}"; do
    [[ " $VRC_BITS_CONFIGS " == *" ${config%%|*} "* ]] && chosen+=("$config")
  done
  configs=("${chosen[@]}")
fi
for scene in tests/scenes/*.json examples/scenes/*.json; do
  small="$work/$(basename "$scene")"
  shrink "$scene" "$small"
  for config in "${configs[@]}"; do
    name="${config%%|*}"
    read -r -a flags <<< "${config#*|}"
    rm -f "$work"/out*.exr
    # An animation writes out_0000.exr (the frame's number before the extension).
    if message="$("$render" "$small" -o "$work/out.exr" "${flags[@]}" --spp "$spp" "${seed_flags[@]}" --frames 0 --quiet 2>&1)"; then
      images=("$work"/out*.exr)
      if [[ -e "${images[0]}" ]]; then
        [[ -n "$keep" ]] && cp "${images[0]}" "$keep/${scene%%/*}-$(basename "$scene" .json)-$name.exr"
        echo "$scene $name $(cat "${images[@]}" | sha256sum | cut -d' ' -f1)" >> "$out"
      else
        echo "$scene $name NO IMAGE" >> "$out"
      fi
    else
      message="${message//$work/TMP}"
      echo "$scene $name FAILED: ${message//$'\n'/ }" >> "$out"
    fi
  done
done

if [[ -n "$compare" ]]; then
  if diff "$compare" "$out"; then
    echo "image-bits.sh: $(wc -l < "$out") renders, all bits identical to $compare"
  else
    echo "image-bits.sh: renders differ from $compare" >&2
    exit 1
  fi
else
  cat "$out"
fi
