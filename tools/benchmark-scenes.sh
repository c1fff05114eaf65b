#!/bin/sh
# The "Every benchmark scene" table of docs/benchmarks.md: every scenes/*.json and the
# generated 1M-triangle terrain (tools/make-terrain.py), each rendered with its defaults for
# RENDER_SECONDS (default 10) by `ppmcl render --time`, under /usr/bin/time -v for the peak RSS;
# scenes with a reference in REFS (default ../shared/refs, NAME.exr) also get the time to
# relMSE 0.01 from `ppmcl bench --target 0.01`. Camera rays/s: pixels x eye passes over the eye
# pass's trace time (the stochastic eye pass; the fixed one's whole pass). One run each (REPEAT=3:
# medians of 3). Triangles: as `ppmcl info` counts them (instances: every copy's).
# Prints a Markdown table; takes about 5 minutes on 2 cores with the defaults.
#   PPMCL=build/ppmcl REFS=../shared/refs RENDER_SECONDS=10 REPEAT=1 tools/benchmark-scenes.sh [SCENE.json ...]
set -eu
ppmcl=${PPMCL:-build/ppmcl}
refs=${REFS:-../shared/refs}
seconds=${RENDER_SECONDS:-10}
repeat=${REPEAT:-1}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

if [ $# -eq 0 ]; then
    python3 tools/make-terrain.py "$work/terrain" >/dev/null
    set -- scenes/*.json "$work/terrain/terrain.json"
fi

echo "| scene | triangles | HitPoints | photons/s | HitPoint updates/s | camera rays/s | time to relMSE 0.01 | peak RSS |"
echo "|---|---|---|---|---|---|---|---|"
for scene in "$@"; do
    name=$(basename "$scene" .json)
    "$ppmcl" info "$scene" >"$work/info" 2>/dev/null
    triangles=$(sed -n 's/^primitives:.*(\([0-9]*\) triangles).*/\1/p' "$work/info")
    pixels=$(sed -n 's/^camera: *\([0-9]*\)x\([0-9]*\).*/\1 * \2/p' "$work/info")
    runs=""
    i=0
    while [ $i -lt "$repeat" ]; do
        i=$((i + 1))
        /usr/bin/time -v -o "$work/time" "$ppmcl" render "$scene" --time "${seconds}s" --quiet \
            --stats-json "$work/stats.json" -o "$work/image.exr" >/dev/null 2>"$work/stderr" ||
            { echo "$name: render failed:" >&2; cat "$work/stderr" >&2; continue; }
        rss=$(sed -n 's/.*Maximum resident set size (kbytes): //p' "$work/time")
        runs="$runs$(python3 -c "
import json
d = json.load(open('$work/stats.json'))
p = d['photon_pass_seconds']
eye = d['eye_trace_seconds'] or d['eye_pass_seconds']
# No photon accepted: the photon pass was skipped (nothing for photons to carry) or found nothing.
passed = d['photons_accepted'] > 0
print(d['hit_points'], d['photons_per_second'] if passed else -1, d['photons_accepted'] / p if passed else -1, $pixels * d['eye_passes'] / eye if eye else 0, $rss)
");"
    done
    target="no reference"
    if [ -f "$refs/$name.exr" ]; then
        target=$("$ppmcl" bench "$scene" --reference "$refs/$name.exr" --target 0.01 --repeat "$repeat" 2>/dev/null |
            awk '$1 == "default" { printf "%s s (%s photons)", $4, $3 }')
    fi
    python3 -c "
import statistics
runs = [list(map(float, r.split())) for r in '$runs'.split(';') if r]
if not runs:
    print('| $name | ${triangles:-0} | (render failed) | | | | | |')
else:
    m = [statistics.median(c) for c in zip(*runs)]
    rate = lambda r, digits: 'no photon pass' if r < 0 else '{:.{}f}M'.format(r / 1e6, digits)
    print('| $name | {:,} | {:,} | {} | {} | {:.1f}M | $target | {:,} MB |'.format(int('${triangles:-0}'), int(m[0]), rate(m[1], 2), rate(m[2], 1), m[3] / 1e6, int(m[4] / 1024)))
"
done
