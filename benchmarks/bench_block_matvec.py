"""Benchmark: the structure step's stiffness product, K x, on the assembled K of a case.

Times scipy's CSR kernel (serial; what ``K @ x`` runs), scipy's BSR kernel, numba's
``structure.stepping.kernels.block_matvec`` (parallel over all of K's 3 x 3 node blocks) and
``structure.stepping.node_blocks`` (the upper triangle of the symmetric K, each block used twice)
on one and two threads, on the K of a built-in case's target (default the [Zhou2019] laminate:
66 945 DOFs, 5.9 M non-zeros; ``--set`` overrides the case, e.g. the [Pernas2020] tube's
published mesh), and what the step multiplies now: the linear-elastic Hex2 regions matrix-free
(``structure.discretisation.matrix_free``) plus the rest of K in upper-triangle blocks, and with
``--thin-layers`` the same with those regions on the thin-layer rule (3 x 3 x 2 points, checked
against that model's own K). Each checks against ``K @ x`` first; rounds alternate the kernels and
the medians and ranges are printed side by side, with the peak resident memory.

    python benchmarks/bench_block_matvec.py [--case zhou2019_laminate_gelatine_128ms] [--rounds 5] [--calls 40]
        [--thin-layers glass_front,glass_back] [--set KEY=VALUE ...]

e.g. the tube at the published resolution: ``--case pernas2020_tube_120ms --set
target.mesh_params.n_circ=32 --set target.mesh_params.axial_size=0.03 --set
target.mesh_params.plate_layers=8 --set target.mesh_params.plate_radial=27``.
"""
from __future__ import annotations

import argparse
import resource
import time

import numba
import numpy as np
from scipy.sparse._sparsetools import bsr_matvec, csr_matvec

from coupling.build import build_target
from coupling.config import load_case
from structure.stepping.kernels import block_matvec
from structure.stepping.node_blocks import NodeBlocks


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--case", default="zhou2019_laminate_gelatine_128ms")
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--calls", type=int, default=40)
    ap.add_argument("--thin-layers", default="", help="regions on the thin-layer rule, comma-separated")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="case override")
    a = ap.parse_args()
    s = build_target(load_case(a.case, ["target.thin_layers=[]", *a.set])[0]).structure
    K = s.K
    B = K.tobsr(blocksize=(3, 3))
    B.sort_indices()
    R = s.K_blocks                                   # the rest of K, beside the matrix-free regions
    print(f"{a.case}: K {K.shape[0]} DOFs, {K.nnz} non-zeros, {B.nnz // 9} blocks (fill {B.nnz / K.nnz:.4f}); "
          f"matrix-free regions {s.matrix_free.regions if s.matrix_free else []}, the rest {R.n_blocks} "
          f"stored blocks ({'upper triangle' if R.symmetric else 'all'})")
    x = np.random.default_rng(0).standard_normal(K.shape[0])
    zero, y, ref = np.zeros_like(x), np.zeros_like(x), K @ x
    flat = B.data.reshape(-1)
    whole = NodeBlocks(K)                            # the whole K, its upper triangle stored

    def scipy_csr():
        y[:] = 0.0
        csr_matvec(K.shape[0], K.shape[1], K.indptr, K.indices, K.data, x, y)

    def scipy_bsr():
        y[:] = 0.0
        bsr_matvec(K.shape[0] // 3, K.shape[1] // 3, 3, 3, B.indptr, B.indices, flat, x, y)

    def blocks():
        block_matvec(B.indptr, B.indices, B.data, x, zero, 0.0, y)

    def upper():
        whole.product(x, zero, 0.0, y)

    def step_product():
        R.product(x, zero, 0.0, y)
        if s.matrix_free is not None:
            s.matrix_free.add_product(x, y)

    two = min(2, numba.config.NUMBA_NUM_THREADS)
    kernels = [("scipy CSR", scipy_csr, 1), ("scipy BSR", scipy_bsr, 1), ("block_matvec", blocks, 1),
               ("block_matvec", blocks, two), ("upper blocks", upper, 1), ("upper blocks", upper, two),
               ("step product", step_product, 1), ("step product", step_product, two)]
    for name, f, _ in kernels:
        f()
        assert np.abs(y - ref).max() <= 1e-12 * np.abs(ref).max(), name
    if a.thin_layers:
        layers = [r for r in a.thin_layers.split(",") if r]
        st = build_target(load_case(a.case, [f"target.thin_layers={layers}", *a.set])[0]).structure
        ref_thin = st.K @ x

        def thin_product():
            st.K_blocks.product(x, zero, 0.0, y)
            st.matrix_free.add_product(x, y)
        thin_product()
        assert np.abs(y - ref_thin).max() <= 1e-12 * np.abs(ref_thin).max(), "thin-layer rule"
        kernels += [("thin-layer", thin_product, 1), ("thin-layer", thin_product, two)]
        print(f"  thin-layer rule on {layers}: the same product with 18 points in those regions")
    times = {k: [] for k in range(len(kernels))}
    for _ in range(a.rounds):
        for k, (name, f, threads) in enumerate(kernels):
            numba.set_num_threads(threads)
            t0 = time.perf_counter()
            for _ in range(a.calls):
                f()
            times[k].append((time.perf_counter() - t0) / a.calls * 1e3)
    base = np.median(times[0])
    for k, (name, _, threads) in enumerate(kernels):
        t = np.array(times[k])
        print(f"  {name:>12}, {threads} thread(s): {np.median(t):6.2f} ms ({t.min():.2f}-{t.max():.2f}), "
              f"{base / np.median(t):.2f}x scipy CSR")
    print(f"peak resident memory (ru_maxrss): {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.0f} MiB")


if __name__ == "__main__":
    main()
