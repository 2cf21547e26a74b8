#!/bin/sh
# Installs what is missing (scripts/install-deps.sh), then configures and
# builds auvsurvey in ./build (or $AUVSURVEY_BUILD_DIR).
set -eu
top=$(cd "$(dirname "$0")/.." && pwd)
build=${AUVSURVEY_BUILD_DIR:-$top/build}
sh "$top/scripts/install-deps.sh"
jobs=$(nproc 2>/dev/null || echo 2)
cmake -S "$top" -B "$build" -DCMAKE_BUILD_TYPE="${CMAKE_BUILD_TYPE:-RelWithDebInfo}" ${AUVSURVEY_CMAKE_ARGS:-}
cmake --build "$build" -j"$jobs"
