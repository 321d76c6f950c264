"""The column pass's scratch and the material stages over it (Johnson-Cook, Prony, Mooney-Rivlin).

``column_pass`` computes an element's points side by side over one scratch array: one row per
quantity, one column per point (rows NQ = 28 apart; nc <= NQ columns used: an element's points
rounded up to a multiple of 4, the padding points at F = I, sigma = 0, w = 0). This module
holds the row layout and each material's stage at all of an element's points, arranged as its
physics allows:

* **Johnson-Cook**: the elastic predictor (``johnson_cook.trial``) side by side; the radial
  return of the points that yield (``johnson_cook.newton_start``, ``newton_step``) in turns:
  each round takes one Newton step of every point still going, so that the steps of
  different points overlap in the processor (the steps of one point wait on one another).
* **Mooney-Rivlin**: the stress of F_new side by side, with J^(-2/3) by Newton steps instead of
  pow (``mooney_rivlin.inverse_cube_root_squared``); a point outside their range again alone.
* **Prony**: the rotation of the stress and of the branches' frame and the deviatoric rate in
  that frame (``prony.predictor``) side by side; the branch recursion (``prony.branches``) one
  point at a time, over the point's history row in place (each Voigt component of all branches
  is one vector loop); the branches' change turned out of the frame (``prony.relaxed``) side by
  side again. Only the frame (9 numbers) goes through the scratch, not the 6 N branch stresses.

Units: SI.
"""
from __future__ import annotations

from numba import njit

from ..materials import johnson_cook, mooney_rivlin, prony
from ..materials.material_point import det9
from .element_loop import JOHNSON_COOK, PRONY

NQ = 28                   # scratch row length: an element's points, padded (at most 28)
# scratch rows: new F, old F, old P / new P, sigma, trial von Mises stress (J-C) or the c:c
# dissipation (Prony), J, work, w P M^T, Prony's frame R - I and its rate / branch change
F_NEW, F_OLD, PIOLA, SIGMA, QTR, JM, WORK, PM, FRAME, CF = 0, 9, 18, 27, 33, 34, 35, 36, 45, 54
ROWS = 60
# Johnson-Cook's Newton lanes, over Prony's rows: a point's state (d, lo, hi, the hardening's
# and the log's references), its theta (-1: elastic) and whether its Newton is still going
LANE, LANE_THETA, LANE_ON = FRAME, FRAME + 9, FRAME + 10


@njit(cache=True, inline="always")
def column6(S, row, q):
    """S's rows row .. row + 5 at point q as a tuple."""
    return (S[row * NQ + q], S[(row + 1) * NQ + q], S[(row + 2) * NQ + q],
            S[(row + 3) * NQ + q], S[(row + 4) * NQ + q], S[(row + 5) * NQ + q])


@njit(cache=True, inline="always")
def column9(S, row, q):
    """S's rows row .. row + 8 at point q as a tuple (a row-major 3 x 3)."""
    return (S[row * NQ + q], S[(row + 1) * NQ + q], S[(row + 2) * NQ + q],
            S[(row + 3) * NQ + q], S[(row + 4) * NQ + q], S[(row + 5) * NQ + q],
            S[(row + 6) * NQ + q], S[(row + 7) * NQ + q], S[(row + 8) * NQ + q])


# The stores are written out, one per row: a loop over a tuple's items indexes it at run time,
# which keeps the compiler from vectorising the loop over the points around it (the
# Mooney-Rivlin stress loop ran at 97 ns a point with such a loop, 40 ns without).
@njit(cache=True, inline="always")
def put3(S, row, q, v):
    """S's rows row .. row + 2 at point q = the 3-tuple v."""
    S[row * NQ + q] = v[0]; S[(row + 1) * NQ + q] = v[1]; S[(row + 2) * NQ + q] = v[2]


@njit(cache=True, inline="always")
def put6(S, row, q, v):
    """S's rows row .. row + 5 at point q = the 6-tuple v (a Voigt stress)."""
    S[row * NQ + q] = v[0]; S[(row + 1) * NQ + q] = v[1]; S[(row + 2) * NQ + q] = v[2]
    S[(row + 3) * NQ + q] = v[3]; S[(row + 4) * NQ + q] = v[4]; S[(row + 5) * NQ + q] = v[5]


@njit(cache=True, inline="always")
def put9(S, row, q, v):
    """S's rows row .. row + 8 at point q = the 9-tuple v (a row-major 3 x 3)."""
    S[row * NQ + q] = v[0]; S[(row + 1) * NQ + q] = v[1]; S[(row + 2) * NQ + q] = v[2]
    S[(row + 3) * NQ + q] = v[3]; S[(row + 4) * NQ + q] = v[4]; S[(row + 5) * NQ + q] = v[5]
    S[(row + 6) * NQ + q] = v[6]; S[(row + 7) * NQ + q] = v[7]; S[(row + 8) * NQ + q] = v[8]


@njit(cache=True, error_model="numpy")
def material_points(mid, params, work, dt, S, hist, k0, nq, cols):
    """The material stage of model ``mid`` (``element_loop``'s ids: Johnson-Cook, Prony or
    Mooney-Rivlin) at an element's points k0 .. k0 + nq - 1 (``cols``: the scratch columns, the
    padded ones included, as ``column_pass.width``); ``work`` = ``element_loop.step_work`` of
    the step."""
    if mid == JOHNSON_COOK:
        johnson_cook_points(params, dt, S, hist, k0, nq, cols)
    elif mid == PRONY:
        prony_points(params, work, S, hist, k0, nq, cols)
    else:
        mooney_rivlin_points(params, S, hist, k0, nq, cols)


@njit(cache=True, error_model="numpy")
def johnson_cook_points(params, dt, S, hist, k0, nq, cols):
    """Johnson-Cook at all of an element's points: the elastic predictor side by side; then
    the radial return of the points that yield, their Newton steps taken in turns (one step of
    each yielding point a round, rounds until all are done), so that the steps of different
    points, independent of one another, overlap in the processor (one point's steps, each
    waiting on the last, ran at about 150 ns a point: the return was a third of the pass)."""
    for q in range(len(cols)):
        a, qtr, jm = johnson_cook.trial(params, column9(S, F_NEW, q), column9(S, F_OLD, q),
                                        column6(S, SIGMA, q))
        put6(S, SIGMA, q, a)
        S[QTR * NQ + q] = qtr
        S[JM * NQ + q] = jm
    left = _newton_starts(params, dt, S, hist, k0, nq)
    per_rate = johnson_cook.rate_factor(params, dt)
    for _ in range(60):
        if left == 0:
            break
        for q in range(nq):
            if S[LANE_ON * NQ + q] != 0.0:
                done, state = johnson_cook.newton_step(params, per_rate, S[QTR * NQ + q],
                                                       hist[k0 + q, 0], S[LANE_THETA * NQ + q],
                                                       _lane(S, q))
                _put_lane(S, q, state)
                if done:
                    S[LANE_ON * NQ + q] = 0.0
                    left -= 1
    for q in range(nq):
        if S[LANE_THETA * NQ + q] >= 0.0:
            _plastic_point(params, dt, S, hist, k0 + q, q)


@njit(cache=True, error_model="numpy")
def _newton_starts(params, dt, S, hist, k0, nq):
    """Each point's yield check: an elastic one's history (plastic rate 0) and theta -1 into
    its lane, a yielding one's theta and Newton start; returns the yielding points' count."""
    n = 0
    for q in range(nq):
        k = k0 + q
        h = _history(hist, k)
        theta = johnson_cook.yield_softening(params, S[QTR * NQ + q], h)
        S[LANE_THETA * NQ + q] = theta
        S[LANE_ON * NQ + q] = 0.0
        if theta < 0.0:
            hist[k, 3] = 0.0
            continue
        _put_lane(S, q, johnson_cook.newton_start(params, S[QTR * NQ + q], h[0], h[4], theta,
                                                  h[3] * dt))
        S[LANE_ON * NQ + q] = 1.0
        n += 1
    return n


@njit(cache=True, inline="always")
def _history(hist, k):
    """Point k's Johnson-Cook history as a tuple (``johnson_cook.radial_return``'s h)."""
    return (hist[k, 0], hist[k, 1], hist[k, 2], hist[k, 3], hist[k, 4])


@njit(cache=True, error_model="numpy")
def _plastic_point(params, dt, S, hist, k, q):
    """A yielding point's new history and stress from the increment its Newton found."""
    h = _history(hist, k)
    d = S[LANE * NQ + q]
    hard = (S[(LANE + 3) * NQ + q], S[(LANE + 4) * NQ + q], S[(LANE + 5) * NQ + q])
    f, hn = johnson_cook.plastic_history(params, dt, S[QTR * NQ + q], S[JM * NQ + q], h, d,
                                         johnson_cook.hardening(params, h[0], d, hard))
    hist[k, 0] = hn[0]; hist[k, 1] = hn[1]; hist[k, 2] = hn[2]; hist[k, 3] = hn[3]
    hist[k, 4] = hn[4]
    put6(S, SIGMA, q, johnson_cook.scale_deviator(column6(S, SIGMA, q), f))


@njit(cache=True, inline="always")
def _lane(S, q):
    """The Newton state of point q (``johnson_cook.newton_start``) from its lane rows."""
    r = LANE * NQ + q
    return (S[r], S[r + NQ], S[r + 2 * NQ], (S[r + 3 * NQ], S[r + 4 * NQ], S[r + 5 * NQ]),
            (S[r + 6 * NQ], S[r + 7 * NQ], S[r + 8 * NQ]))


@njit(cache=True, inline="always")
def _put_lane(S, q, state):
    """Point q's Newton state into its lane rows."""
    r = LANE * NQ + q
    d, lo, hi, hard, log_rate = state
    S[r] = d; S[r + NQ] = lo; S[r + 2 * NQ] = hi
    S[r + 3 * NQ] = hard[0]; S[r + 4 * NQ] = hard[1]; S[r + 5 * NQ] = hard[2]
    S[r + 6 * NQ] = log_rate[0]; S[r + 7 * NQ] = log_rate[1]; S[r + 8 * NQ] = log_rate[2]


@njit(cache=True, error_model="numpy")
def prony_points(params, fac, S, hist, k0, nq, cols):
    """Prony at all of an element's points (module docstring); ``fac`` = ``prony.step_factors``."""
    for q in range(nq):
        for m in range(9):
            S[(FRAME + m) * NQ + q] = hist[k0 + q, 1 + m]
    for q in range(len(cols)):
        s, r, cf, diss0, jm = prony.predictor(params, fac, column9(S, F_NEW, q),
                                              column9(S, F_OLD, q), column6(S, SIGMA, q),
                                              column9(S, FRAME, q))
        put6(S, SIGMA, q, s)
        put6(S, CF, q, cf)
        put9(S, FRAME, q, prony.frame_offset(r))
        S[QTR * NQ + q] = diss0
        S[JM * NQ + q] = jm
    n = int(params[3])
    for q in range(nq):
        h = hist[k0 + q]
        diss, d = prony.branches(h, n, fac, column6(S, CF, q))
        h[0] += S[JM * NQ + q] * max(S[QTR * NQ + q] + diss, 0.0)
        for m in range(9):
            h[1 + m] = S[(FRAME + m) * NQ + q]
        put6(S, CF, q, d)
    for q in range(len(cols)):
        put6(S, SIGMA, q, prony.relaxed(column6(S, SIGMA, q), prony.frame(column9(S, FRAME, q)),
                                       column6(S, CF, q)))


@njit(cache=True, error_model="numpy")
def mooney_rivlin_points(params, S, hist, k0, nq, cols):
    """Mooney-Rivlin at all of an element's points: the stress side by side with J^(-2/3) from
    ``mooney_rivlin.inverse_cube_root_squared``; a point with J outside its range
    (``CUBE_ROOT_RANGE``) is done again one at a time with pow (NaN stress where J <= 0)."""
    for q in range(len(cols)):
        f = column9(S, F_NEW, q)
        J = det9(f)
        a, w = mooney_rivlin.stress(params, f, J, mooney_rivlin.inverse_cube_root_squared(J))
        put6(S, SIGMA, q, a)
        S[QTR * NQ + q] = w
        S[JM * NQ + q] = J
    lo, hi = mooney_rivlin.CUBE_ROOT_RANGE
    for q in range(nq):
        J = S[JM * NQ + q]
        if not lo <= J <= hi:
            a, w = mooney_rivlin.point_stress(params, column9(S, F_NEW, q))
            put6(S, SIGMA, q, a)
            S[QTR * NQ + q] = w
        hist[k0 + q, 0] = S[QTR * NQ + q]
