#!/usr/bin/env bash
# Tests of the vrc-smoke command line: every bad input exits with status 1, one line
# "vrc-smoke: <message>" on stderr and no file written; --help shows the defaults and what the grid
# is; a good run writes the .vdb and names its grid, box and peak.
#
#   tests/smoke_cli_tests.sh PATH/TO/vrc-smoke
set -uo pipefail
SMOKE=$(realpath "$1")
[[ -x "$SMOKE" ]] || { echo "not an executable: $SMOKE" >&2; exit 2; }
WORK=$(mktemp -d "${TMPDIR:-/tmp}/vrc-smoke-tests.XXXXXX")
trap 'rm -rf "$WORK"' EXIT
cd "$WORK" || exit 2
failures=0
passes=0
pass() { passes=$((passes + 1)); echo "ok   $1"; }
failed() {
  failures=$((failures + 1))
  echo "FAIL $1: $2"
  sed 's/^/     stderr| /' stderr
}

# expect_fail NAME PATTERN ARGS...: exit 1, one line on stderr starting "vrc-smoke: " and matching
# PATTERN, nothing written to the folder.
expect_fail() {
  local name=$1 pattern=$2
  shift 2
  "$SMOKE" "$@" >stdout 2>stderr </dev/null
  local rc=$?
  local written
  written=$(ls | grep -v -e '^stdout$' -e '^stderr$')
  if [[ $rc -ne 1 ]]; then failed "$name" "exit status $rc, expected 1"
  elif [[ $(wc -l <stderr) -ne 1 ]]; then failed "$name" "expected one line on stderr"
  elif ! grep -qE -- "^vrc-smoke: .*$pattern" stderr; then failed "$name" "message does not match /$pattern/"
  elif [[ -n "$written" ]]; then failed "$name" "wrote $written"
  else pass "$name"; fi
  rm -f -- $written
}

expect_fail "--frames without a %d pattern" "needs a frame number pattern, e.g. 'anim_%04d.vdb'" -o anim.vdb --frames 3
expect_fail "a .vol output without --to-vol" "must end in \\.vdb" -o x.vol
expect_fail "--res 5000 (CLI11's range)" "--res: Value 5000 not in range 2 to 1024" -o x.vdb --res 5000
expect_fail "a %s pattern" "one integer conversion" -o "f_%s.vdb" --frames 2
expect_fail "a pattern without --frames" "is a frame pattern: add --frames" -o "f_%04d.vdb"
expect_fail "--to-vol into a .vdb" "must end in \\.vol" --to-vol in.vdb -o out.vdb
expect_fail "unknown flag" "" -o x.vdb --no-such-flag

"$SMOKE" --help >stdout 2>stderr </dev/null
if [[ $? -ne 0 ]]; then failed "--help" "exit status not 0"
elif ! grep -q -- '--res.*=40' stdout || ! grep -q -- '--time-step.*=0.02' stdout; then failed "--help" "defaults not shown"
elif ! grep -q '\[0,1\]^3' stdout || ! grep -q '"density"' stdout; then failed "--help" "does not say where the grid lies and its name"
else pass "--help shows the defaults, the grid's box and name"; fi

"$SMOKE" -o one.vdb --res 8 >stdout 2>stderr </dev/null
if [[ $? -ne 0 || ! -s one.vdb ]]; then failed "one frame" "no one.vdb"
elif ! grep -qE "^wrote one.vdb: grid 'density', 8\^3 voxels on \[0,1\]\^3, peak density [0-9.]+$" stdout; then failed "one frame" "summary line"
else pass "one frame, with its grid, box and peak"; fi
"$SMOKE" -o "seq_%02d.vdb" --frames 3 --res 8 -q >stdout 2>stderr </dev/null
if [[ $? -ne 0 || ! -s seq_00.vdb || ! -s seq_02.vdb || -e seq_03.vdb || -s stdout ]]; then failed "--frames 3" "files or -q"
else pass "--frames 3 writes seq_00..02, -q prints nothing"; fi

echo "$passes passed, $failures failed"
[[ $failures -eq 0 ]]
