"""Particle generation for bird substitutes: capsule (cylinder with hemispherical caps),
flat-ended cylinder and sphere, on a simple cubic lattice.

Mass and density are honoured exactly: every particle carries m = M / N and starts at rho0, so the
particle volume is V_p = M / (N rho0). The shape is first fitted to the volume M / rho0
(``fit = "length"`` keeps the diameter, which sets the steady force rho0 A u0^2, and solves for
the length; ``fit = "scale"`` scales diameter and length together; ``fit = "density"`` keeps both
dimensions and takes the bird's density from the weighed mass, rho0 = M / V, a bird as measured;
without ``fit`` the given mass must lie within 20 % of rho0 times the given shape's volume),
then the lattice spacing is chosen
so that the count is as near the request as the lattice allows, and the lattice is finally scaled
by (V_p / dx^3)^(1/3) (within a few per cent of one) so that its number density is exactly
rho0 / m. The effective diameter and length are reported.

Local frame: the axis is z, the nose at z = 0, the body in z > 0; the bird flies towards -z.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from meshes.validation import number, require

SHAPES = ("capsule", "cylinder", "sphere")
FITS = ("length", "scale", "density")
MIN_PARTICLES = 100          # about five particles across the diameter of an L/D = 2 bird
MASS_TOLERANCE = 0.2         # given mass against rho V of the given dimensions, without ``fit``


@dataclass(frozen=True)
class BirdGeometry:
    """Shape request. diameter, length [m]; mass [kg]; density [kg/m^3]; spacing [m] or count."""
    shape: str = "capsule"
    mass: float = 1.0
    density: float = 950.0
    diameter: float = 0.1
    length: float = 0.2
    count: int = 0
    spacing: float = 0.0
    fit: str = ""

    def __post_init__(self):
        require("projectile.shape", self.shape in SHAPES, self.shape, "", f"one of {list(SHAPES)}")
        require("projectile.fit", self.fit in FITS + ("",), self.fit, "", f"one of {list(FITS)}")
        for name, unit in (("mass", "kg"), ("density", "kg/m^3"), ("diameter", "m"), ("length", "m")):
            number(f"projectile.{name}", getattr(self, name), unit, "a positive value", lambda v: v > 0)
        number("projectile.count", self.count, "", "a positive whole particle count (or 0 with a "
               "projectile.spacing)", lambda v: v >= 0 and v.is_integer())
        require("projectile.count", not 0 < self.count < MIN_PARTICLES, self.count, "",
                f"at least {MIN_PARTICLES} particles (about five across the bird's diameter)")
        number("projectile.spacing", self.spacing, "m", "a positive spacing", lambda v: v >= 0)
        require("projectile.spacing", self.count > 0 or self.spacing > 0, self.spacing, "m",
                "a positive spacing (or a particle count in projectile.count)")
        if self.count > 0 and self.spacing > 0:
            raise ValueError("projectile.count / projectile.spacing: expected exactly one of a positive "
                             f"particle count or a positive spacing [m] (got {self.count}, {self.spacing})")
        require("projectile.density", 100.0 <= self.density <= 5000.0, self.density, "kg/m^3",
                "a bird-substitute density in kg/m^3 (100 to 5000; gelatine 950-1090), not g/cm^3")
        implied = self.mass / shape_volume(self.shape, self.diameter, self.length)
        if self.shape != "sphere" and not 1 / 3 <= implied / self.density <= 3:  # a sphere: d from m
            raise ValueError(f"projectile.mass = {self.mass!r} kg: with diameter {self.diameter} m and length "
                             f"{self.length} m it implies {implied:.3g} kg/m^3 against density {self.density} "
                             "kg/m^3, expected consistent SI units (kg, m, kg/m^3; grams or mm given?)")
        if self.fit == "density":            # the weighed bird: the given density gives way to M / V
            object.__setattr__(self, "density", implied)
        off = implied / self.density - 1
        if self.shape != "sphere" and not self.fit and abs(off) > MASS_TOLERANCE:
            raise ValueError(f"projectile.mass = {self.mass!r} kg: {off:+.0%} off the mass of the given diameter, "
                             f"length and density ({self.mass / (1 + off):.4g} kg), expected them within "
                             f"{MASS_TOLERANCE:.0%} or projectile.fit = 'length', 'scale' or 'density' to say which to adjust")
        if self.shape == "capsule" and self.fit == "scale" and self.length < self.diameter:
            raise ValueError(f"projectile.length = {self.length} m: a capsule needs length >= diameter")


def shape_volume(shape, d, length):
    """Volume [m^3] of the shape with diameter ``d`` and overall length ``length``."""
    if shape == "sphere":
        return math.pi * d ** 3 / 6
    if shape == "cylinder":
        return math.pi * d * d / 4 * length
    return math.pi * d * d / 4 * (length - d) + math.pi * d ** 3 / 6


def fitted_dimensions(g: BirdGeometry):
    """(diameter, length) [m] of the shape whose volume is mass / density."""
    vol = g.mass / g.density
    if g.shape == "sphere":
        d = (6 * vol / math.pi) ** (1 / 3)
        return d, d
    if g.fit == "scale":
        s = (vol / shape_volume(g.shape, g.diameter, g.length)) ** (1 / 3)
        return g.diameter * s, g.length * s
    area = math.pi * g.diameter ** 2 / 4
    if g.shape == "cylinder":
        return g.diameter, vol / area
    rest = vol - math.pi * g.diameter ** 3 / 6
    if rest < 0:
        raise ValueError(f"projectile.mass = {g.mass} kg: too small for a capsule of diameter "
                         f"{g.diameter} m at density {g.density} kg/m^3 (expected a length >= diameter)")
    return g.diameter, g.diameter + rest / area


def lattice(shape, d, length, dx):
    """Simple cubic lattice points inside the shape (local frame), symmetric about the axis."""
    r = d / 2
    nr = int(math.floor(r / dx + 0.5)) + 1
    g = (np.arange(-nr, nr) + 0.5) * dx
    gz = (np.arange(int(math.ceil(length / dx))) + 0.5) * dx
    x, y, z = np.meshgrid(g, g, gz, indexing="ij")
    x, y, z = x.ravel(), y.ravel(), z.ravel()
    rr = x * x + y * y
    if shape == "cylinder":
        keep = (rr <= r * r) & (z <= length)
    else:
        zc = np.clip(z, r, max(length - r, r))
        keep = rr + (z - zc) ** 2 <= r * r
    return np.column_stack([x[keep], y[keep], z[keep]])


def estimated_count(g: BirdGeometry) -> int:
    """The particle count ``generate`` will make, before making it (the request, or the fitted
    volume over the spacing cubed)."""
    if g.count > 0:
        return int(g.count)
    d, length = fitted_dimensions(g)
    return int(shape_volume(g.shape, d, length) / g.spacing ** 3)


def generate(g: BirdGeometry):
    """Particle positions (N, 3) [m] in the local frame, and a dict of what was made."""
    d, length = fitted_dimensions(g)
    vol = shape_volume(g.shape, d, length)
    if g.spacing > 0:
        dx = g.spacing
    else:
        lo, hi = 0.5 * (vol / g.count) ** (1 / 3), 2.0 * (vol / g.count) ** (1 / 3)
        for _ in range(60):  # count(dx) is non-increasing: bisect on it
            mid = 0.5 * (lo + hi)
            if len(lattice(g.shape, d, length, mid)) > g.count:
                lo = mid
            else:
                hi = mid
        dx = min((lo, hi), key=lambda s: abs(len(lattice(g.shape, d, length, s)) - g.count))
    pts = lattice(g.shape, d, length, dx)
    n = len(pts)
    if n < MIN_PARTICLES:
        raise ValueError(f"projectile.spacing = {dx:.4g} m: gives only {n} particles, expected a spacing "
                         f"that gives at least {MIN_PARTICLES} (about five across the diameter)")
    m = g.mass / n
    dx_eff = (m / g.density) ** (1 / 3)
    s = dx_eff / dx
    pts *= s
    pts[:, 2] -= pts[:, 2].min() - 0.5 * dx_eff  # the nose surface sits at z = 0
    info = dict(particles=n, particle_mass_kg=m, spacing_m=dx_eff, diameter_m=d * s,
                length_m=length * s, lattice_scale=s)
    return pts, info
