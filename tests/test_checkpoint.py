"""Checkpoint and restart: a run to T and a run to T/2 resumed to T write the same history.csv
byte for byte and the same summary (wall times aside), for a rigid wall and for a coupled,
eroding polycarbonate plate (checkpoint after its first erosion); an interrupted run resumes from
the checkpoint it writes when stopped."""
import json
import signal

import pytest

from coupling import cli
from coupling.config import load_case
from coupling.recorder import Recorder
from coupling.run import Interrupted, resume_case, run_case

from helpers import COARSE_PC_PLATE, signal_at_step

pytestmark = pytest.mark.usefixtures("one_thread")

RIGID = ("pernas2020_rigid_150ms", ["projectile.count=300", "time.output_interval=1e-5"], 4e-4, 7e-5)
PLATE = ("cwiklak2024_pc_plate_50ms", COARSE_PC_PLATE + ["time.output_interval=2e-6"], 8e-5, 1.7e-5)
TIMINGS = {"compile_time_s", "stepping_time_s", "wall_time_s", "particle_steps_per_s", "time_split_s"}


def same_but_timings(a, b):
    return {k: v for k, v in a.items() if k not in TIMINGS} == {k: v for k, v in b.items() if k not in TIMINGS}


@pytest.mark.parametrize("case,sets,t_end,interval", [RIGID, PLATE], ids=["rigid", "eroding_plate"])
def test_half_run_resumed_equals_the_whole_run(tmp_path, case, sets, t_end, interval):
    cfg, raw = load_case(case, sets + [f"time.end={t_end}"])
    whole = run_case(cfg, raw, tmp_path / "whole", progress=False)
    cfg, raw = load_case(case, sets + [f"time.end={t_end / 2}"])
    run_case(cfg, raw, tmp_path / "half", progress=False, checkpoint_interval=interval)
    resumed = resume_case(tmp_path / "half", [f"time.end={t_end}"], progress=False)
    assert (tmp_path / "half" / "history.csv").read_bytes() == (tmp_path / "whole" / "history.csv").read_bytes()
    written = json.loads((tmp_path / "half" / "summary.json").read_text())
    assert written["status"] == "completed"
    assert same_but_timings(json.loads(json.dumps(resumed)), json.loads(json.dumps(whole)))
    if case == PLATE[0]:
        assert whole["punctured"] and whole["first_erosion_s"] < 2 * interval < t_end / 2


def test_interrupted_run_resumes_from_its_last_step(tmp_path, monkeypatch):
    case, sets, t_end, _ = RIGID
    cfg, raw = load_case(case, sets + [f"time.end={t_end}"])
    whole = run_case(cfg, raw, tmp_path / "whole", progress=False)
    after_step = signal_at_step(monkeypatch, 77, signal.SIGTERM)
    with pytest.raises(Interrupted, match="resume with: birdstrike resume"):
        run_case(cfg, raw, tmp_path / "cut", progress=False, checkpoint_interval=1.0)   # due only at a stop
    monkeypatch.setattr(Recorder, "after_step", after_step)
    assert json.loads((tmp_path / "cut" / "summary.json").read_text())["status"] == "interrupted"
    resumed = resume_case(tmp_path / "cut", progress=False)
    assert (tmp_path / "cut" / "history.csv").read_bytes() == (tmp_path / "whole" / "history.csv").read_bytes()
    assert same_but_timings(json.loads(json.dumps(resumed)), json.loads(json.dumps(whole)))
    assert not list((tmp_path / "cut").glob("last_state*"))         # the stop's state is gone


@pytest.mark.parametrize("argv,expect", [
    (["resume", "{tmp}"], "no checkpoint.pkl in it"),
    (["run", "pernas2020_rigid_150ms", "--out", "{tmp}/r", "--checkpoint-interval", "0"],
     "--checkpoint-interval = 0.0 s: expected a positive, finite interval"),
    (["run", "pernas2020_rigid_150ms", "--out", "{tmp}/r", "--checkpoint-interval", "inf"],
     "--checkpoint-interval = inf s"),
    (["run", "pernas2020_rigid_150ms", "--out", "{tmp}/r", "--threads", "0"],
     "--threads = '0': expected a whole number of threads >= 1"),
])
def test_bad_checkpoint_and_thread_input(tmp_path, capsys, argv, expect):
    rc = cli.main([a.replace("{tmp}", str(tmp_path)) for a in argv] + ["--quiet"])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and err.startswith("error: ") and "\n" not in err and expect in err


def test_resume_changes_only_the_end_time(tmp_path, capsys):
    case, sets, _, _ = RIGID
    cfg, raw = load_case(case, sets + ["time.end=1e-4"])
    run_case(cfg, raw, tmp_path, progress=False, checkpoint_interval=3e-5)
    rc = cli.main(["resume", str(tmp_path), "--set", "projectile.velocity=100", "--quiet"])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and "--set projectile.velocity: a resumed run can only change time.end" in err
    rc = cli.main(["resume", str(tmp_path), "--set", "time.end=5e-5", "--quiet"])
    assert rc == 2 and "expected an end time after the checkpoint's t = " in capsys.readouterr().err
