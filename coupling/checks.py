"""The case file's tables checked, each error one line naming the field, its unit and what was
expected (the format is ``meshes.validation``'s, shared by every package).

``build`` makes a frozen configuration dataclass from a table of the case file (unknown and
missing keys, types, booleans where numbers are expected, non-finite numbers anywhere), the unit
of each field from ``UNITS``; the dataclasses check their values with ``require``.
"""
from __future__ import annotations

import dataclasses
import math

from meshes.validation import fail, require


def is_number(v) -> bool:
    """A finite int or float, not a boolean."""
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def check_direction(name, v):
    """A direction [x, y, z] of non-zero length."""
    ok = isinstance(v, (list, tuple)) and len(v) == 3 and all(is_number(a) for a in v) and any(a != 0 for a in v)
    require(name, ok, v, "", "a direction [x, y, z] of non-zero length")


def build(cls, data: dict, prefix: str, **extra):
    names = {f.name for f in dataclasses.fields(cls)}
    unknown = sorted(set(data) - names)
    if unknown:
        raise ValueError(f"{prefix}.{unknown[0]}: unknown key (expected one of {sorted(names - set(extra))})")
    missing = [f.name for f in dataclasses.fields(cls) if f.name not in data and f.name not in extra
               and f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING]
    if missing:
        raise ValueError(f"{prefix}.{missing[0]}: missing key")
    for f in dataclasses.fields(cls):
        if f.name not in data:
            continue
        name, v = f"{prefix}.{f.name}", data[f.name]
        check_finite(name, v)
        unit = UNITS.get(name, "")
        if f.type in ("float", "int") and isinstance(v, bool):
            fail(name, v, unit, "a number, not a boolean")
        if f.default is not dataclasses.MISSING and f.default is not None:
            want = type(f.default)
            if want is float and isinstance(v, int) and not isinstance(v, bool):
                data[f.name] = float(v)
            elif not isinstance(v, want) or isinstance(v, bool) != isinstance(f.default, bool):
                fail(name, v, unit, _KIND.get(want, "a " + want.__name__))
    return cls(**data, **extra)


_KIND = {float: "a number", int: "a whole number", bool: "true or false", str: "a text", list: "a list",
         dict: "a table"}
UNITS = {"projectile.mass": "kg", "projectile.density": "kg/m^3", "projectile.diameter": "m",
         "projectile.length": "m", "projectile.spacing": "m", "projectile.velocity": "m/s",
         "projectile.angle_deg": "deg", "projectile.standoff": "m", "target.size": "m", "target.segment": "m",
         "target.sensor_radius": "m", "target.joint_stiffness": "Pa/m", "target.rayleigh_alpha": "1/s",
         "target.rayleigh_beta": "s", "time.end": "s", "time.dt": "s", "time.output_interval": "s",
         "time.vtk_interval": "s"}


def check_finite(name, v):
    """Every number in ``v`` (a value, a list or a table of them) finite."""
    if isinstance(v, float) and not math.isfinite(v):
        fail(name, v, "", "a finite number")
    if isinstance(v, (list, tuple)):
        for x in v:
            check_finite(name, x)
    elif isinstance(v, dict):
        for k, x in v.items():
            check_finite(f"{name}.{k}", x)


def check_table(name, value):
    if not isinstance(value, dict):
        raise ValueError(f"{name} = {value!r}: a section, expected a table of its keys (e.g. --set {name}.<key>=...)")
    return value
