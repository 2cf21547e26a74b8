#!/bin/sh
# Installs the build into a scratch prefix, then builds and runs a consumer
# project that finds it with find_package(auvsurvey).
# usage: run.sh BUILD_DIR SOURCE_DIR
set -eu
build=$1
src=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cmake --install "$build" --prefix "$work/prefix" >/dev/null
test -x "$work/prefix/bin/oct-insert"
test -f "$work/prefix/share/man/man1/oct-insert.1"
test -f "$work/prefix/include/auvsurvey/map/occupancy_map.hpp"
"$work/prefix/bin/oct-insert" --version
# The Poisson worker starts (its libraries resolve) and refuses an empty request.
rc=0
"$work/prefix/libexec/auvsurvey/auvsurvey-poisson" </dev/null || rc=$?
test "$rc" -eq 1
cmake -S "$src/tests/install/consumer" -B "$work/consumer" -DCMAKE_PREFIX_PATH="$work/prefix" >/dev/null
cmake --build "$work/consumer" >/dev/null
"$work/consumer/consumer" "$work/map.ot"
