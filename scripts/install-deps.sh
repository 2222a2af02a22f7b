#!/usr/bin/env bash
# Installs, with apt, exactly the Debian 12 packages quadsight builds, tests and runs with.
# Then node, npm and the npm packages of the MCAP interop test (tests/interop/mcap_check).
# Idempotent: quiet and fast when everything is present. Works as root or through sudo.
# Usage: scripts/install-deps.sh [--headless]   (--headless skips the GUI stack: VTK, GLFW, ImGui, Xvfb)
set -euo pipefail

build_tools=(cmake g++ make ninja-build pkg-config)
core_libs=(libeigen3-dev libopencv-dev libyaml-cpp-dev libcli11-dev libspdlog-dev libfmt-dev
           nlohmann-json3-dev libsqlite3-dev libhidapi-dev zlib1g-dev libzstd-dev liblz4-dev libjpeg-dev)
test_libs=(libgtest-dev libgmock-dev libbenchmark-dev)
# The libFuzzer targets (tests/fuzz, option QS_FUZZ): clang only recommends its runtime, so both by name.
fuzz_tools=(clang-14 libclang-rt-14-dev)
ui_libs=(libvtk9-dev libglfw3-dev libimgui-dev libgl-dev libgl1-mesa-dri xvfb xauth)

want=("${build_tools[@]}" "${core_libs[@]}" "${test_libs[@]}" "${fuzz_tools[@]}")
if [[ "${1:-}" != "--headless" ]]; then
  want+=("${ui_libs[@]}")
fi

missing=()
for p in "${want[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q '^install ok installed$'; then
    missing+=("$p")
  fi
done
# Commands as root: directly when root, else through sudo. Returns 1 (with one line) when neither.
SUDO=()
need_root() {
  if [[ $(id -u) -eq 0 ]]; then
    SUDO=()
  elif command -v sudo >/dev/null 2>&1; then
    SUDO=(sudo)
  else
    echo "install-deps: missing $1 and not root, and sudo is not available" >&2
    return 1
  fi
}

# apt-get install of the packages in "$@", reporting a failure with the log's tail.
apt_install() {
  export DEBIAN_FRONTEND=noninteractive
  local log
  log=$(mktemp)
  if ! "${SUDO[@]}" apt-get update -qq >"$log" 2>&1; then
    echo "install-deps: 'apt-get update' failed:" >&2; tail -n 20 "$log" >&2; rm -f "$log"; return 1
  fi
  if ! "${SUDO[@]}" apt-get install -y -qq --no-install-recommends "$@" >"$log" 2>&1; then
    echo "install-deps: 'apt-get install $*' failed:" >&2; tail -n 20 "$log" >&2; rm -f "$log"; return 1
  fi
  rm -f "$log"
}

if [[ ${#missing[@]} -gt 0 ]]; then
  need_root "packages (${missing[*]})" || exit 1
  echo "install-deps: installing ${missing[*]}" >&2
  apt_install "${missing[@]}" || exit 1
  still=()
  for p in "${missing[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q '^install ok installed$' || still+=("$p")
  done
  if [[ ${#still[@]} -gt 0 ]]; then
    echo "install-deps: still missing after install: ${still[*]}" >&2; exit 1
  fi
  echo "install-deps: done" >&2
fi

# Node and the npm packages of the MCAP interop test (tests/interop/mcap_check: Foxglove's own
# reader, @mcap/core, reads the files quadsight writes). Any node/npm on PATH will do; otherwise
# Debian 12's nodejs and npm.
if ! command -v node >/dev/null 2>&1 || ! command -v npm >/dev/null 2>&1; then
  need_root "node and npm" || exit 1
  echo "install-deps: installing nodejs npm" >&2
  apt_install nodejs npm || exit 1
  if ! command -v node >/dev/null 2>&1 || ! command -v npm >/dev/null 2>&1; then
    echo "install-deps: node or npm still missing after 'apt-get install nodejs npm'" >&2; exit 1
  fi
fi

# npm ci only when the packages are missing or the lock file changed since they were installed
# (npm writes node_modules/.package-lock.json on every install).
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
check_dir=tests/interop/mcap_check
if [[ ! -d "$root/$check_dir/node_modules/@mcap/core" ||
      "$root/$check_dir/package-lock.json" -nt "$root/$check_dir/node_modules/.package-lock.json" ]]; then
  echo "install-deps: npm ci in $check_dir" >&2
  log=$(mktemp)
  if ! (cd "$root" && npm ci --prefix "$check_dir" --no-audit --no-fund --silent) >"$log" 2>&1; then
    echo "install-deps: 'npm ci --prefix $check_dir' failed (is registry.npmjs.org reachable?); log: $log" >&2
    exit 1
  fi
  rm -f "$log"
fi
