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
