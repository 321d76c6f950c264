"""The cell list finds every pair within the kernel support, and only those, for a compact block
and for a bird spread into a thin, wide sheet with scattered splash (where a dense cell array
over the bounding box would hold millions of empty cells)."""
import numpy as np
import pytest
from scipy.spatial import cKDTree

from projectile.eos import Polynomial
from projectile.neighbours import cell_sort, half_lists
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
    largest = half_lists(x, start, dense, cc, nx, ny, nz, 2, 2, rc, 0.6 * rc, 4, room[:, :cap], count, inner)
    assert largest == count.max() > cap
    assert np.all(room[:, cap] == -7)


def test_verlet_lists_stay_complete_between_rebuilds():
    """A jittered lattice block with random velocities of 20 m/s: at every
    step the pairs computed equal the brute-force count, the lists are renewed only when the
    particles have moved towards each other by the skin, and between renewals the particle order
    does not change."""
    rng = np.random.default_rng(11)
    g = (np.arange(12) + 0.5) * DX
    x = np.array(np.meshgrid(g, g, g, indexing="ij")).reshape(3, -1).T + rng.normal(0, 0.05 * DX, (1728, 3))
    st = ParticleState(x=x, v=rng.normal(0, 20.0, (1728, 3)), m=np.full(1728, 1000.0 * DX ** 3),
                       rho=np.full(1728, 1000.0))
    s = SPHSolver(st, Polynomial.linear(1000.0, 2.25e9), Fluid(1e-3), Numerics(), DX, lost_radius=10.0)
    steps = 0
    for _ in range(60):
        ids = st.ids.copy()
        rebuilds = s.rebuilds
        dt = s.stable_dt()
        s.drift(dt)
        s.kick(dt)
        steps += 1
        brute = 2 * len(cKDTree(st.x).query_pairs(2.0 * s.h * (1 - 1e-12)))
        assert s.pairs == brute
        if s.rebuilds == rebuilds:
            assert np.array_equal(st.ids, ids)
    print(f"{s.rebuilds} list renewals in {steps} steps")
    assert 2 < s.rebuilds < steps        # renewed, but not at every step
