"""Quadrature points per second of the large-deformation element loop: one
``LargeDeformation.add_force`` call (F from u, the material update, first Piola stress, nodal
forces and their sum per node) on the Zhou2019 bolted 2024-T3 plate
(``meshes.plates.bolted_plate(size=0.005)``, 2 287 Hex2, 27 points per element, 28 251 nodes).

The displacement is a bending field of the free span (w = 5 mm x cos^2, ~5 thicknesses) plus a
small random part, advanced a little each call (about a third of the J-C points yield);
``--plastic`` triples it. ``--material`` runs another model on the same plate.
``--baseline [REV]`` times the implementation of git revision REV (default: the last one
before the fused loop) side by side in the same process: rounds alternate which goes first,
each round runs both through the same displacements, and the figures are medians and ranges
over the rounds. Figures: ms per call, M quadrature points/s, ns per element-cycle (wall time
of one call divided by the elements: LS-DYNA's unit), the new loop's parts (element pass,
scatter), each contributor's state arrays and the peak resident memory (ru_maxrss).
Goal: >= 10 M quadrature points/s on 2 threads for Johnson-Cook.
Run:  python benchmarks/bench_large_deformation.py [--threads 1,2] [--baseline] [--rounds 5]
      [--steps 10] [--plastic] [--material johnson_cook|polycarbonate|prony|mooney_rivlin]
"""
from __future__ import annotations

import argparse
import os
import resource
import subprocess
import time

import numba
import numpy as np

import baseline
from structure import LargeDeformation, Structure
from structure.discretisation import column_pass, element_loop

BASELINE_REV = "ec4455f"          # the unfused loop: F pass, update_batch, P pass, serial scatter
GOAL = 10e6
PRESETS = {"johnson_cook": ("johnson_cook", "JohnsonCook", "aluminium_2024_t3"),
           "polycarbonate": ("polycarbonate", "PlasticKinematic", "polycarbonate_cwiklak2024"),
           "prony": ("prony", "Prony", "tpu_krystalflex_pe499"),
           "mooney_rivlin": ("mooney_rivlin", "MooneyRivlin", "gasket_zhou2019")}


def material(package: str, name: str):
    """The preset ``name`` of ``package`` (``structure`` or an old revision's copy)."""
    mod, cls, preset = PRESETS[name]
    return getattr(getattr(baseline.submodule(package, mod), cls), preset)()


def rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def state_mb(c) -> float:
    return sum(v.nbytes for v in vars(c).values() if isinstance(v, np.ndarray)) / 2**20


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=10, help="calls per round and implementation")
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--threads", default="", help="numba threads, e.g. 1,2 (default: all cores)")
    ap.add_argument("--size", type=float, default=0.005, help="element size of the plate mesh, m")
    ap.add_argument("--plastic", action="store_true", help="deflect enough to yield near clamps")
    ap.add_argument("--material", default="johnson_cook", choices=sorted(PRESETS))
    ap.add_argument("--baseline", nargs="?", const=BASELINE_REV, default=None, metavar="REV",
                    help=f"also time git revision REV side by side (default {BASELINE_REV})")
    a = ap.parse_args()
    threads = [int(t) for t in a.threads.split(",")] if a.threads else [numba.get_num_threads()]
    from meshes.plates import bolted_plate
    mesh = bolted_plate(size=a.size)
    mat = material("structure", a.material)
    t0 = time.perf_counter()
    s = Structure(mesh, {"plate": mat}, element="hex2")
    impls = {"new": LargeDeformation(s, "plate", mat)}
    rss = {"new": rss_mb()}
    if a.baseline:
        old = baseline.load(a.baseline, "structure", "large_deformation")
        impls[f"old {a.baseline}"] = baseline.submodule(old, "large_deformation").LargeDeformation(
            s, "plate", material(old.__name__, a.material))
        rss[f"old {a.baseline}"] = rss_mb()
    c = impls["new"]
    ne, n = c.n_elements, c.n_elements * c.n_qp
    load = os.getloadavg()
    rev = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True,
                         text=True).stdout.strip()
    print(f"Zhou2019 plate, bolted_plate(size={a.size}): {ne} Hex2 elements, {n} quadrature "
          f"points, {s.n_nodes} nodes, {a.material} (setup {time.perf_counter() - t0:.1f} s); "
          f"commit {rev}; cores {os.cpu_count()}; load average {load[0]:.2f} {load[1]:.2f}")
    X = s.X
    span = (np.abs(X[:, 0]) < 0.075) & (np.abs(X[:, 1]) < 0.075)
    bump = np.cos(np.pi * X[:, 0] / 0.15) ** 2 * np.cos(np.pi * X[:, 1] / 0.15) ** 2
    shape = np.where(span, bump, 0.0)
    amp = 5e-3 * (3.0 if a.plastic else 1.0)
    noise = 1e-7 * np.random.default_rng(0).normal(size=(s.n_nodes, 3))
    total = (a.rounds + 1) * a.steps * len(threads)
    f = np.zeros(3 * s.n_nodes)
    dt = 5e-8

    def u_at(k):
        u = noise.copy()
        u[:, 2] += amp * shape * (0.5 + 0.5 * k / total)
        return u.ravel()

    for ci in impls.values():                            # compile / warm / preload
        ci.add_force(u_at(0), f, dt, f)
    k0 = 1
    for th in threads:
        numba.set_num_threads(th)
        times = {name: [] for name in impls}
        parts = np.zeros(2)
        for r in range(a.rounds):
            names = list(impls) if r % 2 == 0 else list(impls)[::-1]
            for name in names:
                ci = impls[name]
                wall = 0.0
                for k in range(a.steps):
                    u = u_at(k0 + k)
                    f[:] = 0.0
                    t = time.perf_counter()
                    ci.add_force(u, f, dt, f)
                    wall += time.perf_counter() - t
                times[name].append(wall / a.steps)
            k0 += a.steps
        for k in range(a.steps):                         # the new loop's parts
            u = u_at(k0 + k)
            t = [time.perf_counter()]
            column_pass.element_pass(c, u, dt) if c.columns else element_loop.fused_pass(c, u, dt)
            t.append(time.perf_counter())
            element_loop.scatter(c.conn, c._fe, c.alive, f)
            t.append(time.perf_counter())
            parts += np.diff(t)
            for name, ci in impls.items():               # the others through the same u
                if ci is not c:
                    ci.add_force(u, f, dt, f)
        k0 += a.steps
        yielding = (f"; J-C points yielding in the last call: {100 * np.mean(c.hist[:, 3] > 0):.1f} %"
                    if a.material == "johnson_cook" else "")
        print(f"numba threads: {th}, {a.rounds} rounds x {a.steps} calls{yielding}")
        med = {}
        for name, v in times.items():
            v = np.array(v)
            med[name] = np.median(v)
            print(f"  {name:14s} {med[name] * 1e3:7.2f} ms per call (range {v.min() * 1e3:.2f}-"
                  f"{v.max() * 1e3:.2f}), {n / med[name] / 1e6:6.2f} M points/s (range "
                  f"{n / v.max() / 1e6:.2f}-{n / v.min() / 1e6:.2f}), {med[name] / ne * 1e9:7.0f} "
                  f"ns per element-cycle")
        if len(med) > 1:
            old = [k for k in med if k != "new"][0]
            print(f"  speed-up new / {old}: {med[old] / med['new']:.2f}x")
        if a.material == "johnson_cook":
            print(f"  goal {GOAL / 1e6:.0f} M points/s (2 threads): {n / med['new'] / GOAL:.2f}x")
        print(f"  new: element pass {parts[0] / a.steps * 1e3:.2f} ms, scatter "
              f"{parts[1] / a.steps * 1e3:.2f} ms per call")
    for name, ci in impls.items():
        print(f"state arrays of {name}: {state_mb(ci):.1f} MiB; peak RSS after building it "
              f"{rss[name]:.0f} MiB")
    print(f"peak resident memory (ru_maxrss) of this run: {rss_mb():.0f} MiB")


if __name__ == "__main__":
    main()
