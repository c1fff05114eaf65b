#!/bin/sh
# Reproduces the figures of docs/benchmarks.md (about 10 minutes on 2 cores). Needs the
# shared reference images beside the checkout (../shared/refs). Run on an otherwise idle machine.
set -eu
ppmcl=${PPMCL:-build/ppmcl}
refs=${REFS:-../shared/refs}
out=${OUT:-docs}
caustic=180,270,319,329
# Configurations against each other, at the radius that suits a 1M-photon-per-second budget.
$ppmcl bench scenes/sphere.json --reference "$refs/sphere.exr" --photons 1M,2M,4M,8M,16M --radius 0.05 \
  --compare "direct=photons,rays" "update=photon,batch" "counting=unit,alpha" --roi $caustic \
  --csv "$out/bench-sphere-modes.csv" --plot "$out/bench-sphere-modes.png"
$ppmcl bench scenes/sphere.json --reference "$refs/sphere.exr" --photons 2M,4M,8M,16M,32M \
  --compare "radius=0.02,0.05,0.1,0.5" "alpha=0.5,0.7" --roi $caustic \
  --csv "$out/bench-sphere-radius.csv" --plot "$out/bench-sphere-radius.png"
$ppmcl bench scenes/sphere-clear.json --reference "$refs/sphere-clear.exr" --photons 2M,4M,8M,16M,32M,64M \
  --radius 0.05 --compare "alpha=0.5,0.7" --roi $caustic \
  --csv "$out/bench-sphere-clear.csv" --plot "$out/bench-sphere-clear.png"
