"""The SPH pair loop: continuity with density diffusion, momentum with artificial viscosity and
artificial stress, energy, and the velocity gradient, in one pass over neighbours.

For particle i and neighbours j (r_ij = x_i - x_j, v_ij = v_i - v_j, grad W = dW/dr r_ij / r):
* continuity (Monaghan 1992) with the delta-SPH diffusion of Molteni & Colagrossi 2009:
      drho_i/dt = sum_j m_j v_ij . grad W + delta h c0 sum_j V_j psi_ij . grad W,
      psi_ij = 2 (rho_j - rho_i) (x_j - x_i) / r^2;
* momentum (Monaghan 1992; Libersky et al. 1993 for the deviatoric part), sigma = -P I + s:
      dv_i/dt = -sum_j m_j (P_i/rho_i^2 + P_j/rho_j^2 + Pi_ij + (R_i + R_j) f_ij^n) grad W
                + sum_j m_j (s_i/rho_i^2 + s_j/rho_j^2) . grad W;
* Monaghan artificial viscosity, for v_ij . r_ij < 0:
      Pi_ij = (-alpha c_ij mu_ij + beta mu_ij^2) / rho_ij,  mu_ij = h v_ij . r_ij / (r^2 + 0.01 h^2);
* tensile instability: Monaghan 2000 artificial stress, isotropic form, R_i = eps |P_i| / rho_i^2
  for P_i < 0, f_ij = W(r) / W(dp), n = 4;
* energy, consistent with the momentum equation so that sum m (v dv + de) = 0 exactly:
      de_i/dt = -1/2 sum_j m_j v_ij . A_ij grad W, A_ij the bracketed tensor of the momentum equation;
* velocity gradient (for the elastic-plastic model): L_i = sum_j V_j (v_j - v_i) (x) grad W;
* Newtonian viscosity eta (the ``fluid`` model) in the form of Morris, Fox & Zhu 1997:
      dv_i/dt += sum_j m_j 2 (eta + eta) / (rho_i rho_j) (r_ij . grad W) / (r^2 + 0.01 h^2) v_ij / 2,
  i.e. K_ij v_ij with K_ij = 2 eta (r . grad W) / (rho_i rho_j (r^2 + 0.01 h^2)) <= 0, and its
  heating de_i/dt -= 1/2 sum_j m_j K_ij |v_ij|^2 (a Laplacian, so no velocity gradient is needed).

How the loop is laid out (particles sorted by cell, see ``neighbours``): each pair (i, j > i) is
computed once and its result added to both particles (half lists, one accumulation buffer per
worker). For one particle i the work runs in passes: (1) the distance test over i's Verlet list
(reach 2h plus a skin; the pairs built within 2h minus the skin need none, they are still within
2h), then, in a loop of its own, the compaction of the indices of the neighbours within 2h
without branches (in one loop each store address waits on a distance test: measured 1.8x
slower); in batches of up to ``BATCH`` of them, (2) their data is copied into a
per-worker scratch of one row per field, and the pair terms are computed over that scratch,
without branches, so that the compiler vectorises them (the kernel, the viscosity switch v.r < 0
and the artificial stress are written with min/max); (3) a scalar pass adds the results to i's
sums and to j's rows of the buffer (the vectorised loop keeps no sums of its own: with six it ran
out of vector registers and spilled, 3 % slower). The batch size is a compile-time constant, so
that the scratch rows lie at constant distances and the vectoriser needs no run-time alias checks.
A bird with a deviatoric stress (15 terms per pair with the velocity gradient) takes pass (2) as
one scalar loop that adds each pair to both sides directly, which measured faster than the
scratch for it.

Precision: the vectorised pair terms of a bird without strength run in float32 (mixed precision,
as GROMACS's default build and DualSPHysics do): r_ij and v_ij are differences taken in float64
and then rounded, so only the terms' own relative rounding (~1e-7) is lost, and twice as many
pairs fit in a vector; every sum is float64. The same rounded force term goes to i and, with the
opposite sign, to j, so momentum stays conserved to float64 round-off, and the heating is taken
in float64 as de = 1/2 v_ij . t_ij from that same term, so sum m (v . a + de) = 0 holds to
round-off too. The rates agree with float64 ones to ~1e-6 of the largest (``tests``); the
strength path stays float64.
"""
import numpy as np
from numba import njit, prange

from .kernels import F32, F64, HALF, ONE, TWO, ZERO, shape

# record columns: what every neighbour needs fills the first 64-byte line, the deviatoric stress
# (read only with a strength model) the second, so a bird without strength has 64-byte records.
# R_i = eps max(-P_i, 0) / rho_i^2 follows from PR2.
V, RHO, PR2, C, VOL, IRHO, S = 0, 3, 4, 5, 6, 7, 8
REC_WIDTH = 16
FLUID_REC_WIDTH = 8
# output columns: drho, a (3), de, L (9; only with strength)
OUT_WIDTH = 14
FLUID_OUT_WIDTH = 5
# accumulation buffer columns: drho, a (3), de, diffusion sum, L (9), pad (128-byte rows); a bird
# without strength needs no L, and its buffer's 64-byte rows halve the memory the j halves touch
BUF_WIDTH = 16
FLUID_BUF_WIDTH = 8
DIF, L0 = 5, 6

BATCH = 64      # neighbours per batch (compile-time: fixed offsets between the scratch rows)
# scratch rows (each BATCH long): gathered neighbour fields ...
GX, GV, GRHO, GPR2, GC, GVOL, GIRHO = 0, 3, 6, 7, 8, 9, 10
# ... and per-pair results
OFV, OT, OHV, ODR = 11, 12, 15, 16
SCRATCH_ROWS = 17


# the pair loop's constants (``pair_params``); the density diffusion and the artificial stress are
# passed apart, as None when off, so that their terms are compiled out
H, KERNEL, ALPHA, BETA, ETA, W_DP = range(6)
N_PARAMS = 6


def pair_params(h, kernel_id, alpha, beta, eta, w_dp) -> np.ndarray:
    """The pair loop's constants in one array: smoothing length h [m], the kernel's id
    (``kernels.kernel_id``), the Monaghan viscosity's alpha and beta, the Newtonian viscosity eta
    [Pa s] and the kernel's value at the particle spacing W(dp) [1/m^3]."""
    p = np.zeros(N_PARAMS)
    p[H], p[KERNEL], p[ALPHA], p[BETA], p[ETA], p[W_DP] = h, kernel_id, alpha, beta, eta, w_dp
    return p


@njit(fastmath=True, error_model="numpy", cache=True, inline="always")
def monaghan_viscosity(vdotr, h, c_mean, inv_r2_eps, inv_rho_mean, alpha, beta, k):
    """Monaghan 1992 artificial viscosity, Pi_ij = (-alpha c_ij mu_ij + beta mu_ij^2) / rho_ij with
    mu_ij = h min(v_ij . r_ij, 0) / (r^2 + 0.01 h^2), so zero for a pair that separates; c_ij and
    rho_ij are the pair's means, ``inv_r2_eps`` = 1 / (r^2 + 0.01 h^2), ``inv_rho_mean`` = 1 / rho_ij."""
    mu = h * min(vdotr, k[ZERO]) * inv_r2_eps
    return (-alpha * c_mean * mu + beta * mu * mu) * inv_rho_mean


@njit(fastmath=True, error_model="numpy", cache=True, inline="always")
def monaghan_artificial_stress(pr2_i, pr2_j, w_ratio, eps_as, k):
    """Monaghan 2000 artificial stress, isotropic form: (R_i + R_j) f_ij^n with n = 4,
    R = eps max(-P / rho^2, 0) (only a particle in tension) and f_ij = W(r_ij) / W(dp) (``w_ratio``)."""
    f = w_ratio * w_ratio
    return eps_as * (max(-pr2_i, k[ZERO]) + max(-pr2_j, k[ZERO])) * f * f


@njit(fastmath=True, error_model="numpy", cache=True, inline="always")
def morris_viscosity(eta, fac, r2, inv_r2_eps, irho_i, irho_j, k):
    """Morris, Fox & Zhu 1997 Newtonian viscosity: K_ij = 2 (eta_i + eta_j) / (rho_i rho_j)
    (r_ij . grad W) / (r^2 + 0.01 h^2) / 2 = 2 eta F r^2 / ((r^2 + 0.01 h^2) rho_i rho_j) <= 0,
    with grad W = F r_ij; particle i then gets dv_i/dt += m_j K_ij v_ij."""
    return k[TWO] * eta * fac * r2 * inv_r2_eps * irho_i * irho_j


@njit(fastmath=True, error_model="numpy", cache=True, inline="always")
def delta_sph_diffusion(rho_i, rho_j, fac):
    """Molteni & Colagrossi 2009 delta-SPH density diffusion of the pair: with
    psi_ij = 2 (rho_j - rho_i) (x_j - x_i) / r^2 and grad W = F r_ij, psi_ij . grad_i W = -2 (rho_j - rho_i) F.
    Returns D = 2 (rho_j - rho_i) F: i's diffusion sum takes -V_j D, j's +V_i D (times delta h c0)."""
    return 2.0 * (rho_j - rho_i) * fac


@njit(fastmath=True, error_model="numpy", cache=True, inline="always")
def _pair(kid, c, eps_as, d, v, fi, fj, k=F64):
    """The pair terms that do not need the deviatoric stress, in the precision of the arguments and of
    ``k`` (``kernels.constants``): returns (F of grad W = F r_ij, v_ij . r_ij, the momentum
    equation's scalar P_i/rho_i^2 + P_j/rho_j^2 + Pi_ij + (R_i + R_j) f^4 (Monaghan 1992), the Morris
    factor K_ij). ``c`` = (h, 1/h^4, 1/(h^3 W(dp)), 0.01 h^2, alpha, beta, eta); ``d``, ``v`` = r_ij and
    v_ij; ``fi``, ``fj`` = (rho, 1/rho, P/rho^2, c) of i and j; ``eps_as`` None: no artificial stress."""
    h, sd, sw_dp, eps2, alpha, beta, eta = c
    dx, dy, dz = d
    rhoi, iri, pri, ci = fi
    rhoj, irj, prj, cj = fj
    r2 = dx * dx + dy * dy + dz * dz
    r = np.sqrt(r2)
    wq, dq = shape(kid, r / h, k)
    fac = sd * dq / r
    vdotr = v[0] * dx + v[1] * dy + v[2] * dz
    srho = rhoi + rhoj
    ie = k[ONE] / ((r2 + eps2) * srho)                 # one division for both reciprocals below
    inv_r2_eps = srho * ie
    scal = pri + prj + monaghan_viscosity(vdotr, h, k[HALF] * (ci + cj), inv_r2_eps, k[TWO] * (r2 + eps2) * ie,
                                          alpha, beta, k)
    if eps_as is not None:                              # (None: no artificial stress, compiled out)
        scal += monaghan_artificial_stress(pri, prj, sw_dp * wq, eps_as, k)
    kv = morris_viscosity(eta, fac, r2, inv_r2_eps, iri, irj, k)
    return fac, vdotr, scal, kv


@njit(fastmath=True, error_model="numpy", cache=True, inline="always")
def _constants(params, f):
    """``_pair``'s ``c`` from the parameter array, in the floating type ``f``."""
    h = params[H]
    return (f(h), f(1.0 / (h * h * h * h)), f(1.0 / (h * h * h * params[W_DP])), f(0.01 * h * h),
            f(params[ALPHA]), f(params[BETA]), f(params[ETA]))


@njit(fastmath=True, error_model="numpy", cache=True, inline="always")
def _add_j(buf, j, mi, vi, fv, tx, ty, tz, hv, dr):
    """j's half of a pair: m_i times the pair's rates (V_i for the diffusion sum, unless ``dr`` is
    None: no diffusion) into j's row."""
    buf[j, 0] += mi * fv
    buf[j, 1] += mi * tx
    buf[j, 2] += mi * ty
    buf[j, 3] += mi * tz
    buf[j, 4] += mi * hv
    if dr is not None:
        buf[j, DIF] += vi * dr


@njit(fastmath=True, error_model="numpy", cache=True)
def _flush(i, m, idx, pos, rec, scr, buf, params, eps_as, diffuse):
    """Compute the ``m`` pairs (i, idx[:m]) of a bird without strength and add them to both sides
    in ``buf``: gather into the scratch, a vectorised loop over it, then both halves."""
    B = BATCH
    for k in range(m):                                  # (2) gather
        j = idx[k]
        for d in range(3):
            scr[(GX + d) * B + k] = pos[j, d]
        for c in range(8):
            scr[(GV + c) * B + k] = rec[j, V + c]
    xi, yi, zi = pos[i, 0], pos[i, 1], pos[i, 2]
    vxi, vyi, vzi = rec[i, V], rec[i, V + 1], rec[i, V + 2]
    rhoi, vi = rec[i, RHO], rec[i, VOL]
    f4 = np.float32
    kid = int(params[KERNEL])
    c4 = _constants(params, f4)
    if eps_as is None:
        ea4 = None
    else:
        ea4 = f4(eps_as)
    fi4 = (f4(rhoi), f4(rec[i, IRHO]), f4(rec[i, PR2]), f4(rec[i, C]))
    for k in range(m):                                  # (2) pair terms, vectorised, in float32
        dx = f4(xi - scr[GX * B + k])
        dy = f4(yi - scr[(GX + 1) * B + k])
        dz = f4(zi - scr[(GX + 2) * B + k])
        vx = vxi - scr[GV * B + k]
        vy = vyi - scr[(GV + 1) * B + k]
        vz = vzi - scr[(GV + 2) * B + k]
        rhoj = scr[GRHO * B + k]
        v4 = (f4(vx), f4(vy), f4(vz))
        fj4 = (f4(rhoj), f4(scr[GIRHO * B + k]), f4(scr[GPR2 * B + k]), f4(scr[GC * B + k]))
        fac, vdotr, scal, kv = _pair(kid, c4, ea4, (dx, dy, dz), v4, fi4, fj4, F32)
        sf = scal * fac
        tx = np.float64(sf * dx - kv * v4[0])
        ty = np.float64(sf * dy - kv * v4[1])
        tz = np.float64(sf * dz - kv * v4[2])
        scr[OFV * B + k] = fac * vdotr
        scr[OT * B + k] = tx
        scr[(OT + 1) * B + k] = ty
        scr[(OT + 2) * B + k] = tz
        scr[OHV * B + k] = 0.5 * (vx * tx + vy * ty + vz * tz)  # in float64: sum m (v.a + de) = 0 exactly
        if diffuse is not None:
            scr[ODR * B + k] = delta_sph_diffusion(rhoi, rhoj, fac)
    mi = vi * rhoi
    drho = dif = ax = ay = az = de = 0.0
    for k in range(m):                                  # (3) both halves
        j = idx[k]
        vj = scr[GVOL * B + k]
        mj = vj * scr[GRHO * B + k]
        fv = scr[OFV * B + k]
        tx = scr[OT * B + k]
        ty = scr[(OT + 1) * B + k]
        tz = scr[(OT + 2) * B + k]
        hv = scr[OHV * B + k]
        drho += mj * fv
        if diffuse is None:
            dr = None
        else:
            dr = scr[ODR * B + k]
            dif -= vj * dr
        ax -= mj * tx
        ay -= mj * ty
        az -= mj * tz
        de += mj * hv
        _add_j(buf, j, mi, vi, fv, tx, ty, tz, hv, dr)
    buf[i, 0] += drho
    buf[i, 1] += ax
    buf[i, 2] += ay
    buf[i, 3] += az
    buf[i, 4] += de
    if diffuse is not None:
        buf[i, DIF] += dif


@njit(fastmath=True, error_model="numpy", cache=True)
def _flush_strength(i, m, idx, pos, rec, acc, buf, params, eps_as, diffuse):
    """The same for a bird with a deviatoric stress (and so the velocity gradient): one scalar
    loop that adds each pair to both sides at once (the 15 terms per pair do not pay for a
    vectorised pass through the scratch); ``acc`` (BUF_WIDTH or more) takes i's sums."""
    kid = int(params[KERNEL])
    c = _constants(params, np.float64)
    xi, yi, zi = pos[i, 0], pos[i, 1], pos[i, 2]
    vxi, vyi, vzi = rec[i, V], rec[i, V + 1], rec[i, V + 2]
    rhoi, vi = rec[i, RHO], rec[i, VOL]
    fi = (rhoi, rec[i, IRHO], rec[i, PR2], rec[i, C])
    mi = vi * rhoi
    acc[:BUF_WIDTH] = 0.0
    for k in range(m):
        j = idx[k]
        dx = xi - pos[j, 0]
        dy = yi - pos[j, 1]
        dz = zi - pos[j, 2]
        vx = vxi - rec[j, V]
        vy = vyi - rec[j, V + 1]
        vz = vzi - rec[j, V + 2]
        rhoj = rec[j, RHO]
        fac, vdotr, scal, kv = _pair(kid, c, eps_as, (dx, dy, dz), (vx, vy, vz), fi,
                                     (rhoj, rec[j, IRHO], rec[j, PR2], rec[j, C]))
        gx = fac * dx
        gy = fac * dy
        gz = fac * dz
        sxx = rec[i, S] + rec[j, S]
        syy = rec[i, S + 1] + rec[j, S + 1]
        szz = rec[i, S + 2] + rec[j, S + 2]
        syz = rec[i, S + 3] + rec[j, S + 3]
        sxz = rec[i, S + 4] + rec[j, S + 4]
        sxy = rec[i, S + 5] + rec[j, S + 5]
        fx = sxx * gx + sxy * gy + sxz * gz
        fy = sxy * gx + syy * gy + syz * gz
        fz = sxz * gx + syz * gy + szz * gz
        fv = fac * vdotr
        t0 = scal * gx - kv * vx - fx
        t1 = scal * gy - kv * vy - fy
        t2 = scal * gz - kv * vz - fz
        hv = 0.5 * (scal * fv - kv * (vx * vx + vy * vy + vz * vz) - (vx * fx + vy * fy + vz * fz))
        vj = rec[j, VOL]
        mj = vj * rhoj
        acc[0] += mj * fv
        acc[1] -= mj * t0
        acc[2] -= mj * t1
        acc[3] -= mj * t2
        acc[4] += mj * hv
        if diffuse is None:
            dr = None
        else:
            dr = delta_sph_diffusion(rhoi, rhoj, fac)
            acc[DIF] -= dr * vj
        _add_j(buf, j, mi, vi, fv, t0, t1, t2, hv, dr)
        v3 = (vx, vy, vz)
        g3 = (gx, gy, gz)
        for a in range(3):
            for b in range(3):
                q = v3[a] * g3[b]
                acc[L0 + 3 * a + b] -= vj * q
                buf[j, L0 + 3 * a + b] -= vi * q
    for c in range(BUF_WIDTH - 1):
        buf[i, c] += acc[c]


@njit(fastmath=True, error_model="numpy", cache=True)
def _chunk(i0, i1, rec, pos, half, params, eps_as, diffuse, work):
    """Every pair (i, j) of the half lists ``half`` = (lists, count, inner) with i in [i0, i1) and
    r_ij < 2h; both halves go to this worker's ``work`` = (buf, scr, keep, near): its accumulation
    buffer, batch scratch, distance test and compacted list (a list's length). Returns the number
    of ordered interactions computed (two per pair)."""
    lists, count, inner = half
    buf, scr, keep, near = work
    strength = rec.shape[1] == REC_WIDTH
    h = params[H]
    support2 = 4.0 * h * h
    total = 0
    for i in range(i0, i1):
        xi, yi, zi = pos[i, 0], pos[i, 1], pos[i, 2]
        ci = count[i]
        m = inner[i]
        for k in range(m):                              # (1) the inner pairs, within 2h ...
            near[k] = lists[i, k]
        for k in range(m, ci):                          # ... the distance test of the others ...
            j = lists[i, k]
            dx = xi - pos[j, 0]
            dy = yi - pos[j, 1]
            dz = zi - pos[j, 2]
            keep[k] = dx * dx + dy * dy + dz * dz < support2
        for k in range(m, ci):                          # ... and their compaction, without a branch
            near[m] = lists[i, k]
            m += keep[k]
        for k0 in range(0, m, BATCH):
            nb = min(BATCH, m - k0)
            if strength:
                _flush_strength(i, nb, near[k0:], pos, rec, scr, buf, params, eps_as, diffuse)
            else:
                _flush(i, nb, near[k0:], pos, rec, scr, buf, params, eps_as, diffuse)
        total += 2 * m
    return total


@njit(parallel=True, fastmath=True, error_model="numpy", cache=True)
def interact(rec, pos, half, params, delta_hc0, eps_as, bufs, scratch, out):
    """Rates of all particles into ``out`` from the half lists ``half`` = (lists, count, inner),
    ``lists[i, :count[i]]`` (``neighbours.half_lists``, built with a reach above 2h), of which the
    first ``inner[i]``, built within 2h - skin, are taken without a distance test (beyond 2h the
    kernel adds nothing). ``params``: ``pair_params``. ``delta_hc0`` (delta h c0 of the diffusion)
    and ``eps_as`` (the artificial stress epsilon) may be None: the term is then compiled out. For
    a bird with strength ``rec`` is (n, REC_WIDTH), ``out`` (n, OUT_WIDTH) and ``bufs`` (n_workers,
    n, BUF_WIDTH), one accumulation buffer per parallel worker; without strength they have
    FLUID_REC_WIDTH, FLUID_OUT_WIDTH and FLUID_BUF_WIDTH columns (halving the memory each pass
    touches). ``scratch`` (n_workers, SCRATCH_ROWS BATCH) is the workers' batch space. The
    particles are cut into 16 blocks per worker, dealt out round-robin, so that workers share the
    dense and the sparse parts of the bird alike. Returns the ordered interactions computed."""
    n = rec.shape[0]
    nchunk = bufs.shape[0]
    nblock = 16 * nchunk
    counts = np.zeros(nchunk, np.int64)
    strength = rec.shape[1] == REC_WIDTH
    used = BUF_WIDTH - 1 if strength else DIF + 1  # drho, a, de, diffusion (+ grad v)
    width = half[0].shape[1]
    for t in prange(nchunk):
        bufs[t, :, :used] = 0.0
        work = (bufs[t], scratch[t], np.empty(width, np.int64), np.empty(width, np.int64))
        for b in range(t, nblock, nchunk):
            counts[t] += _chunk(b * n // nblock, (b + 1) * n // nblock, rec, pos, half, params, eps_as, delta_hc0,
                                work)
    for i in prange(n):
        for k in range(5):
            acc = 0.0
            for t in range(nchunk):
                acc += bufs[t, i, k]
            out[i, k] = acc
        if delta_hc0 is not None:
            dif = 0.0
            for t in range(nchunk):
                dif += bufs[t, i, DIF]
            out[i, 0] += delta_hc0 * dif
        if strength:
            for k in range(9):
                acc = 0.0
                for t in range(nchunk):
                    acc += bufs[t, i, L0 + k]
                out[i, 5 + k] = acc
    return counts.sum()
