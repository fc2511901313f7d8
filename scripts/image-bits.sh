#!/usr/bin/env bash
# Image bits of every test and example scene: renders each one small (24x24, 2 spp, frame 0) with pt,
# rc, rc with every cached component on (planner=0, direct_lights=0: the ss_lights cache too) and pm,
# and prints one line per render, "SCENE CONFIG SHA256" of the EXR (or "FAILED: message").
# A refactor must leave this output unchanged:
#
#   scripts/image-bits.sh > before.txt       # on the base commit
#   scripts/image-bits.sh --compare before.txt  # after the change: exit status 1 on any difference
#
# VRC_RENDER (default build/vrc-render) is the renderer to run.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

compare=""
if [[ "${1:-}" == "--compare" ]]; then
  compare="${2:?--compare needs the file of a previous run}"
fi
render="${VRC_RENDER:-build/vrc-render}"
[[ -x "$render" ]] || { echo "image-bits.sh: $render is not built" >&2; exit 1; }

work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT

# A copy of the scene at 24x24 with its relative file names made absolute (the copy lives elsewhere).
shrink() {
  python3 - "$1" "$2" <<'EOF'
import json, os, sys
src, dst = sys.argv[1], sys.argv[2]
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
scene["camera"]["width"] = 24
scene["camera"]["height"] = 24
json.dump(scene, open(dst, "w"))
EOF
}

configs=("pt|--integrator pt" "rc|--integrator rc" "rc-all|--integrator rc --option planner=0 --option direct_lights=0"
         "pm|--integrator pm")
out="$work/bits.txt"
: > "$out"
for scene in tests/scenes/*.json examples/scenes/*.json; do
  small="$work/$(basename "$scene")"
  shrink "$scene" "$small"
  for config in "${configs[@]}"; do
    name="${config%%|*}"
    read -r -a flags <<< "${config#*|}"
    rm -f "$work"/out*.exr
    # An animation writes out_0000.exr (the frame's number before the extension).
    if message="$("$render" "$small" -o "$work/out.exr" "${flags[@]}" --spp 2 --frames 0 --quiet 2>&1)"; then
      images=("$work"/out*.exr)
      if [[ -e "${images[0]}" ]]; then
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
