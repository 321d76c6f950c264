"""The rows of ``birdstrike validate``: what each group runs, what it reads, its bands and why.

Groups (``--only`` names):

- ``rigid``: the rigid-target theory (Wilbeck 1977, ``coupling.theory``) on the four rigid cases:
  impulse / m u0, mid-pulse force / rho0 A u0^2, duration / (L/u0) and the energy error;
- ``modal``: the first six longitudinal modes of the free-free [Pernas2020] tube with its end
  plates against the measured ones, nominal and updated (fitted on modes 1-5, mode 6 predicted);
- ``tube``, ``laminate``, ``puncture``: the published figures of ``coupling.reference``
  (the tube's first strain peak, the [Zhou2019] laminate's centre deflection, the [Cwiklak2024]
  puncture), read as each ``Measurement`` says, within its band.

Quick settings are coarse (the whole quick matrix in 1-2 minutes on two cores, one numba
thread); full ones are the published resolutions. A group with no quick settings is
"skipped (full only)" in quick mode.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .reference import MEASUREMENTS, Measurement

SKIPPED = "skipped (full only)"


@dataclass(frozen=True)
class Band:
    """How far a computed value may be from its reference and still agree, and why.

    ``kind``: "relative" (|computed / reference - 1| <= width), "below" (computed < width,
    for an error measure whose reference is 0) or "equal" (a boolean outcome)."""
    kind: str
    width: float | None
    why: str

    def text(self) -> str:
        if self.kind == "relative":
            return f"±{100 * self.width:g} %"
        if self.kind == "below":
            return f"< {self.width:g}"
        return "equal"

    def holds(self, computed, reference) -> bool:
        if self.kind == "relative":
            return abs(computed / reference - 1.0) <= self.width
        if self.kind == "below":
            return computed < self.width
        return computed == reference


@dataclass(frozen=True)
class Check:
    """One row's question: ``quantity`` of ``case`` against ``reference`` (in ``unit``) from
    ``source``, agreeing within ``band``."""
    group: str
    case: str
    quantity: str
    reference: float | bool
    unit: str
    source: str
    band: Band


def evaluate(check: Check, computed, settings=(), message: str = "") -> dict:
    """The row of ``check`` for a computed value (None: not computed, the row fails)."""
    if isinstance(computed, (float, np.floating)) and not math.isfinite(computed):
        message, computed = (message + "; " if message else "") + f"computed {computed}", None
    if isinstance(computed, (np.floating, np.integer, np.bool_)):
        computed = computed.item()
    ok = computed is not None and bool(check.band.holds(computed, check.reference))
    return _row(check, computed, ok, "pass" if ok else "FAIL", settings, message)


def skipped(check: Check) -> dict:
    """The row of a check that runs with ``--full`` only (neither pass nor fail)."""
    return _row(check, None, None, SKIPPED, (), "")


def _row(check, computed, ok, status, settings, message):
    relative = check.band.kind == "relative" and computed is not None
    return {"group": check.group, "case": check.case, "quantity": check.quantity,
            "computed": computed, "reference": check.reference,
            "deviation": computed / check.reference - 1.0 if relative else None, "unit": check.unit,
            "source": check.source, "band": check.band.text(), "pass": ok, "status": status,
            "why": check.band.why, "settings": " ".join(settings), "message": message}


def run_named(case: str, sets: list, out: Path, log) -> tuple[dict | None, str]:
    """Run a built-in case in ``out/runs/<case>``: (summary, "") or (None, why) on divergence."""
    from projectile.solver import Divergence

    from .config import load_case
    from .run import run_case
    cfg, raw = load_case(case, sets)
    log(f"validate: {case} ({' '.join(sets) or 'as published'})")
    try:
        summary = run_case(cfg, raw, Path(out) / "runs" / case, progress=False)
    except Divergence as exc:
        log(f"  diverged: {exc}")
        return None, f"diverged: {exc}"
    log(f"  {summary['wall_time_s']:.0f} s")
    return summary, ""


def history(out: Path, case: str) -> np.ndarray:
    """The history table of a case run by ``run_named`` (columns by name)."""
    return np.genfromtxt(Path(out) / "runs" / case / "history.csv", delimiter=",", names=True)


# --- rigid-target theory -----------------------------------------------------------------------
RIGID_FULL = {  # the published resolutions (tests/test_validation_rigid_slow.py)
    "pernas2020_rigid_150ms": ["projectile.count=15872"],
    "cwiklak2022_rigid_116ms": ["projectile.spacing=0.005"],
    "delsart2017_rigid_90ms": ["projectile.count=6100"],
    "delsart2017_rigid_47ms": ["projectile.count=6100"],
}
RIGID_QUICK = ["projectile.count=1200"]   # as the fast tests (tests/test_rigid_wall.py)
PULSE_END = 1.4   # time.end in L/u0: the pulse (L/u0 after contact) and its tail are over
RIGID_QUANTITIES = (  # (quantity, summary reader, reference, source, band)
    ("impulse / m u0", lambda s: s["impulse_ratio"], 1.0, "theory: m u0",
     Band("relative", 0.03, "a rigid wall takes all of the bird's momentum once the pulse is over; "
          "3 % (as tests/test_rigid_wall.py) covers the spread bird's last slow particles at the "
          "end of the run")),
    ("mid-pulse force / rho0 A u0^2", lambda s: s["mid_pulse_force_ratio"], 1.0,
     "theory: rho0 A u0^2 (Wilbeck)",
     Band("relative", 0.15, "the steady-flow force of a long jet; a bird of L/D 2-3 has a short "
          "steady phase and its mean over the middle fifth of L/u0 differs by up to 15 % (as the "
          "fast and published-resolution tests)")),
    ("duration / (L/u0)", lambda s: s["duration_s"] / s["duration_theory_s"], 1.0,
     "theory: L/u0 (Wilbeck)",
     Band("relative", 0.25, "L/u0 assumes every slice stops at u0; the computed duration (to 99 % "
          "of the impulse) includes the slowing tail of the spreading bird: 25 % as "
          "tests/test_rigid_wall.py (the published-resolution test does not check it)")),
    ("energy error", lambda s: s["energy_error"], 0.0, "energy conservation",
     Band("below", 0.02, "the balance of kinetic, internal, contact and target energy closes to "
          "2 % of the initial energy in the fast and published-resolution tests")),
)


def rigid_rows(quick: bool, out: Path, log) -> list[dict]:
    """Rows of the rigid-target theory for the four rigid cases (run to PULSE_END L/u0)."""
    from projectile.particles import fitted_dimensions

    from .config import load_case
    rows = []
    for case, full in RIGID_FULL.items():
        base = RIGID_QUICK if quick else full
        cfg, _ = load_case(case, base)
        length = fitted_dimensions(cfg.projectile.geometry)[1]
        sets = base + [f"time.end={PULSE_END * length / cfg.projectile.velocity:.4g}"]
        summary, message = run_named(case, sets, out, log)
        for quantity, read, ref, source, band in RIGID_QUANTITIES:
            check = Check("rigid", case, quantity, ref, "", source, band)
            rows.append(evaluate(check, None if summary is None else read(summary), sets, message))
    return rows


# --- [Pernas2020] modal table -----------------------------------------------------------------
MODAL_QUICK = {"n_circ": 8, "axial_size": 0.2, "plate_radial": 2}   # as tests/test_modal.py
MODAL_FULL = {}   # the mesh of `birdstrike modal` (16 around, 50 mm; docs/validation.md)
FITTED_MODES = 5  # the updated model is fitted on modes 1-5 and predicts mode 6
MODAL_SOURCE = "[Pernas2020] impact hammer"
NOMINAL_BAND = Band("relative", 0.15, "[Pernas2020]'s own nominal LS-DYNA model of the rig was "
                    "9.8-11.2 % off on all six modes (unmodelled mass of gauges, cables and "
                    "suspension, the effective modulus): 15 % is that model error and a margin")
UPDATED_BAND = Band("relative", 0.03, "three parameters (joint stiffness, tube modulus, plate "
                    "density) fitted on modes 1-5; a sound model predicts mode 6 as closely as "
                    "the fit (3 %, the updating test of tests/test_modal.py)")


def modal_frequencies(mesh_params: dict) -> dict:
    """Nominal and updated longitudinal frequencies [Hz] of the free-free tube; the update is
    fitted on the first FITTED_MODES measured modes only."""
    import meshes
    from structure import (PERNAS2020_MEASURED_HZ, TubeUpdater, default_structure,
                           longitudinal_table, modal_analysis)
    s = default_structure(meshes.load("tube", **mesh_params))
    modes, _ = modal_analysis(s, 80)
    nominal = [r["frequency_hz"] for r in longitudinal_table(modes, PERNAS2020_MEASURED_HZ)]
    updater = TubeUpdater(s, measured=PERNAS2020_MEASURED_HZ[:FITTED_MODES], n_modes=80)
    fit = updater.fit(log=lambda *a: None)
    f, longitudinal = updater.full_result
    updated = [float(x) for x in f[longitudinal][:len(PERNAS2020_MEASURED_HZ)]]
    updated += [None] * (len(PERNAS2020_MEASURED_HZ) - len(updated))
    return {"measured_hz": list(PERNAS2020_MEASURED_HZ), "nominal_hz": nominal,
            "updated_hz": updated, "parameters": {k: float(v) for k, v in fit.items()},
            "mesh_params": mesh_params}


def modal_rows(quick: bool, out: Path, log) -> list[dict]:
    """Rows of the modal table (nominal and updated against measured); writes modal.json."""
    params = MODAL_QUICK if quick else MODAL_FULL
    log(f"validate: modal analysis and updating of the tube ({params or 'default mesh'})")
    table = modal_frequencies(params)
    folder = Path(out) / "runs" / "pernas2020_tube_modal"
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "modal.json").write_text(json.dumps(table, indent=1))
    settings = [f"{k}={v}" for k, v in params.items()]
    rows = []
    for key, band, label in (("nominal_hz", NOMINAL_BAND, "nominal"),
                             ("updated_hz", UPDATED_BAND, "updated")):
        for n, (f, fm) in enumerate(zip(table[key], table["measured_hz"]), 1):
            role = "" if key == "nominal_hz" else (" fitted" if n <= FITTED_MODES else " predicted")
            check = Check("modal", "pernas2020_tube_modal", f"f{n} {label}{role}", float(fm), "Hz",
                          MODAL_SOURCE, band)
            rows.append(evaluate(check, f, settings, "" if f is not None else "mode not found"))
    return rows


# --- the published figures of coupling.reference ---------------------------------------------
MEASURED = {  # case: (group, quick sets or None (full only), full sets)
    "pernas2020_tube_120ms": (  # 6 m tube: the far-end echo reaches the gauge after ~2.2 ms
        "tube", ["projectile.count=1200", "time.end=2.1e-3"],
        ["projectile.count=15872", "target.mesh_params.n_circ=32",   # the published mesh of
         "target.mesh_params.axial_size=0.03", "target.mesh_params.plate_layers=8",  # benchmarks/
         "target.mesh_params.plate_radial=27", "time.end=2.1e-3"]),   # bench_coupled_tube.py
    "zhou2019_laminate_gelatine_128ms": (  # the peak comes at ~0.37 ms; quick's 20 mm mesh reads
        # 2.74 mm where 12.5 mm reads 2.82 and the case's 10 mm 2.88 (2-4 times the run time)
        "laminate", ["projectile.count=600", "target.mesh_params.size=0.02", "time.end=5e-4"],
        ["time.end=6e-4"]),
    "cwiklak2024_pc_plate_50ms": (  # the first erosion comes at ~0.5 ms
        "puncture", ["projectile.count=1500", "time.end=8e-4"], []),
}


def measurement_check(m: Measurement) -> Check:
    band = Band("equal", None, m.why) if m.band is None else Band("relative", m.band, m.why)
    label = {"first_peak": f"first peak |{m.quantity}| ({1e3 * m.window_s:g} ms)",
             "peak": f"peak |{m.quantity}|", "summary": m.quantity,
             "time_of_peak": f"time of peak {m.quantity}"}[m.reading]
    return Check(MEASURED[m.case][0], m.case, label, m.value, m.unit, m.source, band)


def read_measurement(m: Measurement, summary: dict, hist) -> tuple[object, str]:
    """(value, note) of a run as the measurement is read: a summary key, the largest |value| of
    a history column (within ``window_s`` of first contact for "first_peak"), or its time."""
    if m.reading == "summary":
        found = m.quantity in summary
        return summary.get(m.quantity), "" if found else f"{m.quantity}: not in the run's summary"
    t, v = hist["time_s"], hist[m.quantity]
    keep = np.ones(len(t), bool)
    if m.reading == "first_peak":
        t0 = summary["first_contact_s"]
        keep = (t >= t0) & (t <= t0 + m.window_s)
        if t[-1] < t0 + m.window_s:
            return None, f"the run ended at {t[-1]:.4g} s, before the window's end"
    if not keep.any():
        return None, "no history row to read"
    i = np.flatnonzero(keep)[np.argmax(np.abs(v[keep]))]
    note = f"signed value {v[i]:.4g} at {t[i]:.4g} s"
    return (t[i] if m.reading == "time_of_peak" else abs(v[i])), note


def measured_rows(group: str, quick: bool, out: Path, log) -> list[dict]:
    """Rows of the published figures of the cases in ``group``."""
    rows = []
    for case, (name, quick_sets, full_sets) in MEASURED.items():
        if name != group:
            continue
        checks = [(m, measurement_check(m)) for m in MEASUREMENTS if m.case == case]
        if quick and quick_sets is None:
            rows += [skipped(c) for _, c in checks]
            continue
        sets = quick_sets if quick else full_sets
        summary, message = run_named(case, sets, out, log)
        hist = history(out, case) if summary is not None else None
        for m, c in checks:
            value, note = (None, message) if summary is None else read_measurement(m, summary, hist)
            rows.append(evaluate(c, value, sets, note))
    return rows


GROUPS = {"rigid": rigid_rows, "modal": modal_rows}
GROUPS.update({name: (lambda q, o, lg, g=name: measured_rows(g, q, o, lg))
               for name, _, _ in MEASURED.values()})
