"""Cell-list neighbour search with particles sorted by cell.

Cells are boxes of edges ``cell`` (3,) (the solver uses cubes of half the list reach, so that the
reach spans two cells each way: 5 x 5 rows of 5 cells, of which a half list reads 13 rows; that
tests about 30 % fewer candidates than 3 x 3 rows of cells twice as wide across, and measured 12 %
faster with a dense grid, 43 % with a sparse one); cell (ix, iy, iz) lies in row r = iy + ny iz
of the grid. Particles are sorted by (row, ix), so those of a row are contiguous and ordered along
x (Ihmsen et al. 2011, "A parallel SPH implementation on multi-core CPUs", index sort): a
particle's neighbour cells are read as one contiguous range per neighbour row, and the symmetric
pair loop reads only the half of them above the particle. A compact grid stores every cell's
offset (dense, nx ny nz + 1); once it has more than 16 cells per particle (a bird spread into a
thin sheet a metre wide, splash far out: millions of empty cells, which would cost more than the
pairs) only the rows' offsets are stored (ny nz + 1), and a row's range is found by a binary
search on ix (``row_range``) and then slid along x as the particle moves.

From the sorted cells, ``half_lists`` builds Verlet lists (Verlet 1967): for each particle the
particles after it within a reach rc = 2h + skin. They stay valid, and the particle order fixed,
until a pair that is not listed has come within 2h (``renewal`` tests that). Each list holds the
pairs built closer than 2h - skin first: the pair loop takes them without a distance test.
"""
import math

import numpy as np
from numba import njit, prange


@njit(cache=True)
def counting_sort(key, nbin):
    """Offsets (nbin + 1) and the order (n) that groups the indices by ``key`` (values in
    [0, nbin)), stable within a group."""
    start = np.zeros(nbin + 1, np.int64)
    for i in range(key.shape[0]):
        start[key[i] + 1] += 1
    for c in range(nbin):
        start[c + 1] += start[c]
    fill = start[:-1].copy()
    order = np.empty(key.shape[0], np.int64)
    for i in range(key.shape[0]):
        order[fill[key[i]]] = i
        fill[key[i]] += 1
    return start, order


@njit(cache=True)
def cell_sort(x, cell, max_rows, dense_per_particle=16):
    """Sort order, start offsets and grid shape for positions ``x`` (n, 3) in cells of edges
    ``cell`` (3,) [m].

    Returns (perm, start, cell coordinates of the sorted particles (n, 3), nx, ny, nz, origin (3),
    dense). ``dense``: the grid has at most ``dense_per_particle`` n cells and ``start`` holds
    the offset of every cell (nx ny nz + 1, counting sort); otherwise only the rows' offsets
    (ny nz + 1). ``perm`` is empty when the grid would exceed ``max_rows`` rows.
    """
    n = x.shape[0]
    lo = np.empty(3)
    hi = np.empty(3)
    for d in range(3):
        lo[d] = x[0, d]
        hi[d] = x[0, d]
    for i in range(n):
        for d in range(3):
            lo[d] = min(lo[d], x[i, d])
            hi[d] = max(hi[d], x[i, d])
    nx = int(math.floor((hi[0] - lo[0]) / cell[0])) + 1
    ny = int(math.floor((hi[1] - lo[1]) / cell[1])) + 1
    nz = int(math.floor((hi[2] - lo[2]) / cell[2])) + 1
    nrow = ny * nz
    if nrow > max_rows:
        return (np.empty(0, np.int64), np.empty(0, np.int64), np.empty((0, 3), np.int64), nx, ny, nz,
                lo, False)
    dense = nx * nrow <= dense_per_particle * n
    key = np.empty(n, np.int64)
    for i in range(n):
        ix = min(int((x[i, 0] - lo[0]) / cell[0]), nx - 1)
        iy = min(int((x[i, 1] - lo[1]) / cell[1]), ny - 1)
        iz = min(int((x[i, 2] - lo[2]) / cell[2]), nz - 1)
        key[i] = ix + nx * (iy + ny * iz)
    if dense:                                       # counting sort by cell
        start, perm = counting_sort(key, nx * nrow)
    else:                                           # stable sort by (row, ix), rows' offsets
        perm = np.argsort(key, kind="mergesort")
        start = np.zeros(nrow + 1, np.int64)
        for i in range(n):
            start[key[i] // nx + 1] += 1
        for r in range(nrow):
            start[r + 1] += start[r]
    cc = np.empty((n, 3), np.int64)
    for k in range(n):
        c = key[perm[k]]
        r = c // nx
        cc[k, 0] = c - r * nx
        cc[k, 1] = r % ny
        cc[k, 2] = r // ny
    return perm, start, cc, nx, ny, nz, lo, dense


@njit(cache=True, inline="always")
def row_range(start, cc, row, x0, x1):
    """[j0, j1): the sorted particles of row ``row`` whose cell ix lies in [x0, x1]."""
    a, b = start[row], start[row + 1]
    lo, hi = a, b
    while lo < hi:                      # first ix >= x0
        mid = (lo + hi) >> 1
        if cc[mid, 0] < x0:
            lo = mid + 1
        else:
            hi = mid
    j0 = lo
    hi = b
    while lo < hi:                      # first ix > x1
        mid = (lo + hi) >> 1
        if cc[mid, 0] <= x1:
            lo = mid + 1
        else:
            hi = mid
    return j0, lo


@njit(parallel=True, fastmath=True, cache=True)
def half_lists(x, grid, reach, radii, nblock, lists, count, inner):
    """Verlet lists of the sorted particles:
    ``lists[i, :count[i]]`` are the j > i within rc (a half list: each pair once), from the
    neighbour rows of higher index (``reach`` = (rx, ryz): rx cells each way along x, ryz rows each
    way across) and the own row above i; the first ``inner[i]`` of them lie within r_in
    (``radii`` = (rc, r_in)). ``grid`` = (start, dense, cc, nx, ny, nz) of ``cell_sort``. Returns
    the largest count; where it exceeds ``lists.shape[1]`` the lists are incomplete and the caller
    enlarges them.

    The particles are cut into ``nblock`` blocks of consecutive particles, so that a block walks its
    rows in order (the sparse grid's windows slide forward along a row)."""
    start, dense, cc, nx, ny, nz = grid
    rx, ryz = reach
    rc, r_in = radii
    n = x.shape[0]
    cap = lists.shape[1]
    last = cap - 1
    rc2 = rc * rc
    rin2 = r_in * r_in
    largest = np.zeros(nblock, np.int64)
    w2 = 2 * ryz + 1
    for b in prange(nblock):
        lo = np.empty(w2 * (ryz + 1), np.int64)   # sliding windows [lo, hi) per neighbour row
        hi = np.empty(w2 * (ryz + 1), np.int64)
        found = np.empty(cap + 1, np.int64)     # the last slot takes what does not fit
        near = np.empty(cap + 1, np.bool_)
        row_i = -1
        for i in range(b * n // nblock, (b + 1) * n // nblock):
            xi, yi, zi = x[i, 0], x[i, 1], x[i, 2]
            ix, iy, iz = cc[i, 0], cc[i, 1], cc[i, 2]
            x0 = max(ix - rx, 0)
            x1 = min(ix + rx, nx - 1)
            if not dense and iy + ny * iz != row_i:     # a new row of i: windows restart at its x0
                row_i = iy + ny * iz
                for kz in range(iz, min(iz + ryz + 1, nz)):
                    for ky in range(max(iy - ryz, 0), min(iy + ryz + 1, ny)):
                        k = (kz - iz) * w2 + ky - iy + ryz
                        lo[k], hi[k] = row_range(start, cc, ky + ny * kz, x0, x1)
            c = 0
            for kz in range(iz, min(iz + ryz + 1, nz)):
                for ky in range(max(iy - ryz, 0), min(iy + ryz + 1, ny)):
                    if kz == iz and ky < iy:
                        continue
                    if dense:
                        row = nx * (ky + ny * kz)
                        j0, j1 = start[row + x0], start[row + x1 + 1]
                    else:   # i moves along x within its row (sorted): each window slides forward
                        k = (kz - iz) * w2 + ky - iy + ryz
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
                        dx = xi - x[j, 0]
                        dy = yi - x[j, 1]
                        dz = zi - x[j, 2]
                        d2 = dx * dx + dy * dy + dz * dz
                        found[min(c, cap)] = j          # kept only if inside (no branch)
                        near[min(c, cap)] = d2 < rin2
                        c += d2 < rc2
            count[i] = c
            largest[b] = max(largest[b], c)
            m = 0
            for k in range(min(c, cap)):                # the inner ones first, then the rest
                lists[i, m] = found[k]
                m += near[k]
            inner[i] = m
            for k in range(min(c, cap)):
                lists[i, min(m, last)] = found[k]      # (an inner one last: m = cap on overflow)
                m += not near[k]
    return largest.max()
