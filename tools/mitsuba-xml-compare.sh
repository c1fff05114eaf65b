#!/bin/sh
# ppmcl and Mitsuba 3 on the same Mitsuba XML file (docs/mitsuba-xml.md). Benchmark only:
# Mitsuba comes from PyPI in a venv outside the repository (tools/mitsuba-reference.py), never a
# build or test dependency.
#
#   tools/mitsuba-xml-compare.sh CACHE_DIR TIME [SCENE.xml...]     e.g.
#   tools/mitsuba-xml-compare.sh /tmp/mitsuba-xml-refs 30s scenes/mitsuba/*.xml
#
# For each scene: two independent Mitsuba renders (seeds 1 and 2, SPP samples per pixel each,
# by the scene's own integrator), cached in CACHE_DIR, and their mean, the reference; then a
# ppmcl render of the same file for TIME, and its relMSE and mean deviation against the
# reference (tools/image-agreement.py), with the reference's own noise from its two halves.
# The machine is shared: keep SPP small unless it is idle. Environment: SPP (default 64),
# ROI_sphere and ROI_<name> (x0,y0,x1,y1: a ptracer's reference is valid only where the
# camera sees a diffuse surface directly; default for sphere: the floor before the ball),
# MITSUBA_PYTHON, PPMCL.
set -eu
[ $# -ge 2 ] || { echo "usage: $0 CACHE_DIR TIME [SCENE.xml...]" >&2; exit 2; }
cache=$1
time=$2
shift 2
tools=$(dirname "$0")
[ $# -gt 0 ] || set -- "$tools"/../scenes/mitsuba/*.xml
python=${MITSUBA_PYTHON:-/work/venv-mitsuba/bin/python}
ppmcl=${PPMCL:-build/ppmcl}
spp=${SPP:-64}
ROI_sphere=${ROI_sphere:-0,324,639,479}
mkdir -p "$cache"

for scene in "$@"; do
  name=$(basename "$scene" .xml)
  roi=$(eval "echo \${ROI_$(echo "$name" | tr -c 'a-zA-Z0-9\n' _):-}")
  roi=${roi:+--roi $roi}
  for seed in 1 2; do
    half=$cache/$name-spp$spp-seed$seed.exr
    [ -f "$half" ] || "$python" "$tools/mitsuba-render-xml.py" "$scene" -o "$half" --spp "$spp" --seed $seed
  done
  first=$cache/$name-spp$spp-seed1.exr
  second=$cache/$name-spp$spp-seed2.exr
  reference=$cache/$name-spp$((2 * spp)).exr
  [ -f "$reference" ] || "$python" "$tools/image-agreement.py" mean "$reference" "$first" "$second"
  image=$cache/$name-ppmcl-$time.exr
  echo "== $name: ppmcl $time against Mitsuba $((2 * spp)) spp ${roi:+($roi)}"
  "$ppmcl" render "$scene" -o "$image" --time "$time" --photons 1000G --quiet 2>/dev/null | grep -E "photons emitted|total" || true
  "$python" "$tools/image-agreement.py" compare "$image" "$reference" --noise "$first" "$second" --worst 3 $roi
done
