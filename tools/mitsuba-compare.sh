#!/bin/sh
# ppmcl against a Mitsuba 3 reference (docs/benchmarks.md, "Against Mitsuba 3"). Benchmark only:
# Mitsuba is installed from PyPI in a venv outside the repository (tools/mitsuba-reference.py
# says how, and which libLLVM its llvm variant needs), never a build or test dependency.
#
#   tools/mitsuba-compare.sh SCENE.json CACHE_DIR [TIME...]      e.g.
#   tools/mitsuba-compare.sh scenes/cornell-box.json /tmp/mitsuba-refs 10s 30s 60s
#
# Renders two independent Mitsuba images (seeds 1 and 2, SPP samples per pixel each) once and
# caches them in CACHE_DIR with their mean, the reference (2 x SPP). Then, for each TIME, a
# ppmcl render of that wall time, compared with the reference by `ppmcl compare` (relMSE) and
# tools/image-agreement.py (mean deviation, the worst blocks, and the reference's own noise from
# its two halves). Run on an otherwise idle machine: the ppmcl renders are timed.
# Environment: SPP (default 1024), INTEGRATOR (path; ptracer for point lights behind glass, whose
# caustics a path tracer cannot find: then only pixels that see a diffuse surface directly are
# valid, so give ROI, e.g. ROI=0,324,639,479 for scenes/sphere.json's floor in front of the
# ball), ROI (x0,y0,x1,y1, inclusive), MITSUBA_PYTHON, PPMCL, OUT (ppmcl images; CACHE_DIR).
set -eu
[ $# -ge 2 ] || { echo "usage: $0 SCENE.json CACHE_DIR [TIME...]" >&2; exit 2; }
scene=$1
cache=$2
shift 2
[ $# -gt 0 ] || set -- 10s 30s 60s
python=${MITSUBA_PYTHON:-/work/venv-mitsuba/bin/python}
ppmcl=${PPMCL:-build/ppmcl}
spp=${SPP:-1024}
integrator=${INTEGRATOR:-path}
out=${OUT:-$cache}
roi=${ROI:+--roi $ROI}
tools=$(dirname "$0")
name=$(basename "$scene" .json)
mkdir -p "$cache" "$out"

for seed in 1 2; do
  half=$cache/$name-$integrator-spp$spp-seed$seed.exr
  [ -f "$half" ] || "$python" "$tools/mitsuba-reference.py" "$scene" -o "$half" --spp "$spp" --seed $seed \
    --integrator "$integrator"
done
first=$cache/$name-$integrator-spp$spp-seed1.exr
second=$cache/$name-$integrator-spp$spp-seed2.exr
reference=$cache/$name-$integrator-spp$((2 * spp)).exr
[ -f "$reference" ] || "$python" "$tools/image-agreement.py" mean "$reference" "$first" "$second"
echo "== Mitsuba against itself: seed 1 against seed 2, $spp spp each"
"$python" "$tools/image-agreement.py" compare "$first" "$second" --worst 3 $roi

for time in "$@"; do
  image=$out/$name-ppmcl-$time.exr
  echo "== ppmcl $time against Mitsuba $((2 * spp)) spp"
  # --photons far beyond what the time allows, so that the time ends the render.
  "$ppmcl" render "$scene" -o "$image" --time "$time" --photons 1000G | grep -E "photons|total|iterations" || true
  "$ppmcl" compare "$image" "$reference" $roi
  "$python" "$tools/image-agreement.py" compare "$image" "$reference" --noise "$first" "$second" $roi \
    --difference "$out/$name-difference-$time.exr"
done
