"""Published measurements the built-in cases are compared with (SI units).

Only responses the studies state in their text or read off their figures; each names its study
and figure or section. ``band`` is the relative half-width a computed value may differ by and
still agree, with its reason in ``why`` (a value read off a plot, shot-to-shot scatter of the
test series); a boolean outcome (puncture) has no band.

The studies (cite them as [Name]):

- [Pernas2020] Pernas-Sanchez et al., Artificial bird strike on Hopkinson tube device, Int. J.
  Impact Eng. 138 (2020) 103477.
- [Zhou2019] Zhou et al., Experimental and numerical investigation of high velocity soft impact
  loading on aircraft materials (Imperial College / BIAM).
- [Cwiklak2024] Cwiklak et al., Polycarbonate samples and rotorcraft windshield for bird model
  impacts, Archives of Transport 70(2) (2024) 79-96.
- [Cwiklak2022] Cwiklak, Kobialka, Gos, Experimental and numerical investigations of bird models
  for bird strike analysis, Energies 15 (2022) 3699.
- [Delsart2017] Delsart, Boyer, Vagnot, Assessment of a substitute bird model for the prediction
  of bird-strike of helicopter structures, ICMMD 2017.

The measured longitudinal frequencies of the [Pernas2020] tube are ``structure.PERNAS2020_MEASURED_HZ``.
"""
from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Measurement:
    """One published figure of a case: ``quantity`` is a history column (read as ``reading``)
    or a summary key; ``value`` in ``unit`` (SI)."""
    case: str
    quantity: str
    reading: str            # "first_peak" (largest |value| within ``window_s`` of first contact:
                            # a window that closes before the first reflection arrives),
                            # "peak" (largest |value|), "summary" (a summary key), "time_of_peak"
    value: float | bool
    unit: str
    source: str
    band: float | None      # relative half-width of agreement; None for a boolean outcome
    why: str
    window_s: float = 0.0   # for "first_peak": the window after first contact [s]


MEASUREMENTS = (
    Measurement("pernas2020_tube_120ms", "strain_gauge_350mm", "first_peak", 700e-6, "strain",
                "[Pernas2020] Fig. 8", 0.2,
                "read off the plot of three shots ('about 700 microstrain'), shot-to-shot scatter",
                window_s=2e-3),  # the first peak: the largest strain before the far-end echo (2.2 ms)
    Measurement("zhou2019_laminate_gelatine_128ms", "centre_displacement_m", "peak", 3.0e-3, "m",
                "[Zhou2019] Fig. 19b", 0.2, "read off the DIC plot ('about 3 mm')"),
    Measurement("cwiklak2024_pc_plate_50ms", "punctured", "summary", True, "",
                "[Cwiklak2024] (test outcome)", None, "the plate was punctured in the test"),
)


def for_case(case: str) -> list[Measurement]:
    """The published measurements of a built-in case (by its name)."""
    return [m for m in MEASUREMENTS if m.case == case]
