"""The one error helper (``meshes.validation``) and the lazy ``meshes`` package it sits in."""
import importlib
import math
import subprocess
import sys

import numpy as np
import pytest

import meshes
from meshes import validation as v


def test_importing_projectile_loads_no_mesher():
    """``import projectile`` (whose EOS checks use ``meshes.validation``) loads neither Gmsh,
    meshio nor scipy.spatial: ``meshes/__init__.py`` imports its builders on first use."""
    code = ("import sys, projectile, projectile.eos, meshes.validation; "
            "print([m for m in ('gmsh', 'meshio', 'scipy.spatial', 'meshes.plates') if m in sys.modules]); "
            "import meshes.step_import, meshes.tube; print(type(meshes.windshield).__name__, type(meshes.tube).__name__)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split("\n")[:2] == ["[]", "function function"]   # the builders, not the submodules


def test_lazy_package_keeps_its_names():
    for name in meshes.__all__:
        assert name in dir(meshes)
        assert getattr(meshes, name) is not None
    from meshes import step_panel, tube, windshield
    importlib.import_module("meshes.step_import")  # binds the submodules; the names stay the builders
    assert meshes.tube is tube and meshes.windshield is windshield and callable(step_panel)
    assert meshes.BUILDERS["tube"] is tube
    with pytest.raises(AttributeError):
        meshes.no_such_name


@pytest.mark.parametrize("value,message", [
    (None, "E is missing: expected a positive modulus in Pa"),
    (True, "E = True Pa: expected a number, a positive modulus"),
    ("7e10", "E = '7e10' Pa: expected a number, a positive modulus"),
    (math.nan, "E = nan Pa: expected a finite number, a positive modulus"),
    (math.inf, "E = inf Pa: expected a finite number, a positive modulus"),
    (-1.0, "E = -1.0 Pa: expected a positive modulus"),
    (-3.2e9, "E = -3.2e+09 Pa: expected a positive modulus"),
    (np.float64(-0.25), "E = -0.25 Pa: expected a positive modulus"),
])
def test_number_rejects_with_one_line(value, message):
    with pytest.raises(ValueError) as e:
        v.number("E", value, "Pa", "a positive modulus", lambda x: x > 0)
    assert str(e.value) == message


def test_number_returns_a_float():
    assert v.number("n", np.int64(3), "-", "a count") == 3.0
    assert v.number("eps", math.inf, "-", "a strain", lambda x: x > 0, finite=False) == math.inf


def test_require_and_length():
    v.require("x", True, 1, "m", "anything")
    with pytest.raises(ValueError, match=r"^kind = 'glued': expected 'a' or 'b'$"):
        v.require("kind", False, "glued", "", "'a' or 'b'")
    assert v.length("plate.width", 0.5) == 0.5
    with pytest.raises(ValueError, match=r"^plate\.width = 0 m: expected a positive length in m$"):
        v.length("plate.width", 0)
    with pytest.raises(ValueError, match=r"^plate\.width = 500 m: expected a length in m up to 20 \(mm given\?\)$"):
        v.length("plate.width", 500)
