"""Outputs that never lie: a run claims its folder ("running", the outputs of an earlier run
removed), writes every summary atomically, and a SIGINT or SIGTERM stops it at the end of a step
with the history so far, the last state and an "interrupted" summary. Both targets implement the
``Target`` protocol the loop is written against; the progress report reads in milliseconds and
writes no carriage-return bar into a log."""
import io
import json
import os
import signal
import subprocess
import sys
import time

import pytest

from coupling import cli
from coupling.build import build_target
from coupling.config import load_case
from coupling.progress import Progress
from coupling.recorder import Recorder
from coupling.run import run_case
from coupling.target import Target

from helpers import signal_at_step

CASE = "pernas2020_rigid_150ms"
TINY = ["projectile.count=300", "time.end=2e-4", "time.output_interval=1e-5"]


def status(folder):
    return json.loads((folder / "summary.json").read_text())["status"]


def test_summary_says_running_and_earlier_outputs_go(tmp_path, monkeypatch, capsys):
    for name in ("vtk/particles_00000.vtu", "fields/strip_00000.csv", "residual_deflection.csv",
                 "last_state_00000.vtu"):
        (tmp_path / name).parent.mkdir(exist_ok=True)
        (tmp_path / name).write_text("stale\n")
    (tmp_path / "summary.json").write_text('{"status": "completed"}\n')
    seen = []
    after_step = Recorder.after_step

    def spy(self, s):
        if not seen:
            seen.append(status(tmp_path))
        after_step(self, s)

    monkeypatch.setattr(Recorder, "after_step", spy)
    cfg, raw = load_case(CASE, TINY)
    run_case(cfg, raw, tmp_path, progress=False)
    assert seen == ["running"]
    err = capsys.readouterr().err
    assert "removed the outputs of an earlier run" in err and "fields" in err and "vtk" in err
    left = sorted(p.name for p in tmp_path.iterdir())
    assert left == ["history.csv", "summary.json"], left        # no stale file, no temporary file
    assert status(tmp_path) == "completed"


def test_sigint_stops_at_the_end_of_a_step(tmp_path, monkeypatch, capsys):
    before = signal.getsignal(signal.SIGINT)       # the default, or SIG_IGN under nohup / &
    signal_at_step(monkeypatch, 30, signal.SIGINT)
    rc = cli.main(["run", CASE, "--out", str(tmp_path), "--quiet", *sum((["--set", s] for s in TINY), [])])
    err = capsys.readouterr().err.strip()
    assert rc == 130 and err.startswith("interrupted: stopped by SIGINT") and "\n" not in err
    assert "(step 30)" in err
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["status"] == "interrupted" and summary["steps"] == 30
    assert summary["time_end_s"] < 2e-4
    assert (tmp_path / "last_state_00000.vtu").is_file()
    rows = (tmp_path / "history.csv").read_text().splitlines()
    assert 2 <= len(rows) - 1 and float(rows[-1].split(",")[0]) <= summary["time_end_s"]
    assert signal.getsignal(signal.SIGINT) is before                      # handler restored


def test_sigterm_from_outside(tmp_path):
    """The command as a user runs it, stopped by SIGTERM once it has written history rows."""
    cmd = [sys.executable, "-m", "coupling.cli", "run", CASE, "--out", str(tmp_path), "--quiet",
           "--set", "projectile.count=300", "--set", "time.end=0.5", "--set", "time.output_interval=1e-6"]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    history = tmp_path / "history.csv"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and proc.poll() is None:
        if history.is_file() and len(history.read_text().splitlines()) > 20:
            break
        time.sleep(0.2)
    assert proc.poll() is None, proc.communicate()
    assert status(tmp_path) == "running"
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert err.strip().startswith("interrupted: stopped by SIGTERM") and "\n" not in err.strip()
    assert status(tmp_path) == "interrupted"


def test_out_that_is_a_file(tmp_path, capsys):
    f = tmp_path / "taken"
    f.write_text("mine\n")
    rc = cli.main(["run", CASE, "--out", str(f), "--quiet"])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and err == f"error: --out {f}: is a file, expected a folder for the run's outputs"
    assert f.read_text() == "mine\n"


@pytest.mark.parametrize("command", [["run", CASE, "--quiet"], ["mesh", "tube"],
                                     ["sweep", CASE, "--vary", "projectile.velocity=[100,150]"]])
def test_out_under_a_missing_folder(tmp_path, capsys, command):
    """A mistyped --out (its folder does not exist) is refused before any work, nothing made."""
    out = tmp_path / "no_such" / ("x.msh" if command[0] == "mesh" else "x")
    rc = cli.main([*command, "--out", str(out)])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and err == (f"error: --out {out}: the folder {out.parent} does not exist, "
                               "expected --out in an existing folder (create it first)")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.skipif(os.geteuid() == 0, reason="root may write anywhere")
def test_out_not_writable(tmp_path, capsys):
    ro = tmp_path / "ro"
    ro.mkdir(mode=0o500)
    rc = cli.main(["run", CASE, "--out", str(ro), "--quiet"])
    assert rc == 2 and "not writable" in capsys.readouterr().err


@pytest.mark.parametrize("case,sets", [(CASE, []), ("zhou2019_plate_gelatine_122ms", ["target.mesh_params.size=0.05"])])
def test_targets_implement_the_protocol(case, sets):
    cfg, _ = load_case(case, sets)
    target = build_target(cfg)
    assert isinstance(target, Target)
    assert target.refresh_surface(0.0) is False              # no erosion: the surface stays
    # no erosion figures either; the friction-clamped plate reports the mass its small border
    # elements were given (``Structure.scale_small_elements``), the rigid wall nothing
    assert set(target.figures()) == ({"added_mass_kg"} if case != CASE else set())


def test_progress_in_a_log_is_plain_lines():
    log = io.StringIO()                                      # not a terminal
    p = Progress("case", 1.6e-3, stream=log, every=0.0)
    for k in range(1, 5):
        p.update(0.4e-3 * k, 10 * k)
    p.close()
    lines = log.getvalue().splitlines()
    assert "\r" not in log.getvalue() and len(lines) == 4
    assert lines[1].startswith("case: 0.800/1.600 ms, step 20,") and lines[1].endswith("steps/s")
    quiet = io.StringIO()
    p = Progress("case", 1.6e-3, stream=quiet, every=60.0)
    for k in range(1000):
        p.update(1e-6 * k, k)
    assert quiet.getvalue() == ""                            # at most a line a minute


def test_thread_count_follows_the_usable_cores(capsys, monkeypatch):
    from coupling import threads
    monkeypatch.delenv(threads.ENV, raising=False)
    monkeypatch.setattr(threads, "usable_cores", lambda: 2)
    assert threads.choose() == 2
    assert threads.choose(5) == 2 and "warning: --threads = 5: more than the 2 cores" in capsys.readouterr().err
    monkeypatch.setenv(threads.ENV, "1")
    assert threads.choose() == 1 and threads.choose(2) == 2        # the option wins over the variable
    monkeypatch.setenv(threads.ENV, "two")
    with pytest.raises(ValueError, match="BIRDSTRIKE_THREADS = 'two': expected a whole number"):
        threads.choose()
    with pytest.raises(ValueError, match="--threads = '-1'"):
        threads.choose("-1")


@pytest.mark.parametrize("user, expected", [(None, "PASSIVE"), ("ACTIVE", "ACTIVE")])
def test_openmp_workers_sleep_unless_the_user_says_otherwise(user, expected):
    """Importing the solvers sets OpenMP's wait policy to passive (idle workers sleep instead of
    spinning: the spinning default stalled runs beside a busy process, docs/performance.md) and
    leaves a policy the user has set alone."""
    env = {k: v for k, v in os.environ.items() if k != "OMP_WAIT_POLICY"}
    if user is not None:
        env["OMP_WAIT_POLICY"] = user
    for package in ("projectile", "structure"):
        out = subprocess.run([sys.executable, "-c", f"import os, {package}; print(os.environ['OMP_WAIT_POLICY'])"],
                             env=env, capture_output=True, text=True, check=True).stdout.strip()
        assert out == expected, package
