#!/bin/sh
# Installs, from Debian 12's packages, whatever ppmcl needs to build and test that is missing.
set -eu
packages="cmake make g++ pkg-config opencl-headers opencl-clhpp-headers ocl-icd-opencl-dev
pocl-opencl-icd libglm-dev libopenimageio-dev nlohmann-json3-dev libcli11-dev gnuplot-nox
libtinyobjloader-dev libassimp-dev zlib1g-dev libpugixml-dev libgtest-dev libbenchmark-dev
pybind11-dev python3-dev python3-numpy python3-pytest libopenmpi-dev openmpi-bin"
missing=""
for p in $packages; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing="$missing $p"
done
[ -z "$missing" ] && exit 0
echo "installing:$missing"
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
# shellcheck disable=SC2086
apt-get install -y -qq --no-install-recommends $missing >/dev/null
