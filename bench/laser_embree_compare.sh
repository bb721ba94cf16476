#!/bin/sh
# Compiles and runs bench/laser_embree_compare.cpp: first-hit rays/s of slmsim's grid and of
# Embree 3 (Debian: apt-get install libembree-dev) on the same bed, one thread, in one run.
# Compiles the laser module's sources itself (they need only core/ headers and fmt), so it does
# not depend on the state of the rest of the build; the executable goes to build/release/bench/.
# The compiler flags follow the project's release build (-O3 -fno-math-errno -fno-trapping-math).
#   bench/laser_embree_compare.sh [spheres ...]     (default: 1000 100000 1000000)
set -eu
root=$(cd "$(dirname "$0")/.." && pwd)
build=${SLMSIM_BUILD:-$root/build/release}
if [ ! -f /usr/include/embree3/rtcore.h ]; then
  echo "laser_embree_compare: Embree 3 headers not found (apt-get install libembree-dev)" >&2
  exit 77
fi
exe=$build/bench/laser_embree_compare
mkdir -p "$build/bench"
${CXX:-g++} -std=c++20 -O3 -DNDEBUG -fopenmp -fno-math-errno -fno-trapping-math \
  -I"$root/src" "$root/bench/laser_embree_compare.cpp" "$root"/src/slmsim/laser/*.cpp -lembree3 -lfmt -o "$exe"
OMP_WAIT_POLICY=PASSIVE exec "$exe" "$@"
