#!/usr/bin/env bash
# Cross-compiles the DiT tests for AArch64 (the NEON kernel) with Debian's g++-aarch64-linux-gnu
# and runs them under qemu-user-static: tests/aarch64/CMakeLists.txt, cmake/aarch64-linux-gnu.cmake.
# Usage: scripts/test-aarch64.sh [BUILD_DIR]   (default build-aarch64). Exits non-zero on failure.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${1:-build-aarch64}
for tool in aarch64-linux-gnu-g++ qemu-aarch64-static; do
  command -v "$tool" >/dev/null || {
    echo "test-aarch64: $tool not found (apt-get install g++-aarch64-linux-gnu qemu-user-static)" >&2
    exit 1
  }
done
LAUNCHER=()
command -v ccache >/dev/null && LAUNCHER=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
cmake -S tests/aarch64 -B "$BUILD" -DCMAKE_TOOLCHAIN_FILE="$PWD/cmake/aarch64-linux-gnu.cmake" "${LAUNCHER[@]}"
cmake --build "$BUILD" -j"$(nproc)"
# ctest runs the binary through CMAKE_CROSSCOMPILING_EMULATOR (qemu-aarch64-static).
ctest --test-dir "$BUILD" --output-on-failure
