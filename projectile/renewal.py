"""When the Verlet lists must be renewed: an exact test, reached through two cheaper bounds.

The half lists (``neighbours.half_lists``) hold, at their build, every pair closer than the reach
rc = 2h + skin. They stay exact as long as no pair that is not listed (built at D0 >= rc) has
come within the kernel support 2h. With d = x - x_ref the displacement since the build, such a
pair needs |d_i - d_j| >= D0 - 2h >= skin. Three tests, each run only when the one before fails:

1. the global bound (``spread``): |d_i - d_j| <= 2 max_k |d_k - mean d|; below the skin the lists
   hold (a bird in flight, which moves as a whole, keeps them);
2. a local bound on boxes of the build's cells (``boxes``: 2 x 2 x 2 cells of rc/2, so edges
   e = rc): for i in box A, j in box B, with mu the box's mean displacement and rad its largest
   |d_k - mu|, |d_i - d_j| <= |d_i - mu_A| + |mu_A - mu_B| + |d_j - mu_B| <= rad_A + |mu_A - mu_B|
   + rad_B, against D0 - 2h >= max(rc, G_AB) - 2h, G_AB the gap between the boxes. Pairs of boxes
   more than ``REACH`` apart are held by the global bound (2 spread < REACH e - 2h);
3. in the pairs of boxes the local bound leaves open (and whose current bounding boxes come
   within 2h), the exact test, pair by pair, of the particles whose own deviation |d_i - mu_A|
   could close the gap: a pair now within 2h that was built at or beyond rc
   (``unlisted_pair_within``).

On the [Pernas2020] bird at 15 872 particles striking the wall this renews the lists 10 times in
200 steps where the global bound alone renews them 40 times (a test costs 0.2-0.4 ms, a build
5-7 ms). The pairs built closer than 2h - skin, which the pair loop takes without a distance test
(``interactions``), may leave 2h once the global bound is passed; the kernels vanish beyond 2h,
so they then add nothing. The test is exact, so the rates are those of lists renewed at every
step (Verlet 1967).
"""
import math

import numpy as np
from numba import njit, prange

from .neighbours import counting_sort

REACH = 2   # box pairs up to this many boxes apart (each way) get the local bound
DEAL = 64   # groups of boxes the exact test deals out to the threads


@njit(cache=True)
def spread(x, x_ref):
    """max_i |d_i - mean d| [m], d = x - x_ref: twice it bounds how far any two particles have
    moved towards each other since the lists were built (a common translation does not count)."""
    n = x.shape[0]
    mean = np.zeros(3)
    for i in range(n):
        for k in range(3):
            mean[k] += x[i, k] - x_ref[i, k]
    mean /= max(n, 1)
    worst = 0.0
    for i in range(n):
        d2 = 0.0
        for k in range(3):
            e = x[i, k] - x_ref[i, k] - mean[k]
            d2 += e * e
        worst = max(worst, d2)
    return math.sqrt(worst)


@njit(cache=True)
def boxes(cc, nx, ny, nz, x_ref, h, rc):
    """Boxes of 2 x 2 x 2 cells (cells rc/2 wide, so boxes rc wide) from the cell coordinates
    ``cc`` (n, 3) of a build: (start offsets (n_box + 1), members (n) grouped by box, their build
    positions (n, 3) in that order, and for each box the occupied boxes up to ``REACH`` apart that
    come after it (itself included) as offsets (n_box + 1) into their indices and the threshold
    max(rc, gap) - 2h of each pair)."""
    bx, by, bz = (nx + 1) // 2, (ny + 1) // 2, (nz + 1) // 2
    nbox = bx * by * bz
    n = cc.shape[0]
    key = np.empty(n, np.int64)
    for i in range(n):
        key[i] = cc[i, 0] // 2 + bx * (cc[i, 1] // 2 + by * (cc[i, 2] // 2))
    start, members = counting_sort(key, nbox)
    ref = np.empty((n, 3))
    for k in range(n):
        for d in range(3):
            ref[k, d] = x_ref[members[k], d]
    occupied = 0
    for a in range(nbox):
        occupied += start[a + 1] > start[a]
    w = 2 * REACH + 1
    most = occupied * w * w * (REACH + 1)       # occupied boxes times the offsets of a half shell
    near = np.empty(most, np.int64)
    thr = np.empty(most)
    near_start = np.zeros(nbox + 1, np.int64)
    q = 0
    for a in range(nbox):
        near_start[a] = q
        if start[a] == start[a + 1]:
            continue
        ax, ay, az = a % bx, (a // bx) % by, a // (bx * by)
        for oz in range(0, min(REACH + 1, bz - az)):
            for oy in range(max(-REACH, -ay), min(REACH + 1, by - ay)):
                for ox in range(max(-REACH, -ax), min(REACH + 1, bx - ax)):
                    b = a + ox + bx * (oy + by * oz)
                    if (oz == 0 and (oy < 0 or (oy == 0 and ox < 0))) or start[b] == start[b + 1]:
                        continue            # each pair of boxes once, occupied ones only
                    g2 = max(abs(ox) - 1, 0) ** 2 + max(abs(oy) - 1, 0) ** 2 + max(abs(oz) - 1, 0) ** 2
                    near[q] = b
                    thr[q] = max(rc, rc * math.sqrt(g2)) - 2.0 * h
                    q += 1
    near_start[nbox] = q
    return start, members, ref, near_start, near[:q].copy(), thr[:q].copy()


@njit(cache=True, inline="always")
def _box_statistics(b, x, start, members, ref, cur, dev, mu, rad, bbox):
    """Box b's positions into ``cur`` (box order), the mean ``mu[b]`` of its displacements, each
    member's deviation ``dev`` from it and their largest, ``rad[b]``, and the box's current
    bounding box, ``bbox[b]`` (lower corner, upper corner)."""
    s0, s1 = start[b], start[b + 1]
    m0 = m1 = m2 = 0.0
    for d in range(3):
        bbox[b, d] = np.inf
        bbox[b, 3 + d] = -np.inf
    for k in range(s0, s1):
        i = members[k]
        cur[k, 0], cur[k, 1], cur[k, 2] = x[i, 0], x[i, 1], x[i, 2]
        for d in range(3):
            bbox[b, d] = min(bbox[b, d], cur[k, d])
            bbox[b, 3 + d] = max(bbox[b, 3 + d], cur[k, d])
        m0 += cur[k, 0] - ref[k, 0]
        m1 += cur[k, 1] - ref[k, 1]
        m2 += cur[k, 2] - ref[k, 2]
    w = 1.0 / max(s1 - s0, 1)
    m0, m1, m2 = m0 * w, m1 * w, m2 * w
    mu[b, 0], mu[b, 1], mu[b, 2] = m0, m1, m2
    r = 0.0
    for k in range(s0, s1):
        e0 = cur[k, 0] - ref[k, 0] - m0
        e1 = cur[k, 1] - ref[k, 1] - m1
        e2 = cur[k, 2] - ref[k, 2] - m2
        dev[k] = math.sqrt(e0 * e0 + e1 * e1 + e2 * e2)
        r = max(r, dev[k])
    rad[b] = r


@njit(cache=True, inline="always")
def _closed_pairs(a, b, need, start, ref, cur, dev, rad, bbox, s2, rc2):
    """How many pairs of a particle of box a and one of box b (each pair once when a == b) whose
    deviations exceed ``need`` together are now within 2h (s2 = 4 h^2) and were built at or
    beyond rc (rc2 = rc^2)."""
    hits = 0
    b0, b1 = start[b], start[b + 1]
    for ka in range(start[a], start[a + 1]):
        di = dev[ka]
        xi, yi, zi = cur[ka, 0], cur[ka, 1], cur[ka, 2]
        g0 = max(bbox[b, 0] - xi, xi - bbox[b, 3], 0.0)   # from i to b's bounding box
        g1 = max(bbox[b, 1] - yi, yi - bbox[b, 4], 0.0)
        g2 = max(bbox[b, 2] - zi, zi - bbox[b, 5], 0.0)
        if di + rad[b] <= need or g0 * g0 + g1 * g1 + g2 * g2 >= s2:
            continue
        ri0, ri1, ri2 = ref[ka, 0], ref[ka, 1], ref[ka, 2]
        for kb in range(b0 if a != b else ka + 1, b1):
            d0 = xi - cur[kb, 0]
            d1 = yi - cur[kb, 1]
            d2 = zi - cur[kb, 2]
            r0 = ri0 - ref[kb, 0]
            r1 = ri1 - ref[kb, 1]
            r2 = ri2 - ref[kb, 2]
            hits += ((di + dev[kb] > need) & (d0 * d0 + d1 * d1 + d2 * d2 < s2)
                     & (r0 * r0 + r1 * r1 + r2 * r2 >= rc2))
    return hits


@njit(parallel=True, fastmath=True, cache=True)
def unlisted_pair_within(x, boxes_, h, rc, cur, dev, mu, rad, bbox):
    """True if a pair built at or beyond ``rc`` is now closer than 2h (tests 2 and 3 above, for
    the box pairs of ``boxes_``, what ``boxes`` returns; the caller has checked the global bound
    for the rest). ``cur`` (n, 3), ``dev`` (n), ``mu`` (n_box, 3), ``rad`` (n_box) and ``bbox``
    (n_box, 6) are work space."""
    start, members, ref, near_start, near, thr = boxes_
    nbox = start.shape[0] - 1
    for b in prange(nbox):
        _box_statistics(b, x, start, members, ref, cur, dev, mu, rad, bbox)
    s2 = 4.0 * h * h
    rc2 = rc * rc
    hits = np.zeros(DEAL, np.int64)
    for t in prange(DEAL):                  # boxes dealt round-robin: the open ones cluster
        for a in range(t, nbox, DEAL):
            for q in range(near_start[a], near_start[a + 1]):
                if hits[t] > 0:
                    break
                b = near[q]
                slack = thr[q] - rad[a] - rad[b]
                m2 = (mu[a, 0] - mu[b, 0]) ** 2 + (mu[a, 1] - mu[b, 1]) ** 2 + (mu[a, 2] - mu[b, 2]) ** 2
                if slack >= 0.0 and m2 <= slack * slack:
                    continue                # (2) the local bound holds
                g0 = max(bbox[b, 0] - bbox[a, 3], bbox[a, 0] - bbox[b, 3], 0.0)
                g1 = max(bbox[b, 1] - bbox[a, 4], bbox[a, 1] - bbox[b, 4], 0.0)
                g2 = max(bbox[b, 2] - bbox[a, 5], bbox[a, 2] - bbox[b, 5], 0.0)
                if g0 * g0 + g1 * g1 + g2 * g2 >= s2:
                    continue                # the boxes are now 2h apart
                need = slack + rad[a] + rad[b] - math.sqrt(m2)
                hits[t] += _closed_pairs(a, b, need, start, ref, cur, dev, rad, bbox, s2, rc2)
    return hits.sum() > 0
