"""scikit-fem explicit structural model and modal analysis of bird-strike targets.

SI units everywhere (m, kg, s, Pa, N, J). Operators (lumped mass, linear-elastic stiffness,
ties, springs) are assembled once with scikit-fem; stepping is plain arrays. Knows nothing of
the projectile (SPH) side, nor of the coupling.

The parts, each a subpackage (docs/architecture.md, "The structure package"):

    materials/       material laws and their material-point contract
    discretisation/  scikit-fem bases, element checks, point location, surfaces, operators,
                     the total-Lagrangian force of nonlinear regions
    stepping/        state, velocity-Verlet step, stable step, mass scaling, energy account
    boundary/        fixed groups, ties, springs, Rayleigh damping, the bolted clamp
    failure/         failure-strain regularisation, through-thickness rule, erosion
    analysis/        read-outs, modal analysis and updating, mode files, springback

``model.Structure`` puts them together, ``model.build`` adds the large-deformation
contributors of the nonlinear regions, ``targets`` the defaults of the built-in targets. What
is imported here is the surface the coupling uses.
"""
import os

os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")    # idle OpenMP workers sleep (as ``projectile``)

from .analysis import (PERNAS2020_MEASURED_HZ, Classifier, TubeUpdater, eigenmodes,
                       face_load, format_table, longitudinal_table, modal_analysis, springback)
from .boundary import BoltedClamp, ClampSpec, Fixed, Rayleigh, Spring, Tie
from .discretisation import LargeDeformation
from .failure import Erosion
from .materials import (MATERIALS, ElasticMaterial, JohnsonCook, MooneyRivlin,
                        PlasticKinematic, Prony, get_material)
from .model import Structure, build
from .stepping import ForceContributor
from .targets import JOINT_STIFFNESS_RIGID, default_materials, default_structure, default_ties

__all__ = ["Structure", "build", "ForceContributor", "LargeDeformation",
           "ElasticMaterial", "MATERIALS", "get_material", "JohnsonCook", "PlasticKinematic",
           "Prony", "MooneyRivlin",
           "Fixed", "Tie", "Spring", "Rayleigh", "BoltedClamp", "ClampSpec", "Erosion",
           "eigenmodes", "modal_analysis", "Classifier", "longitudinal_table", "format_table",
           "PERNAS2020_MEASURED_HZ", "TubeUpdater", "springback", "face_load",
           "default_structure", "default_materials", "default_ties", "JOINT_STIFFNESS_RIGID"]
