"""``birdstrike report RUN_DIR [--out DIR]``: a self-contained HTML report of a run.

The report (``report.html`` with its pictures beside it, relative links only, opens from disk)
holds the offscreen renderings of the bird and the deformed target from first contact to the end
and their animation (``render``), a plot of every history column with the rigid-target theory
where it applies (contact force rho0 A u0^2 over the pulse L/u0, impulse m u0, centre pressure:
Hugoniot and stagnation pressure) and the published measurements of the case
(``reference.for_case``), the energy balance and momentum, the summary, the case's inputs and the
provenance (version, inputs hash, git commit, timings). A run that did not complete says so in
red at the top, and a diverged or interrupted one shows its last state.
"""
from __future__ import annotations

import html
import json
import math
import subprocess
import time
from pathlib import Path

import pandas as pd
from matplotlib.figure import Figure
from matplotlib.ticker import EngFormatter, FuncFormatter, PercentFormatter

from . import render
from .outputs import output_folder
from .reference import for_case

UNITS = (("_per_s", "1/s"), ("_kg_m3", "kg/m³"), ("_J_kg", "J/kg"), ("_m_s", "m/s"), ("_Ns", "N s"),
         ("_Pa", "Pa"), ("_N", "N"), ("_J", "J"), ("_kg", "kg"), ("_deg", "deg"), ("_Hz", "Hz"),
         ("_m", "m"), ("_s", "s"))         # column suffix -> unit, the longest suffixes first
ENERGIES = {"kinetic_energy_J": "bird kinetic", "internal_energy_J": "bird internal",
            "target_kinetic_energy_J": "target kinetic", "target_internal_energy_J": "target internal",
            "contact_energy_J": "contact (springs and damper)"}
MOMENTA = ("momentum_x_Ns", "momentum_y_Ns", "momentum_z_Ns", "bird_momentum_Ns", "target_momentum_Ns")
FORCES = ("contact_force_N", "wall_force_N")
LABELS = {"contact_force_N": "contact force on the bird", "wall_force_N": "wall reaction",
          "momentum_x_Ns": "total, x", "momentum_y_Ns": "total, y", "momentum_z_Ns": "total, z",
          "bird_momentum_Ns": "bird, along the flight", "target_momentum_Ns": "target, along the flight"}
NAMES = {"dt_s": "time step", "back_end_velocity_m_s": "bird back-end velocity",
         "spread_diameter_m": "bird spread diameter", "contact_particles": "particles in contact"}
SHOWN_ELSEWHERE = {"time_s", "energy_error", *ENERGIES, *MOMENTA, *FORCES, "impulse_Ns"}
NOT_A_RUN = "expected the output folder of 'birdstrike run' (with summary.json and history.csv)"


def load_run(run_dir: Path) -> tuple[dict, pd.DataFrame]:
    """The run's summary and history; a one-line error when ``run_dir`` is not a run folder."""
    if not run_dir.is_dir():
        raise ValueError(f"RUN_DIR {run_dir}: not a folder, {NOT_A_RUN}")
    for name in ("summary.json", "history.csv"):
        if not (run_dir / name).is_file():
            raise ValueError(f"RUN_DIR {run_dir}: no {name}, {NOT_A_RUN}")
    try:
        summary = json.loads((run_dir / "summary.json").read_text())
        history = pd.read_csv(run_dir / "history.csv")
    except (ValueError, pd.errors.ParserError) as exc:
        raise ValueError(f"RUN_DIR {run_dir}: unreadable summary.json or history.csv ({exc}), {NOT_A_RUN}") from None
    return summary, history


def git_commit() -> str:
    """The commit of the code writing the report (its package's git checkout), marked when the
    checkout has uncommitted changes; "not a git checkout" otherwise."""
    here = Path(__file__).resolve().parent
    try:
        head = subprocess.run(["git", "-C", str(here), "rev-parse", "HEAD"], capture_output=True,
                              text=True, timeout=10, check=True).stdout.strip()
        dirty = subprocess.run(["git", "-C", str(here), "status", "--porcelain", "--untracked-files=no"],
                               capture_output=True, text=True, timeout=10).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return "not a git checkout"
    return head + (" (with uncommitted changes)" if dirty else "")


def quantity(column: str) -> tuple[str, str]:
    """(name, unit) of a history column from its unit suffix ("contact_force_N" -> contact force, N)."""
    for suffix, unit in UNITS:
        if column.endswith(suffix):
            return column[: -len(suffix)].replace("_", " "), unit
    return column.replace("_", " "), "strain" if "strain" in column else ""


def axes(title: str, unit: str, ylabel: str):
    """A figure with one set of axes: time [ms] across, ``ylabel`` [unit] up (engineering ticks)."""
    fig = Figure(figsize=(9.0, 5.2), dpi=120, layout="constrained")
    ax = fig.add_subplot()
    ax.set_title(title, fontsize=12)
    ax.set_xlabel("time [ms]")
    if unit == "strain":                              # microstrain, the gauges' usual unit
        ax.set_ylabel(f"{ylabel} [µstrain]")
        ax.yaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{1e6 * v:g}"))
    else:
        ax.set_ylabel(f"{ylabel} [{unit}]" if unit else ylabel)
        ax.yaxis.set_major_formatter(EngFormatter(unit=unit))
    ax.grid(alpha=0.3)
    return fig, ax


def theory_lines(ax, column: str, s: dict, t_last: float) -> None:
    """The rigid-target theory where it applies to ``column`` (dashed, labelled); ``t_last``:
    the history's last time [ms]."""
    t0, td = 1e3 * (s.get("first_contact_s") or 0.0), 1e3 * (s.get("duration_theory_s") or 0.0)
    sin_a = math.sin(math.radians(s.get("angle_deg", 90.0)))
    if column in FORCES and s.get("stagnation_force_theory_N"):
        ax.hlines(s["stagnation_force_theory_N"], t0, min(t0 + td, t_last), colors="k", linestyles="--",
                  label=f"rigid-target theory ρ0 A u0² = {s['stagnation_force_theory_N']:.4g} N over L/u0")
    if column in ("impulse_Ns", "bird_momentum_Ns") and s.get("momentum_Ns"):
        ax.axhline(s["momentum_Ns"] * sin_a, color="k", ls="--",
                   label=f"m u0{' sin θ' if sin_a < 1 else ''} = {s['momentum_Ns'] * sin_a:.4g} N s")
    if column == "impulse_Ns" and 0 < t0 + td <= t_last:
        ax.axvline(t0 + td, color="grey", ls=":", label=f"first contact + L/u0 = {t0 + td:.3g} ms")
    if column.startswith("pressure") and column.endswith("_Pa"):
        for key, what, ls in (("hugoniot_pressure_theory_Pa", "Hugoniot (water)", "--"),
                              ("hugoniot_pressure_eos_Pa", "Hugoniot (bird EOS)", "-."),
                              ("stagnation_pressure_theory_Pa", "stagnation ½ ρ0 u0²", ":")):
            if s.get(key):
                ax.axhline(s[key], ls=ls, lw=1.2, color="k", label=f"rigid-target theory: {what} = {s[key]:.4g} Pa")


def measured_lines(ax, column: str, s: dict, history: pd.DataFrame) -> None:
    """The published measurements of ``column``: the value (the sign of the computed peak) and
    its band of agreement, over the window it applies to."""
    t0 = s.get("first_contact_s") or 0.0
    peak = (s.get("peaks") or {}).get(column) or float(history[column].abs().max() or 1.0)
    for m in for_case(s.get("case", "")):
        if m.quantity != column or m.reading not in ("first_peak", "peak"):
            continue
        v = math.copysign(m.value, peak)
        t_end = min(t0 + m.window_s, history["time_s"].iloc[-1]) if m.reading == "first_peak" else None
        t = (1e3 * t0, 1e3 * t_end) if t_end is not None else ax.get_xlim()
        lo, hi = sorted((v * (1 - m.band), v * (1 + m.band)))
        ax.fill_between(t, lo, hi, color="tab:orange", alpha=0.25, lw=0)
        ax.hlines(v, *t, colors="tab:orange", lw=2,
                  label=f"{m.source}: {m.reading.replace('_', ' ')} {number(m.value, m.unit)} ± {m.band:.0%}")


def history_plot(history, s, columns, title, ylabel, path: Path) -> Path:
    """The time histories of ``columns`` (one unit) with theory and measurements."""
    fig, ax = axes(title, quantity(columns[0])[1], ylabel)
    t = 1e3 * history["time_s"]
    for k, c in enumerate(columns):
        ax.plot(t, history[c], lw=1.3 if k == 0 else 1.0, ls="-" if k == 0 else "--",
                label=LABELS.get(c, quantity(c)[0]) if len(columns) > 1 else None)
        measured_lines(ax, c, s, history)
    theory_lines(ax, columns[0], s, float(t.iloc[-1]))
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=8, loc="best")
    fig.savefig(path)
    return path


def energy_plot(history, path: Path) -> Path:
    """The energy balance: every energy of both sides and the contact's, and the relative error."""
    fig = Figure(figsize=(9.0, 6.0), dpi=120, layout="constrained")
    ax, ax_err = fig.subplots(2, 1, sharex=True, height_ratios=(3, 1))
    t = 1e3 * history["time_s"]
    present = [c for c in ENERGIES if c in history]
    for c in present:
        ax.plot(t, history[c], lw=1.3, label=ENERGIES[c])
    ax.plot(t, history[present].sum(axis=1), "k--", lw=1, label="sum of the above")
    ax.set_title("Energy balance", fontsize=12)
    ax.set_ylabel("energy [J]")
    ax.yaxis.set_major_formatter(EngFormatter(unit="J"))
    ax.legend(fontsize=8)
    ax_err.plot(t, history["energy_error"], color="tab:red", lw=1.3)
    ax_err.set_ylabel("error of E0")
    ax_err.yaxis.set_major_formatter(PercentFormatter(1.0))
    ax_err.set_xlabel("time [ms]")
    ax.grid(alpha=0.3), ax_err.grid(alpha=0.3)
    fig.savefig(path)
    return path


def plots(history: pd.DataFrame, s: dict, folder: Path) -> list[tuple[str, Path]]:
    """Every plot of the report as (title, PNG): force, impulse, pressures, energy, momentum,
    then every other history column (the target's sensors, the bird's kinematics) on its own."""
    folder.mkdir(parents=True, exist_ok=True)
    for old in folder.glob("plot_*.png"):                # an earlier report's
        old.unlink()
    if history.empty:
        return []
    cols = list(history.columns)
    pressures = [c for c in cols if c.startswith("pressure") and c.endswith("_Pa")]
    specs = [("Contact force normal to the target", [c for c in FORCES if c in cols], "force"),
             ("Impulse on the target", [c for c in ("impulse_Ns",) if c in cols], "impulse"),
             ("Pressure at the target centre", pressures, "pressure"),
             ("Energy balance", None, ""),
             ("Momentum (total components; bird and target along the flight)",
              [c for c in MOMENTA if c in cols], "momentum")]
    specs += [(NAMES.get(c, quantity(c)[0]).capitalize(), [c], NAMES.get(c, quantity(c)[0])) for c in cols
              if c not in SHOWN_ELSEWHERE and c not in pressures]
    out = []
    for k, (title, columns, ylabel) in enumerate(sp for sp in specs if sp[1] is None or sp[1]):
        path = folder / f"plot_{k:02d}.png"
        out.append((title, energy_plot(history, path) if columns is None
                    else history_plot(history, s, columns, title, ylabel, path)))
    return out


FIGURES = (  # (summary key, what, unit, theory key, theory's name)
    ("particles", "particles", "", None, ""), ("steps", "steps", "", None, ""),
    ("time_end_s", "end time", "s", None, ""), ("velocity_m_s", "impact velocity u0", "m/s", None, ""),
    ("angle_deg", "impact angle", "deg", None, ""), ("mass_kg", "bird mass m", "kg", None, ""),
    ("impulse_Ns", "impulse on the target", "N s", "momentum_Ns", "m u0"),
    ("peak_force_N", "peak contact force", "N", None, ""),
    ("mid_pulse_force_N", "mid-pulse force", "N", "stagnation_force_theory_N", "ρ0 A u0²"),
    ("first_contact_s", "first contact", "s", None, ""),
    ("duration_s", "pulse duration (99 % of the impulse)", "s", "duration_theory_s", "L/u0"),
    ("hugoniot_pressure_eos_Pa", "Hugoniot pressure (bird EOS)", "Pa", "hugoniot_pressure_theory_Pa", "water"),
    ("stagnation_pressure_theory_Pa", "stagnation pressure ½ ρ0 u0²", "Pa", None, ""),
    ("energy_error", "largest energy error", "of E0", None, ""),
    ("final_energy_error", "final energy error", "of E0", None, ""))
SKIP = {k for k, *_ in FIGURES} | {"case", "study", "status", "message", "inputs", "peaks", "peak_times_s",
                                    "time_split_s", "version", "inputs_hash", "momentum_Ns",
                                    "compile_time_s", "stepping_time_s", "wall_time_s",
                                    "stagnation_force_theory_N", "duration_theory_s",
                                    "hugoniot_pressure_theory_Pa", "impulse_ratio", "mid_pulse_force_ratio"}


def flatten(d: dict, prefix="") -> dict:
    """A nested dictionary as {dotted key: value} (the form of ``birdstrike run --set``)."""
    out = {}
    for k, v in d.items():
        out.update(flatten(v, f"{prefix}{k}.") if isinstance(v, dict) else {f"{prefix}{k}": v})
    return out


def number(v, unit="") -> str:
    """A value for a table: 4 significant digits with its unit; booleans and text as they are."""
    if v is None:
        return "–"
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return html.escape(str(v))
    if unit == "of E0":
        return f"{100 * v:.3g} % of E0"
    if unit == "strain":
        return f"{1e6 * v:.4g} µstrain"
    return f"{v:.4g} {unit}".strip()


def table(header, rows) -> str:
    head = "".join(f"<th>{h}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{c}</td>" for c in r) + "</tr>" for r in rows)
    return f"<table><tr>{head}</tr>{body}</table>"


def summary_table(s: dict) -> str:
    """The run's figures next to the rigid-target theory, then every other scalar figure."""
    rows = []
    for key, what, unit, ref, ref_name in FIGURES:
        if key in s:
            theory = f"{ref_name} = {number(s.get(ref), unit)}" if ref else ""
            ratio = f"{s[key] / s[ref]:.3f}" if ref and s.get(key) and s.get(ref) else ""
            rows.append((what, number(s[key], unit), theory, ratio))
    for key, v in flatten({k: v for k, v in s.items() if k not in SKIP}).items():
        if v is None or isinstance(v, (int, float, str, bool)):
            what, unit = quantity(key.replace(".", "_"))
            rows.append((what, number(v, unit), "", ""))
    return table(("figure", "this run", "rigid-target theory", "ratio"), rows)


def computed(m, s: dict, history: pd.DataFrame):
    """This run's value of a published measurement (see ``reference.Measurement.reading``)."""
    t0 = s.get("first_contact_s") or 0.0
    if m.reading == "summary":
        return s.get(m.quantity)
    if m.quantity not in history:
        return None
    if m.reading == "first_peak":
        window = history[(history["time_s"] >= t0) & (history["time_s"] <= t0 + m.window_s)][m.quantity]
        return float(window.abs().max()) if len(window) else None
    key = "peak_times_s" if m.reading == "time_of_peak" else "peaks"
    v = (s.get(key) or {}).get(m.quantity)
    return abs(v) if v is not None and m.reading == "peak" else v


def measurements_table(s: dict, history: pd.DataFrame) -> str:
    """The published measurements of the case against this run's values (magnitudes)."""
    rows = []
    for m in for_case(s.get("case", "")):
        v = computed(m, s, history)
        ok = None if v is None else (v == m.value if m.band is None else abs(v - m.value) <= m.band * abs(m.value))
        agree = {None: "–", True: "yes", False: "no"}[ok]
        band = f"± {m.band:.0%}" if m.band is not None else ""
        rows.append((html.escape(m.source), m.quantity, m.reading.replace("_", " "),
                     f"{number(m.value, m.unit)} {band}", number(v, m.unit), agree, html.escape(m.why)))
    if not rows:
        return "<p>No published measurement for this case in <code>coupling/reference.py</code>.</p>"
    return table(("source", "quantity", "reading", "published", "this run", "agrees", "why the band"), rows)


def provenance(s: dict) -> str:
    """Version, inputs hash, git commit and the run's timings."""
    split = s.get("time_split_s") or {}
    rows = [("version", number(s.get("version"))), ("inputs hash", number(s.get("inputs_hash"))),
            ("git commit (of the code writing this report)", html.escape(git_commit())),
            ("wall time of the run", number(s.get("wall_time_s"), "s")),
            ("compile (or cache load) time", number(s.get("compile_time_s"), "s")),
            ("stepping time", number(s.get("stepping_time_s"), "s"))]
    rows += [(f"time split: {k.removesuffix('_s')}", number(v, "s")) for k, v in split.items()]
    return table(("item", "value"), rows)


STYLE = """body{font-family:sans-serif;max-width:1320px;margin:1em auto;color:#222}
table{border-collapse:collapse;margin:.5em 0}td,th{border:1px solid #bbb;padding:3px 8px;text-align:left}
th{background:#eee}.alarm{color:#fff;background:#c00;padding:.6em;font-weight:bold;font-size:1.15em}
.ok{color:#060}img{max-width:100%;border:1px solid #ccc}.frames img{width:49%}
pre{background:#f6f6f6;padding:.6em;overflow:auto}footer{color:#666;margin-top:2em}"""


def status_banner(s: dict, frames) -> str:
    """Red at the top for a run that did not complete; a quiet line for one that did."""
    status, message = s.get("status", "unknown"), s.get("message") or ""
    if status == "completed":
        return '<p class="ok">Status: completed.</p>'
    if status == "running":
        text = "This run has not finished (status 'running'): its figures are partial."
    else:
        last = [f for f in frames if f.last_state]
        where = f" Its last state (t = {1e3 * last[0].time_s:.4g} ms) is shown below." if last else ""
        text = f"This run {status.upper()}: {message.rstrip('.')}.{where}"
    return f'<p class="alarm" style="color:#fff;background:#c00">{html.escape(text)}</p>'


def page(s, frames, shots, gif, plot_list, history, cost_s, out: Path) -> str:
    """The report's HTML (paths relative to ``out``)."""
    rel = lambda p: html.escape(Path(p).relative_to(out).as_posix())
    title = f"{s.get('case', '?')} ({s.get('study', '')})"
    pics = "".join(f'<a href="{rel(p)}"><img src="{rel(p)}" alt="frame at {1e3 * f.time_s:.4g} ms"></a>'
                   for f, (p, _) in zip(frames, shots))
    figs = "".join(f'<h3>{html.escape(t)}</h3><img src="{rel(p)}" alt="{html.escape(t)}">' for t, p in plot_list)
    description = ((s.get("inputs") or {}).get("case") or {}).get("description", "")
    inputs = "\n".join(f"{k} = {json.dumps(v)}" for k, v in flatten(s.get("inputs") or {}).items())
    return f"""<!DOCTYPE html><html><head><meta charset="utf-8"><title>{html.escape(title)}</title>
<style>{STYLE}</style></head><body>
{status_banner(s, frames)}
<h1>Bird-strike report: {html.escape(title)}</h1><p>{html.escape(description)}</p>
<h2>Summary</h2>{summary_table(s)}
<h2>Published measurements</h2><p>Magnitudes; plotted over the matching histories below.</p>
{measurements_table(s, history)}
<h2>Bird and target</h2><p>Particles coloured by pressure [Pa], the target by its displacement
magnitude [m]; fixed camera and colour limits over the frames.</p>
<div class="frames">{pics}</div>
<h3>Animation</h3><img src="{rel(gif)}" alt="animation of the frames">
<h2>Histories</h2>{figs}
<h2>Inputs</h2><p>The case as run, in the form of <code>--set</code> overrides:</p>
<pre>{html.escape(inputs)}</pre>
<h2>Provenance</h2>{provenance(s)}
<footer>This report took {cost_s:.1f} s to write (the run: {number(s.get('wall_time_s'), 's')} wall).
</footer></body></html>
"""


def write_report(run_dir, out=None) -> Path:
    """Write ``report.html`` (images beside it) for the run in ``run_dir`` into ``out`` (default
    ``RUN_DIR/report``); print and return its path."""
    t_start = time.perf_counter()
    run_dir = Path(run_dir)
    summary, history = load_run(run_dir)
    frames, view = render.report_frames(run_dir, summary)
    out = output_folder(Path(out) if out is not None else run_dir / "report", "the report")
    shots = render.render_frames(frames, view, out / "frames")
    gif = render.write_animation([img for _, img in shots], out / "frames" / "animation.gif")
    plot_list = plots(history, summary, out / "plots")
    path = out / "report.html"
    cost = time.perf_counter() - t_start
    path.write_text(page(summary, frames, shots, gif, plot_list, history, cost, out), encoding="utf-8")
    print(f"{path}: report written in {cost:.1f} s")
    return path


def register(subparsers) -> None:
    """The ``report`` subcommand."""
    p = subparsers.add_parser("report", help="write a self-contained HTML report of a run")
    p.add_argument("run_dir", metavar="RUN_DIR", help="a run's output folder (birdstrike run --out)")
    p.add_argument("--out", metavar="DIR", help="the report's folder (default: RUN_DIR/report)")
    p.set_defaults(func=report_command)


def report_command(args) -> int:
    """``birdstrike report``: write the report, say where it is."""
    path = write_report(args.run_dir, args.out)
    print(f"open {path}")
    return 0
