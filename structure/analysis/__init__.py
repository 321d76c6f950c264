"""Analyses built on the structural model: read-outs of a running model (``readout``, a mixin
of ``structure.Structure``), modal analysis (``modal``), modal updating of the [Pernas2020]
tube (``model_update``), mode-shape files (``mode_output``), and springback, the relaxation
after an impact and its residual deflection (``springback``). Units: SI.
"""
from .modal import (PERNAS2020_MEASURED_HZ, Classifier, eigenmodes, format_table,
                    longitudinal_table, modal_analysis)
from .model_update import TubeUpdater
from .springback import face_load, relax, springback

__all__ = ["PERNAS2020_MEASURED_HZ", "Classifier", "eigenmodes", "format_table",
           "longitudinal_table", "modal_analysis", "TubeUpdater", "face_load", "relax",
           "springback"]
