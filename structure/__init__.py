"""scikit-fem explicit structural model and modal analysis of bird-strike targets.

SI units everywhere (m, kg, s, Pa, N, J). Operators (lumped mass, linear-elastic stiffness,
ties, springs) are assembled once with scikit-fem; stepping is plain arrays (``explicit.py``).
Knows nothing of the projectile (SPH) side.
"""
import os

os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")    # idle OpenMP workers sleep (as ``projectile``)

from .boundary import Fixed, Rayleigh, Spring, Tie
from .explicit import ForceContributor, Structure
from .linear_elastic import MATERIALS, ElasticMaterial, get_material
from .modal import (PERNAS2020_MEASURED_HZ, Classifier, eigenmodes, format_table,
                    longitudinal_table, modal_analysis)
from .targets import default_structure

__all__ = ["Structure", "ForceContributor", "ElasticMaterial", "MATERIALS", "get_material",
           "Fixed", "Tie", "Spring", "Rayleigh", "eigenmodes", "modal_analysis",
           "Classifier", "longitudinal_table", "format_table", "PERNAS2020_MEASURED_HZ",
           "default_structure"]
