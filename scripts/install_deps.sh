#!/usr/bin/env bash
# Installs the Debian 12 packages facefit builds with, when any is missing. Uses sudo when not root.
set -euo pipefail

packages=(cmake make g++ pkg-config libceres-dev libeigen3-dev libgoogle-glog-dev libgflags-dev
          libnanoflann-dev libtinyobjloader-dev libgtest-dev libsuitesparse-dev libstb-dev
          nlohmann-json3-dev zlib1g-dev libtinygltf-dev
          slurm-wlm munge)  # Slurm: the batch test starts a localhost cluster (facefit never links it).
if [[ "${FACEFIT_WITH_CLANG:-0}" == 1 ]]; then
  packages+=(clang libclang-rt-14-dev)
fi
# The tests open the report's 3D view in a real browser (make test sets it; facefit never needs it).
if [[ "${FACEFIT_WITH_BROWSER:-0}" == 1 ]]; then
  packages+=(chromium)
fi

# Node runs the npm test tooling below; Debian's nodejs and npm only when the machine has none.
if ! command -v node > /dev/null || ! command -v npm > /dev/null; then
  packages+=(nodejs npm)
fi

missing=()
for package in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$package" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$package")
  fi
done
if [[ ${#missing[@]} -gt 0 ]]; then
  echo "install_deps: installing ${missing[*]}"
  sudo=""
  if [[ $(id -u) -ne 0 ]]; then sudo="sudo"; fi
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

# From npm, each folder pinned by its package-lock.json: src/viewer (three.js and esbuild, which
# bundle the report's 3D view at build time) and tests/tools (the Khronos glTF validator and
# playwright-core, which drives chromium in the viewer tests). Where the registry is unreachable
# facefit still builds, without the 3D view, and the tests that need these say why they did not
# run (and fail instead under FACEFIT_REQUIRE_NODE_TOOLS=1, as CI sets). `npm ci` reruns only
# when the lock file is newer than node_modules' copy of it.
root="$(cd "$(dirname "$0")/.." && pwd)"
for folder in "$root/src/viewer" "$root/tests/tools"; do
  if [[ -f "$folder/package-lock.json" ]]; then
    installed="$folder/node_modules/.package-lock.json"
    if [[ ! -f "$installed" || "$folder/package-lock.json" -nt "$installed" ]]; then
      echo "install_deps: npm ci in ${folder#"$root"/}"
      if ! (cd "$folder" && npm ci --no-audit --no-fund --loglevel=error); then
        echo "install_deps: npm ci failed in ${folder#"$root"/}; building and testing without it"
      fi
    fi
  fi
done
