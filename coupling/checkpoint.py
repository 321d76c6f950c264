"""Checkpoint and restart: a run continued from a checkpoint writes the same history, bit for bit.

A checkpoint is the whole state of a run at the end of a step: the bird (particles, neighbour
lists and the positions they were built at), the target (displacements, velocities, material
history, eroded elements and the contact surface that follows them), the coupling's state
(impulse, force, running figures), the recorder's (history rows, peaks, schedules, VTU series),
the inputs and the checkpoint schedule. It is pickled as one object graph with cloudpickle
(shared references stay shared; the structure's energy hooks are closures) and written
atomically (temporary file, then a rename). Nothing is rebuilt on restart: a rebuilt neighbour
list would sum the pair forces in another order and the run would drift from the uninterrupted
one at round-off.

Checkpoints are written at the end of the first step at or past each multiple of the interval
[s of simulated time], never at a step cut short by the end time (a longer run does not take
that step), and when a run is interrupted (SIGINT/SIGTERM). ``resume_case`` continues from the
last one: the history is written anew up to its rows and the run goes on to the end time, which
``--set time.end=T`` may move. A run to T/2 resumed to T so takes the same steps as a run to T and
writes the same ``history.csv`` byte for byte, with the same numba kernels (a kernel compiled in
the same process can differ at round-off from one loaded from numba's cache).
"""
from __future__ import annotations

import math
import os
from pathlib import Path

import cloudpickle

from meshes.validation import number, require

from .build import warm_kernels
from .config import apply_sets, case_from_dict
from .finish import VERSION, started
from .outputs import remove_earlier_outputs, write_json

FILE = "checkpoint.pkl"
RESUMABLE_KEYS = ("time.end", "time.max_steps")


def check_interval(interval: float) -> float:
    return number("--checkpoint-interval", interval, "s", "a positive, finite interval of simulated time",
                  lambda v: 0 < v < math.inf, finite=False)   # inf: this message, not "a finite number, ..."


class Checkpoints:
    """The checkpoint schedule of a run writing into ``folder``: every ``interval`` [s]."""

    def __init__(self, folder: Path, interval: float, next_s: float | None = None):
        self.path = Path(folder) / FILE
        self.interval = check_interval(interval)
        self.next_s = self.interval if next_s is None else next_s

    def after_step(self, run) -> None:
        """Write a checkpoint when one is due and the run goes on (not at its last step)."""
        t = run.cfg.time
        st = run.solver.state
        if st.t >= self.next_s and run.scheme.running(t.end, t.max_steps):
            self.next_s = (math.floor(st.t / self.interval) + 1) * self.interval
            self.save(run)

    def save(self, run) -> None:
        blob = cloudpickle.dumps(dict(version=VERSION, run=run, interval=self.interval, next_s=self.next_s))
        tmp = self.path.with_name(f".{self.path.name}.tmp")
        tmp.write_bytes(blob)
        os.replace(tmp, self.path)


def load(folder) -> tuple:
    """(run, checkpoint schedule) from the checkpoint in ``folder``; one-line errors when there is
    none or it was written by another version."""
    folder = Path(folder)
    path = folder / FILE
    if not path.is_file():
        raise ValueError(f"resume {folder}: no {FILE} in it, expected the folder of a run made with "
                         "--checkpoint-interval")
    with open(path, "rb") as f:
        data = cloudpickle.load(f)
    if data.get("version") != VERSION:
        raise ValueError(f"resume {folder}: checkpoint of birdstrike {data.get('version')}, expected one of "
                         f"this version ({VERSION})")
    run = data["run"]
    relocate(run, folder)
    return run, Checkpoints(folder, data["interval"], data["next_s"])


def relocate(run, folder: Path) -> None:
    """Point the run's outputs at ``folder`` (the run folder may have moved since the checkpoint)."""
    rec = run.recorder
    run.out = rec.out = folder
    rec.history.path = folder / "history.csv"
    if rec.vtk is not None:
        for series in rec.vtk:
            series.folder = folder / series.folder.name


def prepare_resume(folder, sets=(), checkpoint_interval: float | None = None):
    """The run of ``folder`` at its last checkpoint, with the end time ``sets`` may move
    (``time.end``, ``time.max_steps`` only), ready to march; returns (run, checkpoints)."""
    run, checkpoints = load(folder)
    for item in sets or ():
        key = item.split("=", 1)[0].strip()
        if key not in RESUMABLE_KEYS:
            raise ValueError(f"--set {key}: a resumed run can only change {', '.join(RESUMABLE_KEYS)} "
                             "(the rest is the checkpoint's state)")
    raw = apply_sets(run.raw, sets)
    cfg = case_from_dict(raw)
    st = run.solver.state
    require("time.end", cfg.time.end > st.t, cfg.time.end, "s",
            f"an end time after the checkpoint's t = {st.t:.6g} s")
    run.cfg = run.recorder.cfg = cfg
    run.raw = raw
    if checkpoint_interval is not None:
        checkpoints.interval = check_interval(checkpoint_interval)
    run.compile_s, run.first_step_s = warm_kernels(cfg), None
    remove_earlier_outputs(run.out, ("last_state*", "residual_deflection.csv", "report"))
    write_json(run.out / "summary.json", started(run))
    run.recorder.history.reopen()
    return run, checkpoints
