#!/usr/bin/env bash
# Tests of the vrc-render command line: every bad input exits with status 1 and exactly one line,
# "vrc-render: <message>", on stderr (and writes no image); a good run writes the EXR, the PNG and
# the statistics file with the required keys, and prints the one-line summary.
#
#   tests/cli_tests.sh PATH/TO/vrc-render SOURCE_DIR [CASE]
#
# CASE selects one group: "bad" or "good" (default: both). ctest runs each group as its own test.
set -uo pipefail

if [[ $# -lt 2 ]]; then
  echo "usage: $0 VRC_RENDER SOURCE_DIR [bad|good|all]" >&2
  exit 2
fi
VRC=$1
SRC=$2
GROUP=${3:-all}
TINY="$SRC/tests/scenes/cli_tiny.json"
[[ -x "$VRC" ]] || { echo "not an executable: $VRC" >&2; exit 2; }
[[ -f "$TINY" ]] || { echo "missing scene: $TINY" >&2; exit 2; }

WORK=$(mktemp -d "${TMPDIR:-/tmp}/vrc-cli-tests.XXXXXX")
trap 'rm -rf "$WORK"' EXIT
failures=0
passes=0

pass() { passes=$((passes + 1)); echo "ok   $1"; }
failed() {
  failures=$((failures + 1))
  echo "FAIL $1: $2"
  if [[ -s "$WORK/stderr" ]]; then sed 's/^/     stderr| /' "$WORK/stderr"; fi
  if [[ -s "$WORK/stdout" ]]; then sed 's/^/     stdout| /' "$WORK/stdout"; fi
}

# expect_fail NAME PATTERN ARGS...: vrc-render ARGS exits 1, prints nothing on stdout, exactly one
# line on stderr that starts with "vrc-render: " (and matches the grep -E PATTERN unless it is
# empty), and leaves no image behind.
expect_fail() {
  local name=$1 pattern=$2
  shift 2
  rm -f "$WORK/out.exr" "$WORK/out.png"
  "$VRC" "$@" >"$WORK/stdout" 2>"$WORK/stderr" </dev/null
  local rc=$?
  local lines
  lines=$(wc -l <"$WORK/stderr")
  if [[ $rc -ne 1 ]]; then failed "$name" "exit status $rc, expected 1"; return; fi
  if [[ $lines -ne 1 || -n "$(tail -c1 "$WORK/stderr")" ]]; then
    failed "$name" "expected exactly one line on stderr, got $lines newline(s)"; return
  fi
  if ! grep -q '^vrc-render: .' "$WORK/stderr"; then failed "$name" "stderr does not start with 'vrc-render: '"; return; fi
  if [[ -n "$pattern" ]] && ! grep -qE -- "$pattern" "$WORK/stderr"; then
    failed "$name" "message does not match /$pattern/"; return
  fi
  if [[ -s "$WORK/stdout" ]]; then failed "$name" "unexpected output on stdout"; return; fi
  if [[ -e "$WORK/out.exr" || -e "$WORK/out.png" ]]; then failed "$name" "an image was written"; return; fi
  pass "$name"
}

# scene NAME JSON: writes a scene file under $WORK and prints its path.
scene() {
  printf '%s\n' "$2" >"$WORK/$1.json"
  printf '%s' "$WORK/$1.json"
}

CAM='"camera": {"origin": [0, 1, 4], "target": [0, 0.5, 0], "fov": 40, "width": 16, "height": 16}'
FLOOR='{"type": "rectangle", "center": [0, 0, 0], "u": [2, 0, 0], "v": [0, 0, -2], "albedo": 0.6}'
BOX='"shape": {"type": "box", "min": [-1, 0, -1], "max": [1, 1.5, 1]}'
LIGHT='"lights": [{"type": "point", "position": [0, 1.2, 0], "intensity": 4}]'

run_bad() {
  local out="$WORK/out.exr"
  expect_fail "missing scene file" "" "$WORK/no-such-scene.json" -o "$out"
  expect_fail "malformed JSON" "" "$(scene malformed '{"camera": {"width": 16,, }')" -o "$out"
  expect_fail "unknown key (named in the message)" "colour_of_fog" \
    "$(scene unknown_key "{$CAM, \"shapes\": [$FLOOR], \"colour_of_fog\": 1, $LIGHT}")" -o "$out"
  expect_fail "negative sigma_t" "" \
    "$(scene negative_sigma_t "{$CAM, \"shapes\": [$FLOOR], \"media\": [{\"sigma_t\": -0.5, $BOX}], $LIGHT}")" -o "$out"
  expect_fail "|g| = 1" "" \
    "$(scene g_one "{$CAM, \"shapes\": [$FLOOR], \"media\": [{\"sigma_t\": 0.5, \"g\": 1.0, $BOX}], $LIGHT}")" -o "$out"
  expect_fail "|g| > 1" "" \
    "$(scene g_minus "{$CAM, \"shapes\": [$FLOOR], \"media\": [{\"sigma_t\": 0.5, \"g\": -1.5, $BOX}], $LIGHT}")" -o "$out"
  expect_fail "zero-area light" "" \
    "$(scene zero_area_light "{$CAM, \"shapes\": [$FLOOR, {\"type\": \"rectangle\", \"center\": [0, 2, 0], \"u\": [0.5, 0, 0], \"v\": [0, 0, 0], \"emission\": 10}]}")" -o "$out"
  expect_fail "zero resolution" "" \
    "$(scene zero_resolution "{\"camera\": {\"width\": 0, \"height\": 16}, \"shapes\": [$FLOOR], $LIGHT}")" -o "$out"
  # Mitsuba 3 XML (a .xml name): a refused element is named with its line.
  printf '<scene version="3.0.0">\n<sensor type="perspective"><float name="fov" value="40"/></sensor>\n<emitter type="envmap"/>\n</scene>\n' >"$WORK/sky.xml"
  expect_fail "Mitsuba XML: envmap refused with element and line" 'line 3: <emitter type="envmap">' "$WORK/sky.xml" -o "$out"
  printf '<scene version="3.0.0">\n<shape type="cube">\n</scene>\n' >"$WORK/broken.xml"
  expect_fail "Mitsuba XML: malformed XML" "line 2: malformed XML" "$WORK/broken.xml" -o "$out"
  expect_fail "unknown integrator" "" "$TINY" -o "$out" --integrator no-such-integrator
  expect_fail "bad --device 9:9" "" "$TINY" -o "$out" --device 9:9
  expect_fail "bad --spp 0" "" "$TINY" -o "$out" --spp 0
  expect_fail "non-numeric --spp" "" "$TINY" -o "$out" --spp many
  expect_fail "unknown option" "" "$TINY" -o "$out" --no-such-option
  expect_fail "no output given" "" "$TINY"
  expect_fail "no scene given" "" -o "$out"
  expect_fail "output not .exr" "" "$TINY" -o "$WORK/out.tiff"
  expect_fail "output folder missing" "" "$TINY" -o "$WORK/no/such/folder/out.exr"
  # Issue 14: debug views are checked before the render, so a bad one leaves no main image.
  expect_fail "--debug-heatmap not .exr/.png" "debug-heatmap.*\\.exr or \\.png" \
    "$TINY" -o "$out" --integrator rc --spp 1 --debug-heatmap "$WORK/heat.tiff"
  expect_fail "--debug-records with pt" "debug-records needs --integrator rc" \
    "$TINY" -o "$out" --debug-records "$WORK/records.png"
  # Special files: refused by type, never read (a FIFO would block, /dev/zero never ends).
  mkfifo "$WORK/fifo.json"
  expect_fail "a FIFO as the scene file" "FIFO, not a regular file" "$WORK/fifo.json" -o "$out"
  expect_fail "/dev/zero as an OBJ file" "OBJ file '/dev/zero'.*character device" \
    "$(scene dev_zero "{$CAM, \"shapes\": [{\"type\": \"obj\", \"file\": \"/dev/zero\"}], $LIGHT}")" -o "$out"
  # A NUL byte in a scene file is named as such, with its place.
  printf '{"camera": {"width": 16,\0 "height": 16}}' >"$WORK/nul.json"
  expect_fail "a NUL byte in the scene file" "line 1, column [0-9]+ \\(byte 25\\): a NUL byte" "$WORK/nul.json" -o "$out"
  # Values that would overflow float32 paths are refused, not rendered black.
  expect_fail "intensity 1e38" "intensity = 1e\\+38 is above 1e\\+20" \
    "$(scene huge_intensity "{$CAM, \"shapes\": [$FLOOR], \"lights\": [{\"type\": \"point\", \"position\": [0, 1.2, 0], \"intensity\": 1e38}]}")" -o "$out"
  # An option name is quoted with its control characters escaped: still one line.
  expect_fail "option name with a newline" "unknown renderer option 'a\\\\nb'" "$TINY" -o "$out" --option "$(printf 'a\nb')=1"
  # --option takes its type from the integrator's option table: an integer option refuses 2.5.
  expect_fail "--option int given a fraction" "--option record_samples takes an integer, got '2.5'" \
    "$TINY" -o "$out" --integrator rc --option record_samples=2.5
  expect_fail "--options of an unknown integrator" "unknown integrator 'xx'" --options --integrator xx
  # Issue 27: messages say how to fix it, without the C function names the user never called.
  expect_fail "missing scene file, no C function name" "^vrc-render: cannot open scene file '.*no-such-scene.json'" \
    "$WORK/no-such-scene.json" -o "$out"
  expect_fail "--photons without --integrator pm" "--photons is an option of pm \\(photon mapping\\), not of pt: add --integrator pm" \
    "$TINY" -o "$out" --photons 1000
  expect_fail "--tolerance with pm" "--tolerance is an option of rc \\(radiance cache\\), not of pm: add --integrator rc" \
    "$TINY" -o "$out" --integrator pm --tolerance 0.1
  expect_fail "--option photons=5 with pt" "--option photons is an option of pm" "$TINY" -o "$out" --option photons=5
  expect_fail "density without type heterogeneous" 'media\[0\]\.density: a density grid needs "type": "heterogeneous"' \
    "$(scene no_type "{$CAM, \"media\": [{\"density\": {\"file\": \"smoke.vdb\"}, $BOX}], $LIGHT}")" -o "$out"
  expect_fail "missing VDB names its medium" "media\\[0\\] 'smoke': '.*nosuch\\.vdb': no such density file" \
    "$(scene no_vdb "{$CAM, \"media\": [{\"name\": \"smoke\", \"type\": \"heterogeneous\", \"density\": {\"file\": \"nosuch.vdb\"}}], $LIGHT}")" -o "$out"
  expect_fail "--size without H" "--size expects WxH" "$TINY" -o "$out" --size 64x
  expect_fail "--size with --width" "exclude each other" "$TINY" -o "$out" --size 8x8 --width 8
  expect_fail "--width 0" "--width must lie in 1 to 16384" "$TINY" -o "$out" --width -3
  # Issue 29: progressive rendering's stop rules refuse what is not a number >= 0.
  expect_fail "--target-error negative" "--target-error must be a relMSE >= 0" "$TINY" -o "$out" --target-error -0.01
  expect_fail "--target-error nan" "--target-error must be a relMSE >= 0" "$TINY" -o "$out" --target-error nan
  expect_fail "--time-limit negative" "--time-limit must be a number of seconds >= 0" "$TINY" -o "$out" --time-limit -2
  expect_fail "--time-limit inf" "--time-limit must be a number of seconds >= 0" "$TINY" -o "$out" --time-limit inf
  expect_fail "--preview-every without a stop rule" "--preview-every needs --target-error or --time-limit" \
    "$TINY" -o "$out" --preview-every 1
  expect_fail "--integrator auto without a target" "--integrator auto needs --target-error or --time-limit" \
    "$TINY" -o "$out" --integrator auto
  expect_fail "--integrator auto with --spp" "--spp is not an option of auto" \
    "$TINY" -o "$out" --integrator auto --target-error 0.01 --spp 4
  expect_fail "--tolerance with auto" "--tolerance is an option of rc" \
    "$TINY" -o "$out" --integrator auto --target-error 0.01 --tolerance 0.1
  expect_fail "--target-error above its range" "target_error' = 1e\\+07 is out of range" "$TINY" -o "$out" --target-error 1e7
  # An animation of 5 frames with 3 density files: refused before any frame is rendered.
  local smoke
  smoke="$(dirname "$VRC")/vrc-smoke"
  if [[ -x "$smoke" ]]; then
    "$smoke" -o "$WORK/seq_%04d.vdb" --frames 3 --res 8 -q
    expect_fail "5 frames, 3 density files" "media\\[0\\]: 2 of frames 0 to 4 have no density file, the first frame 3 \\('seq_0003.vdb'\\)" \
      "$(scene frames5 "{$CAM, \"animation\": {\"frames\": 5}, \"media\": [{\"type\": \"heterogeneous\", \"density\": {\"frames\": \"seq_%04d.vdb\"}}], $LIGHT}")" -o "$out"
    if compgen -G "$WORK/out_*.exr" >/dev/null; then failed "5 frames, 3 density files" "frames were rendered"; fi
  fi
}

hex4() { od -An -tx1 -N4 "$1" | tr -d ' \n'; }

run_good() {
  local dir="$WORK/good"
  mkdir -p "$dir"
  "$VRC" "$TINY" -o "$dir/tiny.exr" --spp 2 --seed 3 --stats "$dir/stats.json" \
    >"$WORK/stdout" 2>"$WORK/stderr" </dev/null
  local rc=$?
  if [[ $rc -ne 0 ]]; then
    failed "good run" "exit status $rc"
  elif [[ "$(hex4 "$dir/tiny.exr" 2>/dev/null)" != "762f3101" ]]; then
    failed "good run" "tiny.exr missing or not an EXR"
  elif [[ "$(hex4 "$dir/tiny.png" 2>/dev/null)" != "89504e47" ]]; then
    failed "good run" "tiny.png missing or not a PNG"
  elif [[ ! -s "$dir/stats.json" ]]; then
    failed "good run" "stats.json missing"
  elif [[ $(wc -l <"$WORK/stdout") -ne 1 ]] ||
       ! grep -qE '^rendered 16x16, 2 spp in [0-9.]+ s \([0-9.]+[kMG]? samples/s\) on .+ -> .*tiny\.exr$' "$WORK/stdout"; then
    failed "good run" "summary line not as expected"
  else
    local key missing=""
    for key in integrator width height spp time_s device output; do
      grep -q "\"$key\":" "$dir/stats.json" || missing="$missing $key"
    done
    if [[ -n "$missing" ]]; then
      failed "good run" "stats.json lacks:$missing"
    elif ! grep -qE '"width": 16,?$' "$dir/stats.json" || ! grep -qE '"spp": 2,?$' "$dir/stats.json"; then
      failed "good run" "stats.json width/spp do not match the render"
    else
      pass "good run writes EXR, PNG, stats and the summary"
    fi
  fi

  "$VRC" "$TINY" -o "$dir/quiet.exr" --spp 1 --quiet >"$WORK/stdout" 2>"$WORK/stderr" </dev/null
  rc=$?
  if [[ $rc -ne 0 ]]; then failed "--quiet" "exit status $rc"
  elif [[ -s "$WORK/stdout" ]]; then failed "--quiet" "printed on stdout"
  elif [[ ! -s "$dir/quiet.exr" || ! -s "$dir/quiet.png" ]]; then failed "--quiet" "images missing"
  else pass "--quiet prints nothing and writes the images"; fi

  # Determinism (issue 14): the same seed on one CPU (one PoCL thread, and TBB sees one CPU: the
  # host's camera pass and waves run on one thread) and on every core with 2 PoCL threads gives
  # identical image bits, for each integrator.
  local integ same=1 first_cpu
  # The first CPU this process may run on (a container's CPU set need not hold CPU 0).
  first_cpu=$(taskset -pc $$ | sed 's/.*: *//; s/[,-].*//')
  for integ in pt rc pm; do
    taskset -c "$first_cpu" env POCL_MAX_PTHREAD_COUNT=1 "$VRC" "$TINY" -o "$dir/det_${integ}_1.exr" --integrator "$integ" \
      --spp 2 --seed 5 -q >"$WORK/stdout" 2>"$WORK/stderr" </dev/null || same=0
    POCL_MAX_PTHREAD_COUNT=2 "$VRC" "$TINY" -o "$dir/det_${integ}_2.exr" --integrator "$integ" \
      --spp 2 --seed 5 -q >"$WORK/stdout" 2>"$WORK/stderr" </dev/null || same=0
    cmp -s "$dir/det_${integ}_1.exr" "$dir/det_${integ}_2.exr" || same=0
  done
  if [[ $same -eq 1 ]]; then pass "1 thread on 1 core and 2 threads give identical bits (pt, rc, pm)"
  else failed "determinism" "images differ between 1 thread on 1 core and 2 threads (or a render failed)"; fi

  "$VRC" --list-devices >"$WORK/stdout" 2>"$WORK/stderr" </dev/null
  rc=$?
  if [[ $rc -ne 0 ]]; then failed "--list-devices" "exit status $rc"
  elif ! grep -qE '^[0-9]+:[0-9]+ ' "$WORK/stdout"; then failed "--list-devices" "no 'P:D ...' line"
  else pass "--list-devices"; fi

  "$VRC" --help >"$WORK/stdout" 2>"$WORK/stderr" </dev/null
  rc=$?
  if [[ $rc -ne 0 ]]; then failed "--help" "exit status $rc"
  elif ! grep -q -- '--spp' "$WORK/stdout"; then failed "--help" "help text lacks --spp"
  elif ! grep -q 'reuse_cache=1' "$WORK/stdout"; then failed "--help" "help text lacks the option defaults (reuse_cache=1)"
  else pass "--help"; fi

  # The option table of an integrator, from the library: every option with its type and default.
  "$VRC" --options --integrator rc >"$WORK/stdout" 2>"$WORK/stderr" </dev/null
  rc=$?
  if [[ $rc -ne 0 ]]; then failed "--options" "exit status $rc"
  elif ! grep -qE '^record_samples_ms +int +256 ' "$WORK/stdout"; then failed "--options" "no 'record_samples_ms int 256' row"
  elif ! grep -qE '^tolerance +float +0.05 ' "$WORK/stdout"; then failed "--options" "no 'tolerance float 0.05' row"
  else pass "--options"; fi

  # Issue 29: --integrator auto renders with the integrator it chose and says which in the stats.
  if ! "$VRC" "$TINY" -o "$dir/auto.exr" --integrator auto --target-error 0.01 --stats "$dir/auto.json" >/dev/null 2>&1; then
    failed "--integrator auto" "the render failed"
  elif ! grep -q '"chose": "pt"' "$dir/auto.json" && ! grep -q '"chose": "rc"' "$dir/auto.json"; then
    failed "--integrator auto" "stats lack the choice"
  else pass "--integrator auto renders and reports its choice"; fi
  # Issue 29: --target-error renders passes until the estimate meets it; the summary says so.
  "$VRC" "$TINY" -o "$dir/target.exr" --spp 2 --target-error 0.01 --preview-every 0 --stats "$dir/target.json" \
    >"$WORK/stdout" 2>"$WORK/stderr" </dev/null
  if [[ $? -ne 0 ]] || ! grep -qE '^rendered 16x16, [0-9]+ passes, [0-9]+ spp, relMSE estimate [0-9.e+-]+, stopped by target_error' "$WORK/stdout"
  then failed "--target-error" "no summary of the passes"
  elif ! grep -q '"stop_reason": "target_error"' "$dir/target.json"; then failed "--target-error" "stats lack the stop reason"
  else pass "--target-error stops at the target"; fi
  "$VRC" "$TINY" -o "$dir/limit.exr" --time-limit 0.5 --preview-every 0.05 --stats "$dir/limit.json" -q </dev/null
  if [[ $? -ne 0 ]] || ! grep -q '"stop_reason": "time_limit"' "$dir/limit.json"; then failed "--time-limit" "did not stop by the limit"
  else pass "--time-limit stops by the limit"; fi

  # Issue 27: --size / --width, --exposure (the PNG only), warnings that still render.
  "$VRC" "$TINY" -o "$dir/size.exr" --size 24x12 --spp 1 >"$WORK/stdout" 2>"$WORK/stderr" </dev/null
  if [[ $? -ne 0 ]] || ! grep -q '^rendered 24x12, 1 spp' "$WORK/stdout"; then failed "--size 24x12" "not rendered at 24x12"
  else pass "--size 24x12"; fi
  "$VRC" "$TINY" -o "$dir/width.exr" --width 20 --spp 1 >"$WORK/stdout" 2>"$WORK/stderr" </dev/null
  if [[ $? -ne 0 ]] || ! grep -q '^rendered 20x20, 1 spp' "$WORK/stdout"; then failed "--width 20" "not 20x20 (aspect kept)"
  else pass "--width alone keeps the aspect ratio"; fi
  "$VRC" "$TINY" -o "$dir/e0.exr" --spp 1 -q </dev/null && "$VRC" "$TINY" -o "$dir/e2.exr" --spp 1 --exposure 2 -q </dev/null
  if cmp -s "$dir/e0.exr" "$dir/e2.exr" && ! cmp -s "$dir/e0.png" "$dir/e2.png"; then pass "--exposure changes the PNG, not the EXR"
  else failed "--exposure" "the EXRs differ or the PNGs are the same"; fi
  local shut
  shut=$(scene shut_in '{"camera": {"origin": [0, 1, 4], "target": [0, 0.8, 0], "fov": 0.8, "width": 16, "height": 16},
    "shapes": [{"type": "box", "min": [-0.2, 0.8, -0.2], "max": [0.2, 1.2, 0.2]}],
    "lights": [{"type": "cosine", "position": [0, 1, 0], "direction": [0, -1, 0], "intensity": 10},
               {"type": "spot", "position": [0, 1, 0], "direction": [0, -1, 0], "cutoff_angle": 0.04, "beam_width": 0.03, "intensity": 10}]}')
  "$VRC" "$shut" -o "$dir/black.exr" --spp 1 -q >"$WORK/stdout" 2>"$WORK/stderr" </dev/null
  rc=$?
  if [[ $rc -ne 0 ]]; then failed "warnings" "exit status $rc"
  elif ! grep -q "^vrc-render: warning: every pixel of '.*black.exr' is 0" "$WORK/stderr"; then failed "warnings" "no all-zero warning"
  elif ! grep -q '^vrc-render: warning: the camera.s fov is 0.8 degrees.*"fov": 45.8' "$WORK/stderr"; then failed "warnings" "no fov warning"
  elif ! grep -q '^vrc-render: warning: lights\[1\]: the spot.s cutoff_angle 0.04 degrees is narrower than a pixel' "$WORK/stderr"; then
    failed "warnings" "no cutoff_angle warning"
  else pass "warnings: an all-zero image, fov in radians, a spot narrower than a pixel"; fi
  "$VRC" "$TINY" -o "$dir/rc_summary.exr" --integrator rc --spp 1 >"$WORK/stdout" 2>"$WORK/stderr" </dev/null
  if [[ $? -ne 0 ]] || ! grep -qE '^rendered 16x16, 1 spp in [0-9.]+ s \(256 camera rays \+ 4.1k surface-term paths, [0-9.]+[kMG]?/s; [0-9.]+[kM]? cache records\)' "$WORK/stdout"; then
    failed "rc summary" "does not count camera rays, surface-term paths and records"
  else pass "rc's summary counts camera rays, surface-term paths and records"; fi

  # A float option by --option (typed from the table) renders.
  "$VRC" "$TINY" -o "$dir/float_option.exr" --integrator rc --spp 1 --option tolerance=0.1 --option ms=0 --quiet \
    >"$WORK/stdout" 2>"$WORK/stderr" </dev/null
  rc=$?
  if [[ $rc -ne 0 || ! -s "$dir/float_option.exr" ]]; then failed "--option float and int" "exit status $rc"
  else pass "--option float and int"; fi
}

case "$GROUP" in
  bad) run_bad ;;
  good) run_good ;;
  all) run_bad; run_good ;;
  *) echo "unknown group: $GROUP" >&2; exit 2 ;;
esac

echo "$passes passed, $failures failed"
[[ $failures -eq 0 ]]
