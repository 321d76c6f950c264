"""Structural materials named in case files.

A region's material is either a library name of a linear-elastic material
(``structure.MATERIALS``: "steel", "al2024_t3", "glass" ...) or a table naming a
nonlinear model and one of its presets, with keyword overrides, e.g.

    [target.materials.plate]
    model = "johnson_cook"
    preset = "aluminium_2024_t3"

Models: johnson_cook ([Zhou2019] 2024-T3), prony ([Zhou2019] TPU, G0 assumed), mooney_rivlin
([Zhou2019] gaskets), plastic_kinematic ([Cwiklak2024] polycarbonate). Nonlinear regions run the
large-deformation contributor of ``structure.discretisation.large_deformation``.
"""
from __future__ import annotations

from structure import JohnsonCook, MooneyRivlin, PlasticKinematic, Prony

MODELS = {"johnson_cook": JohnsonCook, "prony": Prony, "mooney_rivlin": MooneyRivlin,
          "plastic_kinematic": PlasticKinematic}


def material(region: str, spec):
    """The material object (or library name) for ``target.materials.<region>``."""
    if isinstance(spec, str):
        return spec
    field = f"target.materials.{region}"
    if not isinstance(spec, dict) or "model" not in spec or "preset" not in spec:
        raise ValueError(f"{field} = {spec!r}: expected a library name or a table with model and preset")
    kw = {k: v for k, v in spec.items() if k not in ("model", "preset")}
    cls = MODELS.get(spec["model"])
    if cls is None:
        raise ValueError(f"{field}.model = {spec['model']!r}: expected one of {sorted(MODELS)}")
    preset = getattr(cls, spec["preset"], None)
    if preset is None or not callable(preset) or spec["preset"].startswith("_"):
        raise ValueError(f"{field}.preset = {spec['preset']!r}: not a preset of {spec['model']}")
    try:
        return preset(**kw)
    except TypeError as exc:
        raise ValueError(f"{field}: {exc}") from None
