"""Particle generation: mass and density exact, count near the request, symmetric shapes."""
import numpy as np
import pytest

from projectile.particles import BirdGeometry, generate, shape_volume


@pytest.mark.parametrize("shape", ["capsule", "cylinder", "sphere"])
def test_mass_density_and_count(shape):
    g = BirdGeometry(shape=shape, mass=0.357, density=1010.0, diameter=0.0565, length=0.16, count=3000)
    pts, info = generate(g)
    n = len(pts)
    assert abs(n - 3000) / 3000 < 0.05  # a lattice symmetric about the axis grows by whole rings
    assert info["particles"] == n
    assert info["particle_mass_kg"] * n == pytest.approx(0.357, rel=1e-14)
    # the lattice number density is exactly rho0 / m
    assert info["spacing_m"] ** 3 * 1010.0 == pytest.approx(info["particle_mass_kg"], rel=1e-12)
    # the lattice had to be stretched by under 3 % to carry exactly rho0 / m particles per volume
    assert abs(info["lattice_scale"] - 1.0) < 0.03
    assert np.allclose(pts[:, :2].mean(axis=0), 0.0, atol=1e-12)  # symmetric about the axis
    assert pts[:, 2].min() == pytest.approx(0.5 * info["spacing_m"])


def test_fit_length_keeps_the_diameter():
    g = BirdGeometry(mass=1.81, density=950.0, diameter=0.106, length=0.212, count=2000, fit="length")
    _, info = generate(g)
    assert info["diameter_m"] == pytest.approx(0.106, rel=0.03)
    assert shape_volume("capsule", 0.106, info["length_m"] / info["lattice_scale"]) * 950 == pytest.approx(1.81)


def test_fit_density_keeps_the_dimensions_of_the_weighed_bird():
    """[Zhou2019]'s gelatine as weighed: D 25 mm x L 50 mm, 26.2 g: the bird keeps its nominal
    size and takes rho0 = M / V = 1067 kg/m^3 (the EOS card's 968 would need L = 55.6 mm)."""
    g = BirdGeometry(shape="cylinder", mass=0.0262, density=968.0, diameter=0.025, length=0.05,
                     count=1500, fit="density")
    assert g.density == pytest.approx(0.0262 / shape_volume("cylinder", 0.025, 0.05), rel=1e-14)
    assert g.density == pytest.approx(1067.5, abs=0.1)
    pts, info = generate(g)
    assert info["particle_mass_kg"] * len(pts) == pytest.approx(0.0262, rel=1e-14)
    assert info["spacing_m"] ** 3 * g.density == pytest.approx(info["particle_mass_kg"], rel=1e-12)
    assert info["diameter_m"] == pytest.approx(0.025, rel=0.03)
    assert info["length_m"] == pytest.approx(0.05, rel=0.03)


def test_spacing_request():
    g = BirdGeometry(mass=1.0, density=950.0, diameter=0.097, length=0.19, spacing=0.006)
    pts, info = generate(g)
    assert info["spacing_m"] == pytest.approx(0.006, rel=0.05)


@pytest.mark.parametrize("kw,field", [
    (dict(mass=-1.0), "projectile.mass"), (dict(density=0.0), "projectile.density"),
    (dict(diameter=0.0), "projectile.diameter"), (dict(count=0), "projectile.spacing"),
    (dict(count=100, spacing=0.01), "projectile.count"), (dict(shape="duck"), "projectile.shape"),
])
def test_bad_geometry_names_the_field(kw, field):
    args = dict(mass=1.0, density=950.0, diameter=0.1, length=0.2, count=1000) | kw
    with pytest.raises(ValueError, match=field.replace(".", r"\.")):
        BirdGeometry(**args)
