#!/usr/bin/env bash
# The round trip of issue 28: every validation scene (scripts/make_references.py's list) written as
# Mitsuba 3 XML by scripts/mitsuba_scene.py --xml and read back by vrc's Mitsuba loader renders the
# same image as its JSON: bit-identical, or within the noise of another seed (scripts/within-noise.py).
#   tests/mitsuba_round_trip.sh VRC_RENDER SOURCE_DIR VRC_SMOKE LIBVRC
set -euo pipefail
render="$1" src="$2" smoke="$3" lib="$4"
py=""
for candidate in /usr/bin/python3 python3; do
  if command -v "$candidate" >/dev/null 2>&1 && "$candidate" -c "import numpy" 2>/dev/null; then py="$candidate"; break; fi
done
[[ -n "$py" ]] || { echo "mitsuba_round_trip: no python3 with numpy" >&2; exit 1; }
tmp="$(mktemp -d)"; trap 'rm -rf "$tmp"' EXIT
mkdir -p "$tmp/xml" "$tmp/a" "$tmp/b" "$tmp/c"
scenes=$("$py" -c "import sys; sys.path.insert(0, '$src/scripts'); import make_references as m; print(' '.join(m.VALIDATION_SCENES))")
size="${VRC_ROUND_TRIP_SIZE:-32x32}" spp="${VRC_ROUND_TRIP_SPP:-16}"
for n in $scenes; do
  VRC_SMOKE="$smoke" "$py" "$src/scripts/mitsuba_scene.py" "$src/tests/scenes/$n.json" --xml "$tmp/xml/$n.xml" >/dev/null
  "$render" "$src/tests/scenes/$n.json" -o "$tmp/a/$n.exr" --size "$size" --spp "$spp" --seed 1 -q
  "$render" "$src/tests/scenes/$n.json" -o "$tmp/b/$n.exr" --size "$size" --spp "$spp" --seed 2 -q
  "$render" "$tmp/xml/$n.xml" -o "$tmp/c/$n.exr" --size "$size" --spp "$spp" --seed 1 -q 2>"$tmp/$n.warnings"
  # The XML that the script writes is exact: reading it back warns about nothing.
  if [[ -s "$tmp/$n.warnings" ]]; then echo "$n: unexpected warnings:"; cat "$tmp/$n.warnings"; exit 1; fi
done
rm -f "$tmp"/*/*.png
VRC_LIBRARY="$lib" "$py" "$src/scripts/within-noise.py" "$tmp/a" "$tmp/b" "$tmp/c"
