"""`birdstrike validate`: the validation matrix, one row per quantity against its reference.

    birdstrike validate [--quick | --full] [--out DIR] [--json] [--only NAME ...]

Each row: case, quantity, computed, reference, source, band, pass (the rows and their bands, with
the reasons, are in ``coupling.validation_rows``). Writes ``DIR/validation.csv`` and
``DIR/validation.html`` with overlay plots (PNG beside it); each case's run is in
``DIR/runs/<case>/``. ``--quick`` (default): coarse resolutions, a few minutes on two cores;
``--full``: the published resolutions (tens of minutes). Exit status 1 when a row fails, else 0;
a row skipped in quick mode ("skipped (full only)") is no failure.

Python: ``validate(quick=True, out="validation", only=None) -> list[dict]`` (the rows).
"""
from __future__ import annotations

import contextlib
import csv
import html
import json
import sys
import time
from pathlib import Path

import numpy as np

from meshes.validation import require

from .reference import MEASUREMENTS
from .validation_rows import (FITTED_MODES, GROUPS, MEASURED, NOMINAL_BAND, RIGID_FULL,
                              UPDATED_BAND)

COLUMNS = ("group", "case", "quantity", "computed", "reference", "deviation", "unit", "source",
           "band", "pass", "status", "why", "settings", "message")
TABLE = ("case", "quantity", "computed", "reference", "deviation", "source", "band", "status")


def select_groups(only) -> list[str]:
    """The groups to run, in matrix order; an unknown name is a one-line ValueError."""
    if not only:
        return list(GROUPS)
    unknown = [n for n in only if n not in GROUPS]
    if unknown:
        raise ValueError(f"--only {unknown[0]!r}: unknown group, expected one of "
                         f"{', '.join(GROUPS)}")
    return [g for g in GROUPS if g in only]


def validate(quick: bool = True, out="validation", only=None, log=None,
             threads: int | None = None) -> list[dict]:
    """Run the validation matrix (or the groups in ``only``); write ``out/validation.csv`` and
    ``out/validation.html`` with its plots; return the rows. ``log``: progress lines (stderr).
    ``threads``: numba threads (default: 1 for quick, whose small models gain nothing from
    threads and stall 10-50x on a loaded machine; numba's default for full)."""
    groups = select_groups(only)
    log = log or (lambda text: print(text, file=sys.stderr, flush=True))
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    with numba_threads(threads or (1 if quick else None)):
        for g in groups:
            rows += GROUPS[g](quick, out, log)
    write_csv(out / "validation.csv", rows)
    write_html(out / "validation.html", rows, plots(rows, out), quick)
    return rows


@contextlib.contextmanager
def numba_threads(n: int | None):
    """Run numba's parallel kernels on ``n`` threads inside (None: leave them as they are)."""
    import numba
    before = numba.get_num_threads()
    numba.set_num_threads(min(n, numba.config.NUMBA_NUM_THREADS) if n else before)
    try:
        yield
    finally:
        numba.set_num_threads(before)


def exit_status(rows) -> int:
    """1 when a row failed (a skipped row does not), else 0."""
    return int(any(r["pass"] is False for r in rows))


def _fmt(v, column="") -> str:
    if v is None:
        return "-"
    if column == "deviation":
        return f"{100 * v:+.1f} %"
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return str(v)
    return f"{v:.4g}"


def format_table(rows) -> str:
    """The rows as a plain-text table (the columns of TABLE)."""
    cells = [[_fmt(r[c], c) + (f" {r['unit']}" if c in ("computed", "reference") and r["unit"]
                            and r[c] is not None else "") for c in TABLE] for r in rows]
    head = list(TABLE[:-1]) + ["pass"]
    width = [max(len(x) for x in col) for col in zip(head, *cells)]
    lines = ["  ".join(x.ljust(w) for x, w in zip(line, width)).rstrip() for line in [head] + cells]
    lines.insert(1, "  ".join("-" * w for w in width))
    return "\n".join(lines)


def write_csv(path: Path, rows) -> None:
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=COLUMNS)
        w.writeheader()
        w.writerows({k: ("" if r[k] is None else r[k]) for k in COLUMNS} for r in rows)


# --- plots ------------------------------------------------------------------------------------
def _figure(ncols=1):
    from matplotlib.figure import Figure
    fig = Figure(figsize=(5.2 * ncols, 3.8), layout="constrained")
    return fig, fig.subplots(1, ncols, squeeze=False)[0]


def _run_data(out: Path, case: str):
    """(summary, history) of a case's completed run, or None (not run, diverged, empty)."""
    folder = out / "runs" / case
    try:
        summary = json.loads((folder / "summary.json").read_text())
        hist = np.genfromtxt(folder / "history.csv", delimiter=",", names=True)
    except (OSError, ValueError):
        return None
    return (summary, hist) if summary.get("status") == "completed" and hist.size > 1 else None


def plot_rigid(out: Path, cases) -> str | None:
    """Impulse / m u0 and contact force / rho0 A u0^2 over t / (L/u0) against the theory."""
    fig, (a, b) = _figure(2)
    drawn = False
    for case in cases:
        data = _run_data(out, case)
        if data is None:
            continue
        s, h = data
        tau = (h["time_s"] - s["first_contact_s"]) / s["duration_theory_s"]
        a.plot(tau, h["impulse_Ns"] / s["momentum_Ns"], label=case)
        force = np.convolve(h["contact_force_N"], np.ones(5) / 5, mode="same")
        b.plot(tau, force / s["stagnation_force_theory_N"], lw=0.8, label=case)
        drawn = True
    if not drawn:
        return None
    a.axhline(1.0, color="k", ls="--", label="theory: m u0")
    b.axhline(1.0, color="k", ls="--", label="theory: rho0 A u0^2")
    a.set(xlabel="(t - t0) / (L/u0)", ylabel="impulse / m u0", title="rigid wall: impulse")
    b.set(xlabel="(t - t0) / (L/u0)", ylabel="contact force / rho0 A u0^2",
          title="rigid wall: force (5-sample mean)", ylim=(0, 4))
    a.legend(fontsize=7)
    return _save(fig, out, "rigid_theory.png")


def plot_modal(out: Path) -> str | None:
    """Computed (nominal, updated) and measured frequencies of the tube, and their errors."""
    path = out / "runs" / "pernas2020_tube_modal" / "modal.json"
    if not path.is_file():
        return None
    t = json.loads(path.read_text())
    fig, (a, b) = _figure(2)
    n = np.arange(1, len(t["measured_hz"]) + 1)
    fm = np.array(t["measured_hz"], float)
    a.plot(n, fm, "ks", label="measured [Pernas2020]")
    for key, style, label in (("nominal_hz", "o--", "nominal"),
                              ("updated_hz", "^-", f"updated (fitted on 1-{FITTED_MODES})")):
        f = np.array([np.nan if x is None else x for x in t[key]], float)
        a.plot(n, f, style, label=label)
        b.plot(n, 100 * (f / fm - 1), style, label=label)
    for band, c in ((NOMINAL_BAND, "C0"), (UPDATED_BAND, "C1")):
        b.axhspan(-100 * band.width, 100 * band.width, color=c, alpha=0.12)
    b.axhline(0, color="k", lw=0.6)
    a.set(xlabel="longitudinal mode", ylabel="frequency [Hz]", title="free-free tube modes")
    b.set(xlabel="longitudinal mode", ylabel="error [%]",
          title=f"bands: {NOMINAL_BAND.text()} nominal, {UPDATED_BAND.text()} updated")
    a.legend(fontsize=7)
    b.legend(fontsize=7)
    return _save(fig, out, "modal.png")


SCALES = {"strain": (1e6, "microstrain"), "m": (1e3, "mm")}   # plot units of a history column


def plot_measurement(out: Path, m) -> str | None:
    """A history column against its published figure and band (figures read from a history)."""
    data = _run_data(out, m.case) if m.reading != "summary" else None
    if data is None or m.quantity not in data[1].dtype.names:
        return None
    s, h = data
    k, unit = SCALES.get(m.unit, (1.0, m.unit))
    t0 = s["first_contact_s"] if m.reading == "first_peak" else 0.0
    t, y = 1e3 * (h["time_s"] - t0), k * h[m.quantity]
    sign = -1.0 if abs(y.min()) > abs(y.max()) else 1.0   # compression negative: band below 0
    ref = sign * k * m.value
    fig, (a,) = _figure()
    a.plot(t, y, label=f"computed ({s['particles']} particles)")
    a.axhspan(ref * (1 - m.band), ref * (1 + m.band), color="C1", alpha=0.25,
              label=f"{m.source}: {k * m.value:g} {unit} ± {100 * m.band:g} %")
    a.axhline(ref, color="C1", lw=1)
    if m.window_s:
        a.axvspan(0, 1e3 * m.window_s, color="0.5", alpha=0.1, label="window of the first peak")
    a.set(xlabel="t - first contact [ms]" if t0 else "t [ms]", ylabel=f"{m.quantity} [{unit}]",
          title=m.case)
    a.legend(fontsize=7)
    return _save(fig, out, f"{m.case}.png")


def _save(fig, out: Path, name: str) -> str:
    fig.savefig(out / name, dpi=110)
    return name


def plots(rows, out: Path) -> list[tuple[str, str]]:
    """(file name, caption) of the overlay plots of the groups that ran."""
    ran = {r["case"] for r in rows if r["pass"] is not None}
    shots = []
    rigid = [c for c in RIGID_FULL if c in ran]
    if rigid:
        shots.append((plot_rigid(out, rigid), "Rigid wall: impulse and force against the theory"))
    if "pernas2020_tube_modal" in ran:
        shots.append((plot_modal(out), "[Pernas2020] tube: modal table, computed against measured"))
    for m in MEASUREMENTS:
        if m.case in ran and m.case in MEASURED and m.band is not None:
            shots.append((plot_measurement(out, m), f"{m.case}: {m.quantity} against {m.source}"))
    return [(name, caption) for name, caption in shots if name]


# --- HTML -------------------------------------------------------------------------------------
NUMBERS = ("computed", "reference", "deviation")
STYLE = ("body{font-family:sans-serif;margin:1.5em}table{border-collapse:collapse;font-size:90%}"
         "td,th{border:1px solid #ccc;padding:3px 6px;text-align:left}.pass{background:#dfd}"
         ".FAIL{background:#fdd}.skipped{background:#eee}img{max-width:100%}")


def write_html(path: Path, rows, images, quick: bool) -> None:
    """A small self-contained page: the table (status coloured, the reasons of the bands as
    tooltips) and the plots."""
    cols = ("case", "quantity", "computed", "reference", "unit", "deviation", "source", "band",
            "status", "settings", "message")
    head = "".join(f"<th>{c}</th>" for c in cols)
    body = []
    for r in rows:
        cls = r["status"].split()[0]
        cells = "".join(f"<td>{html.escape(_fmt(r[c], c) if c in NUMBERS else str(r[c]))}</td>"
                        for c in cols)
        body.append(f'<tr class="{cls}" title="{html.escape(r["why"])}">{cells}</tr>')
    figs = "".join(f'<figure><img src="{html.escape(n)}" alt="{html.escape(c)}"><figcaption>'
                   f"{html.escape(c)}</figcaption></figure>" for n, c in images)
    failed = sum(r["pass"] is False for r in rows)
    mode = "quick" if quick else "full"
    path.write_text(
        f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>birdstrike validation</title>"
        f"<style>{STYLE}</style></head><body><h1>birdstrike validation ({mode})</h1>"
        f"<p>{len(rows)} rows, {failed} failed; hover a row for the reason of its band. Generated "
        f"{time.strftime('%Y-%m-%d %H:%M')}.</p><table><tr>{head}</tr>{''.join(body)}</table>"
        f"{figs}</body></html>\n")


# --- CLI --------------------------------------------------------------------------------------
def register(subparsers) -> None:
    p = subparsers.add_parser("validate", help="run the validation matrix against theory and the "
                              "published measurements")
    mode = p.add_mutually_exclusive_group()
    mode.add_argument("--quick", dest="full", action="store_false",
                      help="coarse resolutions, a few minutes (default)")
    mode.add_argument("--full", dest="full", action="store_true",
                      help="the published resolutions (tens of minutes)")
    p.add_argument("--out", default="validation", help="output folder (default: validation)")
    p.add_argument("--json", action="store_true", help="print the rows as JSON")
    p.add_argument("--threads", type=int, metavar="N",
                   help="numba threads (default: 1 for --quick, all for --full)")
    p.add_argument("--only", action="extend", nargs="+", metavar="NAME",
                   help=f"run only these groups: {', '.join(GROUPS)} (repeatable)")
    p.set_defaults(func=validate_command, full=False)


def validate_command(args) -> int:
    """Run, print the table (or JSON) and return 1 when a row failed, else 0."""
    t0 = time.perf_counter()
    require("--threads", args.threads is None or args.threads >= 1, args.threads, "", "a number of threads >= 1")
    rows = validate(quick=not args.full, out=args.out, only=args.only, threads=args.threads)
    failed = sum(r["pass"] is False for r in rows)
    say = (lambda text: print(text, file=sys.stderr)) if args.json else print
    if args.json:
        print(json.dumps(rows, indent=1))
    else:
        print(format_table(rows))
    say(f"{len(rows)} rows, {failed} failed, in {time.perf_counter() - t0:.0f} s; wrote "
        f"{Path(args.out) / 'validation.csv'} and {Path(args.out) / 'validation.html'}")
    return exit_status(rows)
