#!/usr/bin/env bash
# Installs, with apt, exactly the Debian 12 packages quadsight builds, tests and runs with.
# Idempotent: quiet and fast when everything is present. Works as root or through sudo.
# Usage: scripts/install-deps.sh [--headless]   (--headless skips the GUI stack: VTK, GLFW, ImGui, Xvfb)
set -euo pipefail

build_tools=(cmake g++ make ninja-build pkg-config)
core_libs=(libeigen3-dev libopencv-dev libyaml-cpp-dev libcli11-dev libspdlog-dev libfmt-dev
           nlohmann-json3-dev libsqlite3-dev libhidapi-dev zlib1g-dev libzstd-dev liblz4-dev)
test_libs=(libgtest-dev libgmock-dev libbenchmark-dev)
ui_libs=(libvtk9-dev libglfw3-dev libimgui-dev libgl-dev libgl1-mesa-dri xvfb xauth)

want=("${build_tools[@]}" "${core_libs[@]}" "${test_libs[@]}")
if [[ "${1:-}" != "--headless" ]]; then
  want+=("${ui_libs[@]}")
fi

missing=()
for p in "${want[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q '^install ok installed$'; then
    missing+=("$p")
  fi
done
[[ ${#missing[@]} -eq 0 ]] && exit 0

if [[ $(id -u) -eq 0 ]]; then
  SUDO=()
elif command -v sudo >/dev/null 2>&1; then
  SUDO=(sudo)
else
  echo "install-deps: missing packages (${missing[*]}) and not root, and sudo is not available" >&2
  exit 1
fi

echo "install-deps: installing ${missing[*]}" >&2
export DEBIAN_FRONTEND=noninteractive
log=$(mktemp)
if ! "${SUDO[@]}" apt-get update -qq >"$log" 2>&1; then
  echo "install-deps: 'apt-get update' failed:" >&2; tail -n 20 "$log" >&2; rm -f "$log"; exit 1
fi
if ! "${SUDO[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" >"$log" 2>&1; then
  echo "install-deps: 'apt-get install ${missing[*]}' failed:" >&2; tail -n 20 "$log" >&2; rm -f "$log"; exit 1
fi
rm -f "$log"
still=()
for p in "${missing[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q '^install ok installed$' || still+=("$p")
done
if [[ ${#still[@]} -gt 0 ]]; then
  echo "install-deps: still missing after install: ${still[*]}" >&2; exit 1
fi
echo "install-deps: done" >&2
