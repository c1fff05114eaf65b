#!/bin/sh
# The skip table of docs/benchmarks.md: photons/s and time to relMSE 0.01 with every skip on,
# and with each one turned off (`--no-skip=NAME`), on sphere (against pbrt's reference; the
# caustic box, and the image at 0.001), glasses and room (against ppmcl's own long renders,
# made here once: about 22 minutes; there is no independent reference for them). Median of
# 3 repeats; the table itself takes about 5 minutes.
# Run on an otherwise idle machine.
set -eu
ppmcl=${PPMCL:-build/ppmcl}
refs=${REFS:-../shared/refs}
own=${OWN_REFS:-build/own-refs}
out=${OUT:-docs}
skips=none,refit,guiding,caustic-guiding,facing-away,zero-weight,photon-pass
mkdir -p "$own"
# Own references: the default estimator (its skips are shown not to bias, tests/test_render.cpp
# Skips.*), R0 0.05, alpha 0.5, far more photons than any run below needs.
[ -f "$own/glasses.exr" ] || $ppmcl render scenes/glasses.json --radius 0.05 --alpha 0.5 --photons 3G --seed 11 \
  -o "$own/glasses.exr" --quiet
[ -f "$own/room.exr" ] || $ppmcl render scenes/room.json --radius 0.05 --alpha 0.5 --photons 1G --seed 11 \
  -o "$own/room.exr" --quiet
$ppmcl bench scenes/sphere.json --reference "$refs/sphere.exr" --radius 0.05 --roi 180,270,319,329 \
  --target 0.01 --repeat 3 --compare "no-skip=$skips" --csv "$out/skips-sphere.csv"
$ppmcl bench scenes/sphere.json --reference "$refs/sphere.exr" --radius 0.05 \
  --target 0.001 --repeat 3 --compare "no-skip=$skips" --csv "$out/skips-sphere-image.csv"
$ppmcl bench scenes/glasses.json --reference "$own/glasses.exr" --radius 0.05 \
  --target 0.01 --repeat 3 --compare "no-skip=$skips" --csv "$out/skips-glasses.csv"
$ppmcl bench scenes/room.json --reference "$own/room.exr" --photons 200M \
  --target 0.01 --repeat 3 --compare "no-skip=$skips" --csv "$out/skips-room.csv"
