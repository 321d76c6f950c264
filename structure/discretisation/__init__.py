"""The discretisation of a TargetMesh: scikit-fem bases, element checks, point location,
surfaces, the linear operators, and the total-Lagrangian internal force of nonlinear regions.

``assembly.Discretization`` (bases and the operators K, lumped M, quadrature data) with its
parts ``mesh_checks`` (Jacobians at corners and quadrature points), ``location`` (a point's
element, shape functions and gradients) and ``surfaces`` (the face table, outward quads, Hex2
sub-quads, the groups of a Structure); ``large_deformation.LargeDeformation`` (the nonlinear
force contributor) with its fused element loop ``element_loop``;
``linear_viscoelastic.LinearViscoelastic`` (a Prony region at small strain, through two linear
operators of ``matrix_free``). Units: SI.
"""
from .assembly import Discretization
from .large_deformation import LargeDeformation
from .linear_viscoelastic import LinearViscoelastic

__all__ = ["Discretization", "LargeDeformation", "LinearViscoelastic"]
