#!/bin/sh
# What `ppmcl merge` of K = 4 parts costs in error against one render of the same photons
# (docs/render-farms.md, "What it costs in error"): sphere at its defaults, per total N and
# seed one joint render of N, four `--part i/4` renders merged, and part 1 alone (a render of
# N / 4), each compared with ../shared/refs/sphere.exr over the image and the caustic box.
#   tools/farm-merge-error.sh [N ...]      (default 4M 16M 64M; seeds 1 2 3; about 15 min)
set -eu
root=$(cd "$(dirname "$0")/.." && pwd)
ppmcl=${PPMCL:-$root/build/ppmcl}
reference=${PPMCL_REFERENCE_DIR:-$root/../shared/refs}/sphere.exr
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
[ $# -gt 0 ] || set -- 4M 16M 64M
for total in "$@"; do
    for seed in 1 2 3; do
        run() { "$ppmcl" render "$root/scenes/sphere.json" --photons "$total" --seed "$seed" --quiet "$@" > /dev/null; }
        run -o "$work/joint.exr"
        for i in 1 2 3 4; do run --part "$i/4" -o "$work/part$i.exr"; done
        "$ppmcl" merge "$work/part1.exr" "$work/part2.exr" "$work/part3.exr" "$work/part4.exr" -o "$work/merged.exr" > /dev/null
        for kind in joint merged part1; do
            echo "$total seed $seed $kind: $("$ppmcl" compare "$work/$kind.exr" "$reference" --roi 180,270,319,329 | tr '\n' ' ')"
        done
    done
done
