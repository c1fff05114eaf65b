#!/bin/sh
# Scaling on one machine (docs/distributed.md): photons/s of one process with one thread
# against two processes (mpirun) with one thread each, and one device against two PoCL
# devices of one thread each; the bytes exchanged per batch. Median of REPEAT runs.
# Usage: tools/scaling-benchmark.sh [PHOTONS] [REPEAT]   (run on an otherwise idle machine)
set -eu
ppmcl=${PPMCL:-build/ppmcl}
photons=${1:-8M}
repeat=${2:-3}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
export POCL_MAX_PTHREAD_COUNT=1
mpirun="mpirun --allow-run-as-root --oversubscribe"
# Photons per second of the whole render after the kernel build: the eye passes (rank 0's
# alone) count, as a user waits for them.
rate() { python3 -c "import json,sys; s=json.load(open(sys.argv[1])); print(s['photons_emitted']/(s['eye_pass_seconds']+s['photon_pass_seconds']))" "$1"; }
# And of the photon pass alone (photons, the merge of the sums, the shrink).
photonRate() { python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['photons_per_second'])" "$1"; }
median() { sort -g | awk '{v[NR]=$1} END {print v[int((NR+1)/2)]}'; }
echo "| scene | batch | photons | 1 process | 2 processes | ratio | photon pass ratio | 1 device | 2 devices | ratio | bytes per batch, 2 processes (sums, eye passes, scene) |"
echo "|---|---|---|---|---|---|---|---|---|---|---|"
for scene in sphere glasses; do
  for batch in ${BATCHES:-256k 1M 4M}; do
    for run in $(seq "$repeat"); do
      flags="scenes/$scene.json --photons $photons --batch $batch --quiet -o $out/image.exr"
      $ppmcl render $flags --stats-json "$out/one.json" >/dev/null
      $mpirun -n 2 $ppmcl render $flags --stats-json "$out/two.json" >/dev/null
      POCL_DEVICES="pthread pthread" $ppmcl render $flags --device 0 --stats-json "$out/d1.json" >/dev/null
      POCL_DEVICES="pthread pthread" $ppmcl render $flags --device 0,1 --stats-json "$out/d2.json" >/dev/null
      for k in one two d1 d2; do rate "$out/$k.json" >>"$out/$k.rates"; done
      for k in one two; do photonRate "$out/$k.json" >>"$out/$k.photon"; done
      python3 -c "import json,sys; s=json.load(open(sys.argv[1])); print(s['bytes_exchanged']/s['batches'])" "$out/two.json" >>"$out/bytes"
    done
    one=$(median <"$out/one.rates"); two=$(median <"$out/two.rates")
    d1=$(median <"$out/d1.rates"); d2=$(median <"$out/d2.rates"); bytes=$(median <"$out/bytes")
    onePhoton=$(median <"$out/one.photon"); twoPhoton=$(median <"$out/two.photon")
    python3 -c "import sys; o,t,a,b,y=map(float,sys.argv[3:8]); p,q=float(sys.argv[8]),float(sys.argv[9]); print(f'| {sys.argv[1]} | {sys.argv[2]} | $photons | {o/1e6:.2f}M/s | {t/1e6:.2f}M/s | {t/o:.2f} | {q/p:.2f} | {a/1e6:.2f}M/s | {b/1e6:.2f}M/s | {b/a:.2f} | {y/1e6:.1f} MB |')" \
      "$scene" "$batch" "$one" "$two" "$d1" "$d2" "$bytes" "$onePhoton" "$twoPhoton"
    rm -f "$out"/*.rates "$out"/*.photon "$out/bytes"
  done
done
