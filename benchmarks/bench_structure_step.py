"""One explicit step of the [Pernas2020] tube model against a bare scipy.sparse CSR matvec of
the same stiffness (issue 3 sec. 7). Goal: step <= 1.5 x matvec. Prints both and the ratio.

    python benchmarks/bench_structure_step.py [--set key=value ...] [--repeat N]
"""
from __future__ import annotations

import argparse
import resource
import time

import numpy as np

import meshes
from structure.targets import default_structure


def best_of(fn, repeat, inner):
    best = np.inf
    for _ in range(repeat):
        t = time.perf_counter()
        for _ in range(inner):
            fn()
        best = min(best, (time.perf_counter() - t) / inner)
    return best


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    p.add_argument("--repeat", type=int, default=7)
    p.add_argument("--inner", type=int, default=50)
    a = p.parse_args()
    params = dict(kv.split("=", 1) for kv in a.set)
    s = default_structure(meshes.build("tube", **params))
    dt = s.stable_dt()
    rng = np.random.default_rng(0)
    s.set_state(u=1e-6 * rng.standard_normal((s.n_nodes, 3)),
                v=1e-3 * rng.standard_normal((s.n_nodes, 3)))
    f = np.zeros((s.n_nodes, 3))
    f[s.surface_nodes("impact_face"), 2] = 1.0
    K, x = s.K, rng.standard_normal(s.K.shape[0])
    s.step(dt, f)                     # compile / warm up
    K @ x
    t_mv = best_of(lambda: K @ x, a.repeat, a.inner)
    t_st = best_of(lambda: s.step(dt, f), a.repeat, a.inner)
    print(f"tube model: {s.n_nodes} nodes, {K.shape[0]} DOFs, {K.nnz} non-zeros "
          f"({K.nnz / K.shape[0]:.0f} per row)")
    print(f"scipy CSR matvec K @ x : {1e6 * t_mv:9.1f} us")
    print(f"explicit step          : {1e6 * t_st:9.1f} us")
    print(f"ratio step / matvec    : {t_st / t_mv:9.2f}  (goal <= 1.5)")
    print(f"peak resident memory (ru_maxrss): {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.0f} MiB")


if __name__ == "__main__":
    main()
