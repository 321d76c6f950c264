"""The ballistic limit on Dask: ``birdstrike threshold``.

    birdstrike threshold CASE --vary KEY=LO:HI --until CRITERION [--tol T] [--set KEY=VALUE ...]
                         [--scheduler tcp://HOST:PORT | --workers N] --out DIR

The smallest value of KEY (e.g. ``projectile.velocity`` [m/s]) at which the criterion holds, by
k-section of the bracket [LO, HI]: the criterion must fail at LO and hold at HI (checked first, a
one-line error saying which end is wrong); then each round runs k interior points evenly spaced in
the bracket at once, k = the cluster's worker threads (bisection for k = 1, fewer points once the
bracket is within a few tolerances), and the bracket shrinks to the first point where the
criterion holds and the point before it, by a factor k + 1 per round, until it is no wider than
``--tol`` (in KEY's unit, default 1). The result is the bracket's upper end: the smallest value
found at which the criterion holds. A criterion that holds at a point and fails at a higher one is
not monotonic in KEY; the search goes on from the first point that holds and says so.

Criterion grammar (``--until``)::

    CRITERION := FIGURE | FIGURE OP NUMBER
    FIGURE    := NAME | "peaks." COLUMN      a summary.json key, or a history column's peak
    OP        := ">" | "<" | ">=" | "<="

A bare FIGURE must be a boolean summary key (``punctured``); ``peak_force_N>2e5`` or
``peaks.strain_gauge_350mm>=0.002`` compare a number. A figure that is null in a summary (e.g.
``first_erosion_s`` without erosion) does not satisfy a comparison. Anything else is a one-line
error; a figure the case's summary does not have is one after the first round.

Outputs in DIR: ``runs/<key>=<value>/`` (every run, the bracketing ones included; finished runs
are reused when the command is run again), ``threshold.json`` (the value, the bracket and every
run) and ``threshold.png`` (the figure against the varied value, the bracket shaded).
"""
from __future__ import annotations

import json
import re
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .sweep import add_cluster_options, build_points, dask_client, read_summary, run_points

GRAMMAR = "FIGURE or FIGURE>NUMBER (also <, >=, <=), FIGURE a summary key or peaks.<column>"
PATTERN = re.compile(r"\s*(?P<figure>[A-Za-z_]\w*(?:\.\w+)?)\s*(?:(?P<op>>=|<=|>|<)\s*"
                     r"(?P<value>[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?))?\s*")
COMPARE = {">": np.greater, "<": np.less, ">=": np.greater_equal, "<=": np.less_equal}


class ThresholdError(RuntimeError):
    """The search cannot go on (a run diverged or failed); one line."""


@dataclass(frozen=True)
class Criterion:
    """``figure`` (a summary key or ``peaks.<column>``), and ``op`` ``value`` for a comparison."""
    text: str
    figure: str
    op: str | None = None
    value: float | None = None

    @classmethod
    def parse(cls, text: str) -> "Criterion":
        m = PATTERN.fullmatch(text or "")
        if m is None or ("." in m["figure"] and not m["figure"].startswith("peaks.")):
            raise ValueError(f"--until {text!r}: unknown criterion, expected {GRAMMAR}")
        value = float(m["value"]) if m["value"] else None
        return cls(text.strip(), m["figure"], m["op"], value)

    def figure_of(self, summary: dict):
        """The figure in a summary (None when null); a one-line error when it has no such key."""
        source, name = summary, self.figure
        if name.startswith("peaks."):
            source, name = summary.get("peaks") or {}, name.split(".", 1)[1]
        if name not in source:
            known = ", ".join(sorted(k for k, v in source.items() if isinstance(v, (bool, int, float))))
            raise ValueError(f"--until {self.text!r}: the summary has no {self.figure!r}, expected "
                             f"one of {known}")
        return source[name]

    def holds(self, summary: dict) -> bool:
        v = self.figure_of(summary)
        if self.op is None:
            if not isinstance(v, bool):
                raise ValueError(f"--until {self.text!r}: {self.figure} = {v!r} is not true/false, "
                                 f"expected a comparison such as {self.figure}>VALUE")
            return v
        if isinstance(v, bool) or not isinstance(v, (int, float, type(None))):
            raise ValueError(f"--until {self.text!r}: {self.figure} = {v!r} is not a number")
        return v is not None and bool(COMPARE[self.op](v, self.value))


def parse_bracket(text: str) -> tuple[str, float, float]:
    """``KEY=LO:HI`` with LO < HI."""
    key, sep, spec = (text or "").partition("=")
    parts = spec.split(":")
    try:
        lo, hi = float(parts[0]), float(parts[1])
    except (ValueError, IndexError):
        lo = hi = None
    if not sep or not key.strip() or len(parts) != 2 or lo is None:
        raise ValueError(f"--vary {text!r}: expected KEY=LO:HI, e.g. projectile.velocity=100:200")
    if not lo < hi:
        raise ValueError(f"--vary {key.strip()}={spec}: LO = {lo:g} >= HI = {hi:g}, expected LO < HI")
    return key.strip(), lo, hi


def interior(lo: float, hi: float, k: int, tol: float) -> list[float]:
    """k points evenly spaced inside (lo, hi), fewer when fewer bring the bracket within tol."""
    k = max(1, min(k, int(np.ceil((hi - lo) / tol)) - 1))
    return [lo + (hi - lo) * j / (k + 1) for j in range(1, k + 1)]


def run_id(key: str, value: float) -> str:
    return f"{key.rsplit('.', 1)[-1]}={value:.10g}"


class Search:
    """The runs of one search: each value's summary, figure and verdict."""

    def __init__(self, case, key, sets, criterion, client, out: Path, progress):
        self.case, self.key, self.sets, self.criterion = case, key, list(sets), criterion
        self.client, self.runs_dir, self.progress = client, out / "runs", progress
        self.runs = {}                                       # value -> {id, holds, figure, status}

    def evaluate(self, values: list[float]) -> list[bool]:
        """Run the values (in parallel; finished runs reused) and return the criterion at each."""
        ids = [run_id(self.key, v) for v in values]
        points = build_points(self.case, self.sets, [{self.key: float(v)} for v in values], ids)
        self.runs_dir.mkdir(parents=True, exist_ok=True)
        records = run_points(self.client, points, self.runs_dir, self.progress, desc="threshold")
        for v, p in zip(values, points):
            r, s = records[p.id], read_summary(self.runs_dir / p.id)
            if r["status"] != "completed" or s is None:
                why = r.get("message") or (s or {}).get("message", "")
                raise ThresholdError(f"run {p.id} {r['status']} ({why}): the criterion cannot be "
                                     "judged there; narrow the bracket or fix the case")
            holds, figure = self.criterion.holds(s), self.criterion.figure_of(s)
            self.runs[v] = dict(id=p.id, value=v, holds=holds, figure=figure, status=r["status"])
        return [self.runs[v]["holds"] for v in values]


def find_threshold(case: str, vary: str, until: str, out, tol=1.0, sets=(), scheduler=None,
                   workers=None, client=None, progress=True) -> dict:
    """The search (module docstring); writes threshold.json and threshold.png, returns the result."""
    from .run import output_folder
    key, lo, hi = parse_bracket(vary)
    criterion = Criterion.parse(until)
    if not tol > 0:
        raise ValueError(f"--tol {tol:g}: expected a positive tolerance in the unit of {key}")
    build_points(case, sets, [{key: lo}, {key: hi}])         # bad input before any run
    out = output_folder(out)
    with dask_client(scheduler, workers, client) as c:
        k = max(1, sum(c.nthreads().values()))
        search = Search(case, key, sets, criterion, c, out, progress)
        at_lo, at_hi = search.evaluate([lo, hi])
        if at_lo or not at_hi:
            end, value, want, fix = ("LO", lo, "fail", "lower") if at_lo else ("HI", hi, "hold", "raise")
            raise ValueError(f"--until {criterion.text!r}: {'holds' if at_lo else 'fails'} at {end}: "
                             f"{key} = {value:g}, expected it to {want} there ({fix} {end})")
        rounds, monotonic = 0, True
        while hi - lo > tol:
            xs = interior(lo, hi, k, tol)
            verdicts = search.evaluate(xs)
            first = verdicts.index(True) if True in verdicts else len(xs)
            monotonic &= all(verdicts[first:])
            lo, hi = ([lo] + xs)[first], (xs + [hi])[first]
            rounds += 1
    result = dict(case=case, sets=list(sets), key=key, criterion=criterion.text, tol=tol, value=hi,
                  bracket=[lo, hi], rounds=rounds, workers=k, monotonic=monotonic,
                  runs=[search.runs[v] for v in sorted(search.runs)])
    (out / "threshold.json").write_text(json.dumps(result, indent=2) + "\n")
    plot_threshold(result, out / "threshold.png")
    return result


def plot_threshold(result: dict, path: Path) -> None:
    """The figure (the verdict as 0/1 for a boolean criterion) against the varied value; runs
    where the criterion holds filled, fails hollow; the final bracket shaded, the limit dashed."""
    from matplotlib.figure import Figure
    runs = result["runs"]
    x = np.array([r["value"] for r in runs])
    y = np.array([np.nan if r["figure"] is None else float(r["figure"]) for r in runs])
    holds = np.array([r["holds"] for r in runs])
    fig = Figure(figsize=(6, 4))
    ax = fig.add_subplot()
    ax.plot(x, y, "-", color="0.7")
    ax.plot(x[holds], y[holds], "o", color="C3", label="criterion holds")
    ax.plot(x[~holds], y[~holds], "o", mfc="none", color="C0", label="criterion fails")
    ax.axvspan(*result["bracket"], color="C1", alpha=0.3, label="final bracket")
    ax.axvline(result["value"], color="C1", ls="--", label=f"limit {result['value']:.4g}")
    name = Criterion.parse(result["criterion"])
    if name.value is not None:
        ax.axhline(name.value, color="0.4", ls=":")
    ax.set(xlabel=result["key"], ylabel=name.figure, title=f"until {result['criterion']}")
    ax.legend(fontsize="small")
    fig.savefig(path, dpi=100, bbox_inches="tight")


def register(subparsers) -> None:
    p = subparsers.add_parser("threshold", help="smallest value of a parameter at which a "
                              "criterion holds (ballistic limit), by k-section on Dask")
    p.add_argument("case", help="built-in case name or .toml file")
    p.add_argument("--vary", required=True, metavar="KEY=LO:HI",
                   help="the parameter and its bracket, e.g. projectile.velocity=100:200")
    p.add_argument("--until", required=True, metavar="CRITERION",
                   help=f"e.g. punctured, peak_force_N>2e5 ({GRAMMAR})")
    p.add_argument("--tol", type=float, default=1.0, help="final bracket width in KEY's unit (default 1)")
    p.add_argument("--out", required=True, help="output folder")
    add_cluster_options(p)
    p.set_defaults(func=threshold_command)


def threshold_command(args) -> int:
    """0 with the limit found; 1 when a run diverged or failed on the way; Ctrl-C raises
    ``Interrupted`` (the command's exit 130), the finished runs kept for the next try."""
    from .run import Interrupted
    try:
        r = find_threshold(args.case, args.vary, args.until, args.out, args.tol, args.set,
                           args.scheduler, args.workers, progress=not args.quiet)
    except ThresholdError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        raise Interrupted(f"search stopped; finished runs kept in {args.out} (resume: same command)") from None
    lo, hi = r["bracket"]
    print(f"{r['key']} = {hi:.6g}: smallest value found where '{r['criterion']}' holds (fails at "
          f"{lo:.6g}; bracket {hi - lo:.3g} <= tol {r['tol']:g}) after {len(r['runs'])} runs in "
          f"{r['rounds']} rounds of up to {r['workers']}")
    if not r["monotonic"]:
        print("warning: the criterion failed above a value where it held (not monotonic)")
    print(f"runs in {Path(args.out) / 'runs'}, result in threshold.json, plot threshold.png")
    return 0
