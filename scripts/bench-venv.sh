#!/usr/bin/env bash
# Creates (once) the Python environment the benchmarks run in and prints its python's path.
#
#   py="$(bash scripts/bench-venv.sh)"          # then "$py" bench/... 
#
# A venv at $VRC_BENCH_VENV (default ~/.cache/vrc-bench/venv, kept across builds and worktrees)
# with the packages below, installed with pip. Idempotent: when the venv's stamp names the same
# package list, nothing is installed and no network is needed. On a machine without python3's venv
# module it first installs python3, python3-venv and python3-pip with apt-get (as root or through
# sudo), as scripts/install-deps.sh does. It also installs Debian's libllvm19 where it can: Mitsuba's
# fast llvm_ad_rgb variant needs it (with PoCL's LLVM 15 it aborts); without it the benchmarks fall
# back to scalar_rgb. Set VRC_BENCH_NO_APT=1 to never call apt-get.
# Everything but the path goes to stderr.
set -euo pipefail

PIP_PACKAGES=(numpy matplotlib OpenEXR flip-evaluator mitsuba)
venv="${VRC_BENCH_VENV:-$HOME/.cache/vrc-bench/venv}"
stamp="$venv/.vrc-bench-packages"
want="${PIP_PACKAGES[*]}"

as_root() {
  if [[ $(id -u) -eq 0 ]]; then "$@"
  elif command -v sudo >/dev/null 2>&1; then sudo "$@"
  else return 1; fi
}
installed() { [[ "$(dpkg-query -W -f='${Status}' "$1" 2>/dev/null || true)" == "install ok installed" ]]; }
apt_install() {
  [[ "${VRC_BENCH_NO_APT:-0}" != 1 ]] && command -v apt-get >/dev/null 2>&1 || return 1
  echo "bench-venv: apt-get install $*" >&2
  local log
  log="$(mktemp)"
  if { as_root apt-get update -qq && as_root env DEBIAN_FRONTEND=noninteractive \
         apt-get install -y -qq --no-install-recommends "$@"; } >"$log" 2>&1; then
    rm -f "$log"
  else
    echo "bench-venv: apt-get install $* failed: $(tail -1 "$log")" >&2
    rm -f "$log"
    return 1
  fi
}

# libllvm19 for Mitsuba's llvm variants (optional: scalar_rgb works without it).
if command -v dpkg-query >/dev/null 2>&1 && ! installed libllvm19; then
  apt_install libllvm19 || echo "bench-venv: could not install libllvm19; Mitsuba will run scalar_rgb" >&2
fi

if [[ -x "$venv/bin/python" && -f "$stamp" && "$(cat "$stamp")" == "$want" ]]; then
  echo "$venv/bin/python"
  exit 0
fi

py=/usr/bin/python3
[[ -x "$py" ]] || py="$(command -v python3 || true)"
if [[ -z "$py" ]] || ! "$py" -c 'import venv, ensurepip' 2>/dev/null; then
  apt_install python3 python3-venv python3-pip ||
    { echo "bench-venv: python3 with its venv module is missing and could not be installed (run as root)" >&2; exit 1; }
  py=/usr/bin/python3
fi
echo "bench-venv: creating $venv with ${PIP_PACKAGES[*]} (once; a few minutes)" >&2
mkdir -p "$(dirname "$venv")"
[[ -x "$venv/bin/python" ]] || "$py" -m venv "$venv" >&2 ||
  { echo "bench-venv: python3 -m venv $venv failed" >&2; exit 1; }
"$venv/bin/python" -m pip install -q --disable-pip-version-check "${PIP_PACKAGES[@]}" >&2 ||
  { echo "bench-venv: pip install ${PIP_PACKAGES[*]} failed" >&2; exit 1; }
"$venv/bin/python" -c 'import numpy, matplotlib, OpenEXR, flip_evaluator, mitsuba' >&2 ||
  { echo "bench-venv: the packages installed but do not import" >&2; exit 1; }
echo "$want" > "$stamp"
echo "$venv/bin/python"
