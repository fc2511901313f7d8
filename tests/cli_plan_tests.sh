#!/usr/bin/env bash
# Tests of vrc-render's planner flags: --plan prints one line per effect and renders nothing without
# -o; --plan-json writes {"effects": [...]} with the five keys; --force changes the plan; bad forces
# exit 1 with one line on stderr.
#
#   tests/cli_plan_tests.sh PATH/TO/vrc-render SOURCE_DIR
set -uo pipefail
VRC=$1
SRC=$2
WORK=$(mktemp -d "${TMPDIR:-/tmp}/vrc-cli-plan.XXXXXX")
trap 'rm -rf "$WORK"' EXIT
failures=0
check() { if eval "$2"; then echo "ok   $1"; else echo "FAIL $1"; failures=$((failures + 1)); fi; }

BOXED="$SRC/tests/scenes/plan_boxed_light.json"
"$VRC" "$BOXED" --integrator rc --plan >"$WORK/out" 2>"$WORK/err"
check "plan exits 0" "[[ $? -eq 0 ]]"
check "plan: one line per effect plus a header" "[[ \$(wc -l <'$WORK/out') -eq 9 ]]"
check "plan: the header names every column" "grep -Eq '^effect +plan +method +estimate +reason$' '$WORK/out'"
check "plan: the boxed light is skipped" "grep -Eq '^light:0 +skipped' '$WORK/out'"
check "plan: the free light is kept" "grep -Eq '^light:1 +kept' '$WORK/out'"
check "plan: nothing rendered" "[[ ! -e '$WORK/out.exr' && ! -s '$WORK/err' ]]"

"$VRC" "$BOXED" --integrator rc --plan-json "$WORK/plan.json" --force ms=off --force light:0=on >/dev/null 2>"$WORK/err"
check "plan-json exits 0" "[[ $? -eq 0 ]]"
check "plan-json: effects with name, enabled, method, estimate, reason" "python3 - '$WORK/plan.json' <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
e = {x['name']: x for x in d['effects']}
assert all(set(['name', 'enabled', 'method', 'estimate', 'reason']) <= set(x) for x in d['effects'])
assert e['ms']['enabled'] is False and e['ms']['reason'] == 'forced off'
assert e['light:0']['enabled'] is True and e['light:0']['reason'] == 'forced on'
PY"

"$VRC" "$SRC/tests/scenes/plan_thin_point.json" -o "$WORK/img.exr" --integrator rc --spp 1 --stats "$WORK/stats.json" -q
check "render stats include the plan" "python3 -c \"import json; d = json.load(open('$WORK/stats.json')); assert d['plan']['effects'][0]['name'] == 'light:0'\""

for bad in "ms" "ms=maybe" "fog=on" "light:9=off"; do
  "$VRC" "$BOXED" --integrator rc --plan --force "$bad" >"$WORK/out" 2>"$WORK/err"
  rc=$?
  check "--force $bad: exit 1, one line" "[[ $rc -eq 1 && \$(wc -l <'$WORK/err') -eq 1 ]] && grep -q '^vrc-render: ' '$WORK/err'"
done
"$VRC" "$BOXED" --integrator pt --plan --force ms=off >"$WORK/out" 2>"$WORK/err"
check "pt: --force ms is refused" "[[ $? -eq 1 ]] && grep -q 'only light:N' '$WORK/err'"

[[ $failures -eq 0 ]] || { echo "$failures failure(s)"; exit 1; }
