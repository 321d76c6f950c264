"""Parameter sweeps on Dask: ``birdstrike sweep``.

    birdstrike sweep CASE --vary KEY=START:STOP:N [--vary KEY=[a,b,c] ...] [--set KEY=VALUE ...]
                     [--scheduler tcp://HOST:PORT | --workers N] --out DIR
    birdstrike sweep CASE --samples N [--seed S] --dist KEY=uniform:a:b|normal:mu:sigma ... --out DIR

The design: the full factorial of the ``--vary`` axes (``START:STOP:N``: N values evenly spaced,
ends included; ``[a,b,c]``: those values), or N Latin-hypercube samples (scipy.stats.qmc, seed S,
default 0: a resumed sweep has the same points) of the ``--dist`` parameters: uniform on [a, b],
or normal (mean mu, standard deviation sigma) through its ppf. Every case is built with
``load_case`` before any run is submitted.

DIR holds ``sweep.json`` (the definition), ``runs/<id>/`` (run folders, e.g. ``003_velocity=150``),
``results.csv`` and ``results.parquet`` (per run: run_id, the parameters under their keys, the
summary's scalars under their names -- status, impulse_Ns, momentum_Ns, peak_force_N ... -- and
``peak_<column>`` for its ``peaks``) and per varied parameter ``<key>.png`` (figures against it).

One Dask task per run (``client.submit(run_point, ..., retries=2, pure=False)``); finished runs
(summary.json "completed" or "diverged", with their inputs' inputs_hash) are not submitted again.
A run whose worker dies is rescheduled (up to ``distributed.scheduler.allowed-failures`` deaths);
one that raises is retried twice, then "failed"; one that diverges is "diverged", and the sweep
goes on. Workers write the run folders: with ``--scheduler`` DIR must be on a shared file system.

Default cluster: a ``distributed.LocalCluster`` with one worker process per core this process may
use (``len(os.sched_getaffinity(0))``, or ``--workers N``), one thread each, and one numba thread
per run (NUMBA_NUM_THREADS=1 in the workers' environment from their start, before they import
numba, but not left in this process, whose numba would refuse the change at its next compile;
and ``numba.set_num_threads(1)`` in the task, for clusters set up otherwise). Why: numba's
threads on top of the processes would oversubscribe the cores, and an SPH run whose threads share
a core stalls at every parallel loop -- measured here, a 2-thread numba SPH run slows 30-50x when
one of 2 cores is busy. Independent runs need no communication, so processes scale better.
"""
from __future__ import annotations

import itertools
import json
import math
import os
import re
import sys
from contextlib import contextmanager, nullcontext
from dataclasses import dataclass
from pathlib import Path
from unittest.mock import patch

import numpy as np

from .config import case_from_dict, inputs_hash, load_case, parse_value

HEADLINE = ("impulse_Ns", "impulse_ratio", "peak_force_N", "mid_pulse_force_N", "energy_error",
            "duration_s", "punctured", "first_erosion_s")
VARY_FORM = "KEY=START:STOP:N or KEY=[a,b,c], e.g. projectile.velocity=100:200:5"
DIST_FORM = "KEY=uniform:a:b or KEY=normal:mu:sigma, e.g. projectile.velocity=normal:120:5"


@dataclass(frozen=True)
class Point:
    """One run of a sweep: its id (its folder under runs/), varied values, raw case and its hash."""
    id: str
    params: dict
    raw: dict
    hash: str


@dataclass
class SweepResult:
    """A finished sweep: the results table, {run id: record}, the output folder, the runs run now."""
    table: object
    records: dict
    out: Path
    executed: list


def parse_number(text: str, what: str):
    """An int or float from its text; a one-line error naming ``what`` otherwise."""
    value = parse_value(text.strip())
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"{what}: {text.strip()!r} is not a number")
    return value


def parse_vary(text: str) -> tuple[str, list]:
    """``KEY=START:STOP:N`` (N values from START to STOP inclusive) or ``KEY=[a,b,c]``."""
    key, sep, spec = (t.strip() for t in text.partition("="))
    if spec.startswith("[") and spec.endswith("]"):
        values = [parse_value(v.strip()) for v in spec[1:-1].split(",") if v.strip()]
        if values:
            return key, values
    parts = spec.split(":")
    if not sep or not key or len(parts) != 3:
        raise ValueError(f"--vary {text!r}: expected {VARY_FORM}")
    start, stop = (parse_number(p, f"--vary {key}") for p in parts[:2])
    n = parse_number(parts[2], f"--vary {key} N")
    if not isinstance(n, int) or n < 1:
        raise ValueError(f"--vary {key}: N = {parts[2]}, expected a whole number of values >= 1")
    values = np.linspace(start, stop, n).tolist()
    if isinstance(start, int) and isinstance(stop, int) and all(v == round(v) for v in values):
        values = [int(round(v)) for v in values]
    return key, values


def parse_dist(text: str) -> tuple[str, tuple]:
    """``KEY=uniform:a:b`` (a < b) or ``KEY=normal:mu:sigma`` (sigma > 0) -> (KEY, (kind, p1, p2))."""
    key, sep, spec = (t.strip() for t in text.partition("="))
    parts = [t.strip() for t in spec.split(":")]
    if not sep or not key or len(parts) != 3:
        raise ValueError(f"--dist {text!r}: expected {DIST_FORM}")
    if parts[0] not in ("uniform", "normal"):
        raise ValueError(f"--dist {key}: unknown distribution {parts[0]!r}, expected uniform or normal")
    a, b = (float(parse_number(t, f"--dist {key}")) for t in parts[1:])
    if not (a < b if parts[0] == "uniform" else b > 0):
        raise ValueError(f"--dist {key}={spec}: expected "
                         f"{'a < b' if parts[0] == 'uniform' else 'a standard deviation sigma > 0'}")
    return key, (parts[0], a, b)


def factorial(axes: dict) -> list[dict]:
    """Every combination of the axes' values, the last axis varying fastest."""
    return [dict(zip(axes, combo)) for combo in itertools.product(*axes.values())]


def latin_hypercube(dists: dict, samples: int, seed: int) -> list[dict]:
    """``samples`` Latin-hypercube points of the distributions (uniform scaled, normal by its ppf)."""
    from scipy.stats import norm, qmc
    try:
        sampler = qmc.LatinHypercube(d=len(dists), rng=seed)
    except TypeError:                                        # scipy < 1.15
        sampler = qmc.LatinHypercube(d=len(dists), seed=seed)
    u = sampler.random(samples)
    columns = [a + u[:, j] * (b - a) if kind == "uniform" else norm.ppf(u[:, j], a, b)
               for j, (kind, a, b) in enumerate(dists.values())]
    return [dict(zip(dists, map(float, row))) for row in zip(*columns)]


def run_id(index: int, count: int, params: dict) -> str:
    """A readable, stable folder name: the index and the varied values, e.g. ``003_velocity=150``."""
    names = [k.rsplit(".", 1)[-1] for k in params]
    if len(set(names)) < len(names):
        names = list(params)
    values = [f"{v:.6g}" if isinstance(v, float) else str(v) for v in params.values()]
    text = "_".join(f"{n}={v}" for n, v in zip(names, values))
    text = re.sub(r"[^\w.=+-]", "-", text)[:120]
    return f"{index:0{max(3, len(str(count - 1)))}d}_{text}"


def build_points(case: str, sets, designs: list[dict], ids=None) -> list[Point]:
    """Every point's case built (and so checked) with ``load_case``: a bad value raises here."""
    points = []
    for i, params in enumerate(designs):
        extra = [f"{k}={json.dumps(v)}" for k, v in params.items()]   # TOML text
        try:
            _, raw = load_case(case, list(sets) + extra)
        except ValueError as exc:
            raise ValueError(f"run {', '.join(extra)}: {exc}") from None
        name = ids[i] if ids is not None else run_id(i, len(designs), params)
        points.append(Point(name, params, raw, inputs_hash(raw)))
    return points


def claim_folder(out: Path, definition: dict) -> None:
    """Write ``sweep.json``, or check that the one there defines the same sweep."""
    path = out / "sweep.json"
    definition = json.loads(json.dumps(definition))
    if path.is_file():
        old = json.loads(path.read_text())
        if old != definition:
            what = next((k for k in definition if old.get(k) != definition[k]), "definition")
            raise ValueError(f"--out {out}: holds another sweep (its {what!r} differs); expected the "
                             "same sweep to resume it, or another folder")
    else:
        path.write_text(json.dumps(definition, indent=2) + "\n")


def check_cluster_options(scheduler, workers) -> None:
    if scheduler and workers is not None:
        raise ValueError("--workers: not with --scheduler (the cluster there has its own workers)")
    if workers is not None and workers < 1:
        raise ValueError(f"--workers {workers}: expected at least 1 worker process")


@contextmanager
def dask_client(scheduler: str | None = None, workers: int | None = None, client=None):
    """The client runs go through: ``client`` itself, one of the cluster at ``scheduler``, or one
    of a LocalCluster of ``workers`` processes (default: the cores) of one thread and one numba
    thread each (module docstring)."""
    check_cluster_options(scheduler, workers)
    if client is not None:
        yield client
        return
    from distributed import Client, LocalCluster
    if scheduler:
        with Client(scheduler) as remote:
            yield remote
        return
    n = len(os.sched_getaffinity(0)) if workers is None else workers     # the usable cores
    with patch.dict(os.environ, NUMBA_NUM_THREADS="1"):    # the workers' from their start, not left here
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                               dashboard_address=":0", env={"NUMBA_NUM_THREADS": "1"})
    with cluster, Client(cluster) as local:
        yield local


def run_point(raw: dict, out: str) -> dict:
    """The Dask task: one run into ``out`` on one numba thread. A divergence is a result (its
    summary says so), not an error; returns the status, the worker's pid and numba's threads."""
    import numba
    from projectile.solver import Divergence
    from .run import run_case
    numba.set_num_threads(1)
    status, message = "completed", ""
    try:
        run_case(case_from_dict(raw), raw, Path(out), progress=False)
    except Divergence as exc:
        status, message = "diverged", str(exc)
    return dict(status=status, message=message, pid=os.getpid(), executed=True,
                numba_threads=numba.get_num_threads(), numba_pool=numba.config.NUMBA_NUM_THREADS)


def read_summary(folder: Path) -> dict | None:
    try:
        return json.loads((folder / "summary.json").read_text())
    except (OSError, ValueError):
        return None


def is_finished(folder: Path, point: Point) -> bool:
    """The run in ``folder`` completed or diverged with this point's inputs."""
    s = read_summary(folder)
    return s is not None and s.get("status") in ("completed", "diverged") and s.get("inputs_hash") == point.hash


def run_points(client, points: list[Point], runs_dir: Path, progress=True, desc="sweep") -> dict:
    """Submit the points not finished yet, one task each, and wait for them (a tqdm bar over the
    runs); returns {id: record}: the task's record, ``executed`` False for a run done earlier, or
    status "failed" with the error of a task that failed its retries."""
    from distributed import as_completed
    from tqdm import tqdm
    records = {p.id: dict(status=read_summary(runs_dir / p.id)["status"], executed=False)
               for p in points if is_finished(runs_dir / p.id, p)}
    futures = {client.submit(run_point, p.raw, str(runs_dir / p.id), retries=2, pure=False): p
               for p in points if p.id not in records}
    with tqdm(total=len(points), initial=len(records), desc=desc, unit="run",
              disable=not progress, file=sys.stderr) as bar:
        for future in as_completed(futures):
            point = futures[future]
            try:
                records[point.id] = future.result()
            except Exception as exc:                          # the run's error, after its retries
                message = f"{type(exc).__name__}: {' '.join(str(exc).split())}"
                records[point.id] = dict(status="failed", message=message, executed=True)
            bar.update(1)
    return records


def result_row(point: Point, summary: dict | None, record: dict) -> dict:
    """One table row: id, parameters, status, then the summary's scalars under their names and its
    peaks as peak_<column>."""
    row = dict(run_id=point.id, **point.params)
    if record["status"] == "failed" or summary is None:
        return dict(row, status="failed", message=record.get("message", "no summary.json"))
    row.update(status=summary.get("status"), message=summary.get("message", ""))
    for key, value in summary.items():
        if value is None or isinstance(value, (bool, int, float, str)):
            row.setdefault(key, value)
    for column, value in (summary.get("peaks") or {}).items():
        row.setdefault(f"peak_{column}", value)
    return row


def results_table(points: list[Point], runs_dir: Path, records: dict):
    """The table (a pandas DataFrame, one row per point) and the names of its peak columns."""
    import pandas as pd
    summaries = [read_summary(runs_dir / p.id) for p in points]
    table = pd.DataFrame([result_row(p, s, records[p.id]) for p, s in zip(points, summaries)])
    peaks = sorted({f"peak_{c}" for s in summaries if s for c in (s.get("peaks") or {})})
    return table, peaks


def plot_results(table, keys, figures, out: Path, lines=True) -> list[Path]:
    """One PNG per varied parameter, ``<key>.png``: each figure against it, completed runs as dots
    (``lines``: joined, one line per combination of the other parameters), diverged runs as red
    crosses; returns the files."""
    from matplotlib.figure import Figure
    from pandas import to_numeric

    def numeric(column):                                     # booleans as 0/1, text as NaN
        return to_numeric(column, errors="coerce").to_numpy(float)
    figures = [c for c in figures if c in table and np.isfinite(numeric(table[c])).any()]
    cols, paths = min(4, max(1, len(figures))), []
    rows = max(1, math.ceil(len(figures) / cols))
    done, bad = table[table["status"] == "completed"], table[table["status"] == "diverged"]
    for key in keys:
        others = [k for k in keys if k != key] if lines else []
        groups = list(done.groupby(others, sort=True)) if others else [((), done)]
        fig = Figure(figsize=(4 * cols, 3 * rows))
        fig.subplots_adjust(left=0.3 / cols, right=0.98, bottom=0.25 / rows, top=0.98,
                            wspace=0.5, hspace=0.4)
        for i, name in enumerate(figures):
            ax = fig.add_subplot(rows, cols, i + 1)
            for level, g in groups:
                g = g.sort_values(key)
                label = ", ".join(f"{k.rsplit('.', 1)[-1]}={v}" for k, v in zip(others, level))
                ax.plot(numeric(g[key]), numeric(g[name]), "o-" if lines else "o", label=label or None)
            if len(bad):
                ax.plot(numeric(bad[key]), numeric(bad[name]), "x", color="red", label="diverged")
            ax.set(xlabel=key, ylabel=name)
            if i == 0 and (others or len(bad)):
                ax.legend(fontsize="small")
        paths.append(out / f"{key}.png")
        fig.savefig(paths[-1], dpi=90)
    return paths


def design_of(vary=(), dists=(), samples=None, seed=0) -> tuple[dict, list[dict]]:
    """The sweep's definition entries and its list of points from the command's options."""
    if vary and (samples is not None or dists):
        raise ValueError("--vary: not with --samples/--dist, expected a factorial (--vary) or "
                         "Latin-hypercube samples (--samples N --dist ...)")
    if vary:
        axes = dict(parse_vary(v) for v in vary)
        if len(axes) < len(vary):
            raise ValueError("--vary: a key given twice, expected each parameter once")
        return dict(design="factorial", vary=axes), factorial(axes)
    if samples is None:
        raise ValueError("--dist: expected --samples N with it" if dists else
                         f"expected --vary {VARY_FORM}; or --samples N --dist {DIST_FORM}")
    if not dists or samples < 1:
        raise ValueError(f"--samples {samples}: expected at least 1 sample" if dists else
                         f"--samples {samples}: expected the sampled parameters' --dist {DIST_FORM}")
    law = dict(parse_dist(d) for d in dists)
    if len(law) < len(dists):
        raise ValueError("--dist: a key given twice, expected each parameter once")
    return (dict(design="latin_hypercube", dist={k: ":".join(map(str, v)) for k, v in law.items()},
                 samples=samples, seed=seed), latin_hypercube(law, samples, seed))


def run_sweep(case: str, out, vary=(), dists=(), samples=None, seed=0, sets=(), scheduler=None,
              workers=None, client=None, progress=True) -> SweepResult:
    """Run a sweep (module docstring) into ``out``; every input is checked before any run."""
    from .run import output_folder
    check_cluster_options(scheduler, workers)
    entries, designs = design_of(vary, dists, samples, seed)
    points = build_points(case, sets or (), designs)
    out = output_folder(out)
    definition = dict(case=case, sets=list(sets or ()), **entries,
                      runs=[dict(id=p.id, params=p.params) for p in points])
    claim_folder(out, definition)
    runs_dir = out / "runs"
    pending = any(not is_finished(runs_dir / p.id, p) for p in points)
    with dask_client(scheduler, workers, client) if pending else nullcontext() as c:
        records = run_points(c, points, runs_dir, progress)     # no cluster when all are done
    table, peaks = results_table(points, runs_dir, records)
    table.to_csv(out / "results.csv", index=False)
    table.to_parquet(out / "results.parquet", index=False)
    plot_results(table, list(designs[0]), [*HEADLINE, *peaks], out, entries["design"] == "factorial")
    executed = [i for i, r in records.items() if r.get("executed")]
    return SweepResult(table, records, out, executed)


def add_cluster_options(p) -> None:
    p.add_argument("--scheduler", metavar="ADDR", help="an existing Dask cluster, e.g. tcp://host:8786")
    p.add_argument("--workers", type=int, help="worker processes of the local cluster (default: "
                   "the cores this process may use)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="override a case key for every run (repeatable)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")


def register(subparsers) -> None:
    p = subparsers.add_parser("sweep", help="run a parameter sweep of a case on Dask")
    p.add_argument("case", help="built-in case name or .toml file")
    p.add_argument("--vary", action="append", default=[], metavar="KEY=START:STOP:N|KEY=[a,b]",
                   help="a factorial axis (repeatable)")
    p.add_argument("--samples", type=int, help="Latin-hypercube samples of the --dist parameters")
    p.add_argument("--seed", type=int, default=0, help="Latin-hypercube seed (default 0)")
    p.add_argument("--dist", action="append", default=[], metavar="KEY=uniform:a:b|normal:mu:sigma",
                   help="a sampled parameter's distribution (repeatable)")
    p.add_argument("--out", required=True, help="output folder")
    add_cluster_options(p)
    p.set_defaults(func=sweep_command)


def sweep_command(args) -> int:
    """0 when every run completed or diverged (the count of diverged ones printed), 1 if any failed;
    Ctrl-C raises ``Interrupted`` (the command's exit 130), the finished runs kept."""
    from .run import Interrupted
    try:
        r = run_sweep(args.case, args.out, args.vary, args.dist, args.samples, args.seed, args.set,
                      args.scheduler, args.workers, progress=not args.quiet)
    except KeyboardInterrupt:
        raise Interrupted(f"sweep stopped; finished runs kept in {args.out} (resume: same command)") from None
    n, count = len(r.table), r.table["status"].value_counts()
    failed = int(count.get("failed", 0))
    print(f"{n} runs: {count.get('completed', 0)} completed, {count.get('diverged', 0)} diverged, "
          f"{failed} failed ({len(r.executed)} run now, {n - len(r.executed)} done earlier)")
    for row in r.table[r.table["status"] == "failed"].itertuples():
        print(f"  {row.run_id}: {row.message}")
    print(f"results in {r.out / 'results.csv'} (and .parquet), plots {r.out}/<parameter>.png")
    return 1 if failed else 0
