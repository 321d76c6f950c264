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

Particle data for the neighbour side is packed in one record per particle (REC columns) so that a
neighbour costs two cache lines; particles are sorted by cell (see ``neighbours``).
"""
import numpy as np
from numba import njit, prange

from .kernels import dw_dr, w
from .neighbours import row_range

# record columns: what every neighbour needs fills the first 64-byte line, the deviatoric stress
# (read only with a strength model) the second
V, RHO, PR2, C, VOL, R, S = 0, 3, 4, 5, 6, 7, 8
REC_WIDTH = 16
# output columns: drho, a (3), de, L (9)
OUT_WIDTH = 14


@njit(fastmath=True, cache=True, inline="always")
def _add(buf, i, strength, drho, dif, ax, ay, az, de, l0, l1, l2, l3, l4, l5, l6, l7, l8):
    """Accumulate a particle's sums; the velocity gradient only where a strength model needs it."""
    buf[i, 0] += drho
    buf[i, 1] += ax
    buf[i, 2] += ay
    buf[i, 3] += az
    buf[i, 4] += de
    buf[i, 14] += dif
    if not strength:
        return
    buf[i, 5] += l0
    buf[i, 6] += l1
    buf[i, 7] += l2
    buf[i, 8] += l3
    buf[i, 9] += l4
    buf[i, 10] += l5
    buf[i, 11] += l6
    buf[i, 12] += l7
    buf[i, 13] += l8


@njit(fastmath=True, error_model="numpy", cache=True)
def _chunk(i0, i1, rec, pos, start, dense, cc, nx, ny, nz, reach, h, kid, alpha, beta, eps_as, w_dp,
           strength, eta, buf):
    """Symmetric evaluation of every pair (i, j > i) with i in [i0, i1): the neighbour cells of
    higher index (half shell, 13 of 27, plus the own cell above i); i's and j's sums both go to
    this chunk's buffer. Returns the number of ordered interactions computed (two per pair)."""
    support2 = 4.0 * h * h
    eps2 = 0.01 * h * h
    count = 0
    w2 = 2 * reach + 1
    lo = np.empty(w2 * (reach + 1), np.int64)   # sliding windows [lo, hi) per neighbour row
    hi = np.empty(w2 * (reach + 1), np.int64)
    row_i = -1
    for i in range(i0, i1):
        xi, yi, zi = pos[i, 0], pos[i, 1], pos[i, 2]
        vxi, vyi, vzi = rec[i, V], rec[i, V + 1], rec[i, V + 2]
        rhoi, pri, ci, ri, vi = rec[i, RHO], rec[i, PR2], rec[i, C], rec[i, R], rec[i, VOL]
        mi = vi * rhoi
        drho = dif = ax = ay = az = de = 0.0
        l0 = l1 = l2 = l3 = l4 = l5 = l6 = l7 = l8 = 0.0
        ix, iy, iz = cc[i, 0], cc[i, 1], cc[i, 2]
        x0 = max(ix - reach, 0)
        x1 = min(ix + reach, nx - 1)
        if not dense and iy + ny * iz != row_i:     # a new row of i: windows restart at its x0
            row_i = iy + ny * iz
            for kz in range(iz, min(iz + reach + 1, nz)):
                for ky in range(max(iy - reach, 0), min(iy + reach + 1, ny)):
                    k = (kz - iz) * w2 + ky - iy + reach
                    lo[k], hi[k] = row_range(start, cc, ky + ny * kz, x0, x1)
        for kz in range(iz, min(iz + reach + 1, nz)):
            for ky in range(max(iy - reach, 0), min(iy + reach + 1, ny)):
                if kz == iz and ky < iy:
                    continue
                if dense:
                    row = nx * (ky + ny * kz)
                    j0, j1 = start[row + x0], start[row + x1 + 1]
                else:   # i moves along x within its row (sorted): each window slides forward
                    k = (kz - iz) * w2 + ky - iy + reach
                    end = start[ky + ny * kz + 1]
                    j0 = lo[k]
                    while j0 < end and cc[j0, 0] < x0:
                        j0 += 1
                    j1 = max(hi[k], j0)
                    while j1 < end and cc[j1, 0] <= x1:
                        j1 += 1
                    lo[k] = j0
                    hi[k] = j1
                if kz == iz and ky == iy:
                    j0 = i + 1
                for j in range(j0, j1):
                    dx = xi - pos[j, 0]
                    dy = yi - pos[j, 1]
                    dz = zi - pos[j, 2]
                    r2 = dx * dx + dy * dy + dz * dz
                    if r2 >= support2:
                        continue
                    count += 2
                    r = np.sqrt(r2)
                    fac = dw_dr(kid, r, h) / r
                    gx = fac * dx
                    gy = fac * dy
                    gz = fac * dz
                    rhoj = rec[j, RHO]
                    vj = rec[j, VOL]
                    mj = vj * rhoj
                    vx = vxi - rec[j, V]
                    vy = vyi - rec[j, V + 1]
                    vz = vzi - rec[j, V + 2]
                    vdotr = vx * dx + vy * dy + vz * dz
                    fv = fac * vdotr
                    drho_rho = 2.0 * (rhoj - rhoi) * fac
                    scal = pri + rec[j, PR2]
                    if vdotr < 0.0:
                        mu = h * vdotr / (r2 + eps2)
                        scal += (-alpha * 0.5 * (ci + rec[j, C]) * mu + beta * mu * mu) / (0.5 * (rhoi + rhoj))
                    rr = ri + rec[j, R]
                    if rr != 0.0:
                        f = w(kid, r, h) / w_dp
                        f = f * f
                        scal += rr * f * f
                    tx = scal * gx
                    ty = scal * gy
                    tz = scal * gz
                    hv = 0.5 * scal * fv
                    if eta > 0.0:  # enters as a_i += m_j K v_ij (t is subtracted)
                        kv = 2.0 * eta * fac * r2 / (rhoi * rhoj * (r2 + eps2))
                        tx -= kv * vx
                        ty -= kv * vy
                        tz -= kv * vz
                        hv -= 0.5 * kv * (vx * vx + vy * vy + vz * vz)
                    qj0 = qj1 = qj2 = qj3 = qj4 = qj5 = qj6 = qj7 = qj8 = 0.0
                    if strength:
                        sxx = rec[i, S] + rec[j, S]
                        syy = rec[i, S + 1] + rec[j, S + 1]
                        szz = rec[i, S + 2] + rec[j, S + 2]
                        syz = rec[i, S + 3] + rec[j, S + 3]
                        sxz = rec[i, S + 4] + rec[j, S + 4]
                        sxy = rec[i, S + 5] + rec[j, S + 5]
                        fx = sxx * gx + sxy * gy + sxz * gz
                        fy = sxy * gx + syy * gy + syz * gz
                        fz = sxz * gx + syz * gy + szz * gz
                        tx -= fx
                        ty -= fy
                        tz -= fz
                        hv -= 0.5 * (vx * fx + vy * fy + vz * fz)
                        qj0 = vx * gx
                        qj1 = vx * gy
                        qj2 = vx * gz
                        qj3 = vy * gx
                        qj4 = vy * gy
                        qj5 = vy * gz
                        qj6 = vz * gx
                        qj7 = vz * gy
                        qj8 = vz * gz
                    drho += mj * fv
                    dif -= drho_rho * vj
                    ax -= mj * tx
                    ay -= mj * ty
                    az -= mj * tz
                    de += mj * hv
                    l0 -= vj * qj0
                    l1 -= vj * qj1
                    l2 -= vj * qj2
                    l3 -= vj * qj3
                    l4 -= vj * qj4
                    l5 -= vj * qj5
                    l6 -= vj * qj6
                    l7 -= vj * qj7
                    l8 -= vj * qj8
                    _add(buf, j, strength, mi * fv, drho_rho * vi, mi * tx, mi * ty, mi * tz, mi * hv,
                         -vi * qj0, -vi * qj1, -vi * qj2, -vi * qj3, -vi * qj4, -vi * qj5,
                         -vi * qj6, -vi * qj7, -vi * qj8)
        _add(buf, i, strength, drho, dif, ax, ay, az, de, l0, l1, l2, l3, l4, l5, l6, l7, l8)
    return count


@njit(parallel=True, fastmath=True, error_model="numpy", cache=True)
def interact(rec, pos, start, dense, cc, nx, ny, nz, reach, h, kid, alpha, beta, delta_hc0, eps_as, w_dp,
             strength, eta, bufs, out):
    """Rates of all particles into ``out`` (n, OUT_WIDTH); ``bufs`` (n_workers, n, OUT_WIDTH + 1)
    holds one accumulation buffer per parallel worker. The particles are cut into 16 blocks per
    worker, dealt out round-robin, so that workers share the dense and the sparse parts of the bird
    alike. Returns the ordered interactions computed."""
    n = rec.shape[0]
    nchunk = bufs.shape[0]
    nblock = 16 * nchunk
    counts = np.zeros(nchunk, np.int64)
    used = OUT_WIDTH if strength else 5  # drho, a, de (+ grad v for a strength model)
    for t in prange(nchunk):
        bufs[t, :, :used] = 0.0
        bufs[t, :, OUT_WIDTH] = 0.0
        for b in range(t, nblock, nchunk):
            counts[t] += _chunk(b * n // nblock, (b + 1) * n // nblock, rec, pos, start, dense, cc, nx, ny, nz,
                                reach, h, kid, alpha, beta, eps_as, w_dp, strength, eta, bufs[t])
    for i in prange(n):
        for k in range(used):
            acc = 0.0
            for t in range(nchunk):
                acc += bufs[t, i, k]
            out[i, k] = acc
        dif = 0.0
        for t in range(nchunk):
            dif += bufs[t, i, OUT_WIDTH]
        out[i, 0] += delta_hc0 * dif
    return counts.sum()
