#!/bin/sh
# The --halt-noise table of docs/benchmarks.md: for each scene with a reference in
# ../shared/refs and each threshold, a render that halts at it (one run each), its photons,
# time, the estimate it halted on, and its true relMSE against the reference.
# Usage: tools/halt-noise-table.sh [thresholds...]   (default 0.01 0.003 0.001)
set -eu
here=$(cd "$(dirname "$0")/.." && pwd)
ppmcl="$here/build/ppmcl"
refs="$here/../shared/refs"
thresholds=${*:-0.01 0.003 0.001}
out=$(mktemp -d)
echo "| scene | threshold | photons | seconds | estimate at halt | true relMSE | true / threshold |"
echo "|---|---|---|---|---|---|---|"
for scene in sphere sphere-clear; do
    for t in $thresholds; do
        "$ppmcl" render "$here/scenes/$scene.json" --halt-noise "$t" --quiet -o "$out/$scene.exr" --stats-json "$out/$scene.json" > /dev/null
        true_error=$("$ppmcl" compare "$out/$scene.exr" "$refs/$scene.exr" | sed -n 's/.*relMSE \([^ ]*\).*/\1/p')
        python3 - "$out/$scene.json" "$scene" "$t" "$true_error" <<'PY'
import json, sys
s = json.load(open(sys.argv[1])); scene, t, true_error = sys.argv[2], float(sys.argv[3]), float(sys.argv[4])
print(f"| {scene} | {t:g} | {s['photons_emitted']/1e6:.1f}M | {s['total_seconds']:.1f} | {s.get('estimated_rel_mse', float('nan')):.2g} | {true_error:.2g} | {true_error/t:.2g} |")
PY
    done
done
rm -rf "$out"
