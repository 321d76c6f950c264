"""Default structural models of the built-in targets (materials and connections), usable with
any mesh that carries the same physical-group names (a user's ``.msh`` included).

[Pernas2020] tube: aluminium AW6060-T66 tube (E = 70.6 GPa, nu = 0.28, rho = 2500) tied to two
steel end plates (E = 210 GPa, nu = 0.3, rho = 7850) by a spring layer of stiffness
``joint_stiffness`` [Pa/m] per unit area, normal and shear, on the tube end rings. The default,
7.06e13 Pa/m (= E_tube / 1 mm), is a practically rigid joint; modal updating fits it.
Plates: the mesh's suggested materials (``mesh.info['material']``).
"""
from __future__ import annotations

from .boundary import Fixed, Tie
from .explicit import Structure
from .linear_elastic import MATERIALS, get_material

JOINT_STIFFNESS_RIGID = 70.6e9 / 1e-3     # Pa/m


def tube_materials(E_tube=None, rho_tube=None, rho_plate=None):
    tube = MATERIALS["al6060_t66"]
    plate = MATERIALS["steel"]
    tube = tube.replace(**{k: v for k, v in (("E", E_tube), ("rho", rho_tube)) if v})
    plate = plate.replace(**({"rho": rho_plate} if rho_plate else {}))
    return {"tube": tube, "end_plate_impact": plate, "end_plate_far": plate}


def default_materials(mesh, overrides: dict | None = None, skip=()) -> dict:
    """Region -> material: overrides, then the builder's suggestion, then tube defaults; the
    regions in ``skip`` (given a material of another kind by the caller) are left out."""
    out = {}
    sugg = dict(mesh.info.get("material", {}))
    if "tube" in mesh.regions:
        sugg.update({k: v for k, v in tube_materials().items() if k in mesh.regions})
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
    """Tube-to-plate spring layers where the mesh has the [Pernas2020] joint groups."""
    ties = []
    for end in ("impact", "far"):
        s, m = f"tube_end_{end}", f"plate_joint_{end}"
        if s in mesh.surfaces and m in mesh.surfaces:
            ties.append(Tie(s, m, joint_stiffness))
    return ties


def default_structure(mesh, materials: dict | None = None, fixed=(), joint_stiffness=None,
                      element=None, **kw) -> Structure:
    """Structure of a built-in (or same-named) target; free-free unless ``fixed`` is given
    (names of groups to clamp)."""
    mats = default_materials(mesh, materials)
    ties = default_ties(mesh, joint_stiffness or JOINT_STIFFNESS_RIGID)
    fx = [f if isinstance(f, Fixed) else Fixed(f) for f in fixed]
    return Structure(mesh, mats, fixed=fx, ties=ties, element=element, **kw)
