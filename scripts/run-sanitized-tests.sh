#!/bin/sh
# The ASan+UBSan CI job (README "Sanitizers"): the whole suite on a build with
# -fsanitize=address,undefined at -O1, in build-asan/. Any sanitizer report
# fails the test it happens in (halt_on_error; UBSan does not recover). Leak
# reports are off: OpenCV, GDAL and Embree keep process-lifetime allocations
# that LSan counts as leaks. The malformed-input suite runs without its
# address-space limit (ASan reserves terabytes of shadow memory) and with 30 s
# a run instead of 10 (sanitized code runs 2 to 3 times slower). Benchmarks
# are not built. ccache is used when it is installed.
set -eu
top=$(cd "$(dirname "$0")/.." && pwd)
export AUVSURVEY_BUILD_DIR=${AUVSURVEY_BUILD_DIR:-$top/build-asan}
launcher=
command -v ccache >/dev/null 2>&1 && launcher=-DCMAKE_CXX_COMPILER_LAUNCHER=ccache
export AUVSURVEY_CMAKE_ARGS="-DAUVSURVEY_SANITIZE=address,undefined -DAUVSURVEY_BUILD_BENCHMARKS=OFF $launcher ${AUVSURVEY_CMAKE_ARGS:-}"
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=0:halt_on_error=1:abort_on_error=0:detect_stack_use_after_return=0}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
export AUVSURVEY_MAX_VM_KB=unlimited
export AUVSURVEY_MAX_SECONDS=${AUVSURVEY_MAX_SECONDS:-30}
exec sh "$top/scripts/run-tests.sh"
