"""Quadrature-point updates per second of the batched Johnson-Cook kernel (issue 4 sec. 6).

Goal: >= 2 M updates/s on 2 cores. The batch is the Zhou2019 bolted 2024-T3 plate
(230 x 230 x 1 mm, twelve holes, 5 mm elements, one layer) from ``meshes.plates.bolted_plate``
with 27 quadrature points per Hex2 element (2287 elements, 61 749 points); without Gmsh it falls
back to 46 x 46 = 2116 elements (57 132 points).
Two loadings, both with a fresh F per step (as the element loop would give):
  elastic  - small strain increments about a rotating, stretched state (no point yields);
  plastic  - every point is driven past yield at ~1e3 /s and keeps flowing (radial return +
             Newton on the rate term each step: the worst case).
``--baseline [REV]`` also times the kernel of git revision REV (default: the last one before
the element-loop work) on the same loads, alternating old and new per step, and prints both
with their ratio; every run prints its peak resident memory (ru_maxrss).
Run:  python benchmarks/bench_johnson_cook.py [--steps 50] [--threads 1] [--baseline [REV]]
Timings on a shared machine vary: compare old and new only within one run.
"""
from __future__ import annotations

import argparse
import os
import resource
import time

import numba
import numpy as np

from structure.materials.johnson_cook import N_HISTORY, JohnsonCook, update_batch

GOAL = 2.0e6
BASELINE_REV = "ec4455f"


def plate_points(size: float = 0.005) -> tuple[int, str]:
    """27 quadrature points per Hex2 element of the Zhou2019 plate mesh (or its estimate)."""
    try:
        from meshes.plates import bolted_plate
        mesh = bolted_plate(size=size)
    except Exception as exc:  # builder missing or Gmsh unavailable: size it by hand
        n_el = round(0.230 / size) ** 2
        return 27 * n_el, (f"sized as the Zhou2019 plate, {n_el} Hex2 elements x 27 points; "
                           f"mesh builder unavailable: {exc}")
    n_el = len(mesh.region("plate"))
    return 27 * n_el, (f"Zhou2019 plate mesh meshes.plates.bolted_plate(size={size}): "
                       f"{n_el} Hex2 elements x 27 points")


def run(n: int, steps: int, plastic: bool, kernels: dict, seed: int = 0) -> dict:
    """Time ``steps`` batched updates of each kernel in ``kernels`` (name -> update_batch), the
    kernels alternating step by step on their own copies of the same state; F_new = (I + L dt)
    F_old with a random strain direction and spin per point (built outside the timed calls)."""
    p = JohnsonCook.aluminium_2024_t3().params()
    dt = 5e-8
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(n, 3, 3))
    D = 0.5 * (A + np.transpose(A, (0, 2, 1)))
    D /= np.linalg.norm(D, axis=(1, 2))[:, None, None] * np.sqrt(2.0 / 3.0)   # unit equivalent
    W = 0.5 * (A - np.transpose(A, (0, 2, 1))) * 50.0                        # spin, rad/s
    rate = 1e3 if plastic else 1e-2
    L = np.ascontiguousarray(rate * dt * D + dt * W)
    sigma = np.zeros((n, 6))
    hist = np.zeros((n, N_HISTORY))       # an older kernel reads its first columns only
    F_old = np.ascontiguousarray(np.broadcast_to(np.eye(3), (n, 3, 3)))
    if plastic:   # one large step past yield (eps ~ 1 %) so that every timed step is plastic
        F_new = np.ascontiguousarray(np.eye(3) + 0.01 * D)
        update_batch(p, F_new, F_old, dt, sigma, hist)
        F_old = F_new
    state = {k: (sigma.copy(), hist.copy()) for k in kernels}
    for k, kern in kernels.items():
        kern(p, F_old, F_old, dt, sigma.copy(), hist.copy())   # compile / warm
    wall = {k: 0.0 for k in kernels}
    for i in range(steps):
        F_new = np.ascontiguousarray(F_old + L @ F_old)
        names = list(kernels) if i % 2 == 0 else list(kernels)[::-1]
        for k in names:
            t0 = time.perf_counter()
            kernels[k](p, F_new, F_old, dt, *state[k])
            wall[k] += time.perf_counter() - t0
        F_old = F_new
    frac = np.mean(state["new"][1][:, 3] > 0)
    print(f"  {'plastic' if plastic else 'elastic'}: {steps} steps, yielding in the last step: "
          f"{100 * frac:.0f} % of points")
    if len(kernels) > 1:
        s_new = state["new"][0]
        for k in kernels:
            if k != "new":
                d = np.abs(state[k][0] - s_new).max() / max(np.abs(s_new).max(), 1e-300)
                print(f"    largest stress difference {k} against new: {d:.1e} (relative)")
    return {k: n * steps / v for k, v in wall.items()}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=50)
    ap.add_argument("--points", type=int, default=0, help="override the point count")
    ap.add_argument("--threads", type=int, default=0, help="numba threads (default: all cores)")
    ap.add_argument("--size", type=float, default=0.005, help="element size of the plate mesh, m")
    ap.add_argument("--baseline", nargs="?", const=BASELINE_REV, default=None, metavar="REV",
                    help=f"also time git revision REV's kernel (default {BASELINE_REV})")
    a = ap.parse_args()
    n, how = plate_points(a.size)
    if a.points:
        n, how = a.points, "set by --points"
    print(f"Johnson-Cook batched kernel: {n} quadrature points ({how})")
    if a.threads:
        numba.set_num_threads(a.threads)
    load = os.getloadavg()
    print(f"numba threads: {numba.get_num_threads()} (cores: {os.cpu_count()}; load average "
          f"{load[0]:.2f} {load[1]:.2f})")
    kernels = {"new": update_batch}
    if a.baseline:
        import baseline
        old = baseline.load(a.baseline, "structure", "johnson_cook")
        kernels[f"old {a.baseline}"] = baseline.submodule(old, "johnson_cook").update_batch
    for plastic in (False, True):
        r = run(n, a.steps, plastic, kernels)
        for k, v in r.items():
            ratio = f", new / old {r['new'] / v:.2f}x" if k != "new" else ""
            print(f"  {k:12s} updates/s: {v / 1e6:.2f} M   ratio to the 2 M/s goal: "
                  f"{v / GOAL:.2f}{ratio}")
    print(f"peak resident memory (ru_maxrss): "
          f"{resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.0f} MiB")


if __name__ == "__main__":
    main()
