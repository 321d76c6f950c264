"""Gmsh builders of the published bird-strike targets, returning meshes with named regions.

SI units everywhere (m). Every builder returns a :class:`TargetMesh` (linear hexahedra with
volume, surface and point physical groups); :func:`load` accepts a built-in name or a user's
``.msh`` with the same physical-group names, or a STEP/IGES panel (``meshes.step_import``).
"""
from __future__ import annotations

import inspect
import os

from .plates import bolted_plate, laminate, perimeter_holes, polycarbonate_plate, rigid_plate
from .step_import import CAD_SUFFIXES, load_cad, step_panel
from .target import TargetMesh, merge, read_msh, write_msh
from .tube import tube
from .windshield import windshield

BUILDERS = {"tube": tube, "bolted_plate": bolted_plate, "laminate": laminate,
            "polycarbonate_plate": polycarbonate_plate, "rigid_plate": rigid_plate,
            "windshield": windshield}


def _coerce(value: str, default):
    if isinstance(default, bool):
        if value.lower() in ("1", "true", "yes"):
            return True
        if value.lower() in ("0", "false", "no"):
            return False
        raise ValueError(f"expected true or false, got '{value}'")
    if isinstance(default, int):
        return int(value)
    if isinstance(default, float):
        return float(value)
    if isinstance(default, tuple):
        return tuple(float(v) for v in value.split(","))
    return value


def build(name: str, **params) -> TargetMesh:
    """Build a built-in target by name; string parameter values are converted to the type of
    the builder's default (``--set key=value`` on the command line)."""
    if name not in BUILDERS:
        raise ValueError(f"target '{name}': unknown, expected one of {sorted(BUILDERS)} or a "
                         ".msh file")
    fn = BUILDERS[name]
    sig = inspect.signature(fn).parameters
    kw = {}
    for k, v in params.items():
        if k not in sig:
            raise ValueError(f"{name}.{k}: unknown parameter, expected one of {list(sig)}")
        d = sig[k].default
        if isinstance(v, str) and d is not None and not isinstance(d, str):
            try:
                v = _coerce(v, d)
            except ValueError as e:
                raise ValueError(f"{name}.{k} = '{v}': {e}") from None
        kw[k] = v
    return fn(**kw)


def load(name_or_path: str | os.PathLike, **params) -> TargetMesh:
    """A built-in target by name, a ``.msh`` file path, or a STEP/IGES panel (``step_panel``,
    ``params`` its thickness, frame_width, size, flip, units)."""
    s = os.fspath(name_or_path)
    if s.lower().endswith(CAD_SUFFIXES):
        return load_cad(s, **params)
    if s.endswith(".msh") or os.path.sep in s:
        if params:
            raise ValueError(f"mesh file '{s}': --set parameters apply to built-in targets "
                             "only")
        return read_msh(s)
    return build(s, **params)


__all__ = ["TargetMesh", "BUILDERS", "build", "load", "read_msh", "write_msh", "merge",
           "tube", "bolted_plate", "laminate", "polycarbonate_plate", "rigid_plate",
           "perimeter_holes", "windshield", "step_panel", "load_cad"]
