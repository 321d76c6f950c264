"""Cell-list neighbour search with particles sorted by cell.

Cells are boxes of edges ``cell`` (3,) (the solver uses h along x and 2h across, so that the 2h
support spans two cells along a row and one across: 3 x 3 rows of 5 cells, fewer and longer
contiguous ranges than 5 x 5 rows of cubes of h); cell (ix, iy, iz) lies in row r = iy + ny iz
of the grid. Particles are sorted by (row, ix), so those of a row are contiguous and ordered along
x (Ihmsen et al. 2011, "A parallel SPH implementation on multi-core CPUs", index sort): a
particle's neighbour cells are read as one contiguous range per neighbour row, and the symmetric
pair loop reads only the half of them above the particle. A compact grid stores every cell's
offset (dense, nx ny nz + 1); once it has more than 16 cells per particle (a bird spread into a
thin sheet a metre wide, splash far out: millions of empty cells, which would cost more than the
pairs) only the rows' offsets are stored (ny nz + 1), and a row's range is found by a binary
search on ix (``row_range``) and then slid along x as the particle moves.
"""
import math

import numpy as np
from numba import njit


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
    nbin = nx * nrow if dense else nrow
    start = np.zeros(nbin + 1, np.int64)
    if dense:                                       # counting sort by cell
        for i in range(n):
            start[key[i] + 1] += 1
        for c in range(nbin):
            start[c + 1] += start[c]
        fill = start[:-1].copy()
        perm = np.empty(n, np.int64)
        for i in range(n):
            perm[fill[key[i]]] = i
            fill[key[i]] += 1
    else:                                           # stable sort by (row, ix), rows' offsets
        perm = np.argsort(key, kind="mergesort")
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
