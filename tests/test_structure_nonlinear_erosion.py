"""Element erosion (issue 4, sec. 2 last item, sec. 4): an eroded element removes exactly its
mass from the dynamics and its faces from the contact surface; the kinetic energy it carried
is booked as an erosion loss; a polycarbonate bar torn apart keeps its energy balance."""
import numpy as np
import pytest
from helpers import box_mesh

from structure import build
from structure.failure.erosion import Erosion
from structure.materials.polycarbonate import PlasticKinematic

PC = PlasticKinematic.polycarbonate_cwiklak2024()


pytestmark = pytest.mark.usefixtures("one_thread")


def block(element, nx=3, ny=2):
    s, cs = build(box_mesh(nx, ny, 1, 3e-3, 2e-3, 1e-3), {"solid": PC}, element=element)
    return s, cs["solid"], Erosion(s, cs["solid"])


@pytest.mark.parametrize("element", ["hex1", "hex2"])
def test_eroded_element_removes_exactly_its_mass_and_faces(element):
    s, c, er = block(element)
    rng = np.random.default_rng(1)
    s.set_state(v=rng.normal(size=(s.n_nodes, 3)))
    m0, ke0 = s.node_mass.sum(), s.energies()["kinetic_J"]
    top0 = s.surface("z1")
    e = 1                                                  # bottom row, middle element
    m_e = PC.rho * s.mesh.hex_volumes()[e]
    er.erode([e])
    assert abs((m0 - s.node_mass.sum()) / m_e - 1) < 1e-12
    assert abs((m0 - s.mass.sum() / 3) / m_e - 1) < 1e-12
    assert abs(er.eroded_mass / m_e - 1) < 1e-12
    assert abs((ke0 - s.energies()["kinetic_J"]) - er.kinetic_loss) < 1e-12 * ke0
    # contact surface: exactly the eroded element's top faces are gone
    top = er.surface("z1")
    own = np.all(np.isin(top0, c.conn[e]), axis=1)
    per_face = 1 if element == "hex1" else 4
    assert own.sum() == per_face and len(top) == len(top0) - per_face
    assert {tuple(f) for f in top} == {tuple(f) for f in top0[~own]}
    # newly exposed faces: the 3 faces shared with live neighbours (left, right, behind),
    # oriented out of the live element, i.e. towards the hole
    ex = er.exposed_faces()
    assert len(ex) == 3 * per_face
    X = s.X
    nrm = np.cross(X[ex[:, 2]] - X[ex[:, 0]], X[ex[:, 3]] - X[ex[:, 1]])
    hole = s.mesh.points[s.mesh.hexes[e]].mean(axis=0)
    assert np.all(np.einsum("ij,ij->i", nrm, hole - X[ex].mean(axis=1)) > 0)
    assert np.all(np.isin(ex, c.conn[e]).all(axis=1))     # they lie on the hole's walls
    assert len(er.surface("z1", include_exposed=True)) == len(top) + len(ex)
    assert c.alive[e] == 0 and np.all(c.sigma[e * c.n_qp:(e + 1) * c.n_qp] == 0)


@pytest.mark.parametrize("element", ["hex1", "hex2"])
def test_orphan_nodes_get_zero_mass_and_stay_frozen(element):
    """Eroding the whole bottom row leaves its outer nodes with no element: mass exactly 0,
    velocity 0, and they do not move while the rest of the block keeps going."""
    s, _, er = block(element)
    s.set_state(v=np.tile([1.0, 2.0, -3.0], (s.n_nodes, 1)))
    ke0 = s.energies()["kinetic_J"]
    er.erode([0, 1, 2])
    orphan = np.where(s.node_mass == 0)[0]
    assert len(orphan) == (4 * 2 if element == "hex1" else 7 * 2 * 3)   # rows with y < ly/2
    assert np.all(s.X[orphan, 1] < 1e-3 - 1e-12)          # all on the eroded side
    assert np.all(s.minv.reshape(-1, 3)[orphan] == 0) and np.all(s.v[orphan] == 0)
    assert abs(s.node_mass.sum() - 0.5 * PC.rho * 6e-9) < 1e-12 * PC.rho * 6e-9
    assert abs(s.energies()["kinetic_J"] - 0.5 * ke0) < 1e-12 * ke0   # uniform v: half gone
    u0 = s.u[orphan].copy()
    for _ in range(20):
        s.step(s.stable_dt())
    assert np.all(s.u[orphan] == u0) and np.isfinite(s.u).all()


def test_polycarbonate_bar_tears_and_erodes_with_energy_balance():
    """A free polycarbonate bar (Hex1, 12 x 1 x 1 mm) given its first longitudinal mode shape
    v_x = -v0 cos(pi x / L), v0 = 120 m/s, yields at the centre, reaches its failure strain
    there and the failed elements erode. No external work, so kinetic + internal + erosion
    losses (kinetic + internal) stays at the initial kinetic energy (1 %, measured 0.7 %;
    step at half the stable one), and plastic work is never negative. The same balance is the
    Structure's own account, kinetic_J + internal_J (stored) + dissipated_J (plastic work of
    the live elements + erosion losses, booked through remove_mass / add_energy_loss)."""
    L = 12e-3
    s, cs = build(box_mesh(12, 1, 1, L, 1e-3, 1e-3), {"solid": PC}, element="hex1")
    c = cs["solid"]
    er = Erosion(s, c)
    v = np.zeros((s.n_nodes, 3))
    v[:, 0] = -120.0 * np.cos(np.pi * s.X[:, 0] / L)
    s.set_state(v=v)
    e0 = s.energies()["kinetic_J"]
    dt = 0.5 * s.stable_dt()
    worst, wp = 0.0, 0.0
    for _ in range(1000):
        s.step(dt)
        er.update()
        e = s.energies()
        total = e["kinetic_J"] + e["internal_J"] + e["dissipated_J"]    # stored + dissipated
        worst = max(worst, abs(total - e0) / e0)
        assert e["removed_kinetic_J"] == er.kinetic_loss and e["losses_J"] == er.internal_loss
        live_work = e["internal_J"] + e["contributor_dissipation_J"]       # = c.energy()
        assert abs(live_work - c.energy()) < 1e-9 * e0
        assert np.all(c.hist[:, 1] >= 0.0)
        wp_now = c.dissipation() + er.dissipation_loss
        assert wp_now >= wp - 1e-12 * e0
        wp = wp_now
    assert len(er.eroded) >= 1 and er.kinetic_loss > 0 and er.internal_loss > 0   # torn
    assert np.all(er.stations.cut(er.failed_points())[c.alive == 0])   # cut through
    assert worst < 0.01, worst
    assert abs(er.eroded_mass / (PC.rho * 1e-9 * len(er.eroded)) - 1) < 1e-12
    assert abs(s.node_mass.sum() / (PC.rho * 1e-9 * (12 - len(er.eroded))) - 1) < 1e-12
