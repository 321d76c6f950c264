"""The ballistic limit (coupling.threshold): the criterion grammar, bad input, and a k-section on
two workers for the puncture speed of the coarse polycarbonate plate of tests/helpers.py (within
60 us it punctures at 140 m/s and not at 40 m/s): the bracket ends are runs on either
side of the criterion, no wider than the tolerance, reached in fewer rounds than bisection."""
import argparse
import json
import math

import pytest

from coupling import threshold
from coupling.threshold import Criterion, find_threshold, interior, parse_bracket
from helpers import COARSE_PC_PLATE

CASE = "cwiklak2024_pc_plate_50ms"
SETS = COARSE_PC_PLATE + ["time.end=6e-5"]
SUMMARY = {"punctured": True, "peak_force_N": 2.0e5, "first_erosion_s": None, "status": "completed",
           "peaks": {"strain_gauge_350mm": 0.003, "contact_force_N": 1.5e5}}


@pytest.fixture(scope="module")
def limit(client, tmp_path_factory):
    out = tmp_path_factory.mktemp("limit")
    return out, find_threshold(CASE, "projectile.velocity=40:140", "punctured", out, tol=5,
                               sets=SETS, client=client, progress=False)


@pytest.mark.parametrize("text, expected", [
    ("punctured", True),
    ("peak_force_N>1e5", True),
    ("peak_force_N > 2e5", False),
    ("peak_force_N>=2e5", True),
    ("peak_force_N<2.5e5", True),
    ("peaks.strain_gauge_350mm>=0.002", True),
    ("peaks.contact_force_N<1e5", False),
    ("first_erosion_s<1", False),                             # null: no erosion, never satisfied
])
def test_criterion_on_a_summary(text, expected):
    assert Criterion.parse(text).holds(SUMMARY) is expected


@pytest.mark.parametrize("text", ["punctured==true", "peak_force_N>", "peak_force_N>abc", "> 3",
                                  "summary.peak_force_N>1", "peak force>1", "", "punctured and x"])
def test_unknown_criterion_is_one_line(text):
    with pytest.raises(ValueError, match="unknown criterion, expected FIGURE or FIGURE>NUMBER"):
        Criterion.parse(text)


@pytest.mark.parametrize("text, message", [
    ("peak_force_N", "peak_force_N = 200000.0 is not true/false"),
    ("punctured>1", "punctured = True is not a number"),
    ("eroded_mass_kg>0", "the summary has no 'eroded_mass_kg', expected one of "),
    ("peaks.strain_gauge_100mm>0", "no 'peaks.strain_gauge_100mm', expected one of contact_force_N"),
])
def test_criterion_on_a_summary_without_that_figure(text, message):
    with pytest.raises(ValueError, match=message) as err:
        Criterion.parse(text).holds(SUMMARY)
    assert "\n" not in str(err.value)


@pytest.mark.parametrize("vary, until, tol, message", [
    ("projectile.velocity=200:100", "punctured", 1, "LO = 200 >= HI = 100, expected LO < HI"),
    ("projectile.velocity=100:100", "punctured", 1, "LO = 100 >= HI = 100"),
    ("projectile.velocity=100", "punctured", 1, "expected KEY=LO:HI"),
    ("projectile.velocity=100:200:3", "punctured", 1, "expected KEY=LO:HI"),
    ("projectile.velocity=100:200", "punctured", 0, "--tol 0: expected a positive tolerance"),
    ("projectile.velocity=100:200", "punctured", -1, "--tol -1"),
    ("projectile.velocity=100:200", "punctured!", 1, "unknown criterion"),
    ("projectile.velocity=100:2000", "punctured", 1, "projectile.velocity = 2000.0 m/s"),
])
def test_bad_input_is_one_line_before_any_run(tmp_path, vary, until, tol, message):
    out = tmp_path / "t"
    with pytest.raises(ValueError, match=message) as err:
        find_threshold(CASE, vary, until, out, tol=tol, sets=SETS, progress=False)
    assert "\n" not in str(err.value) and not out.exists()


def test_interior_points_k_section():
    assert interior(0, 90, 2, 1) == [30, 60]
    assert interior(0, 90, 1, 1) == [45]
    assert interior(0, 2.5, 4, 1) == pytest.approx([2.5 / 3, 5 / 3])   # 2 points reach the tolerance
    assert parse_bracket(" projectile.velocity = 100:200") == ("projectile.velocity", 100.0, 200.0)


def test_limit_bracketed_by_runs_either_side(limit):
    out, r = limit
    lo, hi = r["bracket"]
    assert 40 <= lo < hi <= 140 and hi - lo <= 5 and r["value"] == hi
    by_value = {run["value"]: run for run in r["runs"]}
    for value, punctured in ((lo, False), (hi, True), (40, False), (140, True)):
        s = json.loads((out / "runs" / by_value[value]["id"] / "summary.json").read_text())
        assert s["status"] == "completed" and s["punctured"] is punctured
        assert s["inputs"]["projectile"]["velocity"] == pytest.approx(value)
    # k-section with 2 workers: (140 - 40) / 3^3 = 3.7 <= 5 after 3 rounds of 2 (bisection: 5)
    assert r["workers"] == 2 and r["rounds"] == 3 and len(r["runs"]) == 2 + 3 * 2
    assert json.loads((out / "threshold.json").read_text()) == json.loads(json.dumps(r))
    assert (out / "threshold.png").stat().st_size > 5_000


def test_rerun_reuses_the_runs(limit, client):
    out, r = limit
    mtimes = sorted(p.stat().st_mtime_ns for p in out.glob("runs/*/summary.json"))
    again = find_threshold(CASE, "projectile.velocity=40:140", "punctured", out, tol=5, sets=SETS,
                           client=client, progress=False)
    assert again["bracket"] == r["bracket"]
    assert sorted(p.stat().st_mtime_ns for p in out.glob("runs/*/summary.json")) == mtimes


def test_criterion_must_fail_at_lo_and_hold_at_hi(limit, client, tmp_path):
    """Bracket ends on the same side of the limit: a one-line error naming the end (these runs
    are the ones done for the limit, reused)."""
    out, r = limit
    lo, hi = r["bracket"]
    with pytest.raises(ValueError, match=f"fails at HI: projectile.velocity = {lo:g}, expected it "
                                         "to hold there \\(raise HI\\)"):
        find_threshold(CASE, f"projectile.velocity=40:{lo!r}", "punctured", out, sets=SETS, client=client)
    with pytest.raises(ValueError, match="holds at LO: projectile.velocity = .*\\(lower LO\\)"):
        find_threshold(CASE, f"projectile.velocity={hi!r}:140", "punctured", out, sets=SETS, client=client)


def test_command_prints_the_limit(limit, client, capsys):
    """The threshold subcommand on the finished search, through --scheduler (every run reused)."""
    out, r = limit
    p = argparse.ArgumentParser(prog="birdstrike")
    threshold.register(p.add_subparsers())
    args = p.parse_args(["threshold", CASE, "--vary", "projectile.velocity=40:140", "--until",
                         "punctured", "--tol", "5", "--scheduler", client.scheduler.address,
                         "--quiet", "--out", str(out),
                         *sum((["--set", s] for s in SETS), [])])
    assert args.func(args) == 0
    text = capsys.readouterr().out
    assert f"projectile.velocity = {r['value']:.6g}: smallest value found where 'punctured' holds" in text
    assert math.isclose(json.loads((out / "threshold.json").read_text())["value"], r["value"])


def test_diverged_run_stops_the_search(tmp_path, monkeypatch, capsys):
    """In-process workers (so that the patched solver reaches them): the run at HI diverges, the
    criterion cannot be judged there, the command says so in one line and returns 1."""
    import numpy as np
    from distributed import LocalCluster
    from projectile.solver import SPHSolver
    drift = SPHSolver.drift

    def poisoned(self, dt):
        drift(self, dt)
        if self.state.step == 20 and np.abs(self.state.v).max() > 175:
            self.state.v[5, 0] = np.nan

    monkeypatch.setattr(SPHSolver, "drift", poisoned)
    p = argparse.ArgumentParser(prog="birdstrike")
    threshold.register(p.add_subparsers())
    with LocalCluster(processes=False, n_workers=1, threads_per_worker=1, protocol="tcp://",
                      dashboard_address=":0") as cluster:
        args = p.parse_args(["threshold", "pernas2020_rigid_150ms", "--vary", "projectile.velocity=100:200",
                             "--until", "peak_force_N>2e5", "--set", "projectile.count=300", "--set",
                             "time.end=2e-4", "--scheduler", cluster.scheduler_address, "--quiet",
                             "--out", str(tmp_path)])
        assert args.func(args) == 1
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: run velocity=200 diverged (SPH diverged at t = ") and "\n" not in err
    assert err.endswith("the criterion cannot be judged there; narrow the bracket or fix the case")
