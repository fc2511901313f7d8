#!/usr/bin/env bash
# Installs what vrc needs to build and test on Debian 12. Idempotent: when every package is
# already installed it changes nothing and needs no network; otherwise it runs apt-get update and
# installs the missing ones. Works as root (no sudo needed) or as a user with sudo.
set -euo pipefail

PACKAGES=(
  build-essential cmake pkg-config git ca-certificates
  pocl-opencl-icd ocl-icd-opencl-dev opencl-headers clinfo
  libembree-dev libopenvdb-dev libnanovdb-dev libboost-dev libboost-iostreams-dev libopenexr-dev libtbb-dev
  libgtest-dev nlohmann-json3-dev libcli11-dev libpng-dev
  libtinyxml2-dev  # Mitsuba 3 XML scenes (lib/scene/mitsuba_loader.cpp)
  python3 python3-venv python3-pip python3-numpy python3-pytest python3-pyopencl
  python3-matplotlib python3-distributed  # examples/python: the error plot (Agg), frames on Dask
  clang libclang-rt-14-dev  # libFuzzer, for scripts/fuzz.sh
  oclgrind  # scripts/oclgrind.sh: every kernel under an OpenCL device simulator
)

missing=()
for pkg in "${PACKAGES[@]}"; do
  status=$(dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null || true)
  [[ "$status" == "install ok installed" ]] || missing+=("$pkg")
done

# Intel's OpenCL CPU runtime (from PyPI, into a venv of its own), the second implementation the
# label opencl-impls runs the kernels on (docs/opencl-implementations.md). Idempotent: nothing is
# fetched once libintelocl.so is there. VRC_INTEL_OPENCL=0 skips it.
install_intel_opencl() {
  [[ "${VRC_INTEL_OPENCL:-1}" == 0 ]] && return 0
  local venv="${VRC_INTEL_VENV:-$HOME/.local/share/vrc/intel-opencl}"
  if [[ -n "$(find "$venv" -maxdepth 4 -name libintelocl.so 2>/dev/null | head -n 1)" ]]; then
    echo "install-deps: Intel's OpenCL CPU runtime is in $venv"
    return 0
  fi
  echo "install-deps: installing Intel's OpenCL CPU runtime into $venv"
  # Without PyPI (a machine behind a proxy whose certificate it lacks) the rest still builds and
  # tests: the label's tests then skip, saying why. One warning line, not a failure.
  if ! { python3 -m venv "$venv" && "$venv/bin/pip" install --quiet --disable-pip-version-check \
           intel-opencl-rt==2026.2.0 intel-cmplr-lib-rt==2026.2.1; } >/tmp/vrc-intel-opencl.log 2>&1 ||
     [[ -z "$(find "$venv" -maxdepth 4 -name libintelocl.so | head -n 1)" ]]; then
    echo "install-deps: warning: Intel's OpenCL CPU runtime could not be installed from PyPI ($(grep -m1 ERROR /tmp/vrc-intel-opencl.log || tail -n 1 /tmp/vrc-intel-opencl.log)); ctest -L opencl-impls will skip" >&2
    rm -rf "$venv"
  fi
  return 0
}

if [[ ${#missing[@]} -eq 0 ]]; then
  echo "install-deps: all ${#PACKAGES[@]} packages are installed"
  install_intel_opencl
  exit 0
fi
echo "install-deps: installing ${missing[*]}"

if [[ $(id -u) -eq 0 ]]; then
  as_root=()
elif command -v sudo >/dev/null 2>&1; then
  as_root=(sudo)
else
  echo "install-deps: missing packages (${missing[*]}) and not root, no sudo: run this as root" >&2
  exit 1
fi

export DEBIAN_FRONTEND=noninteractive
# The package lists are needed to install anything; a minimal image often ships without them.
"${as_root[@]}" apt-get update
"${as_root[@]}" env DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends "${missing[@]}"
install_intel_opencl
echo "install-deps: done"
