"""The Python driver API: the cases, runs and analyses of the command line, from a script.

    from coupling import api

    case = api.load_case("pernas2020_tube_120ms", **{"projectile.velocity": 150})
    result = api.run(case, out="runs/x", progress=False)
    result.history                      # pandas DataFrame, units in the column names
    result.summary                      # dict (summary.json)
    ax = result.plot("strain_gauge_350mm")
    result.render(t=1e-3, path="x.png")
    result.report()                     # report.html
    again = api.load_result("runs/x")   # a finished run
    mesh = api.mesh("tube", axial_size=0.05)
    table = api.modal("tube")

Keys are the case file's dotted keys (``birdstrike run --set``), values Python values; an
unknown key or a bad value raises a ``ValueError`` with the one-line message the command line
prints. SI units throughout.
"""
from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

from meshes.validation import require

from . import config
from . import threads as numba_threads
from .config import CaseConfig


@dataclass(frozen=True)
class Case:
    """A validated case (``config``) and the raw dictionary it came from (``raw``)."""
    config: CaseConfig
    raw: dict

    @property
    def name(self) -> str:
        return self.config.name

    def with_(self, **values) -> "Case":
        """This case with ``{dotted key: value}`` changed, e.g. ``case.with_(**{"projectile.velocity": 120})``."""
        raw = config.set_values(self.raw, values)
        return Case(config.case_from_dict(raw), raw)


def cases() -> dict:
    """{built-in case name: its description}."""
    return config.builtin_cases()


def load_case(name_or_path: str, **values) -> Case:
    """A built-in case by name or a TOML case file, with ``{dotted key: value}`` overrides."""
    raw = config.set_values(config.load_raw(name_or_path), values)
    return Case(config.case_from_dict(raw), raw)


def run(case: Case, out, progress=True, report=False, checkpoint_interval=None, threads=None) -> "Result":
    """Run ``case`` into the folder ``out``; ``report``: also write its report; ``threads``: numba
    threads (None: as numba is set, see ``coupling.threads``). A run that does
    not complete raises (``projectile.solver.Divergence``, ``coupling.run.Interrupted``) after
    writing its outputs; ``load_result(out)`` reads them."""
    from .run import run_case
    require("case", isinstance(case, Case), case, "", "a Case from api.load_case")
    if threads is not None:
        numba_threads.apply(threads)
    run_case(case.config, case.raw, Path(out), progress=progress, snapshots=report,
             checkpoint_interval=checkpoint_interval)
    result = Result(Path(out))
    if report:
        result.report()
    return result


def resume(folder, end: float | None = None, progress=True) -> "Result":
    """Continue the run in ``folder`` from its last checkpoint, to ``end`` [s] if given."""
    from .run import resume_case
    resume_case(Path(folder), [f"time.end={end!r}"] if end is not None else [], progress=progress)
    return Result(Path(folder))


def load_result(folder) -> "Result":
    """The outputs of a run in ``folder`` (finished or not: see ``Result.status``)."""
    return Result(Path(folder))


class Result:
    """The outputs of one run: ``summary`` (dict), ``history`` (DataFrame), ``status``, and
    plots, renderings and the report made from them."""

    def __init__(self, folder: Path):
        self.folder = Path(folder)
        if not (self.folder / "summary.json").is_file() or not (self.folder / "history.csv").is_file():
            raise ValueError(f"{self.folder}: not a run folder, expected summary.json and history.csv "
                             "(written by birdstrike run)")
        self._history = None

    def __repr__(self):
        s = self.summary
        return f"Result({str(self.folder)!r}, case={s.get('case')!r}, status={s.get('status')!r})"

    @property
    def summary(self) -> dict:
        return json.loads((self.folder / "summary.json").read_text())

    @property
    def status(self) -> str:
        return self.summary["status"]

    @property
    def history(self):
        """The history as a pandas DataFrame (one row per output time, units in the column names)."""
        if self._history is None:
            import pandas as pd
            self._history = pd.read_csv(self.folder / "history.csv")
        return self._history

    def plot(self, column: str, ax=None):
        """A matplotlib Axes with ``column`` against time [ms]."""
        h = self.history
        if column not in h.columns:
            raise ValueError(f"column {column!r}: not in this run's history, expected one of {list(h.columns)}")
        if ax is None:
            import matplotlib
            matplotlib.use("Agg", force=False)
            import matplotlib.pyplot as plt
            ax = plt.figure(figsize=(8, 4.5)).add_subplot()
        ax.plot(h["time_s"] * 1e3, h[column], label=column)
        ax.set_xlabel("time [ms]")
        ax.set_ylabel(axis_label(column))
        ax.set_title(f"{self.summary.get('case', '')}: {column}")
        ax.grid(True, alpha=0.3)
        return ax

    def render(self, t: float, path, size=(1280, 800)) -> Path:
        """A picture of the bird and the target at the frame nearest ``t`` [s] (offscreen PyVista)."""
        from .render import render_at
        return render_at(self.folder, t, Path(path), size=size)

    def report(self, out=None) -> Path:
        """Write ``report.html`` (``birdstrike report``); returns its path."""
        from .report import write_report
        return write_report(self.folder, out)


UNITS = {"_s": "s", "_N": "N", "_Ns": "N s", "_J": "J", "_Pa": "Pa", "_m": "m", "_m_s": "m/s"}


def axis_label(column: str) -> str:
    """'contact_force_N' -> 'contact force [N]'; a column without a unit suffix is dimensionless."""
    for suffix in sorted(UNITS, key=len, reverse=True):
        if column.endswith(suffix):
            return f"{column[: -len(suffix)].replace('_', ' ')} [{UNITS[suffix]}]"
    return f"{column.replace('_', ' ')} [-]"


def mesh(name: str, out=None, **params):
    """A built-in target mesh (``birdstrike mesh``: tube, bolted_plate, laminate,
    polycarbonate_plate, rigid_plate) or a ``.msh`` file, with builder parameters; written to
    ``out`` (``.msh`` keeps the physical groups) when given."""
    import meshes
    m = meshes.load(name, **params)
    if out is not None:
        meshes.write_msh(m, out)
    return m


def modal(target: str = "tube", update: bool = False, n_modes: int = 80, materials=None, fixed=(),
          element=None, joint_stiffness=None, **params) -> dict:
    """Modal analysis (``birdstrike modal``): {"modes": rows} and, with ``update`` (the
    [Pernas2020] tube), {"updated": fitted parameters and modes}; rows hold frequency_hz,
    measured_hz and error where measured frequencies exist."""
    from .structure_cli import modal_rows, updated_tube
    quiet = lambda *a: None  # noqa: E731
    s, _, _, rows, measured = modal_rows(target, params, materials, fixed, element, joint_stiffness, n_modes, quiet)
    result = {"modes": rows}
    if update:
        if measured is None:
            raise ValueError(f"update: target '{target}' has no tube region, expected the [Pernas2020] tube")
        result["updated"] = updated_tube(s, n_modes, measured, quiet)
    return result
