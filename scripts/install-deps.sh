#!/bin/sh
# Install the Debian 12 packages auvsurvey needs to build and test.
# Does nothing when they are all present; needs root (or sudo) otherwise.
set -eu

PACKAGES="
build-essential
cmake
pkg-config
git
liboctomap-dev
octomap-tools
libpcl-dev
liblzf-dev
libcgal-dev
libeigen3-dev
libopencv-dev
libgdal-dev
gdal-bin
libembree-dev
libcli11-dev
libgtest-dev
libgmock-dev
libbenchmark-dev
mandoc
gnuplot-nox
parallel
"

missing=""
for p in $PACKAGES; do
    if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
        missing="$missing $p"
    fi
done

if [ -z "$missing" ]; then
    echo "install-deps: all build dependencies are present"
    exit 0
fi

if [ "$(id -u)" -eq 0 ]; then
    SUDO=""
elif command -v sudo >/dev/null 2>&1; then
    SUDO="sudo"
else
    echo "install-deps: missing packages:$missing; run this script as root or install sudo" >&2
    exit 1
fi

echo "install-deps: installing:$missing"
$SUDO env DEBIAN_FRONTEND=noninteractive apt-get update -q
# shellcheck disable=SC2086
$SUDO env DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends $missing
