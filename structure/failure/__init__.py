"""Failure of the structure: point failure becomes a removed element.

``regularisation`` (the failure strain scaled by the element size, crack band),
``through_thickness`` (an element is cut when a stack of points through its thickness has
failed) and ``erosion`` (``Erosion``: cut elements leave the model with their mass, energy and
faces). They sit above the materials (the failed flag, the failure strain), the
discretisation (quadrature stacks, element sizes, the face table) and the stepping (mass
removal, the energy account), and nothing below depends on them. Units: SI.
"""
from .erosion import Erosion

__all__ = ["Erosion"]
