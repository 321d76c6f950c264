"""Through-thickness failure and the regularised failure strain (issue 13, items 3 and 4): a
plate strip bent until its outer fibres fail keeps its elements, the same strip stretched until
its mid-surface fails loses them; a failed point carries only a compressive pressure; the
failure strain scales with the in-plane element size by the crack-band law."""
import numpy as np
import pytest
from helpers import box_mesh

from structure import build
from structure.failure.erosion import Erosion
from structure.failure.regularisation import failure_strain
from structure.materials.polycarbonate import FAILED, FAILURE_STRAIN, PlasticKinematic, update

PC = PlasticKinematic.polycarbonate_cwiklak2024()
L, W, T = 12e-3, 2e-3, 0.5e-3                    # strip, one Hex2 element through T

pytestmark = pytest.mark.usefixtures("one_thread")


def strip(material=PC, n=3):
    """The strip in n elements along its length."""
    s, cs = build(box_mesh(n, 1, 1, L, W, T), {"solid": material}, element="hex2")
    return s, cs["solid"], Erosion(s, cs["solid"])


def load(s, c, er, field, steps=200, dt=1e-7):
    """Drive the strip through displacement fields ``field(k)`` (n_nodes, 3), k = 1 .. steps,
    applying the erosion rule after each."""
    f = np.zeros(3 * s.n_nodes)
    for k in range(1, steps + 1):
        c.add_force(field(k / steps).ravel(), None, dt, f)
        er.update()


def layer_of_points(c, s):
    """(ne, nq) height of each quadrature point above the mid-surface over T/2."""
    b = s.disc.region_basis(c.elements, vector=False)
    z = np.asarray(b.global_coordinates())[2]
    return (z - T / 2) / (T / 2)


def test_bending_that_fails_the_outer_fibres_keeps_the_element():
    """Pure bending onto an arc of curvature kappa (fibre at height z' above the mid-surface:
    x -> (R - z') sin(x / R), stretch 1 - kappa z'), to an outer-layer strain of 3.5 x the
    failure strain at the Gauss layers (z' = +-0.387 T): the two outer layers (18 of 27
    points, which the old half-of-the-points rule eroded) fail, the mid-surface does not, and
    no element is removed (12 elements along the strip, so that the Hex2 field follows the
    arc)."""
    s, c, er = strip(n=12)
    X = s.X
    zp = X[:, 2] - T / 2

    def field(a):
        kappa = a * 3.5 * PC.failure_strain / (0.3873 * T)
        R = 1.0 / kappa
        th = X[:, 0] / R
        x = np.column_stack([(R - zp) * np.sin(th), X[:, 1], R - (R - zp) * np.cos(th)])
        return x - X

    load(s, c, er, field)
    failed = er.failed_points()
    zeta = layer_of_points(c, s)
    assert failed[np.abs(zeta) > 0.5].all() and not failed[np.abs(zeta) < 0.5].any()
    assert failed.mean() > 0.5                 # the old rule (half of the points) would erode
    assert len(er.eroded) == 0 and np.all(c.alive == 1)


def test_membrane_stretch_that_fails_the_mid_surface_removes_the_element():
    s, c, er = strip()
    X = s.X

    def field(a):
        u = np.zeros_like(X)
        u[:, 0] = a * 0.12 * X[:, 0]    # uniaxial strain: eps_p,eq about 2/3 of it
        return u

    load(s, c, er, field)
    assert len(er.eroded) == 3 and np.all(c.alive == 0)


def test_a_failed_point_keeps_only_a_compressive_pressure():
    """Uniaxial stretch to failure, then further stretch (no tension, no deviator), then a
    volumetric compression (a pressure K tr(D dt), no deviator)."""
    p = PC.params()
    K = PC.bulk_modulus()
    sigma, hist = np.zeros(6), np.zeros(PC.n_history)
    F_old = np.eye(3)
    for k in range(1, 80):
        F_new = np.diag([1 + 1e-3 * k, 1 - 0.35e-3 * k, 1 - 0.35e-3 * k])
        update(p, F_new, F_old, 1e-7, sigma, hist)
        F_old = F_new
    assert hist[FAILED] == 1.0 and np.all(sigma == 0.0)     # failed in tension: no stress
    F_new = F_old @ np.diag([0.99, 0.99, 0.99])              # compress by 3 % in volume
    update(p, F_new, F_old, 1e-7, sigma, hist)
    mean = sigma[:3].mean()
    assert mean < 0 and np.allclose(sigma[:3], mean) and np.all(sigma[3:] == 0)
    assert abs(mean / (K * 3 * np.log(0.99)) - 1) < 0.02


def test_failure_strain_follows_the_crack_band_law_of_the_element_size():
    """failure_size = 4 mm on a strip of 4 x 2 mm in-plane elements (in-plane size
    sqrt(8) mm): every point gets eps_loc + (eps_ref - eps_loc) h_ref / h; the stations find
    the 0.5 mm thickness along z."""
    mat = PlasticKinematic.polycarbonate_cwiklak2024(failure_size=4e-3, localisation_strain=0.005)
    s, c, er = strip(mat)
    h = np.sqrt(4e-3 * 2e-3)
    assert np.allclose(er.stations.thickness, T) and np.allclose(er.stations.in_plane_size, h)
    expected = 0.005 + 0.02 * 4e-3 / h
    assert np.allclose(c.hist[:, FAILURE_STRAIN], expected)
    assert np.allclose(er.failure_strains, failure_strain(0.025, 0.005, 4e-3, h))
    # the points fail at that plastic strain, not at the card's 0.025: ramp a stretch past
    # failure in 400 steps (3e-4 of strain each); a failed point's eps_p stays where it failed
    for material, at in ((mat, expected), (PC, 0.025)):
        s, c, er = strip(material)
        X = s.X
        load(s, c, er, lambda a: np.outer(a * 0.12 * X[:, 0], [1, 0, 0]), steps=400)
        assert np.all(c.alive == 0)
        assert np.all(c.hist[:, 0] >= at) and np.all(c.hist[:, 0] < at + 5e-4)
