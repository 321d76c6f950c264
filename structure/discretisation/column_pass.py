"""The J-C, Prony and Mooney-Rivlin element pass of ``LargeDeformation``, points side by side.

The same total-Lagrangian pass as ``element_loop`` (its docstring has the equations: F = I + H M,
the material update, P = sigma cof(F), the trapezoidal work, f_a = sum_q w P M^T G_a), arranged
so that the compiler vectorises it:

* **blocks of NB elements**: H of the whole block is one matrix product, U (3 NB x nn, the
  block's nodal displacements) times the reference gradients Gm (nn x 3 NQ), and so are the
  forces, Pm (3 NB x 3 NQ) times Gm^T, straight into the element forces fe (BLAS dgemm
  through numba's ``np.dot``; NB = 32 keeps each product below OpenBLAS's size for threading
  it, so the BLAS stays on the calling thread);
* **the points of an element side by side**: F, P (the old P from sigma cof(F): the state
  keeps none), the work and Pm for all of an element's
  points at once, over a scratch with one row per quantity and one column per point (nc columns,
  ``columns``: the points rounded up to a multiple of 4, so Hex2's 27 points take 28 and the
  thin-layer rule's 18 take 20; a padding point stays at F = I, sigma = 0, w = 0), in loops
  the compiler turns into AVX2 code (``error_model="numpy"``: no Python zero-division checks;
  one scratch array with rows a fixed length apart, so it sees the rows do not overlap);
* **the material** (``column_materials``): the parts of its update without a history side by
  side too (Johnson-Cook's elastic predictor; Prony's rotations; Mooney-Rivlin's stress), the
  rest point by point (Johnson-Cook's radial return, only where a point yields, its Newton
  steps taken in rounds over those points; Prony's branch recursion, over the history in
  place).

The blocks are dealt to the chunks of a prange in turn, so that a yielding region, where the
return costs most, is shared by the threads, and each of T threads gets every T-th block
(``lead_block``). The element forces are then added by ``element_loop.scatter``. Every loop
over an element's columns runs to ``len(cols)``, a tuple's length (``width``), so that its
trip count is a constant of the compiled pass. The plastic-kinematic model stays in
``element_loop``'s point-by-point pass (called through the scratch it measured 0.95x).
``elastic_forces`` is the same blocks and stages without a state, with Hooke's law: the
matrix-free K x of ``matrix_free``. Units: SI.
"""
from __future__ import annotations

import numpy as np
from numba import njit, prange

from . import column_materials
from .column_materials import (F_NEW, F_OLD, JM, NQ, PIOLA, PM, ROWS, SIGMA, WORK, column6, column9,
                               material_points, put3)
from .element_loop import (CHUNKS_PER_THREAD, chunk_count, first_piola, scatter, step_work,
                           stamp_with_materials)

NB = 32                   # elements per block (module docstring: below OpenBLAS's threading size)


def columns(nq: int) -> int:
    """The columns of an element with nq points: nq rounded up to a multiple of 4 (a vector
    of four doubles), at most NQ; the padding points stay at F = I, sigma = 0, w = 0."""
    if nq > NQ:
        raise ValueError(f"large_deformation.element = {nq} quadrature points: expected at most {NQ}")
    return min(NQ, -(-nq // 4) * 4)


def width(nc: int) -> tuple:
    """The scratch columns of an element as a tuple of nc zeros, the passes' ``cols``: numba
    compiles a pass for each tuple length, so every loop over the columns, ``range(len(cols))``,
    has a trip count known to the compiler, which vectorises it without a scalar remainder
    loop (the deformation gradient at 28 columns: 13.7 ns a column with the count read from an
    array's shape, 7.2 ns with it constant)."""
    return (0,) * nc


def column_gradients(basis):
    """(Gm (nn, 3 nc), Ms (nel, 9, nc), w (nel, nc)) of a scalar scikit-fem basis, nc =
    ``columns(nq)``: the reference element's gradients at the Gauss points, Gm[a, i nc + q] =
    dN_a/dxi_i (q), the inverse Jacobians Ms[e, 3 i + j, q] = dxi_i/dX_j, so that dN_a/dX_j =
    sum_i Gm[a, i nc + q] Ms[e, 3 i + j, q] (scikit-fem's ``gbasis``), and the quadrature
    weights; the padding columns q >= nq are zero."""
    X = basis.X
    G = np.stack([basis.elem.lbasis(X, i)[1] for i in range(basis.Nbfun)], axis=-1)  # (3, nq, nn)
    M = np.asarray(basis.mapping.invDF(X, tind=basis.tind))                          # (3, 3, e, q)
    nq, nn, ne = G.shape[1], G.shape[2], M.shape[2]
    nc = columns(nq)
    Gm = np.zeros((nn, 3, nc))
    Gm[:, :, :nq] = G.transpose(2, 0, 1)
    Ms = np.zeros((ne, 9, nc))
    Ms[:, :, :nq] = M.reshape(9, ne, nq).transpose(1, 0, 2)
    w = np.zeros((ne, nc))
    w[:, :nq] = basis.dx
    return Gm.reshape(nn, 3 * nc), Ms, w


@njit(cache=True)
def lead_block(ch, nchunk):
    """The first block of chunk ``ch``; a chunk takes every nchunk-th block from it. The
    threads take the chunks of a prange in contiguous runs (static schedule), and
    ``chunk_count`` makes CHUNKS_PER_THREAD chunks a thread, so the chunks of one thread start
    at blocks a thread count apart: thread t of T gets the blocks b = t mod T, and two
    threads' block counts differ by at most one (block b to chunk b mod nchunk gave thread 0 of
    2 six of a gasket's ten blocks)."""
    if nchunk % CHUNKS_PER_THREAD:
        return ch
    nt = nchunk // CHUNKS_PER_THREAD
    return (ch % CHUNKS_PER_THREAD) * nt + ch // CHUNKS_PER_THREAD


# ----------------------------------------------------------------------------- the stages
@njit(cache=True, error_model="numpy")
def block_gradients(U, Hb, u, conn, Gm, blk):
    """(e0, nb) of block ``blk`` (elements e0 .. e0 + nb - 1) and its displacement gradients
    in the reference frame, Hb[3 r + i, k nc + q] = sum_a u_ia dN_a/dxi_k, one matrix product."""
    e0 = blk * NB
    nb = min(NB, conn.shape[0] - e0)
    gather(U, u, conn, e0, nb)
    np.dot(U[:3 * nb], Gm, Hb[:3 * nb])
    return e0, nb


@njit(cache=True, error_model="numpy")
def block_forces(Pb, GmT, fe, e0, nb):
    """The block's element forces fe[e0 + r, i, a] = sum_(k, q) Pb[3 r + i, k nc + q] dN_a/dxi_k,
    one matrix product."""
    np.dot(Pb[:3 * nb], GmT, fe[e0:e0 + nb].reshape((3 * nb, fe.shape[2])))


@njit(cache=True, error_model="numpy")
def gather(U, u, conn, e0, nb):
    """U[3 r + i, a] = u of node a of element e0 + r, component i."""
    for r in range(nb):
        for a in range(conn.shape[1]):
            c = 3 * conn[e0 + r, a]
            U[3 * r, a] = u[c]; U[3 * r + 1, a] = u[c + 1]; U[3 * r + 2, a] = u[c + 2]


@njit(cache=True, error_model="numpy")
def deformation(S, Hb, r, Ms, e, cols, identity, row=F_NEW):
    """F = identity I + H M at the element's points (1: the deformation gradient, 0: the
    displacement gradient) into the 9 scratch rows from ``row``, from its gradient rows
    Hb[3 r + i, k nc + q], nc = len(cols)."""
    nc = len(cols)
    for q in range(nc):               # one loop, nine outputs a pass: vectorised, not unrolled
        for i in range(3):
            h0 = Hb[3 * r + i, q]
            h1 = Hb[3 * r + i, nc + q]
            h2 = Hb[3 * r + i, 2 * nc + q]
            for j in range(3):
                d = identity if i == j else 0.0
                S[(row + 3 * i + j) * NQ + q] = d + (h0 * Ms[e, j, q] + h1 * Ms[e, 3 + j, q]
                                                     + h2 * Ms[e, 6 + j, q])


@njit(cache=True, error_model="numpy")
def load_state(S, F, sigma, k0, nq, cols):
    """The points' old F and sigma into the scratch (point k0 + q in column q), and their old
    P = sigma cof(F) from them (the state keeps no P: 72 bytes a point less to read and write
    every step, for some 60 flops a point in vector loops)."""
    for q in range(nq):
        k = k0 + q
        for i in range(3):
            for j in range(3):
                S[(F_OLD + 3 * i + j) * NQ + q] = F[k, i, j]
        for i in range(6):
            S[(SIGMA + i) * NQ + q] = sigma[k, i]
    for q in range(len(cols)):
        p = first_piola(column9(S, F_OLD, q), column6(S, SIGMA, q))
        put3(S, PIOLA, q, p[0]); put3(S, PIOLA + 3, q, p[1]); put3(S, PIOLA + 6, q, p[2])


@njit(cache=True, error_model="numpy")
def piola(S, Ms, w, e, cols):
    """At the element's points: P = sigma cof(F) (over the old P rows, after the trapezoidal
    work (P_old + P) : (F - F_old) into the work row) and Pm = w P M^T. The scratch is the only
    array written (one array: the compiler sees its rows apart and vectorises)."""
    for q in range(len(cols)):
        f = column9(S, F_NEW, q)
        fo = column9(S, F_OLD, q)
        po = column9(S, PIOLA, q)
        p = first_piola(f, column6(S, SIGMA, q))
        p00, p01, p02 = p[0]
        p10, p11, p12 = p[1]
        p20, p21, p22 = p[2]
        S[WORK * NQ + q] = ((po[0] + p00) * (f[0] - fo[0]) + (po[1] + p01) * (f[1] - fo[1])
                            + (po[2] + p02) * (f[2] - fo[2]) + (po[3] + p10) * (f[3] - fo[3])
                            + (po[4] + p11) * (f[4] - fo[4]) + (po[5] + p12) * (f[5] - fo[5])
                            + (po[6] + p20) * (f[6] - fo[6]) + (po[7] + p21) * (f[7] - fo[7])
                            + (po[8] + p22) * (f[8] - fo[8]))
        m = (Ms[e, 0, q], Ms[e, 1, q], Ms[e, 2, q], Ms[e, 3, q], Ms[e, 4, q], Ms[e, 5, q],
             Ms[e, 6, q], Ms[e, 7, q], Ms[e, 8, q])
        wq = w[e, q]
        _piola_row(S, q, wq, 0, p00, p01, p02, m)
        _piola_row(S, q, wq, 1, p10, p11, p12, m)
        _piola_row(S, q, wq, 2, p20, p21, p22, m)


@njit(cache=True, inline="always")
def _piola_row(S, q, wq, i, r0, r1, r2, m):
    """Row i of P into the scratch, and of Pm = w P M^T."""
    S[(PIOLA + 3 * i) * NQ + q] = r0
    S[(PIOLA + 3 * i + 1) * NQ + q] = r1
    S[(PIOLA + 3 * i + 2) * NQ + q] = r2
    S[(PM + 3 * i) * NQ + q] = wq * (r0 * m[0] + r1 * m[1] + r2 * m[2])
    S[(PM + 3 * i + 1) * NQ + q] = wq * (r0 * m[3] + r1 * m[4] + r2 * m[5])
    S[(PM + 3 * i + 2) * NQ + q] = wq * (r0 * m[6] + r1 * m[7] + r2 * m[8])


@njit(cache=True, inline="always")
def _small_strain_stress(g, lam, mu):
    """(s00, s11, s22, s01, s02, s12) = lam tr(eps) I + 2 mu eps of eps = sym(g), g row-major."""
    t = lam * (g[0] + g[4] + g[8])
    return (t + 2.0 * mu * g[0], t + 2.0 * mu * g[4], t + 2.0 * mu * g[8],
            mu * (g[1] + g[3]), mu * (g[2] + g[6]), mu * (g[5] + g[7]))


@njit(cache=True, inline="always")
def _stress_rows(S, Ms, w, e, q, s):
    """Pm = w sigma M^T of point q from sigma = (s00, s11, s22, s01, s02, s12)."""
    m = (Ms[e, 0, q], Ms[e, 1, q], Ms[e, 2, q], Ms[e, 3, q], Ms[e, 4, q], Ms[e, 5, q],
         Ms[e, 6, q], Ms[e, 7, q], Ms[e, 8, q])
    wq = w[e, q]
    _piola_row(S, q, wq, 0, s[0], s[3], s[4], m)
    _piola_row(S, q, wq, 1, s[3], s[1], s[5], m)
    _piola_row(S, q, wq, 2, s[4], s[5], s[2], m)


@njit(cache=True, error_model="numpy")
def hooke(S, Ms, w, e, cols, lam, mu):
    """Small strain at the element's points, from the displacement gradient in the F_NEW rows:
    sigma = lam tr(eps) I + 2 mu eps, eps = sym(grad u), and Pm = w sigma M^T."""
    for q in range(len(cols)):
        _stress_rows(S, Ms, w, e, q, _small_strain_stress(column9(S, F_NEW, q), lam, mu))


@njit(cache=True, error_model="numpy")
def hooke_pair(S, Ms, w, e, cols, moduli):
    """``hooke`` of two gradients, the F_NEW rows with (lam_a, mu_a) and the F_OLD rows with
    (lam_b, mu_b) of ``moduli``: the stresses summed."""
    for q in range(len(cols)):
        a = _small_strain_stress(column9(S, F_NEW, q), moduli[0], moduli[1])
        b = _small_strain_stress(column9(S, F_OLD, q), moduli[2], moduli[3])
        _stress_rows(S, Ms, w, e, q, (a[0] + b[0], a[1] + b[1], a[2] + b[2], a[3] + b[3],
                                      a[4] + b[4], a[5] + b[5]))


@njit(cache=True, error_model="numpy")
def to_block(S, Pb, r, cols):
    """The element's Pm rows into rows 3 r .. 3 r + 2 of the block (Pb[3 r + i, j nc + q])."""
    nc = len(cols)
    for q in range(nc):
        for i in range(3):
            for j in range(3):
                Pb[3 * r + i, j * nc + q] = S[(PM + 3 * i + j) * NQ + q]


@njit(cache=True, error_model="numpy")
def store_state(S, F, sigma, wint, k0, nq):
    """The points' new F, sigma and work increment from the scratch into the state."""
    for q in range(nq):
        k = k0 + q
        for i in range(3):
            for j in range(3):
                F[k, i, j] = S[(F_NEW + 3 * i + j) * NQ + q]
        for i in range(6):
            sigma[k, i] = S[(SIGMA + i) * NQ + q]
        wint[k] += 0.5 * S[WORK * NQ + q]


@njit(cache=True, error_model="numpy")
def _scratch(nn, nq, nc):
    """A chunk's scratch: U and the gradient block (left unset: the gather and the matrix
    product write a block's rows in full before they are read), the Pm block (zeroed: a dead
    element's rows are not written) with nc columns per direction, and the point rows, zeroed
    (the padding points at F_old = I)."""
    S = np.zeros(ROWS * NQ)
    for q in range(nq, NQ):
        S[F_OLD * NQ + q] = 1.0; S[(F_OLD + 4) * NQ + q] = 1.0; S[(F_OLD + 8) * NQ + q] = 1.0
    return np.empty((3 * NB, nn)), np.empty((3 * NB, 3 * nc)), np.zeros((3 * NB, 3 * nc)), S


@njit(parallel=True, cache=True, error_model="numpy")
def material_forces(material, elements, u, dt, F, sigma, hist, wint, fe, nchunk):
    """One element pass (module docstring) over the live elements. ``material`` = (id, params,
    the step's work: ``column_materials.material_points``); ``elements`` = (conn, Gm, Gm^T, Ms,
    w, alive, nq, cols) of ``column_gradients`` and ``width``, read only; the arrays the pass
    writes (F, sigma, hist, wint, fe) come on their own (a prange loop's writes to an array
    unpacked from a tuple are lost in numba 0.68.1: docs/architecture.md)."""
    mid, params, work = material
    conn, Gm, GmT, Ms, w, alive, nq, cols = elements
    ne, nn = conn.shape[0], conn.shape[1]
    nblocks = (ne + NB - 1) // NB
    for ch in prange(nchunk):
        U, Hb, Pb, S = _scratch(nn, nq, len(cols))
        for blk in range(lead_block(ch, nchunk), nblocks, nchunk):
            e0, nb = block_gradients(U, Hb, u, conn, Gm, blk)
            for r in range(nb):
                e = e0 + r
                if alive[e] == 0:
                    continue
                deformation(S, Hb, r, Ms, e, cols, 1.0)
                load_state(S, F, sigma, e * nq, nq, cols)
                material_points(mid, params, work, dt, S, hist, e * nq, nq, cols)
                piola(S, Ms, w, e, cols)
                to_block(S, Pb, r, cols)
                store_state(S, F, sigma, wint, e * nq, nq)
            block_forces(Pb, GmT, fe, e0, nb)


@njit(cache=True, error_model="numpy")
def hooke_block(S, Hb, Pb, Ms, w, cols, lame, e0, nb):
    """Small-strain stress and w sigma M^T of the block's elements, from their gradients Hb."""
    for e in range(e0, e0 + nb):
        deformation(S, Hb, e - e0, Ms, e, cols, 0.0)
        hooke(S, Ms, w, e, cols, lame[e, 0], lame[e, 1])
        to_block(S, Pb, e - e0, cols)


@njit(parallel=True, cache=True, error_model="numpy")
def elastic_forces(elements, lame, x, fe, nchunk):
    """The element forces of linear elasticity at displacement x, f_a = sum_q w sigma dN_a/dX
    with sigma = lam tr(eps) I + 2 mu eps of eps = sym(grad x) (the element's K x, matrix-free):
    the blocks and stages of ``material_forces`` without a state. ``elements`` = (conn, Gm,
    Gm^T, Ms, w, nq, cols), ``lame`` (nel, 2) = (lam, mu) per element."""
    conn, Gm, GmT, Ms, w, nq, cols = elements
    for ch in prange(nchunk):
        U, Hb, Pb, S = _scratch(conn.shape[1], nq, len(cols))
        for blk in range(lead_block(ch, nchunk), (conn.shape[0] + NB - 1) // NB, nchunk):
            e0, nb = block_gradients(U, Hb, x, conn, Gm, blk)
            hooke_block(S, Hb, Pb, Ms, w, cols, lame, e0, nb)
            block_forces(Pb, GmT, fe, e0, nb)


@njit(parallel=True, cache=True, error_model="numpy")
def elastic_pair_forces(elements, moduli, x, y, fe, nchunk):
    """The element forces K_a x + K_b y of two small-strain operators on the same elements,
    ``moduli`` = (lam_a, mu_a, lam_b, mu_b), in one pass: both gradients, one stress, one force
    product (``linear_viscoelastic``'s bulk and deviatoric operators)."""
    conn, Gm, GmT, Ms, w, nq, cols = elements
    for ch in prange(nchunk):
        U, Hb, Pb, S = _scratch(conn.shape[1], nq, len(cols))
        Hy = np.empty_like(Hb)
        for blk in range(lead_block(ch, nchunk), (conn.shape[0] + NB - 1) // NB, nchunk):
            e0, nb = block_gradients(U, Hy, y, conn, Gm, blk)
            block_gradients(U, Hb, x, conn, Gm, blk)
            for e in range(e0, e0 + nb):
                deformation(S, Hb, e - e0, Ms, e, cols, 0.0)
                deformation(S, Hy, e - e0, Ms, e, cols, 0.0, F_OLD)
                hooke_pair(S, Ms, w, e, cols, moduli)
                to_block(S, Pb, e - e0, cols)
            block_forces(Pb, GmT, fe, e0, nb)


def run(c, u, dt, f_int) -> None:
    """``LargeDeformation.add_force`` of a Johnson-Cook, Prony or Mooney-Rivlin region: the
    element pass, the scatter."""
    element_pass(c, u, dt)
    scatter(c.conn, c._fe, c.alive, f_int)


def element_pass(c, u, dt) -> None:
    """``material_forces`` over the elements of ``LargeDeformation`` ``c``."""
    material = (c.material_id, c.params, step_work(c.material_id, c.params, dt))
    elements = (c.conn, c.Gm, c.GmT, c.Ms, c.wq, c.alive, c.n_qp, c.cols)
    material_forces(material, elements, u, dt, c.F, c.sigma, c.hist, c.wint, c._fe,
                    chunk_count(c.n_elements))


stamp_with_materials(material_forces, column_materials)
stamp_with_materials(elastic_forces, column_materials)
