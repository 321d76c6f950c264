"""Numba kernels of the explicit step (velocity Verlet / central difference, Belytschko et al.
2014 sec. 6.2), over flat float64 arrays of length 3 n_nodes:

    v_{n+1/2} = v_n + dt/2 [M^-1 (f_ext - f_int(u_n, v_{n-1/2})) - alpha v_n]
    u_{n+1}   = u_n + dt v_{n+1/2}
    f_int     = K (u_{n+1} + beta v_{n+1/2}) (+ nonlinear contributors)
    v_{n+1}   = v_{n+1/2} + dt/2 [M^-1 (f_ext - f_int) - alpha v_{n+1/2}]

with Rayleigh damping C = alpha M + beta K. ``minv`` is zero on fixed DOFs (which never move).
Works are accumulated with the trapezoidal rule: W_int += (f_int_n + f_int_{n+1}) / 2 . du and
W_ext += (wp f_ext_kick1 + wc f_ext_kick2) . du with the weights (wp, wc) the caller gives:
(1, 0) for a force held over the step (both kicks use the same f_ext, ``Structure.step``),
(1/2, 1/2) for the two-phase step whose kicks use f_n and f_{n+1} (``predict``/``correct``).
With a non-diagonal mass (``mass_scaling.py``) the caller passes the acceleration
acc = M^-1 (f_ext - f_int) it computed and books the mass-damping work itself; an empty ``acc``
means the lumped M^-1 = ``minv``.
"""
from __future__ import annotations

from numba import njit, prange

# the work account (Structure.work) the step kernels add to [J]
EXTERNAL_WORK = 0          # trapezoidal work of f_ext
INTERNAL_WORK = 1          # trapezoidal work of f_int
DAMPING_WORK = 2           # mass-damping work alpha m v^2 dt


@njit(cache=True)
def predictor(u, v, f_ext, f_int, minv, free, alpha, dt, work, wext, acc):
    """First half kick and drift; work[EXTERNAL_WORK] += wext f_ext.du,
    work[INTERNAL_WORK] += f_int.du / 2."""
    scaled = acc.shape[0] > 0
    we = 0.0
    wi = 0.0
    h = 0.5 * dt
    for i in range(u.shape[0]):
        ai = acc[i] if scaled else minv[i] * (f_ext[i] - f_int[i])
        vi = v[i] + h * (ai - alpha * free[i] * v[i])
        du = dt * vi
        v[i] = vi
        u[i] += du
        we += f_ext[i] * du
        wi += 0.5 * f_int[i] * du
    work[EXTERNAL_WORK] += wext * we
    work[INTERNAL_WORK] += wi


@njit(parallel=True, fastmath=True, cache=True)
def block_matvec(indptr, indices, blocks, u, v, beta, out):
    """out = K (u + beta v) for K in 3 x 3 blocks (scipy's BSR layout: block row i holds
    ``blocks[indptr[i]:indptr[i + 1]]`` in block columns ``indices[...]``), one parallel pass over
    the node rows. A block's nine numbers share one column index (a ninth of CSR's index
    traffic), and the pass runs on every thread, where scipy's CSR kernel is serial."""
    for bi in prange(indptr.shape[0] - 1):
        s0 = s1 = s2 = 0.0
        for k in range(indptr[bi], indptr[bi + 1]):
            j = 3 * indices[k]
            x0 = u[j] + beta * v[j]
            x1 = u[j + 1] + beta * v[j + 1]
            x2 = u[j + 2] + beta * v[j + 2]
            s0 += blocks[k, 0, 0] * x0 + blocks[k, 0, 1] * x1 + blocks[k, 0, 2] * x2
            s1 += blocks[k, 1, 0] * x0 + blocks[k, 1, 1] * x1 + blocks[k, 1, 2] * x2
            s2 += blocks[k, 2, 0] * x0 + blocks[k, 2, 1] * x1 + blocks[k, 2, 2] * x2
        out[3 * bi] = s0
        out[3 * bi + 1] = s1
        out[3 * bi + 2] = s2


@njit(cache=True)
def corrector(v, f_ext, f_int, minv, free, alpha, dt, mass, work, wext, acc):
    """Second half kick; work[EXTERNAL_WORK] += wext f_ext.du, work[INTERNAL_WORK] += f_int.du / 2,
    work[DAMPING_WORK] += alpha m v^2 dt (mass damping; lumped mass only, empty ``acc``), du = dt v_{n+1/2}."""
    scaled = acc.shape[0] > 0
    h = 0.5 * dt
    we = 0.0
    wi = 0.0
    wd = 0.0
    for i in range(v.shape[0]):
        vh = v[i]
        we += f_ext[i] * dt * vh
        wi += 0.5 * f_int[i] * dt * vh
        ai = acc[i] if scaled else minv[i] * (f_ext[i] - f_int[i])
        if not scaled:
            wd += alpha * free[i] * mass[i] * vh * vh * dt
        v[i] = vh + h * (ai - alpha * free[i] * vh)
    if wext != 0.0:
        work[EXTERNAL_WORK] += wext * we
    work[INTERNAL_WORK] += wi
    work[DAMPING_WORK] += wd
