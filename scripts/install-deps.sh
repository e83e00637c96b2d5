#!/usr/bin/env bash
# Installs every Debian package that libhdc's build, tests, tools and training need.
# Idempotent and non-interactive; runs `apt-get update` once.
set -euo pipefail
PKGS=(
  build-essential cmake pkg-config git
  libeigen3-dev nlohmann-json3-dev liburdfdom-dev catch2 libbenchmark-dev libcli11-dev
  libmujoco-dev libosmesa6-dev ffmpeg libglfw3-dev xvfb xauth
  clang libclang-rt-14-dev
  g++-aarch64-linux-gnu qemu-user-static
  python3 python3-torch python3-numpy python3-pytest python3-tqdm python3-matplotlib python3-joblib
  python3-setuptools python3-pip python3-venv
  libopenblas0-pthread
)
SUDO=""
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null || { echo "install-deps: need root or sudo" >&2; exit 1; }
  SUDO="sudo"
fi
missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#PKGS[@]} packages present"
  exit 0
fi
echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
