"""Gmsh builders of the published bird-strike targets, returning meshes with named regions.

SI units everywhere (m). Every builder returns a :class:`TargetMesh` (linear hexahedra with
volume, surface and point physical groups); :func:`load` accepts a built-in name or a user's
``.msh`` with the same physical-group names, or a STEP/IGES panel (``meshes.step_import``).
"""
from __future__ import annotations

import importlib
import inspect
import os
import sys
import types
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from .target import TargetMesh

# Loaded on first use (PEP 562), so that ``import meshes.validation``, which every package does,
# loads neither Gmsh, meshio nor scipy: {name: the submodule defining it}.
_LAZY = {"bolted_plate": "plates", "laminate": "plates", "perimeter_holes": "plates",
         "polycarbonate_plate": "plates", "rigid_plate": "plates", "CAD_SUFFIXES": "step_import",
         "load_cad": "step_import", "step_panel": "step_import", "TargetMesh": "target",
         "merge": "target", "read_msh": "target", "write_msh": "target", "tube": "tube",
         "windshield": "windshield"}
_BUILDER_NAMES = ("tube", "bolted_plate", "laminate", "polycarbonate_plate", "rigid_plate", "windshield")


def __getattr__(name):
    if name == "BUILDERS":
        value = {k: getattr(sys.modules[__name__], k) for k in _BUILDER_NAMES}
    elif name in _LAZY:
        value = getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
    else:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(_LAZY) | {"BUILDERS"})


class _Package(types.ModuleType):
    """``meshes.tube`` and ``meshes.windshield`` stay the builder functions when the import system
    binds the submodules of the same names to the package (as the eager imports had it)."""

    def __setattr__(self, name, value):
        if name in ("tube", "windshield") and isinstance(value, types.ModuleType):
            value = getattr(value, name)
        super().__setattr__(name, value)


sys.modules[__name__].__class__ = _Package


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
    builders = sys.modules[__name__].BUILDERS
    if name not in builders:
        raise ValueError(f"target '{name}': unknown, expected one of {sorted(builders)} or a "
                         ".msh file")
    fn = builders[name]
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
    from .step_import import CAD_SUFFIXES, load_cad
    from .target import read_msh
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
