"""The explicit time integration of the structure: state, velocity-Verlet step and its numba
kernels, the critical step, selective mass scaling, and the energy account.

``explicit.ExplicitStepping`` (state, ``step``/``predict``/``correct``, stable step cache) and
``accounting.MassEnergyAccount`` (mass changes, ``energies()``) are mixins of
``structure.Structure``; ``kernels`` (predictor, corrector, CSR matvec), ``stable_step``
(Lanczos estimate of omega_max) and ``mass_scaling`` (``SelectiveMassScaling``) what they
call. Units: SI.
"""
from .explicit import ForceContributor, StructureState
from .mass_scaling import SelectiveMassScaling

__all__ = ["ForceContributor", "StructureState", "SelectiveMassScaling"]
