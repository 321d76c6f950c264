"""The clamp options of a plate bolted between two frames (``[target.clamp]``), on a mesh with
the groups ``clamped`` (the border faces under the frames), ``clamped_front``,
``clamped_back`` and ``bolt_hole_<i>`` (the holes' walls), as ``meshes.plates`` builds them:

- ``built_in``: the border fixed in x, y and z ([Zhou2019]'s own model; it cannot draw in);
- ``pinned_holes``: the border held out of plane and free to slide in plane, the hole walls
  pinned (the bolts as rigid pins with no clearance): the compliant bound;
- ``friction``: the border held out of plane by the frames, its in-plane slip resisted by
  Coulomb friction under the bolts' clamping pressure, the bolt shanks bearing on the hole walls
  once the radial clearance has closed (``structure.BoltedClamp``), with
  ``friction_coefficient``, ``bolt_torque`` [N m], ``bolt_diameter`` [m], ``nut_factor``,
  ``hole_clearance`` [m] and ``bolt_modulus`` [Pa] in the same table (checked for every
  kind, used by this one).
"""
from __future__ import annotations

from meshes.validation import require

KINDS = ("built_in", "pinned_holes", "friction")


def frees_border(spec: dict) -> bool:
    """Whether the clamp lets the border slide in plane (``pinned_holes``, ``friction``): its
    small elements around the bolt holes then take part in the stable step, so the build scales
    their mass (``Structure.scale_small_elements``)."""
    return bool(spec) and spec.get("kind") in ("pinned_holes", "friction")


def holes_of(mesh) -> list[str]:
    """The mesh's ``bolt_hole_<i>`` groups in order."""
    return sorted((g for g in mesh.surfaces if g.startswith("bolt_hole_") and g[10:].isdigit()),
                  key=lambda g: int(g[10:]))


def clamp_supports(spec: dict, mesh):
    """(extra ``Fixed`` supports, a function structure -> contributor or None) for
    ``target.clamp`` = ``spec`` on ``mesh``; one-line errors for a bad kind, missing groups or
    bad parameters, before anything is built."""
    from structure import BoltedClamp, ClampSpec, Fixed
    if not spec:
        return [], None
    kind = spec.get("kind")
    require("target.clamp.kind", kind in KINDS, kind, "", " or ".join(repr(k) for k in KINDS))
    need = ["clamped"] + (["clamped_front", "clamped_back"] if kind == "friction" else [])
    missing = [g for g in need if g not in mesh.surfaces]
    holes = holes_of(mesh)
    if missing or (kind != "built_in" and not holes):
        raise ValueError(f"target.clamp.kind = {kind!r}: mesh '{mesh.name}' lacks the groups "
                         f"{missing or ['bolt_hole_<i>']}, expected a plate bolted between frames "
                         "(meshes.plates with holes)")
    params = {k: v for k, v in spec.items() if k != "kind"}
    try:                                  # checked for every kind, used by 'friction'
        clamp = ClampSpec(**params) if params or kind == "friction" else None
    except TypeError as exc:
        raise ValueError(f"target.clamp: {exc}, expected friction_coefficient, bolt_torque [N m], "
                         "bolt_diameter [m], hole_clearance [m] (nut_factor, bolt_modulus [Pa])") from None
    if kind == "built_in":
        return [Fixed("clamped")], None
    if kind == "pinned_holes":
        return [Fixed("clamped", "z")] + [Fixed(g) for g in holes], None
    return [Fixed("clamped", "z")], lambda s: BoltedClamp(s, ["clamped_front", "clamped_back"], holes, clamp)
