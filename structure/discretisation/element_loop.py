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

all in one pass over the element (``fused_forces``: a prange over chunks of elements, each
chunk with its own small scratch, nothing allocated per element and no array views in the
point loop), F, sigma, hist, P and wint updated in place; Pm of all the element's points is
kept (3 x 3 nq) and each node's force is three dot products with G_a over them (GT, nn x 3 nq).
The element forces fe (nel, 3, nn) are then added into the nodal forces by a serial
``scatter`` in element order. Reading the 9 numbers of
M per point (G is shared and stays in cache) instead of the 3 nn stored gradients per point,
and one pass instead of three, is what makes the loop fast; the sums (reassociated dot
products, vectorised) differ from those with stored gradients by round-off only. Dead elements
(``alive`` 0) are skipped by both passes: their points' state stays as the kill left it.

The material update runs inline, chosen by an integer id (``MATERIALS``: the models' own
``update`` functions; Prony's with its per-step factors computed once per call). Johnson-Cook,
Prony and Mooney-Rivlin run ``column_pass`` instead, this pass with an element's points side by side, whose
history-free stages vectorise (here only on elements of more than its 28 points). A model not in the
table runs the unfused path of ``large_deformation`` (its ``update_batch``).

Numba keys a kernel's disk cache on its own file only: the fused kernel's cache stamp also holds
the material modules' stamps and ``material_point``'s (their shared helpers), so editing one
recompiles it (``stamp_with_materials``; a kernel that calls into another module of its own
passes that module too). Units: SI.
"""
from __future__ import annotations

import os

import numba
import numpy as np
from numba import njit, prange

from ..materials import johnson_cook, material_point, mooney_rivlin, polycarbonate, prony
from ..materials.material_point import rows9


@njit(cache=True, inline="always")
def first_piola(f, s):
    """First Piola stress P = J sigma F^-T = sigma cof(F) (3 x 3 tuple of rows) from F (a
    row-major 9-tuple) and the Cauchy stress s (Voigt: 11, 22, 33, 23, 13, 12)."""
    c00 = f[4] * f[8] - f[5] * f[7]
    c01 = f[5] * f[6] - f[3] * f[8]
    c02 = f[3] * f[7] - f[4] * f[6]
    c10 = f[2] * f[7] - f[1] * f[8]
    c11 = f[0] * f[8] - f[2] * f[6]
    c12 = f[1] * f[6] - f[0] * f[7]
    c20 = f[1] * f[5] - f[2] * f[4]
    c21 = f[2] * f[3] - f[0] * f[5]
    c22 = f[0] * f[4] - f[1] * f[3]
    s00 = s[0]; s11 = s[1]; s22 = s[2]; s12 = s[3]; s02 = s[4]; s01 = s[5]
    return ((s00 * c00 + s01 * c10 + s02 * c20, s00 * c01 + s01 * c11 + s02 * c21,
             s00 * c02 + s01 * c12 + s02 * c22),
            (s01 * c00 + s11 * c10 + s12 * c20, s01 * c01 + s11 * c11 + s12 * c21,
             s01 * c02 + s11 * c12 + s12 * c22),
            (s02 * c00 + s12 * c10 + s22 * c20, s02 * c01 + s12 * c11 + s22 * c21,
             s02 * c02 + s12 * c12 + s22 * c22))


@njit(cache=True)
def first_piola_of(F, s):
    """``first_piola`` of a 3 x 3 array F (a call: numba's own inlining is not for prange loops)."""
    return first_piola(rows9(F), s)


JOHNSON_COOK, PLASTIC_KINEMATIC, PRONY, MOONEY_RIVLIN = 0, 1, 2, 3
MATERIALS = {johnson_cook.JohnsonCook: JOHNSON_COOK,
             polycarbonate.PlasticKinematic: PLASTIC_KINEMATIC,
             prony.Prony: PRONY, mooney_rivlin.MooneyRivlin: MOONEY_RIVLIN}
_NO_WORK = np.zeros((5, 0))
CHUNKS_PER_THREAD = 4
PAD = 4                   # G's and GT's inner axes padded with zeros to whole AVX2 vectors


def chunk_count(n_elements: int) -> int:
    """The number of prange chunks for a pass over ``n_elements`` elements: CHUNKS_PER_THREAD
    per numba thread, at least 1, at most one per element."""
    return max(1, min(n_elements, CHUNKS_PER_THREAD * numba.get_num_threads()))


def material_id(material) -> int:
    """The fused kernel's id of a material model, -1 if it has none (unfused path)."""
    return MATERIALS.get(type(material), -1)


def step_work(mid: int, params: np.ndarray, dt: float) -> np.ndarray:
    """What a material precomputes once per step (Prony: its branch factors)."""
    return prony.step_factors(params, dt) if mid == PRONY else _NO_WORK


def reference_gradients(basis):
    """(G (nq, 3, nn'), GT (nn, 3 nq'), M (nel, nq, 3, 3)) of a scalar scikit-fem basis: the
    reference element's gradients at the Gauss points, G[q, i, a] = GT[a, 3 q + i] (nn' and
    3 nq' padded with zeros to whole multiples of PAD), and the inverse Jacobians, dN_a/dX_j =
    sum_i G[q, i, a] M[e, q, i, j] (scikit-fem's ``gbasis``)."""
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


@njit(cache=True)
def scatter(conn, fe, alive, f_int):
    """f_int[3 conn[e, a] + i] += fe[e, i, a] over live elements, in element order (serial: a
    small pass, no write races, the same sums at any thread count)."""
    for e in range(conn.shape[0]):
        if alive[e] == 0:
            continue
        for a in range(conn.shape[1]):
            c = 3 * conn[e, a]
            f_int[c] += fe[e, 0, a]
            f_int[c + 1] += fe[e, 1, a]
            f_int[c + 2] += fe[e, 2, a]


@njit(cache=True, fastmath={"reassoc", "contract"})
def _grad_row(ue, G, q, k):
    """sum_a ue[i, a] G[q, k, a] for i = 0, 1, 2 (vectorised: reassociated sums)."""
    s0 = 0.0; s1 = 0.0; s2 = 0.0
    for a in range(G.shape[2]):
        g = G[q, k, a]
        s0 += ue[0, a] * g; s1 += ue[1, a] * g; s2 += ue[2, a] * g
    return s0, s1, s2


@njit(cache=True, fastmath={"reassoc", "contract"})
def _force(pm, GT, a):
    """sum_r pm[i, r] GT[a, r] for i = 0, 1, 2: node a's force from the points' w P M^T."""
    s0 = 0.0; s1 = 0.0; s2 = 0.0
    for r in range(GT.shape[1]):
        g = GT[a, r]
        s0 += pm[0, r] * g; s1 += pm[1, r] * g; s2 += pm[2, r] * g
    return s0, s1, s2


@njit(parallel=True, cache=True)
def fused_forces(material, elements, u, dt, F, sigma, hist, P, wint, fe, nchunk):
    """One element pass (module docstring) over the live elements (the scatter skips the
    dead ones, whose fe is left as it was). ``material`` = (id, params, step work of
    ``step_work``), ``elements`` = (conn, G, GT, M, w, alive), both read only; the arrays the
    pass writes (F, sigma, hist, P, wint, fe) come on their own (a prange loop's writes to an
    array unpacked from a tuple are lost in numba 0.68.1: docs/architecture.md)."""
    mid, params, work = material
    conn, G, GT, M, w, alive = elements
    ne, nq, nn = M.shape[0], M.shape[1], conn.shape[1]
    per = (ne + nchunk - 1) // nchunk
    for ch in prange(nchunk):
        ue = np.zeros((3, G.shape[2]))
        pm = np.zeros((3, GT.shape[1]))
        Fn = np.empty((3, 3))
        for e in range(ch * per, min(ne, (ch + 1) * per)):
            if alive[e] == 0:
                continue
            for a in range(nn):
                c = 3 * conn[e, a]
                ue[0, a] = u[c]; ue[1, a] = u[c + 1]; ue[2, a] = u[c + 2]
            for q in range(nq):
                k = e * nq + q
                h00, h10, h20 = _grad_row(ue, G, q, 0)
                h01, h11, h21 = _grad_row(ue, G, q, 1)
                h02, h12, h22 = _grad_row(ue, G, q, 2)
                for j in range(3):
                    m0 = M[e, q, 0, j]; m1 = M[e, q, 1, j]; m2 = M[e, q, 2, j]
                    Fn[0, j] = h00 * m0 + h01 * m1 + h02 * m2
                    Fn[1, j] = h10 * m0 + h11 * m1 + h12 * m2
                    Fn[2, j] = h20 * m0 + h21 * m1 + h22 * m2
                Fn[0, 0] += 1.0; Fn[1, 1] += 1.0; Fn[2, 2] += 1.0
                Fo = F[k]
                sl = sigma[k]
                hl = hist[k]
                if mid == JOHNSON_COOK:
                    johnson_cook.update(params, Fn, Fo, dt, sl, hl)
                elif mid == PLASTIC_KINEMATIC:
                    polycarbonate.update(params, Fn, Fo, dt, sl, hl)
                elif mid == PRONY:
                    prony.update_prepared(params, work, Fn, Fo, sl, hl)
                else:
                    mooney_rivlin.update(params, Fn, Fo, dt, sl, hl)
                f = Fn
                p = first_piola_of(f, sl)
                dw = 0.0
                for i in range(3):
                    for j in range(3):
                        dw += (P[k, i, j] + p[i][j]) * (f[i, j] - Fo[i, j])
                wint[k] += 0.5 * dw
                wq = w[e, q]
                for i in range(3):
                    r0 = p[i][0]; r1 = p[i][1]; r2 = p[i][2]
                    P[k, i, 0] = r0; P[k, i, 1] = r1; P[k, i, 2] = r2
                    for j in range(3):                        # Pm = w P M^T
                        pm[i, 3 * q + j] = wq * (r0 * M[e, q, j, 0] + r1 * M[e, q, j, 1]
                                                 + r2 * M[e, q, j, 2])
                    for j in range(3):
                        Fo[i, j] = f[i, j]
            for a in range(nn):                               # f_a = sum_q Pm G_a
                f0, f1, f2 = _force(pm, GT, a)
                fe[e, 0, a] = f0; fe[e, 1, a] = f1; fe[e, 2, a] = f2


def fused_pass(c, u, dt) -> None:
    """``fused_forces`` over the elements of ``LargeDeformation`` ``c``: its state and element forces."""
    fused_forces((c.material_id, c.params, step_work(c.material_id, c.params, dt)),
                 (c.conn, c.G, c.GT, c.M, c.w, c.alive), u, dt, c.F, c.sigma, c.hist, c.P, c.wint, c._fe, chunk_count(c.n_elements))


def run_fused(c, u, dt, f_int) -> None:
    """``LargeDeformation.add_force`` of a material with a fused id: element pass, scatter."""
    fused_pass(c, u, dt)
    scatter(c.conn, c._fe, c.alive, f_int)


def stamp_with_materials(kernel, *modules) -> None:
    """Add the material modules' (mtime, size), and those of ``modules``, to the kernel's cache
    stamp (module docstring)."""
    files = [m.__file__ for m in (material_point, johnson_cook, polycarbonate, prony, mooney_rivlin,
                                  *modules)]
    cache_file = getattr(getattr(kernel, "_cache", None), "_cache_file", None)
    if cache_file is not None and hasattr(cache_file, "_source_stamp"):
        st = tuple((os.stat(p).st_mtime, os.stat(p).st_size) for p in files)
        cache_file._source_stamp = (cache_file._source_stamp, st)


stamp_with_materials(fused_forces)
