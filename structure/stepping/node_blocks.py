"""The step's K x from K's 3 x 3 node blocks, with a symmetric K stored as its upper triangle.

K of the stepped regions (elasticity, ties, springs) is symmetric, so only its blocks K_ij with
j >= i are kept, and row i of the product is

    y_i = sum_{j >= i} K_ij x_j + sum_{j < i} K_ji^T x_j,

each stored block used twice: as it is for its own row, transposed for its column's row (the
symmetric sparse storage of Saad 2003, "Iterative Methods for Sparse Linear Systems", 2nd ed.,
sec. 3.4). The step streams about half the blocks from memory: on the [Pernas2020] tube at the
published resolution (677 270 blocks) the product is memory-bound, so half the data is most of
the time (measured in ``benchmarks/bench_block_matvec.py --case pernas2020_tube_120ms``).

In parallel, without write races and with the same sums at any thread count: the block rows are
cut into a fixed number of chunks of about CHUNK_BLOCKS stored blocks each (the number depends on
K alone). A chunk zeroes and writes its own rows; what its transposed blocks add to the rows of
later chunks goes into a spill buffer of its own, and the spills are added after the parallel
pass, serially in chunk order. So every y_i is summed in an order fixed by K. The pass streams
the blocks and their 32-bit column indices and nothing else: a transposed block goes to its
column's row when that row is in the chunk, else to the chunk's next spill slot (``slots``, in
block order), and u + beta v is formed once before it (1.21-1.27x over 64-bit columns and a
scatter table per block, on the tube). A K that is not symmetric (to 1e-12 of its largest
entry) keeps all its blocks (``kernels.block_matvec``).
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from numba import njit, prange

from . import kernels

CHUNK_BLOCKS = 16384          # stored blocks per chunk of the parallel pass (about)


class NodeBlocks:
    """``product(u, v, beta, out)``: out = K (u + beta v), K (3 n x 3 n, scipy sparse) in 3 x 3
    node blocks; ``n_blocks`` the stored blocks, ``symmetric`` whether only the upper triangle
    is stored."""

    def __init__(self, K):
        B = sp.bsr_matrix(K.tocsr(), blocksize=(3, 3))
        B.sort_indices()
        scale = abs(K).max() if K.nnz else 0.0
        self.symmetric = K.nnz == 0 or abs(K - K.T).max() <= 1e-12 * scale
        if not self.symmetric:
            self.full = B
            self.n_blocks = B.nnz // 9
            return
        n = B.shape[0] // 3
        rows = np.repeat(np.arange(n), np.diff(B.indptr))
        upper = B.indices >= rows
        r, cols = rows[upper], B.indices[upper].astype(np.int32)   # 32-bit: less to stream
        self.blocks = np.ascontiguousarray(B.data[upper])
        self.indptr = np.concatenate([[0], np.cumsum(np.bincount(r, minlength=n))]).astype(np.int64)
        self.cols = cols
        self.n_blocks = len(cols)
        self.cuts, target, self.spill_rows, self.spill_start = _chunks(self.indptr, r, cols)
        spilled = target < 0                                # in block order: a chunk's in turn
        self.slots = np.ascontiguousarray(-1 - target[spilled], dtype=np.int32)
        self.first_spill = np.searchsorted(np.flatnonzero(spilled), self.indptr[self.cuts]).astype(np.int64)
        self._spill = np.zeros(3 * len(self.spill_rows))
        self._x = np.zeros(B.shape[0])              # u + beta v when beta is not 0

    def product(self, u, v, beta, out) -> None:
        """out = K (u + beta v) (flat, 3 n)."""
        if not self.symmetric:
            B = self.full
            kernels.block_matvec(B.indptr, B.indices, B.data, u, v, beta, out)
            return
        if self.n_blocks == 0:                 # no linear K (e.g. every region matrix-free)
            out.fill(0.0)
            return
        x = u
        if beta != 0.0:
            x = self._x
            np.multiply(v, beta, out=x)
            x += u
        upper_product((self.indptr, self.cols, self.blocks, self.slots),
                      (self.cuts, self.spill_rows, self.spill_start, self.first_spill), x, out, self._spill)


def _chunks(indptr, rows, cols):
    """(cuts, target, spill rows, spill start): the chunks' first rows (and the end), for each
    stored block where its transposed part goes (its column's row j >= 0 inside its own chunk,
    else -1 - s for slot s of its chunk's spill), the rows of the spill slots and each chunk's
    first slot."""
    n = len(indptr) - 1
    nchunk = max(1, -(-int(indptr[-1]) // CHUNK_BLOCKS))
    inner = np.searchsorted(indptr, np.linspace(0, indptr[-1], nchunk + 1)[1:-1])
    cuts = np.unique(np.concatenate([[0], inner.clip(0, n), [n]]))
    chunk = np.repeat(np.arange(len(cuts) - 1), np.diff(cuts))[rows]
    spills = cols >= cuts[1:][chunk]
    target = cols.copy()
    slot_rows, start = [np.zeros(0, dtype=np.int64)], [0]
    for c in range(len(cuts) - 1):
        sel = np.nonzero(spills & (chunk == c))[0]
        uniq, inv = np.unique(cols[sel], return_inverse=True)
        target[sel] = -1 - (start[-1] + inv)
        slot_rows.append(uniq)
        start.append(start[-1] + len(uniq))
    return (cuts.astype(np.int64), target, np.concatenate(slot_rows).astype(np.int64),
            np.array(start, dtype=np.int64))


@njit(parallel=True, fastmath=True, cache=True)
def upper_product(upper, chunks, x, out, spill):
    """out = K x from the upper triangle ``upper`` = (indptr, cols, blocks, slots) and the chunks
    ``chunks`` = (cuts, spill rows, spill start, first spilled block) of ``NodeBlocks`` (module
    docstring); ``spill`` the spill buffer (3 per slot)."""
    indptr, cols, blocks, slots = upper
    cuts, spill_rows, spill_start, first_spill = chunks
    for c in prange(cuts.shape[0] - 1):
        for k in range(3 * cuts[c], 3 * cuts[c + 1]):
            out[k] = 0.0
        for k in range(3 * spill_start[c], 3 * spill_start[c + 1]):
            spill[k] = 0.0
        sp = first_spill[c]
        for i in range(cuts[c], cuts[c + 1]):
            sp = _row(indptr, cols, blocks, slots, x, out, spill, i, cuts[c + 1], sp)
    for m in range(spill_rows.shape[0]):
        j = 3 * spill_rows[m]
        out[j] += spill[3 * m]; out[j + 1] += spill[3 * m + 1]; out[j + 2] += spill[3 * m + 2]


@njit(cache=True, fastmath=True, inline="always")
def _row(indptr, cols, blocks, slots, x, out, spill, i, end, sp):
    """Row i's stored blocks: K_ij x_j into its own sum, K_ij^T x_i into row j, or, for a row j
    of a later chunk (j >= end), into the spill slot ``slots[sp]``; returns the next sp."""
    y0 = x[3 * i]
    y1 = x[3 * i + 1]
    y2 = x[3 * i + 2]
    s0 = s1 = s2 = 0.0
    for k in range(indptr[i], indptr[i + 1]):
        j = cols[k]
        b = blocks[k]
        x0 = x[3 * j]
        x1 = x[3 * j + 1]
        x2 = x[3 * j + 2]
        s0 += b[0, 0] * x0 + b[0, 1] * x1 + b[0, 2] * x2
        s1 += b[1, 0] * x0 + b[1, 1] * x1 + b[1, 2] * x2
        s2 += b[2, 0] * x0 + b[2, 1] * x1 + b[2, 2] * x2
        if j == i:
            continue
        t0 = b[0, 0] * y0 + b[1, 0] * y1 + b[2, 0] * y2
        t1 = b[0, 1] * y0 + b[1, 1] * y1 + b[2, 1] * y2
        t2 = b[0, 2] * y0 + b[1, 2] * y1 + b[2, 2] * y2
        if j < end:
            out[3 * j] += t0; out[3 * j + 1] += t1; out[3 * j + 2] += t2
        else:
            m = 3 * slots[sp]
            sp += 1
            spill[m] += t0; spill[m + 1] += t1; spill[m + 2] += t2
    out[3 * i] += s0
    out[3 * i + 1] += s1
    out[3 * i + 2] += s2
    return sp
