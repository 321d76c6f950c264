"""Default structural models of the built-in targets: what the mesh builder states, nothing
inferred from a group's name.

Materials: ``mesh.info['material']`` {region: library name} as the builder suggests them
(the [Pernas2020] tube: AW6060-T66 tube, E = 70.6 GPa, nu = 0.28, rho = 2500, and steel end
plates, E = 210 GPa, nu = 0.3, rho = 7850; the plates their sheet's alloy), overridden per
region. Ties: ``mesh.info['ties']`` [[slave, master], ...], spring layers of stiffness
``joint_stiffness`` [Pa/m] per unit area, normal and shear (the tube's end rings on its end
plates; the default, 7.06e13 Pa/m = E_tube / 1 mm, is a practically rigid joint; modal updating
fits it). A user's ``.msh`` carries no such statement: its materials come from the case
(``target.materials``) and it has no ties.
"""
from __future__ import annotations

from .boundary.conditions import Fixed, Tie
from .materials.linear_elastic import MATERIALS, get_material
from .model import Structure

JOINT_STIFFNESS_RIGID = 70.6e9 / 1e-3     # Pa/m


def default_materials(mesh, overrides: dict | None = None, skip=()) -> dict:
    """Region -> material: overrides, then the builder's suggestion; the regions in ``skip``
    (given a material of another kind by the caller) are left out."""
    out = {}
    sugg = dict(mesh.info.get("material", {}))
    for r in mesh.regions:
        if r in skip:
            continue
        m = (overrides or {}).get(r, sugg.get(r))
        if m is None:
            raise ValueError(f"material of region '{r}': not given, expected --material "
                             f"{r}=NAME with NAME one of {sorted(MATERIALS)}")
        out[r] = get_material(m)
    for r in overrides or {}:
        mesh.region(r)
    return out


def default_ties(mesh, joint_stiffness=JOINT_STIFFNESS_RIGID):
    """The spring layers the mesh builder states (``mesh.info['ties']``), of stiffness
    ``joint_stiffness`` [Pa/m]."""
    return [Tie(slave, master, joint_stiffness) for slave, master in mesh.info.get("ties", [])]


def default_structure(mesh, materials: dict | None = None, fixed=(), joint_stiffness=None,
                      element=None, **kw) -> Structure:
    """Structure of a built-in (or same-named) target; free-free unless ``fixed`` is given
    (names of groups to clamp)."""
    mats = default_materials(mesh, materials)
    ties = default_ties(mesh, joint_stiffness or JOINT_STIFFNESS_RIGID)
    fx = [f if isinstance(f, Fixed) else Fixed(f) for f in fixed]
    return Structure(mesh, mats, fixed=fx, ties=ties, element=element, **kw)
