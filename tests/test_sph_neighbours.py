"""The cell list finds every pair within the kernel support, and only those, for a compact block
and for a bird spread into a thin, wide sheet with scattered splash (where a dense cell array
over the bounding box would hold millions of empty cells)."""
import numpy as np
import pytest
from scipy.spatial import cKDTree

from projectile.eos import Polynomial
from projectile.neighbours import cell_sort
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
