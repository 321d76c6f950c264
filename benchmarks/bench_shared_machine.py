"""Benchmark: a run on a machine it shares, with another run or with a busy process.

Times ``birdstrike run CASE`` (default ``pernas2020_rigid_150ms``, the default thread count) as
separate processes in three settings: alone; two of it started together (the pair's wall time,
until both have finished); and one beside a busy process (a pure-Python spin loop, one core).
The goals: the pair within 2.5x the single run's wall time, the run beside the spin loop within
2x its idle time.

Each setting runs under OpenMP's passive wait policy (birdstrike's default, ``threads``) and
with the previous behaviour side by side: libgomp's own default, where a worker thread spins
after each parallel region (``OMP_WAIT_POLICY`` set to an empty value, which libgomp takes as
unset). The stepping time each run's summary reports is printed with its wall time.

    python benchmarks/bench_shared_machine.py [--case pernas2020_rigid_150ms] [--set time.end=4e-4]
        [--policies passive,previous] [--settings alone,pair,busy]
"""
from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

POLICIES = {"passive": "PASSIVE", "previous": ""}
SPIN = "import time\nwhile True:\n    pass\n"


def start_run(case, sets, policy, out: Path):
    env = dict(os.environ, OMP_WAIT_POLICY=POLICIES[policy])
    env.pop("BIRDSTRIKE_THREADS", None)
    cmd = [sys.executable, "-m", "coupling.cli", "run", case, "--quiet", "--out", str(out)]
    for s in sets:
        cmd += ["--set", s]
    return subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)


def wait_all(procs, outs) -> list[float]:
    """Wait for the runs; their stepping times [s] from the summaries."""
    stepping = []
    for p, out in zip(procs, outs):
        _, err = p.communicate()
        if p.returncode != 0:
            raise SystemExit(f"run into {out} failed:\n{err[-2000:]}")
        stepping.append(json.loads((out / "summary.json").read_text())["stepping_time_s"])
    return stepping


def timed(case, sets, policy, runs: int, busy: bool, base: Path):
    """Start ``runs`` runs together (beside a spin loop if ``busy``); return (wall s, stepping s)."""
    spin = subprocess.Popen([sys.executable, "-c", SPIN]) if busy else None
    try:
        if busy:
            time.sleep(0.5)
        outs = [base / f"{policy}-{runs}-{busy}-{k}" for k in range(runs)]
        t0 = time.perf_counter()
        procs = [start_run(case, sets, policy, out) for out in outs]
        stepping = wait_all(procs, outs)
        return time.perf_counter() - t0, stepping
    finally:
        if spin is not None:
            spin.kill()
            spin.wait()


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--case", default="pernas2020_rigid_150ms")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--policies", default="passive,previous")
    ap.add_argument("--settings", default="alone,pair,busy")
    a = ap.parse_args()
    policies = a.policies.split(",")
    settings = a.settings.split(",")
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    print(f"{a.case} {' '.join(a.set)}; {cores} cores; load average {os.getloadavg()[0]:.2f}")
    with tempfile.TemporaryDirectory() as tmp:
        base = Path(tmp)
        subprocess.run([sys.executable, "-m", "coupling.cli", "run", a.case, "--quiet", "--out", str(base / "warm"),
                        "--set", "time.end=1e-5"], check=True, stdout=subprocess.DEVNULL)   # numba's cache
        for policy in policies:
            wall = {}
            for setting in settings:
                runs, busy = {"alone": (1, False), "pair": (2, False), "busy": (1, True)}[setting]
                wall[setting], stepping = timed(a.case, a.set, policy, runs, busy, base)
                print(f"{policy:>8} {setting:>5}: wall {wall[setting]:6.1f} s, stepping "
                      + ", ".join(f"{s:.1f}" for s in stepping) + " s", flush=True)
            if "alone" in wall:
                ratios = [f"{s} / alone = {wall[s] / wall['alone']:.2f}x (goal {goal})"
                          for s, goal in (("pair", "<= 2.5x"), ("busy", "<= 2x")) if s in wall]
                print(f"{policy:>8}: " + "; ".join(ratios))
    print(f"peak resident memory of the largest run (ru_maxrss of the children): "
          f"{resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024:.0f} MiB")


if __name__ == "__main__":
    main()
