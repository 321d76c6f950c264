"""One-line input errors, the same in every package: ``<field> = <value> <unit>: expected <what>``
(``<field> is missing: expected <what> in <unit>`` for None; no unit, nothing in its place).

Every package checks its inputs with these few functions, so the format is written once (``fail``).
They live in ``meshes``, the bottom package: projectile, structure and coupling may all import it
(projectile and structure never import each other), and ``meshes/__init__.py`` loads its builders
lazily, so ``import meshes.validation`` loads neither Gmsh, meshio nor scipy.
"""
from __future__ import annotations

import math
from numbers import Real

MAX_LENGTH_M = 20.0  # no bird-strike target dimension is larger: a larger one was given in mm


def shown(value) -> str:
    """``value`` as an error shows it: its repr (a numpy scalar as the number it holds), a float
    in exponent form where that is exact and shorter (3.2e+09, not 3200000000.0)."""
    if getattr(value, "shape", None) == () and hasattr(value, "item"):
        value = value.item()
    if isinstance(value, float):
        g = f"{value:g}"
        if "e" in g and float(g) == value:
            return g
    return repr(value)


def fail(field: str, value, unit: str, expected: str):
    """Raise the one-line ValueError naming ``field``, ``value`` [``unit``] and what was expected."""
    if value is None:
        raise ValueError(f"{field} is missing: expected {expected}{f' in {unit}' if unit else ''}")
    raise ValueError(f"{field} = {shown(value)}{f' {unit}' if unit else ''}: expected {expected}")


def require(field: str, ok, value, unit: str, expected: str) -> None:
    """``fail`` unless ``ok``."""
    if not ok:
        fail(field, value, unit, expected)


def number(field: str, value, unit: str, expected: str, ok=None, finite: bool = True) -> float:
    """``value`` as a float, or ``fail``: None (missing), a boolean or not a real number, NaN,
    an infinity (unless ``finite`` is False), or ``ok(v)`` false."""
    if value is None:
        fail(field, None, unit, expected)
    if isinstance(value, bool) or not isinstance(value, Real):
        fail(field, value, unit, f"a number, {expected}")
    v = float(value)
    if math.isnan(v) or (finite and math.isinf(v)):
        fail(field, value, unit, f"a finite number, {expected}")
    require(field, ok is None or ok(v), value, unit, expected)
    return v


def length(field: str, value) -> float:
    """A positive length [m] up to ``MAX_LENGTH_M`` (a larger one was given in mm)."""
    v = number(field, value, "m", "a positive length in m", lambda v: v > 0)
    require(field, v <= MAX_LENGTH_M, value, "m", f"a length in m up to {MAX_LENGTH_M:g} (mm given?)")
    return v
