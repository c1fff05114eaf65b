#!/usr/bin/env python3
"""The cost model of docs/distributed.md: per batch (an SPPM iteration), the time P processes
spend exchanging and in what every process repeats (the HitPoint tree), against the time they
trace photons; and the batch at which the exchange stays under 5 % of the time.

Bytes per process and batch (host/render/replicas.cpp):
  batch sums   MPI_Allreduce of 28 n bytes (uint32 count, 3 double flux per statistics);
               a bandwidth-optimal allreduce moves 2 (P-1)/P of that in and out
  eye pass     MPI_Allgatherv of every process's HitPoints (64 bytes each) and radii (4 bytes
               a pixel): each process receives (P-1)/P of 64 h + 4 n (SPPM only)
  latency      2 log2(P) hops for each of the 4 small collectives and the 2 large ones
Serial per batch: the HitPoint tree (built by every process from all HitPoints, SPPM only),
measured on one process.
"""
import argparse
import math


def model(n, h, photons_per_second_per_process, processes, bandwidth, latency, tree_seconds, sppm):
    p = processes
    share = (p - 1) / p
    sums = 2 * share * 28 * n
    eye = share * (64 * h + 4 * n) if sppm else 0.0
    hops = 6 * 2 * math.log2(p)
    exchange = (sums + eye) / bandwidth + hops * latency
    serial = exchange + (tree_seconds if sppm else 0.0)
    # Photons per batch so that the serial part is at most 5 % of the batch's time.
    batch_for_5_percent = 19 * serial * p * photons_per_second_per_process
    return sums + eye, exchange, serial, batch_for_5_percent


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--processes", type=int, default=100)
    parser.add_argument("--rate", type=float, default=8e6, help="photons/s of one process (one device)")
    args = parser.parse_args()
    networks = {"100 Gb/s InfiniBand": (12.5e9, 2e-6), "10 Gb/s Ethernet": (1.25e9, 30e-6)}
    # name: statistics n, HitPoints h, HitPoint tree seconds per iteration on one process:
    # sphere's measured (eye_tree_seconds / eye_passes, 8M photons in 8 iterations: 0.32 s /
    # 8, the build, upload and refit), the others scaled by their HitPoints.
    sphere_tree, sphere_hit_points = 0.040, 0.70 * 307200
    scenes = {
        "sphere 640x480": (307200, sphere_hit_points, sphere_tree),
        "glasses 640x480": (307200, 0.95 * 307200, sphere_tree * 0.95 * 307200 / sphere_hit_points),
        "4K (3840x2160), HitPoints in 90 % of pixels": (3840 * 2160, 0.9 * 3840 * 2160,
                                                         sphere_tree * 0.9 * 3840 * 2160 / sphere_hit_points),
    }
    print(f"{args.processes} processes at {args.rate / 1e6:.0f}M photons/s each\n")
    print("| scene | eye pass | network | bytes per process and batch | exchange | + tree (SPPM) | batch for < 5 % | its time |")
    print("|---|---|---|---|---|---|---|---|")
    for scene, (n, h, tree) in scenes.items():
        for sppm in (True, False):
            for network, (bandwidth, latency) in networks.items():
                moved, exchange, serial, batch = model(n, h, args.rate, args.processes, bandwidth, latency, tree, sppm)
                seconds = batch / (args.processes * args.rate)
                print(f"| {scene} | {'stochastic' if sppm else 'fixed'} | {network} | {moved / 1e6:.1f} MB | "
                      f"{exchange * 1e3:.1f} ms | {serial * 1e3:.1f} ms | {batch / 1e6:,.0f}M | {seconds:.2f} s |")


if __name__ == "__main__":
    main()
