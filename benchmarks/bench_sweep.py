"""Benchmark: a sweep of 8 coarse runs on Dask against the same runs one after another.

The runs: a coarse bird (800 particles) on the [Pernas2020] tube of 30 mm elements (the published
axial size), 1.2 ms, at 8 speeds evenly spaced from 100 to 200 m/s. One after another:
in this process, numba on the cores this process may use (as ``birdstrike run`` would). Sweep:
``run_sweep`` on the default cluster (one worker process per core, one numba thread each), its
wall time counted from the call, the cluster's start-up included. Goal: throughput ratio >= 1.6
on a 2-core machine. Prints both wall times, the ratio, the machine's load average around each
part (other processes on the cores change both figures), and the largest relative difference of
the peak tube strain between the two (one numba thread against several: round-off only).

    python benchmarks/bench_sweep.py [--runs 8] [--workers N] [--threads N] [--set key=value ...]

``--threads 1`` runs the sequential part on one numba thread: the baseline without the stalls of
threads sharing busy cores (the sweep's gain is then the process parallelism alone).
"""
from __future__ import annotations

import argparse
import os
import resource
import tempfile
import time
from pathlib import Path

import numpy as np

from coupling import threads
from coupling.config import load_case
from coupling.run import run_case
from coupling.sweep import run_sweep

CASE = "pernas2020_tube_200ms"
COARSE = ["projectile.count=800", "time.end=1.2e-3", "target.mesh_params.axial_size=0.03"]
GOAL = 1.6


def one_after_another(sets, speeds, out: Path) -> tuple[float, list[float]]:
    """Wall time [s] of the runs in this process and each run's peak tube strain."""
    t0 = time.perf_counter()
    strains = []
    for i, v in enumerate(speeds):
        cfg, raw = load_case(CASE, sets + [f"projectile.velocity={v!r}"])
        strains.append(run_case(cfg, raw, out / f"{i:03d}", progress=False)["peaks"]["strain_gauge_350mm"])
    return time.perf_counter() - t0, strains


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=8, help="runs (speeds from 100 to 200 m/s)")
    ap.add_argument("--workers", type=int, help="sweep worker processes (default: the cores)")
    ap.add_argument("--threads", help="numba threads of the sequential runs (default: the cores)")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="case override")
    a = ap.parse_args()
    sets = COARSE + a.set
    speeds = np.linspace(100.0, 200.0, a.runs).tolist()
    n_threads = threads.apply(a.threads)
    with tempfile.TemporaryDirectory() as tmp:
        load0 = os.getloadavg()[0]
        t_seq, seq_strain = one_after_another(sets, speeds, Path(tmp) / "sequential")
        load1 = os.getloadavg()[0]
        t0 = time.perf_counter()
        r = run_sweep(CASE, Path(tmp) / "sweep", vary=[f"projectile.velocity=100:200:{a.runs}"],
                      sets=sets, workers=a.workers, progress=False)
        t_sweep = time.perf_counter() - t0
        load2 = os.getloadavg()[0]
    workers = a.workers or len(os.sched_getaffinity(0))
    sweep_strain = r.table["peak_strain_gauge_350mm"].to_numpy(float)
    diff = np.max(np.abs(sweep_strain - seq_strain) / np.abs(seq_strain))
    ratio = t_seq / t_sweep
    print(f"{a.runs} runs of {CASE} ({', '.join(sets)}), speeds {speeds[0]:g}-{speeds[-1]:g} m/s")
    print(f"  one after another, 1 process x {n_threads} numba threads: {t_seq:8.1f} s  "
          f"(load average {load0:.1f} -> {load1:.1f})")
    print(f"  sweep, {workers} worker processes x 1 numba thread:   {t_sweep:8.1f} s  "
          f"(load average {load1:.1f} -> {load2:.1f}; cluster start-up included)")
    print(f"  throughput ratio {ratio:.2f}x (goal >= {GOAL}x: {'met' if ratio >= GOAL else 'not met'}); "
          f"peak tube strain: largest relative difference {diff:.1e}")
    print(f"  peak resident memory (ru_maxrss): this process {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.0f} MiB "
          "(without the Dask worker processes)")


if __name__ == "__main__":
    main()
