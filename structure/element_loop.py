"""The fused total-Lagrangian element loop of ``LargeDeformation``: one pass per element.

The element's shape-function gradients are the reference element's, G_a(q) = dN_a/dxi at the
Gauss point q (one (nq, 3, nn) table for every element), times the inverse Jacobian of the
element's map at that point, M = dxi/dX (nel, nq, 3, 3): dN_a/dX = G_a M (the chain rule, as
scikit-fem computes its gradients). With them, per element and point (Belytschko, Liu & Moran
2014, "Nonlinear Finite Elements", Box 4.3; Bathe 2014, sec. 6.2.3)

    H = sum_a u_a (x) G_a,        F = I + H M                   (deformation gradient)
    sigma, hist <- update(params, F, F_old, dt, sigma, hist)     (the material's own point update)
    P = sigma cof(F) = J sigma F^-T,   dW = (P_old + P) : (F - F_old) / 2   (trapezoidal work)
    Pm = w P M^T,                 f_a += sum_q Pm G_a               (nodal internal force)

all in one pass over the element's points (``fused_forces``: a prange over chunks of elements,
each chunk with its own small scratch, nothing allocated per element), F, sigma, hist, P and
wint updated in place; the element forces fe (nel, 3, nn) are then summed per node
(``gather``, a prange over nodes, each node's terms in element order: the same sums as a serial
scatter). Reading 81 numbers per point (G is shared and stays in cache) instead of the 3 nn
gradients per point is what makes the loop fast; the sums differ from those with the stored
gradients by round-off only.

The material update runs inline, chosen by an integer id (``MATERIALS``: the models' own
``update`` functions; Prony's with its per-step factors computed once per call). A model not in
the table runs the unfused path of ``large_deformation`` (its ``update_batch``).

Numba keys a kernel's disk cache on its own file only: the fused kernel's cache stamp also holds
the material modules' stamps, so editing a material recompiles it. Units: SI.
"""
from __future__ import annotations

import os

import numba
import numpy as np
from numba import njit, prange

from . import johnson_cook, material_point, mooney_rivlin, polycarbonate, prony

JOHNSON_COOK, PLASTIC_KINEMATIC, PRONY, MOONEY_RIVLIN = 0, 1, 2, 3
MATERIALS = {johnson_cook.JohnsonCook: JOHNSON_COOK, polycarbonate.PlasticKinematic: PLASTIC_KINEMATIC,
             prony.Prony: PRONY, mooney_rivlin.MooneyRivlin: MOONEY_RIVLIN}
_NO_WORK = np.zeros((0, 5))
CHUNKS_PER_THREAD = 4
PAD = 4                   # G's node axis padded with zeros to whole 4-double vectors


def material_id(material) -> int:
    """The fused kernel's id of a material model, -1 if it has none (unfused path)."""
    return MATERIALS.get(type(material), -1)


def step_work(mid: int, params: np.ndarray, dt: float) -> np.ndarray:
    """What a material precomputes once per step (Prony: its branch factors)."""
    return prony.step_factors(params, dt) if mid == PRONY else _NO_WORK


def reference_gradients(basis):
    """(G (nq, 3, nn), M (nel, nq, 3, 3)) of a scalar scikit-fem basis: the reference element's
    gradients at the Gauss points and the inverse Jacobians, dN_a/dX_j = sum_i G[q, i, a] M[e, q,
    i, j] (scikit-fem's ``gbasis``)."""
    X = basis.X
    G = np.stack([basis.elem.lbasis(X, i)[1] for i in range(basis.Nbfun)], axis=-1)  # (3, nq, nn)
    M = basis.mapping.invDF(X, tind=basis.tind)                                    # (3, 3, e, q)
    nq, nn = G.shape[1], G.shape[2]
    padded = np.zeros((nq, 3, -(-nn // PAD) * PAD))
    padded[:, :, :nn] = G.transpose(1, 0, 2)
    GT = np.zeros((nn, -(-3 * nq // PAD) * PAD))
    GT[:, :3 * nq] = G.transpose(2, 1, 0).reshape(nn, 3 * nq)
    return (padded, GT,
            np.ascontiguousarray(np.asarray(M).transpose(2, 3, 0, 1)))


def node_lists(conn):
    """Per node of the region, its (element, local node) entries in element order, as
    (nodes, ptr, entries) with entries e * nn + a: the gather's CSR."""
    flat = conn.ravel()
    order = np.argsort(flat, kind="stable")
    nodes, counts = np.unique(flat[order], return_counts=True)
    ptr = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
    return nodes.astype(np.int64), ptr, order.astype(np.int64)


@njit(parallel=True, cache=True)
def gather(nodes, ptr, entries, nn, fe, f_int):
    """f_int[3 n + i] += fe[e, i, a] over each node's entries e * nn + a, in element order."""
    for j in prange(nodes.shape[0]):
        c = 3 * nodes[j]
        f0 = f_int[c]; f1 = f_int[c + 1]; f2 = f_int[c + 2]
        for k in range(ptr[j], ptr[j + 1]):
            e = entries[k] // nn
            a = entries[k] - e * nn
            f0 += fe[e, 0, a]; f1 += fe[e, 1, a]; f2 += fe[e, 2, a]
        f_int[c] = f0; f_int[c + 1] = f1; f_int[c + 2] = f2


@njit(cache=True, fastmath={"reassoc", "contract"})
def _dot3(x0, x1, x2, g):
    """(x0 . g, x1 . g, x2 . g) over the padded length of g (vectorised: reassociated sums)."""
    s0 = 0.0; s1 = 0.0; s2 = 0.0
    for a in range(g.shape[0]):
        s0 += x0[a] * g[a]; s1 += x1[a] * g[a]; s2 += x2[a] * g[a]
    return s0, s1, s2


@njit(parallel=True, cache=True)
def fused_forces(mid, params, work, u, conn, G, GT, M, w, alive, dt, F, sigma, hist, P, wint,
                 fe, nchunk):
    """One element pass (module docstring) over the live elements; dead ones get fe = 0."""
    ne, nq, nn = M.shape[0], M.shape[1], conn.shape[1]
    per = (ne + nchunk - 1) // nchunk
    for ch in prange(nchunk):
        ue = np.zeros((3, G.shape[2]))
        Fn = np.empty((3, 3))
        pm = np.zeros((3, GT.shape[1]))
        pm0 = pm[0]; pm1 = pm[1]; pm2 = pm[2]
        for e in range(ch * per, min(ne, (ch + 1) * per)):
            if alive[e] == 0:
                fe[e] = 0.0
                continue
            for a in range(nn):
                c = 3 * conn[e, a]
                ue[0, a] = u[c]; ue[1, a] = u[c + 1]; ue[2, a] = u[c + 2]
            u0 = ue[0]; u1 = ue[1]; u2 = ue[2]
            for q in range(nq):
                k = e * nq + q
                m = M[e, q]
                g0 = G[q, 0]; g1 = G[q, 1]; g2 = G[q, 2]
                h00, h10, h20 = _dot3(u0, u1, u2, g0)
                h01, h11, h21 = _dot3(u0, u1, u2, g1)
                h02, h12, h22 = _dot3(u0, u1, u2, g2)
                for j in range(3):
                    Fn[0, j] = h00 * m[0, j] + h01 * m[1, j] + h02 * m[2, j]
                    Fn[1, j] = h10 * m[0, j] + h11 * m[1, j] + h12 * m[2, j]
                    Fn[2, j] = h20 * m[0, j] + h21 * m[1, j] + h22 * m[2, j]
                Fn[0, 0] += 1.0; Fn[1, 1] += 1.0; Fn[2, 2] += 1.0
                Fo = F[k]
                s = sigma[k]
                if mid == JOHNSON_COOK:
                    johnson_cook.update(params, Fn, Fo, dt, s, hist[k])
                elif mid == PLASTIC_KINEMATIC:
                    polycarbonate.update(params, Fn, Fo, dt, s, hist[k])
                elif mid == PRONY:
                    prony.update_prepared(params, work, Fn, Fo, s, hist[k])
                else:
                    mooney_rivlin.update(params, Fn, Fo, dt, s, hist[k])
                f = Fn
                c00 = f[1, 1] * f[2, 2] - f[1, 2] * f[2, 1]
                c01 = f[1, 2] * f[2, 0] - f[1, 0] * f[2, 2]
                c02 = f[1, 0] * f[2, 1] - f[1, 1] * f[2, 0]
                c10 = f[0, 2] * f[2, 1] - f[0, 1] * f[2, 2]
                c11 = f[0, 0] * f[2, 2] - f[0, 2] * f[2, 0]
                c12 = f[0, 1] * f[2, 0] - f[0, 0] * f[2, 1]
                c20 = f[0, 1] * f[1, 2] - f[0, 2] * f[1, 1]
                c21 = f[0, 2] * f[1, 0] - f[0, 0] * f[1, 2]
                c22 = f[0, 0] * f[1, 1] - f[0, 1] * f[1, 0]
                s00 = s[0]; s11 = s[1]; s22 = s[2]; s12 = s[3]; s02 = s[4]; s01 = s[5]
                p00 = s00 * c00 + s01 * c10 + s02 * c20
                p01 = s00 * c01 + s01 * c11 + s02 * c21
                p02 = s00 * c02 + s01 * c12 + s02 * c22
                p10 = s01 * c00 + s11 * c10 + s12 * c20
                p11 = s01 * c01 + s11 * c11 + s12 * c21
                p12 = s01 * c02 + s11 * c12 + s12 * c22
                p20 = s02 * c00 + s12 * c10 + s22 * c20
                p21 = s02 * c01 + s12 * c11 + s22 * c21
                p22 = s02 * c02 + s12 * c12 + s22 * c22
                pk = P[k]
                dw = ((pk[0, 0] + p00) * (f[0, 0] - Fo[0, 0]) + (pk[0, 1] + p01) * (f[0, 1] - Fo[0, 1])
                      + (pk[0, 2] + p02) * (f[0, 2] - Fo[0, 2]) + (pk[1, 0] + p10) * (f[1, 0] - Fo[1, 0])
                      + (pk[1, 1] + p11) * (f[1, 1] - Fo[1, 1]) + (pk[1, 2] + p12) * (f[1, 2] - Fo[1, 2])
                      + (pk[2, 0] + p20) * (f[2, 0] - Fo[2, 0]) + (pk[2, 1] + p21) * (f[2, 1] - Fo[2, 1])
                      + (pk[2, 2] + p22) * (f[2, 2] - Fo[2, 2]))
                wint[k] += 0.5 * dw
                pk[0, 0] = p00; pk[0, 1] = p01; pk[0, 2] = p02
                pk[1, 0] = p10; pk[1, 1] = p11; pk[1, 2] = p12
                pk[2, 0] = p20; pk[2, 1] = p21; pk[2, 2] = p22
                for i in range(3):
                    for j in range(3):
                        Fo[i, j] = f[i, j]
                wq = w[e, q]                                  # Pm = w P M^T
                for i in range(3):
                    r0 = pk[i, 0]; r1 = pk[i, 1]; r2 = pk[i, 2]
                    for j in range(3):
                        pm[i, 3 * q + j] = wq * (r0 * m[j, 0] + r1 * m[j, 1] + r2 * m[j, 2])
            for a in range(nn):                               # f_a = sum_q Pm G_a
                f0, f1, f2 = _dot3(pm0, pm1, pm2, GT[a])
                fe[e, 0, a] = f0; fe[e, 1, a] = f1; fe[e, 2, a] = f2


def run_fused(c, u, dt, f_int) -> None:
    """``LargeDeformation.add_force`` of a material with a fused id: element pass, then gather."""
    nchunk = max(1, min(c.n_elements, CHUNKS_PER_THREAD * numba.get_num_threads()))
    fused_forces(c.material_id, c.params, step_work(c.material_id, c.params, dt), u, c.conn,
                 c.G, c.GT, c.M, c.w, c.alive, dt, c.F, c.sigma, c.hist, c.P, c.wint, c._fe, nchunk)
    gather(c.nodes, c.node_ptr, c.node_entries, c.conn.shape[1], c._fe, f_int)


def _stamp_with_materials(kernel) -> None:
    """Add the material modules' (mtime, size) to the kernel's cache stamp (module docstring)."""
    files = [m.__file__ for m in (johnson_cook, polycarbonate, prony, mooney_rivlin, material_point)]
    cache_file = getattr(getattr(kernel, "_cache", None), "_cache_file", None)
    if cache_file is not None and hasattr(cache_file, "_source_stamp"):
        st = tuple((os.stat(p).st_mtime, os.stat(p).st_size) for p in files)
        cache_file._source_stamp = (cache_file._source_stamp, st)


_stamp_with_materials(fused_forces)
