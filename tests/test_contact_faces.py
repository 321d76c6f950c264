"""The contact loads a plate feels: consistent nodal loads on Hex2 and Hex1 faces (the tensor product
of [1, 4, 1]/6, or 1/4 each), the damper on the contact point's velocity with the same weights, the
gap to the true closest point at free rims, hole rims and folds (no force from a face's extended
plane), a flat surface of many faces acting as one plane, and a coarse eroding plate on which the
contact creates no energy."""
import numpy as np
from helpers import COARSE_PC_PLATE, box_mesh

from coupling.config import load_case
from coupling.contact import ContactSurface
from coupling.scheme import total_force
from coupling.face_triangles import triangulate
from coupling.fe_target import StructureTarget
from coupling.run import run_case
from structure import Structure
from structure.materials.linear_elastic import ElasticMaterial

D0 = 1e-3
L = 0.02                                                  # element edge [m]
ALUMINIUM = ElasticMaterial(70e9, 0.3, 2700.0)


def plate_target(element):
    """A 3 x 3 element, 4 mm plate; the contact surface of its top face (z = 4 mm) as the coupling
    builds it (``StructureTarget``)."""
    s = Structure(box_mesh(3, 3, 1, 3 * L, 3 * L, 0.004), {"solid": ALUMINIUM}, element=element)
    t = StructureTarget(s, face="z1")
    return t, ContactSurface(t.nodes, t.tris, D0)


def press_centre_face(t, surf, n=30, height=0.5 * D0, pv=None, node_v=None):
    """Particles on an n x n grid over the central element's top face, all at one height (a uniform
    pressure); returns the contact result."""
    g = L + (np.arange(n) + 0.5) / n * L
    xx, yy = np.meshgrid(g, g, indexing="ij")
    px = np.column_stack([xx.ravel(), yy.ravel(), np.full(n * n, 0.004 + height)])
    pv = np.zeros_like(px) if pv is None else pv
    return px, surf.penalty(px, pv, np.full(n * n, 1e-4), np.full(n * n, 1e6), 0.2, node_v)


def face_share(t, res, weight_1d):
    """(measured, consistent) share of the total normal force of every loaded node."""
    X = t.nodes
    fz = -res.node_force[:, 2]
    loaded = np.abs(fz) > 1e-12 * np.abs(fz).max()
    # the consistent share: the product of the 1-D weights at the node's place on the central face
    pos = np.rint((X[loaded, :2] - L) / L * (len(weight_1d) - 1)).astype(int)
    assert ((pos >= 0) & (pos < len(weight_1d))).all(), "a node off the pressed face is loaded"
    expect = weight_1d[pos[:, 0]] * weight_1d[pos[:, 1]]
    return fz[loaded] / fz.sum(), expect, loaded.sum()


def test_hex2_face_takes_the_consistent_loads():
    t, surf = plate_target("hex2")
    _, res = press_centre_face(t, surf)
    got, expect, n = face_share(t, res, np.array([1.0, 4.0, 1.0]) / 6.0)
    assert n == 9
    print("Hex2 shares x 36:", np.round(got * 36, 3))
    assert np.allclose(got, expect, rtol=0.02)      # corner 1/36, mid-edge 4/36, centre 16/36
    assert np.abs(res.particle_force.sum(axis=0) + res.node_force.sum(axis=0)).max() <= 1e-12 * np.abs(
        res.particle_force).sum()


def test_hex1_face_takes_a_quarter_at_each_corner():
    t, surf = plate_target("hex1")
    _, res = press_centre_face(t, surf)
    got, expect, n = face_share(t, res, np.array([0.5, 0.5]))
    assert n == 4
    assert np.allclose(got, expect, rtol=0.02)


def test_damper_takes_the_contact_points_velocity():
    """Only the face's centre node moves, and each particle moves with its contact point (v_q =
    N_centre(xi, eta) v_c): no relative velocity, so the damper is silent and the force is the
    spring's, k (d0 - g), the same as on a face at rest."""
    t, surf = plate_target("hex2")
    X = t.nodes
    centre = np.argmin(np.linalg.norm(X - [1.5 * L, 1.5 * L, 0.004], axis=1))
    node_v = np.zeros_like(X)
    node_v[centre] = [0.0, 0.0, 3.0]
    g = L + (np.arange(30) + 0.5) / 30 * L
    xi, eta = np.meshgrid(2 * (g - L) / L - 1, 2 * (g - L) / L - 1, indexing="ij")
    pv = np.zeros((900, 3))
    pv[:, 2] = 3.0 * ((1 - xi ** 2) * (1 - eta ** 2)).ravel()        # N_centre of the 9-node face
    _, moving = press_centre_face(t, surf, pv=pv, node_v=node_v)
    _, still = press_centre_face(t, surf)
    assert np.allclose(moving.particle_force, still.particle_force, rtol=1e-9, atol=0.0)
    assert np.allclose(still.particle_force[:, 2], 1e6 * 0.5 * D0)


def flat_surface(n=2, nodes_per_face=4):
    """An n x n grid of square faces of edge L in z = 0, outward +z, as bilinear quads."""
    g = np.linspace(0.0, n * L, n + 1)
    xx, yy = np.meshgrid(g, g, indexing="ij")
    nodes = np.column_stack([xx.ravel(), yy.ravel(), np.zeros(xx.size)])
    idx = np.arange((n + 1) ** 2).reshape(n + 1, n + 1)
    quads = np.column_stack([idx[:-1, :-1].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel(),
                             idx[:-1, 1:].ravel()])
    return nodes, quads


def one(surf, x, v=(0.0, 0.0, 0.0)):
    """The contact of one particle at x (stiffness 1e6 N/m, no damping)."""
    px = np.array([x], float)
    return surf.penalty(px, np.array([v], float), np.ones(1), np.full(1, 1e6), 0.0)


def test_free_rim_pushes_only_along_the_true_separation():
    nodes, quads = flat_surface()
    surf = ContactSurface(nodes, triangulate(quads)[0], D0)
    edge = 2 * L
    # beside the rim and below the extended plane, farther than d0 from the rim: no force
    res = one(surf, [edge + 1.2 * D0, L, -0.5 * D0])
    assert res.face[0] == -1 and not res.particle_force.any()
    # within d0 of the rim: pushed away from it along the true separation, by k (d0 - |e|)
    for x in ([edge + 0.5 * D0, 0.5 * L, -0.3 * D0], [edge + 0.4 * D0, L, 0.3 * D0]):   # edge, vertex
        res = one(surf, x)
        e = np.array(x) - [edge, x[1], 0.0]
        f = res.particle_force[0]
        assert np.allclose(f, 1e6 * (D0 - np.linalg.norm(e)) * e / np.linalg.norm(e), rtol=1e-9)
        assert np.allclose(res.node_force.sum(axis=0), -f, rtol=1e-12)


def test_hole_rim_no_force_from_the_walls_extended_plane():
    """The rim of an eroded hole: the live element's top face (z = 0, x < 0) and the wall the
    hole uncovered (x = 0, z in [-4 mm, 0], facing the hole at x > 0) share the rim edge."""
    top = np.array([[-L, 0, 0], [0, 0, 0], [0, L, 0], [-L, L, 0]], float)
    wall = np.array([[0, 0, -0.004], [0, L, -0.004]], float)
    nodes = np.vstack([top, wall])
    quads = np.array([[0, 1, 2, 3], [1, 4, 5, 2]])                 # top: +z; wall: +x
    surf = ContactSurface(nodes, triangulate(quads)[0], D0)
    assert np.allclose(surf.normals[[0, 2]], [0, 0, 1]) and np.allclose(surf.normals[[1, 3]], [1, 0, 0])
    # above the live face, 1.5 d0 up and 0.5 d0 behind the wall's plane: out of contact
    res = one(surf, [-0.5 * D0, L / 2, 1.5 * D0])
    assert res.face[0] == -1 and not res.particle_force.any()
    # in the hole beside the wall: pushed into the hole by the wall
    res = one(surf, [0.5 * D0, L / 2, -0.002])
    assert np.allclose(res.particle_force[0], [1e6 * 0.5 * D0, 0, 0], rtol=1e-9)
    # over the rim, diagonally out: along the separation from the rim edge (a rounded edge)
    res = one(surf, [0.3 * D0, L / 2, 0.4 * D0])
    assert np.allclose(res.particle_force[0], 1e6 * 0.5 * D0 * np.array([0.6, 0, 0.8]), rtol=1e-9)


def test_flat_surface_of_many_faces_acts_as_one_plane():
    nodes, quads = flat_surface(3)
    for faces in (quads, quads[:, [1, 2, 3, 0]]):             # both diagonals
        surf = ContactSurface(nodes, triangulate(faces)[0], D0)
        # across an interior edge, a diagonal and over an interior vertex, above and inside
        for z in (0.4 * D0, -0.4 * D0):
            for x, y in [(L + dx, 1.5 * L) for dx in np.linspace(-1e-3, 1e-3, 9)] + [(L, L), (1.5 * L, 1.5 * L)]:
                res = one(surf, [x, y, z])
                assert np.allclose(res.particle_force[0], [0, 0, 1e6 * (D0 - z)], rtol=1e-12, atol=1e-9)
                assert np.allclose(res.node_force.sum(axis=0), -res.particle_force[0], rtol=1e-12)


def test_valley_fold_pushes_a_penetrated_particle_out():
    """Two faces meeting at a concave fold (a valley seen from the bird): a particle just behind
    the fold line has its closest point on the fold for both faces; it is pushed out, straight up
    (the fold's pseudo-normal side), not along one face's normal."""
    s = 0.2                                                          # slope of the valley flanks
    nodes = np.array([[-L, 0, s * L], [0, 0, 0], [0, L, 0], [-L, L, s * L],
                      [L, 0, s * L], [L, L, s * L]], float)
    quads = np.array([[0, 1, 2, 3], [1, 4, 5, 2]])
    surf = ContactSurface(nodes, triangulate(quads)[0], D0)
    res = one(surf, [0.0, L / 2, -0.3 * D0])
    f = res.particle_force[0]
    assert np.allclose(f, [0, 0, 1e6 * 1.3 * D0], rtol=1e-9, atol=1e-9)


def test_contact_creates_no_energy_on_an_eroding_plate(tmp_path):
    """The coarse eroding PC plate of test_coupled_erosion: the contact's energy (springs and
    damper, the negative work of the contact on both sides) never falls below -1 % of the bird's
    kinetic energy, before or after the first elements erode (on a face's extended plane the
    particles beside a hole's walls took forces from faces 4-6 d0 away: -18 %)."""
    cfg, raw = load_case("cwiklak2024_pc_plate_50ms", COARSE_PC_PLATE + ["time.end=6e-5"])
    s = run_case(cfg, raw, tmp_path, progress=False)
    h = np.genfromtxt(tmp_path / "history.csv", delimiter=",", names=True)
    ke0 = h["kinetic_energy_J"][0]
    print(f"min contact energy {h['contact_energy_J'].min() / ke0:.2%} of the bird's kinetic energy")
    assert s["punctured"] is True
    assert h["contact_energy_J"].min() >= -0.01 * ke0


def test_total_force_is_numpys_row_sum_bit_for_bit():
    """The scheme's force totals (``total_force``) take the rows in numpy's order: the same bits
    as ``f.sum(axis=0)`` (so the force balance and impulse figures do not move), on forces of
    mixed signs and magnitudes where another order would round differently."""
    rng = np.random.default_rng(5)
    for n in (1, 7, 15872):
        f = rng.normal(size=(n, 3)) * 10.0 ** rng.uniform(-6, 6, size=(n, 1))
        np.testing.assert_array_equal(total_force(f), f.sum(axis=0))
    f = rng.normal(size=(20000, 3)) * 10.0 ** rng.uniform(-6, 6, size=(20000, 1))
    assert not np.array_equal(f[::-1].sum(axis=0), f.sum(axis=0))   # the order shows in the bits
