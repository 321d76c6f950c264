"""Material laws of the structure and the material-point contract they share.

``material_point`` states the contract (``update(params, F_new, F_old, dt, sigma, hist)`` per
quadrature point, objective Jaumann rate by Hughes-Winget) and its helpers; one module per
law: ``linear_elastic`` (the small-strain library of the operators), ``johnson_cook``,
``polycarbonate`` (plastic-kinematic with failure), ``prony`` (viscoelastic TPU),
``mooney_rivlin`` (hyperelastic gaskets). Knows nothing of elements or meshes. Units: SI.
"""
from .johnson_cook import JohnsonCook
from .linear_elastic import MATERIALS, ElasticMaterial, get_material
from .mooney_rivlin import MooneyRivlin
from .polycarbonate import PlasticKinematic
from .prony import Prony

__all__ = ["ElasticMaterial", "MATERIALS", "get_material", "JohnsonCook", "PlasticKinematic",
           "Prony", "MooneyRivlin"]
