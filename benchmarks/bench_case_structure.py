"""Benchmark: where a case's structure step goes, for two settings of the case side by side.

Builds the target of a built-in case twice, as the case file has it and with ``--set`` overrides
(default: ``target.thin_layers=[]``, the full 3 x 3 x 3 rule everywhere), and times in the same
process, alternating the two: each force contributor (the nonlinear regions, a clamp), the
matrix-free product of the elastic regions, and one whole explicit step of the structure under a
point load, on one and two threads. Prints the medians and ranges and the ratios side by side,
with the quadrature points of each region and the peak resident memory.

    python benchmarks/bench_case_structure.py [CASE] [--set KEY=VALUE ...] [--rounds 5] [--calls 20]

e.g. the [Zhou2019] laminate's thin-layer rule against the full rule:
``python benchmarks/bench_case_structure.py zhou2019_laminate_gelatine_128ms``.
"""
from __future__ import annotations

import argparse
import resource
import time

import numba
import numpy as np

from coupling.build import build_target
from coupling.config import load_case


def parts(s, u, f, dt, fe) -> dict:
    """name -> a call of each timed part of structure ``s``."""
    calls = {c.name if hasattr(c, "name") else type(c).__name__: (lambda c=c: c.add_force(u, u, dt, f))
             for c in s.contributors}
    if s.matrix_free is not None:
        calls["matrix-free elastic"] = lambda: s.matrix_free.add_product(u, f)
    calls["whole step"] = lambda: s.step(dt, fe)
    return calls


def time_rounds(models: dict, rounds: int, calls: int) -> dict:
    """(model, part) -> per-call times [ms], the models alternating in each round."""
    res = {(k, n): [] for k, p in models.items() for n in p}
    for r in range(rounds):
        for k in (list(models) if r % 2 == 0 else list(models)[::-1]):
            for n, g in models[k].items():
                t0 = time.perf_counter()
                for _ in range(calls):
                    g()
                res[(k, n)].append((time.perf_counter() - t0) / calls * 1e3)
    return res


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("case", nargs="?", default="zhou2019_laminate_gelatine_128ms")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--calls", type=int, default=20)
    a = ap.parse_args()
    other = a.set or ["target.thin_layers=[]"]
    labels = {"case": [], " ".join(other): other}
    structures = {k: build_target(load_case(a.case, sets)[0]).structure for k, sets in labels.items()}
    s0 = next(iter(structures.values()))
    u = np.random.default_rng(0).normal(size=3 * s0.n_nodes) * 1e-6 * s0.free
    f = np.zeros_like(u)
    dt = min(s.stable_dt() for s in structures.values())
    fe = np.zeros((s0.n_nodes, 3))
    fe[s0.nearest_node(s0.X.mean(axis=0)), 2] = -1e4
    models = {k: parts(s, u, f, dt, fe) for k, s in structures.items()}
    for k, s in structures.items():
        points = {getattr(c, "name", ""): c.n_qp for c in s.contributors if hasattr(c, "n_qp")}
        print(f"{a.case} [{k}]: points per element {points}, matrix-free "
              f"{s.matrix_free.regions if s.matrix_free else []}")
        for g in models[k].values():
            g()
    first, second = labels
    for threads in sorted({1, min(2, numba.config.NUMBA_NUM_THREADS)}):
        numba.set_num_threads(threads)
        res = time_rounds(models, a.rounds, a.calls)
        print(f"numba threads: {threads}, {a.rounds} rounds x {a.calls} calls")
        for n in models[first]:
            ta, tb = np.array(res[(first, n)]), np.array(res.get((second, n), [np.nan]))
            print(f"  {n:>20}: case {np.median(ta):6.2f} ms ({ta.min():.2f}-{ta.max():.2f}), "
                  f"{second} {np.median(tb):6.2f} ms ({tb.min():.2f}-{tb.max():.2f}), "
                  f"{np.median(tb) / np.median(ta):.2f}x")
    print(f"peak resident memory (ru_maxrss): {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.0f} MiB")


if __name__ == "__main__":
    main()
