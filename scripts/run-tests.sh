#!/bin/sh
# The README's test command: set up, build, and run every test.
set -eu
top=$(cd "$(dirname "$0")/.." && pwd)
build=${AUVSURVEY_BUILD_DIR:-$top/build}
sh "$top/scripts/build.sh"
jobs=$(nproc 2>/dev/null || echo 2)
ctest --test-dir "$build" -j"$jobs" --output-on-failure --timeout 600
