"""Isotropic linear elasticity (Hooke's law), the material of the explicit elastic structure.

    sigma = lambda tr(eps) I + 2 mu eps,   lambda = E nu / ((1 + nu)(1 - 2 nu)),
    mu = E / (2 (1 + nu))

assembled by scikit-fem (``skfem.models.elasticity.linear_elasticity``). The dilatational wave
speed c_d = sqrt((lambda + 2 mu) / rho) bounds the element time step; the bar speed is
sqrt(E / rho). Library values from the studies ([Pernas2020], [Zhou2019], [Cwiklak2022],
[Cwiklak2024]); the values they leave out are assumptions, listed in ``docs/cases.md``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from meshes.validation import number


@dataclass(frozen=True)
class ElasticMaterial:
    """Linear elastic material: E [Pa], nu [-], rho [kg/m^3]."""
    E: float
    nu: float
    rho: float
    name: str = "elastic"

    def __post_init__(self):
        own = f"material '{self.name}'"
        number(f"{own}.E", self.E, "Pa", "a positive Young's modulus", lambda v: v > 0)
        number(f"{own}.rho", self.rho, "kg/m^3", "a positive density", lambda v: v > 0)
        number(f"{own}.nu", self.nu, "(-)", "a Poisson ratio in (-1, 0.5)", lambda v: -1.0 < v < 0.5)

    @property
    def lame(self) -> tuple[float, float]:
        lam = self.E * self.nu / ((1 + self.nu) * (1 - 2 * self.nu))
        return lam, self.E / (2 * (1 + self.nu))

    def dilatational_modulus(self) -> float:
        lam, mu = self.lame
        return lam + 2 * mu

    def wave_speed(self) -> float:
        """Dilatational wave speed [m/s]."""
        return math.sqrt(self.dilatational_modulus() / self.rho)

    def bar_speed(self) -> float:
        """Longitudinal bar wave speed sqrt(E / rho) [m/s]."""
        return math.sqrt(self.E / self.rho)

    def replace(self, **kw) -> "ElasticMaterial":
        d = dict(E=self.E, nu=self.nu, rho=self.rho, name=self.name)
        d.update(kw)
        return ElasticMaterial(**d)


MATERIALS = {
    "al6060_t66": ElasticMaterial(70.6e9, 0.28, 2500.0, "al6060_t66"),   # [Pernas2020]
    "steel": ElasticMaterial(210e9, 0.30, 7850.0, "steel"),              # [Pernas2020]
    "al2024_t3": ElasticMaterial(73.1e9, 0.33, 2780.0, "al2024_t3"),     # [Zhou2019] assumed
    "glass": ElasticMaterial(71.7e9, 0.21, 2440.0, "glass"),             # [Zhou2019]
    # TPU at its assumed glassy shear modulus G0 = 1 GPa, nu = 0.485 (elastic stand-in for the
    # Prony model of issue 4) [Zhou2019]
    "tpu": ElasticMaterial(2 * 1.0e9 * 1.485, 0.485, 1070.0, "tpu"),
    # gasket rubber, small-strain Mooney-Rivlin G = 2 (C10 + C01) = 1.72 MPa, nu = 0.49
    # (nearly incompressible stand-in) [Zhou2019]
    "rubber_gasket": ElasticMaterial(2 * 1.72e6 * 1.49, 0.49, 1060.0, "rubber_gasket"),
    "polycarbonate": ElasticMaterial(3.2e9, 0.35, 1190.0, "polycarbonate"),  # [Cwiklak2024]
}


def get_material(name_or_material) -> ElasticMaterial:
    """A library material by name, or the material itself."""
    if isinstance(name_or_material, str):
        if name_or_material not in MATERIALS:
            raise ValueError(f"material '{name_or_material}': unknown, expected one of "
                             f"{sorted(MATERIALS)} or an ElasticMaterial(E [Pa], nu, "
                             "rho [kg/m^3])")
        return MATERIALS[name_or_material]
    return name_or_material
