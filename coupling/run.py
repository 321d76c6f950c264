"""The impact driver: one case from its configuration to its outputs.

``run_case`` does three things:

1. set up: compile (or load from numba's cache) the kernels, build the target and the bird
   (``build``), the partitioned scheme (``scheme``) and the recorder (``recorder``); every check
   of the inputs happens here, before any stepping. Then the outputs of an earlier run in the
   folder are removed (said on stderr) and ``summary.json`` says ``"status": "running"``;
2. march: the scheme's step until the end time, the recorder after each step. A divergence
   (non-finite state, particles lost) or SIGINT/SIGTERM stops the march at the end of the
   current step and writes the last state;
3. finish (``finish``): the target's relaxation, its figures and ``summary.json`` with the
   status ("completed", "diverged" or "interrupted"). A run that did not complete raises
   after its outputs are written.

Every summary write is atomic (a temporary file renamed over the old one), so a killed run leaves
"running", never a stale "completed".
"""
from __future__ import annotations

import signal
import threading
import time
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

from projectile.solver import Divergence, SPHSolver

from .build import build_bird, build_target, report_fit, warm_kernels
from .config import CaseConfig
from .finish import finish, started
from .checkpoint import Checkpoints, check_interval, prepare_resume
from .outputs import output_folder, remove_earlier_outputs, write_json
from .progress import Progress
from .recorder import Recorder
from .scheme import CouplingState, PartitionedScheme
from .target import Target

class Interrupted(RuntimeError):
    """A run stopped by SIGINT or SIGTERM (its outputs so far are written)."""


@dataclass
class Run:
    """One run's parts: its case, output folder, the two sides and what couples and records them."""
    cfg: CaseConfig
    raw: dict
    out: Path
    solver: SPHSolver
    info: dict
    d0: float
    target: Target
    scheme: PartitionedScheme
    state: CouplingState
    recorder: Recorder
    compile_s: float
    first_step_s: float | None = None    # (``step``; None: not yet taken in this process)


def run_case(cfg: CaseConfig, raw: dict, out: Path, progress=True, snapshots=False, checkpoint_interval=None):
    """Run a case; write its outputs under ``out``; return the summary dictionary. ``snapshots``:
    keep the frames a report renders when the case writes no VTU series; ``checkpoint_interval``
    [s of simulated time]: write a checkpoint that often (None: none; ``checkpoint``)."""
    t_start = time.perf_counter()
    if checkpoint_interval is not None:
        check_interval(checkpoint_interval)
    run = set_up(cfg, raw, out, snapshots)
    checkpoints = Checkpoints(run.out, checkpoint_interval) if checkpoint_interval is not None else None
    return complete(run, t_start, progress, checkpoints)


def resume_case(folder, sets=(), progress=True, checkpoint_interval=None):
    """Continue the run in ``folder`` from its last checkpoint (``checkpoint``), to the end time
    ``sets`` may move (``time.end=T``); returns the summary dictionary."""
    t_start = time.perf_counter()
    run, checkpoints = prepare_resume(folder, sets, checkpoint_interval)
    return complete(run, t_start, progress, checkpoints)


def complete(run: Run, t_start: float, progress=True, checkpoints=None):
    """March a set-up run to its end and finish it; raise when it did not complete."""
    t_loop = time.perf_counter()
    status, message = march(run, progress, checkpoints)
    first = run.first_step_s or 0.0
    stepping_s = time.perf_counter() - t_loop - first
    run.compile_s += first
    run.recorder.close(run.state, status == "completed")
    summary = finish(run, status, message, stepping_s, t_start)
    if status == "diverged":
        raise Divergence(f"{message}; last state and history written to {run.out}")
    if status == "interrupted":
        raise Interrupted(f"{message}; history, last state and summary written to {run.out}")
    return summary


def set_up(cfg: CaseConfig, raw: dict, out, snapshots=False) -> Run:
    """Everything before the first step, inputs checked; then the folder is claimed for the run."""
    out = output_folder(out)
    p = cfg.projectile
    compile_s = warm_kernels(cfg)
    target = build_target(cfg)
    solver, info, d0 = build_bird(cfg, target)
    dt_stable = solver.stable_dt()
    if cfg.time.dt > dt_stable:
        raise ValueError(f"time.dt = {cfg.time.dt:.4g} s: above the stable step {dt_stable:.4g} s "
                         "(expected a step at or below it, or 0 for automatic)")
    scheme = PartitionedScheme(solver, target, cfg.contact, d0, cfg.time.dt or dt_stable, cfg.time.dt)
    state = scheme.start()
    report_fit(p.geometry, info)
    remove_earlier_outputs(out)
    run = Run(cfg, raw, out, solver, info, d0, target, scheme, state, None, compile_s)
    write_json(out / "summary.json", started(run))
    run.recorder = Recorder(out, cfg, solver, target, snapshots)
    return run


def march(run: Run, progress=True, checkpoints=None) -> tuple[str, str]:
    """Step to the end time; returns (status, message)."""
    t = run.cfg.time
    st = run.solver.state
    bar = Progress(run.cfg.name, t.end) if progress else None
    if not run.recorder.history.rows:
        run.recorder.record(run.state)
    with stop_signals() as caught:
        try:
            while run.scheme.running(t.end, t.max_steps):
                step(run)
                run.recorder.after_step(run.state)
                if checkpoints is not None:
                    checkpoints.after_step(run)
                if bar is not None:
                    bar.update(st.t, st.step)
                if caught:
                    return stopped(run, checkpoints, f"stopped by {caught[0]} at t = {st.t:.6g} s (step {st.step})")
        except Divergence as exc:
            run.recorder.last_state()
            return "diverged", str(exc)
        finally:
            if bar is not None:
                bar.close()
    return "completed", ""


def step(run: Run) -> None:
    """One step of the scheme. The first one in this process is timed apart (``first_step_s``,
    booked as compile time, and left out of the time split): numba compiles the target's
    kernels, or loads them from its cache, on their first call, which ``warm_kernels`` does not
    cover."""
    if run.first_step_s is not None:
        run.scheme.step(run.state, run.cfg.time.end)
        return
    split = dict(run.state.time_split_s)
    t0 = time.perf_counter()
    run.scheme.step(run.state, run.cfg.time.end)
    run.first_step_s = time.perf_counter() - t0
    run.state.time_split_s.update(split)


def stopped(run: Run, checkpoints, message: str) -> tuple[str, str]:
    """An interrupted run: its last state, and a checkpoint to resume from when it keeps them."""
    run.recorder.last_state()
    if checkpoints is not None:
        checkpoints.save(run)
        message += "; resume with: birdstrike resume " + str(run.out)
    return "interrupted", message


@contextmanager
def stop_signals():
    """While inside, SIGINT and SIGTERM append their name to the yielded list instead of stopping
    the process (the march stops at the end of the step); a second one stops it at once. Outside
    the main thread (a Dask worker's task) signals are left alone."""
    caught = []
    if threading.current_thread() is not threading.main_thread():
        yield caught
        return
    names = {signal.SIGINT: "SIGINT", signal.SIGTERM: "SIGTERM"}
    old = {sig: signal.getsignal(sig) for sig in names}

    def handler(sig, frame):
        if caught:                                           # the second signal: stop now
            signal.signal(sig, old[sig])
            signal.raise_signal(sig)
        caught.append(names[sig])

    for sig in names:
        signal.signal(sig, handler)
    try:
        yield caught
    finally:
        for sig, h in old.items():
            signal.signal(sig, h)
