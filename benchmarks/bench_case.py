"""Benchmark: one built-in case run by the current code and by a git revision, side by side.

Runs ``birdstrike run CASE`` as separate processes: the current code, the revision REV's
(the repository as it was there, ``baseline.tree``), and the current code again, so that a
steady drift of the machine cancels in the mean of the two current runs. Prints each run's
stepping time (compile and the first step apart, as the summary books them), its split between
SPH, contact and structure, the bird and structure steps and the peak resident memory, and
the current / previous ratios; with ``--goal S`` also the stepping time against S seconds.

    python benchmarks/bench_case.py CASE --baseline REV [--set key=value ...] [--threads N] [--goal S]

e.g. ``python benchmarks/bench_case.py zhou2019_laminate_gelatine_128ms --baseline f997ee4 --goal 40``
(issue 17's goal: the laminate at the default resolution stepped in 40 s). A revision's first
run compiles its kernels into its own numba cache (counted as compile time, not stepping).
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import baseline

ROOT = Path(__file__).resolve().parents[1]


def run(code: Path, case, sets, threads, out: Path) -> dict:
    """``birdstrike run`` of the code in ``code`` into ``out``; its summary, with the process's
    peak resident memory (``os.wait4``'s ru_maxrss)."""
    env = dict(os.environ, PYTHONPATH=str(code))
    cmd = [sys.executable, "-m", "coupling.cli", "run", case, "--quiet", "--out", str(out)]
    cmd += ["--threads", str(threads)] if threads else []
    for s in sets:
        cmd += ["--set", s]
    with open(out.with_suffix(".log"), "w") as log:
        proc = subprocess.Popen(cmd, cwd=code, env=env, stdout=log, stderr=subprocess.STDOUT)
        _, status, usage = os.wait4(proc.pid, 0)
        proc.returncode = os.waitstatus_to_exitcode(status)
    if proc.returncode != 0:
        raise SystemExit(f"{code}: {' '.join(cmd)} failed:\n{out.with_suffix('.log').read_text()[-2000:]}")
    summary = json.loads((out / "summary.json").read_text())
    summary["peak_rss_MiB"] = usage.ru_maxrss / 1024
    return summary


def warm(code: Path, case, sets, threads, out: Path) -> None:
    """A run of a few steps, so that each code's numba cache holds its kernels before the timed
    runs (a revision before the summary booked the first step as compile time would count the
    structure's compile as stepping)."""
    run(code, case, [*sets, "time.end=2e-6", "time.output_interval=1e-6"], threads, out)


def line(label, s) -> str:
    split = ", ".join(f"{k[:-2]} {v:.1f}" for k, v in s["time_split_s"].items())
    return (f"  {label:>18}: stepping {s['stepping_time_s']:7.1f} s ({split} s), compile {s['compile_time_s']:.1f} s, "
            f"{s['steps']} bird / {s['target_steps']} structure steps, peak RSS {s['peak_rss_MiB']:.0f} MiB")


def same_figures(now, was, rev, shown=5) -> str:
    """The largest relative differences of the runs' headline figures (the summary's peaks and
    impulse), to see that a speed change left the results alone or by how much it moved them."""
    keys = [k for k in now.get("peaks", {}) if k in was.get("peaks", {})]
    pairs = [(k, now["peaks"][k], was["peaks"][k]) for k in keys] + [("impulse_Ns", now["impulse_Ns"], was["impulse_Ns"])]
    rel = sorted(((abs(a - b) / max(abs(b), 1e-300), k, a, b) for k, a, b in pairs
                  if isinstance(a, (int, float))), reverse=True)
    worst = "; ".join(f"{k} {a:.6g} against {b:.6g} ({d:.1e})" for d, k, a, b in rel[:shown])
    return (f"  figures: {len(rel)} peaks and the impulse; the largest relative differences to {rev}: "
            f"{worst}")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("case")
    ap.add_argument("--baseline", required=True, metavar="REV")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--threads", default="", help="numba threads of every run (default: each run's own default)")
    ap.add_argument("--goal", type=float, default=0.0, help="stepping time goal [s] of the current code")
    a = ap.parse_args()
    old = baseline.tree(a.baseline)
    print(f"{a.case} {' '.join(a.set)}: current code against {a.baseline}; load average {os.getloadavg()[0]:.2f}")
    with tempfile.TemporaryDirectory() as tmp:
        runs = [("current", ROOT), (a.baseline, old), ("current again", ROOT)]
        for k, code in enumerate((ROOT, old)):
            warm(code, a.case, a.set, a.threads, Path(tmp) / f"warm{k}")
        res = {}
        for k, (label, code) in enumerate(runs):
            res[label] = run(code, a.case, a.set, a.threads, Path(tmp) / f"run{k}")
            print(line(label, res[label]), flush=True)
    print(same_figures(res["current"], res[a.baseline], a.baseline))
    now = 0.5 * (res["current"]["stepping_time_s"] + res["current again"]["stepping_time_s"])
    was = res[a.baseline]["stepping_time_s"]
    print(f"  stepping: current (mean of two) {now:.1f} s against {was:.1f} s: {was / now:.2f}x faster"
          + (f"; goal {a.goal:g} s: {now / a.goal:.2f}x the goal ({'met' if now <= a.goal else 'not met'})"
             if a.goal else ""))


if __name__ == "__main__":
    main()
