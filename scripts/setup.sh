#!/usr/bin/env bash
# Installs the Debian packages imunav builds with (only those missing), then configures and
# builds in ./build (Release). Run as root on Debian 12 or later; idempotent.
#   scripts/setup.sh            packages + build
#   scripts/setup.sh --deps     packages only
set -euo pipefail
cd "$(dirname "$0")/.."

packages=(
  build-essential cmake            # compiler and build system
  libeigen3-dev                    # Eigen 3.4: the filter core's fixed-size matrices
  libgeographiclib-dev             # GeographicLib: WGS84 geodesy, normal gravity, WMM2025 evaluation
  libceres-dev                     # Ceres Solver: noise tuning and sensor calibration
  nlohmann-json3-dev               # JSON configuration, dataset.json, summary.json
  libcli11-dev                     # CLI11: the imunav command line
  libfast-float-dev                # fast_float: CSV number parsing
  libsqlite3-dev                   # SQLite 3: the .db3 files of ROS 2 bags (io/src/ros2_bag.cpp)
  libgtest-dev googletest          # GoogleTest: the test suite
  libbenchmark-dev                 # Google Benchmark: bench/
  clang libclang-rt-14-dev         # clang with libFuzzer + ASan/UBSan runtimes: scripts/fuzz.sh
  gcc-arm-none-eabi libnewlib-arm-none-eabi libstdc++-arm-none-eabi-newlib  # bench/mcu cross build
  qemu-system-arm                  # bench/mcu: runs the Cortex-M4 build, counts instructions
  pybind11-dev python3-dev python3-numpy  # the Python module imunav (python/, IMUNAV_BUILD_PYTHON)
  python3-pytest                   # its tests (python/tests, run by ctest)
  python3-matplotlib               # examples/python and examples/labs: the figures
  python3-distributed              # examples/dask: fusing many recordings on a dask cluster
  chromium                         # headless browser: tests/analysis/report.cpp renders the HTML report
)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
[ "${1:-}" = "--deps" ] && exit 0

cmake -S . -B build -DCMAKE_BUILD_TYPE=Release > build.log 2>&1 || { cat build.log; exit 1; }
cmake --build build -j"$(nproc)" >> build.log 2>&1 || { tail -50 build.log; exit 1; }
echo "setup: built in ./build (log: build.log)"
