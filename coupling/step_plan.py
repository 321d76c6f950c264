"""The step plan of the partitioned scheme: how long a bird step is, given the target's step.

With the bird's stable step dt_b, the target's dt_s and r = dt_b / dt_s > 1, two plans keep both
sides within their stable steps:

    bird-led:    bird steps of dt_b,    n = ceil(r) equal substeps of dt_b / n (< dt_s);
    target-led:  bird steps of m dt_s,  m = floor(r) substeps of exactly dt_s.

The bird-led plan wastes a part of the target's step whenever r is not a whole number (r = 2.3:
three substeps of 0.77 dt_s); the target-led plan takes more, shorter bird steps. With c_b and
c_s the cost of one bird and one target step, their costs per unit of simulated time are

    bird-led:    (c_b + n c_s) / dt_b,      target-led:    (c_b + m c_s) / (m dt_s),

and ``bird_step`` takes the cheaper. The costs are estimated from the model's sizes with the
per-item costs of ``BIRD_NS`` and ``TARGET_NS`` (nanoseconds on two threads of the development
machine, measured with the README's benchmarks, docs/performance.md), never from timings of the
run itself: the plan, and with it every result, depends on the model only, not on the machine
or its load. Only the choice near a tie depends on their accuracy, where both plans cost about
the same. A fixed step (``time.dt``) is never changed.
"""
from __future__ import annotations

import math

# one bird step: per pair evaluation of the SPH sums (bench_sph_rigid_wall.py: 48-50 M pairs/s)
BIRD_NS = {"pair": 20.0}
# one target step: per DOF (the two step kernels), per stored 3 x 3 block of the linear
# stiffness (its upper triangle, each block used twice: bench_block_matvec.py gave the product
# 1.36x faster than over all the blocks at 4.3 ns each, so 2 x 4.3 / 1.36 = 6 ns a stored
# block; 32-bit indices and no scatter table since made it 1.21-1.24x faster on two threads:
# 4.8 ns), per quadrature point of a matrix-free elastic region and of
# a nonlinear region by material (bench_large_deformation.py), per branch and DOF of a
# small-strain Prony region (its recursion: 0.3 ms for 17 x 21 285 on one thread, 0.8 ns, about
# half on two); "other" for any other model
TARGET_NS = {"dof": 5.0, "block": 4.8, "matrix_free_point": 42.0, "branch_dof": 0.5, "JohnsonCook": 90.0,
             "Prony": 180.0, "MooneyRivlin": 115.0, "PlasticKinematic": 170.0, "other": 400.0}


def bird_step(dt_bird: float, dt_target: float, bird_ns: float, target_ns: float) -> float:
    """The bird step of the cheaper plan (module docstring): ``dt_bird`` or a whole number of
    ``dt_target`` [s]; ``bird_ns`` and ``target_ns`` the estimated costs of one step of each."""
    r = dt_bird / dt_target
    if not math.isfinite(r) or r < 1.0:
        return dt_bird
    n, m = math.ceil(r * (1 - 1e-12)), math.floor(r * (1 + 1e-12))
    if m == n:
        return dt_bird
    bird_led = (bird_ns + n * target_ns) / dt_bird
    target_led = (bird_ns + m * target_ns) / (m * dt_target)
    return m * dt_target if target_led < bird_led else dt_bird


def bird_cost(pairs: int) -> float:
    """The estimated cost [ns] of a bird step that evaluates ``pairs`` particle pairs."""
    return BIRD_NS["pair"] * pairs


def target_cost(counts: dict) -> float:
    """The estimated cost [ns] of a target step from its counts (``Target.step_counts``: keys
    of ``TARGET_NS``, a material's class name for the points of its nonlinear regions)."""
    return sum(TARGET_NS.get(k, TARGET_NS["other"]) * v for k, v in counts.items())
