"""Boundary conditions and connections of the structure: fixed groups, ties (spring layers),
springs to ground, Rayleigh damping (``conditions``), and the bolted clamp with friction under
the bolts' preload and bolt bearing after the hole clearance (``clamp``). Units: SI.
"""
from .clamp import BoltedClamp, ClampSpec
from .conditions import Fixed, Rayleigh, Spring, Tie

__all__ = ["Fixed", "Tie", "Spring", "Rayleigh", "BoltedClamp", "ClampSpec"]
