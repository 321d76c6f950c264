"""The cell list finds every pair within the kernel support, and only those, for a compact block
and for a bird spread into a thin, wide sheet with scattered splash (where a dense cell array
over the bounding box would hold millions of empty cells)."""
import numpy as np
import pytest
from scipy.spatial import cKDTree

from projectile.eos import Polynomial
from projectile.neighbours import cell_sort, half_lists
from projectile.renewal import spread
from projectile.solver import Numerics, SPHSolver
from projectile.state import ParticleState
from projectile.strength import Fluid

DX = 0.004


def cloud(kind):
    rng = np.random.default_rng(7)
    if kind == "block":
        return rng.random((3000, 3)) * 0.06
    sheet = np.column_stack([rng.uniform(-0.8, 0.8, (3000, 2)), rng.uniform(0, 0.006, 3000)])
    splash = rng.uniform(-0.8, 0.8, (200, 3)) * [1.0, 1.0, 0.25]
    return np.vstack([sheet, splash, rng.random((500, 3)) * 0.03])


@pytest.mark.parametrize("kind", ["block", "sheet"])
def test_pair_count_equals_brute_force(kind):
    x = cloud(kind)
    st = ParticleState(x=x.copy(), v=np.zeros_like(x), m=np.full(len(x), 1e-3),
                       rho=np.full(len(x), 1000.0))
    s = SPHSolver(st, Polynomial.linear(1000.0, 2.25e9), Fluid(1e-3), Numerics(), DX,
                  lost_radius=10.0)
    brute = 2 * len(cKDTree(x).query_pairs(2.0 * s.h * (1 - 1e-12)))
    assert s.pairs == brute
    perm, start, cc, nx, ny, nz, _, dense = cell_sort(st.x, s.cell, 50_000_000)
    assert dense == (kind == "block")       # the sheet's bounding box is mostly empty cells
    assert len(start) == (nx * ny * nz if dense else ny * nz) + 1 and start[-1] == len(x)
    assert np.all(np.diff(cc[:, 0] + nx * (cc[:, 1] + ny * cc[:, 2])) >= 0)   # sorted by cell
    print(f"{kind}: {s.pairs} ordered pairs, grid {nx} x {ny} x {nz} = {nx * ny * nz} cells "
          f"in {ny * nz} rows")


@pytest.mark.parametrize("kind", ["block", "sheet"])
def test_half_lists_hold_each_pair_once_inner_ones_first(kind):
    """Right after a build each pair within the list reach rc appears once, in the list of its
    lower index, and the first ``inner`` entries of a list are those closer than 2h - skin."""
    x = cloud(kind)
    st = ParticleState(x=x.copy(), v=np.zeros_like(x), m=np.full(len(x), 1e-3), rho=np.full(len(x), 1000.0))
    s = SPHSolver(st, Polynomial.linear(1000.0, 2.25e9), Fluid(1e-3), Numerics(), DX, lost_radius=10.0)
    expected = {tuple(p) for p in cKDTree(st.x).query_pairs(s.rc * (1 - 1e-12))}
    listed = set()
    r_in = 2.0 * s.h - s.skin
    for i in range(st.n):
        js = s._lists[i, :s._count[i]]
        assert np.all(js > i)
        d = np.linalg.norm(st.x[js] - st.x[i], axis=1)
        ni = s._inner[i]
        assert np.all(d[:ni] < r_in) and np.all(d[ni:] >= r_in)
        listed.update((i, int(j)) for j in js)
    assert listed == expected


def test_overflowing_half_lists_write_nothing_past_their_rows():
    """Lists too short for the pairs report the largest count and leave the memory after each
    row alone (a sentinel column behind them), so that the caller can enlarge them."""
    x = cloud("block")
    rc = 3.0 * DX
    perm, start, cc, nx, ny, nz, _, dense = cell_sort(x, np.full(3, 0.5 * rc), 50_000_000)
    x = x[perm]
    cap = 4
    room = np.full((len(x), cap + 1), -7, np.int32)
    count, inner = np.zeros(len(x), np.int64), np.zeros(len(x), np.int64)
    largest = half_lists(x, (start, dense, cc, nx, ny, nz), (2, 2), (rc, 0.6 * rc), 4, room[:, :cap], count, inner)
    assert largest == count.max() > cap
    assert np.all(room[:, cap] == -7)


def test_half_lists_of_exactly_their_capacity_are_complete():
    """Lists whose longest count equals their capacity hold every pair (a full list's last entry
    was once overwritten by a later rejected candidate)."""
    x = cloud("block")
    rc = 3.0 * DX
    perm, start, cc, nx, ny, nz, _, dense = cell_sort(x, np.full(3, 0.5 * rc), 50_000_000)
    x = x[perm]
    count, inner = np.zeros(len(x), np.int64), np.zeros(len(x), np.int64)
    probe = np.zeros((len(x), 1), np.int32)
    cap = half_lists(x, (start, dense, cc, nx, ny, nz), (2, 2), (rc, 0.6 * rc), 4, probe, count, inner)
    lists = np.zeros((len(x), cap), np.int32)
    assert half_lists(x, (start, dense, cc, nx, ny, nz), (2, 2), (rc, 0.6 * rc), 4, lists, count, inner) == cap
    listed = {(i, int(j)) for i in range(len(x)) for j in lists[i, :count[i]]}
    assert listed == {tuple(p) for p in cKDTree(x).query_pairs(rc * (1 - 1e-12))}


def fresh_rates(st, s):
    """drho, a, de in original order from lists built afresh at the state ``st`` of solver ``s``
    (no external force)."""
    twin = ParticleState(**{k: np.array(getattr(st, k)) for k in ("x", "v", "m", "rho", "e", "s", "ids")})
    ref = SPHSolver(twin, Polynomial.linear(1000.0, 2.25e9), Fluid(1e-3), s.num, DX, lost_radius=10.0)
    return [ref.state.by_id(k) for k in ("drho", "a", "de")]


def test_verlet_lists_give_the_rates_of_fresh_lists_at_every_step():
    """A jittered lattice block with random velocities of 40 m/s: at every step each pair within
    2h is in the kept lists (the renewal test is exact) and the rates (drho/dt, a, de/dt) equal
    those from lists built afresh at that state (to the rounding of the single-precision pair
    terms, whose sums depend on the order: 1e-7 of the largest rate); the lists are renewed, but
    not at every step, and between renewals the particle order does not change."""
    rng = np.random.default_rng(11)
    g = (np.arange(12) + 0.5) * DX
    x = np.array(np.meshgrid(g, g, g, indexing="ij")).reshape(3, -1).T + rng.normal(0, 0.05 * DX, (1728, 3))
    st = ParticleState(x=x, v=rng.normal(0, 40.0, (1728, 3)), m=np.full(1728, 1000.0 * DX ** 3),
                       rho=np.full(1728, 1000.0))
    s = SPHSolver(st, Polynomial.linear(1000.0, 2.25e9), Fluid(1e-3), Numerics(), DX, lost_radius=10.0)
    steps = 60
    for _ in range(steps):
        ids = st.ids.copy()
        rebuilds = s.rebuilds
        dt = s.stable_dt()
        s.drift(dt)
        want = fresh_rates(st, s)           # at the drifted positions and predicted velocities
        s.kick(dt)
        listed = {(i, int(j)) for i in range(st.n) for j in s._lists[i, :s._count[i]]}
        assert {tuple(p) for p in cKDTree(st.x).query_pairs(2.0 * s.h)} <= listed
        for got, want in zip([st.by_id(k) for k in ("drho", "a", "de")], want):
            assert np.abs(got - want).max() <= 1e-6 * np.abs(want).max()
        if s.rebuilds == rebuilds:
            assert np.array_equal(st.ids, ids)
    print(f"{s.rebuilds} list renewals in {steps} steps")
    assert 2 < s.rebuilds < steps        # renewed, but not at every step


def test_a_rigidly_turning_block_keeps_its_lists():
    """A block turning as a rigid body (rim speed 20 m/s) moves its particles apart by far more
    than the skin, so the global bound alone would renew its lists, but no two particles come
    closer: the exact test keeps the lists of the first build."""
    g = (np.arange(12) - 5.5) * DX
    x = np.array(np.meshgrid(g, g, g, indexing="ij")).reshape(3, -1).T
    omega = 20.0 / np.abs(x).max()
    v = omega * np.column_stack([-x[:, 1], x[:, 0], np.zeros(len(x))])
    st = ParticleState(x=x.copy(), v=v, m=np.full(len(x), 1000.0 * DX ** 3), rho=np.full(len(x), 1000.0))
    s = SPHSolver(st, Polynomial.linear(1000.0, 2.25e9), Fluid(1e-3), Numerics(), DX, lost_radius=10.0)
    for _ in range(150):
        dt = s.stable_dt()
        s.drift(dt)
        s.kick(dt)
    assert 2.0 * spread(st.x, s._x_ref) > 2.0 * s.skin     # well past the global bound
    assert s.rebuilds == 1
