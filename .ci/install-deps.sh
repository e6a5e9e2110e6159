#!/usr/bin/env bash
# Installs the Debian packages cagewarp builds and tests with (skips what is present),
# and the Khronos glTF validator (npm) into build/node for the test suite.
set -euo pipefail
cd "$(dirname "$0")/.."
PKGS="cmake ninja-build g++ pkg-config libglfw3-dev libglm-dev libimgui-dev libtinygltf-dev nlohmann-json3-dev
libeigen3-dev libegl-dev libgl-dev libgl1-mesa-dri libegl-mesa0 libgtest-dev libbenchmark-dev libstb-dev
xvfb xauth nodejs npm ccache clang libfuzzer-14-dev libclang-rt-14-dev"
missing=""
for p in $PKGS; do
  # node/npm may come from another distribution of Node.js (whose nodejs package conflicts with Debian's npm)
  case "$p" in nodejs) command -v node >/dev/null 2>&1 && continue ;; npm) command -v npm >/dev/null 2>&1 && continue ;; esac
  dpkg -s "$p" >/dev/null 2>&1 || missing="$missing $p"
done
if [ -n "$missing" ]; then
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  echo "installing:$missing"
  $SUDO apt-get update -q
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -q $missing
fi
if [ ! -f build/node/node_modules/gltf-validator/package.json ]; then
  mkdir -p build/node
  (cd build/node && npm install --no-audit --no-fund --silent gltf-validator@2.0.0-dev.3.10 >/dev/null) ||
    echo "warning: could not install gltf-validator; validator tests will fail" >&2
fi
