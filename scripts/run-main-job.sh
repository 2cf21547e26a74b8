#!/bin/sh
# The README's main command: set up, build, and run the main job
# (examples/main-job.sh) with its outputs in ./out/main-job.
set -eu
top=$(cd "$(dirname "$0")/.." && pwd)
build=${AUVSURVEY_BUILD_DIR:-$top/build}
sh "$top/scripts/build.sh"
PATH="$build/bin:$PATH" sh "$top/examples/main-job.sh" "${1:-$top/out/main-job}"
