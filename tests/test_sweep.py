"""Sweeps on Dask (coupling.sweep) on tiny rigid-wall cases: the design (factorial axes, Latin-
hypercube strata), bad input found before any run, one row and one finished folder per run, a
rerun that runs nothing, a diverged run recorded while the sweep goes on, a failed run's exit code,
and a worker killed mid-run: its run is redone elsewhere and every run is done."""
import argparse
import json
import os
import signal
import threading
import time

import numpy as np
import pandas as pd
import pytest
from scipy.stats import norm

from coupling import sweep
from coupling.sweep import latin_hypercube, parse_dist, parse_vary, run_sweep

CASE = "pernas2020_rigid_150ms"
TINY = ["projectile.count=300", "time.end=2e-4"]
AXES = ["projectile.velocity=100:150:2", "projectile.count=[300,400]"]
NUMBA_ENV = os.environ.get("NUMBA_NUM_THREADS")


@pytest.fixture(scope="module")
def factorial(client, tmp_path_factory):
    out = tmp_path_factory.mktemp("factorial")
    return run_sweep(CASE, out, vary=AXES, sets=TINY, client=client, progress=False)


def command(argv):
    """The sweep subcommand's arguments, parsed as the birdstrike command would."""
    p = argparse.ArgumentParser(prog="birdstrike")
    sweep.register(p.add_subparsers())
    return p.parse_args(["sweep", CASE, *argv])


def test_vary_forms():
    assert parse_vary("projectile.velocity=100:200:5") == ("projectile.velocity", [100, 125, 150, 175, 200])
    key, values = parse_vary("time.end = 1e-4:2e-4:3")
    assert key == "time.end" and np.allclose(values, [1e-4, 1.5e-4, 2e-4])
    assert parse_vary("projectile.velocity=100:110:2") == ("projectile.velocity", [100, 110])
    assert all(isinstance(v, int) for v in parse_vary("projectile.count=[300, 400]")[1])
    assert parse_vary("projectile.velocity=100.0:150:3")[1] == [100.0, 125.0, 150.0]
    assert parse_dist("projectile.velocity=normal:120:5") == ("projectile.velocity", ("normal", 120.0, 5.0))


@pytest.mark.parametrize("options, message", [
    (dict(vary=["projectile.velocity=100:200"]), "expected KEY=START:STOP:N or KEY=\\[a,b,c\\]"),
    (dict(vary=["projectile.velocity100:200:3"]), "expected KEY=START:STOP:N"),
    (dict(vary=["projectile.velocity=100:200:0"]), "N = 0, expected a whole number of values >= 1"),
    (dict(vary=["projectile.velocity=100:200:2.5"]), "expected a whole number"),
    (dict(vary=["projectile.velocity=a:200:2"]), "'a' is not a number"),
    (dict(samples=4, dists=["projectile.velocity=lognormal:1:2"]), "unknown distribution 'lognormal'"),
    (dict(samples=4, dists=["projectile.velocity=uniform:200:100"]), "expected a < b"),
    (dict(samples=4, dists=["projectile.velocity=normal:120:0"]), "standard deviation"),
    (dict(vary=AXES[:1], samples=4, dists=["projectile.velocity=uniform:1:2"]), "not with --samples"),
    (dict(samples=4), "--samples 4: expected the sampled parameters' --dist"),
    (dict(samples=0, dists=["projectile.velocity=uniform:100:200"]), "at least 1 sample"),
    (dict(dists=["projectile.velocity=uniform:100:200"]), "--dist: expected --samples N"),
    (dict(), "expected --vary"),
    (dict(vary=["projectile.velocity=[100, 5000]"]), "run projectile.velocity=5000: projectile.velocity"),
    (dict(vary=["projectile.colour=[1, 2]"]), "projectile.colour"),
    (dict(vary=AXES[:1], workers=0), "--workers 0: expected at least 1"),
])
def test_bad_input_is_one_line_before_any_run(tmp_path, options, message):
    out = tmp_path / "sweep"
    with pytest.raises(ValueError, match=message) as err:
        run_sweep(CASE, out, sets=TINY, progress=False, **options)
    assert "\n" not in str(err.value)
    assert not out.exists()                                  # no folder, no cluster, no run


def test_latin_hypercube_has_one_sample_per_stratum():
    dists = {"projectile.velocity": ("uniform", 100.0, 200.0), "projectile.mass": ("normal", 0.35, 0.02)}
    points = latin_hypercube(dists, 10, seed=3)
    v = np.array([p["projectile.velocity"] for p in points])
    m = np.array([p["projectile.mass"] for p in points])
    assert sorted(np.floor((v - 100.0) / 100.0 * 10).astype(int)) == list(range(10))
    assert sorted(np.floor(norm.cdf(m, 0.35, 0.02) * 10).astype(int)) == list(range(10))
    assert latin_hypercube(dists, 10, seed=3) == points
    assert latin_hypercube(dists, 10, seed=4) != points


def test_factorial_table_one_row_per_finished_run(factorial):
    t, out = factorial.table, factorial.out
    assert len(t) == 4 and set(t["status"]) == {"completed"}
    assert list(t["projectile.velocity"]) == [100, 100, 150, 150]
    assert list(t["projectile.count"]) == [300, 400, 300, 400]
    for row in t.itertuples():
        s = json.loads((out / "runs" / row.run_id / "summary.json").read_text())
        assert s["status"] == "completed" and s["inputs_hash"] == row.inputs_hash
        assert s["inputs"]["projectile"]["velocity"] == getattr(row, "velocity_m_s")
    assert np.allclose(t["momentum_Ns"], t["mass_kg"] * t["projectile.velocity"])
    for count in (300, 400):        # before the bird is used up, impulse(t) ~ rho A u^2 t: x 2.25
        runs = t[t["projectile.count"] == count].set_index("projectile.velocity")
        assert 1.5 < runs["impulse_Ns"][150] / runs["impulse_Ns"][100] < 3.0
        assert runs["peak_force_N"][150] > runs["peak_force_N"][100]
    assert {"impulse_Ns", "peak_force_N", "peak_wall_force_N", "peak_contact_force_N"} <= set(t)
    stored = pd.read_parquet(out / "results.parquet")
    assert stored["run_id"].tolist() == t["run_id"].tolist()
    assert np.allclose(pd.read_csv(out / "results.csv")["impulse_Ns"], stored["impulse_Ns"])
    assert (out / "projectile.velocity.png").stat().st_size > 10_000
    assert (out / "projectile.count.png").is_file()
    assert [r["id"] for r in json.loads((out / "sweep.json").read_text())["runs"]] == t["run_id"].tolist()


def test_each_run_on_one_numba_thread_in_its_own_process(factorial):
    """Workers start with NUMBA_NUM_THREADS=1 (a pool of one thread) and runs use one thread;
    this process's environment is left as it was (its numba would refuse a change)."""
    records = [factorial.records[i] for i in factorial.executed]
    assert len(records) == 4
    assert all(r["numba_pool"] == 1 and r["numba_threads"] == 1 for r in records)
    assert os.getpid() not in {r["pid"] for r in records}
    assert os.environ.get("NUMBA_NUM_THREADS") == NUMBA_ENV


def test_rerun_runs_nothing(factorial):
    """Finished runs are not submitted again (no cluster is started) and their files stay."""
    summaries = sorted((factorial.out / "runs").glob("*/summary.json"))
    mtimes = [p.stat().st_mtime_ns for p in summaries]
    again = run_sweep(CASE, factorial.out, vary=AXES, sets=TINY, progress=False)
    assert again.executed == []
    assert [p.stat().st_mtime_ns for p in summaries] == mtimes
    assert again.table["impulse_Ns"].tolist() == factorial.table["impulse_Ns"].tolist()


def test_another_sweep_into_the_folder_is_an_error(factorial):
    with pytest.raises(ValueError, match="holds another sweep \\(its 'vary' differs\\)"):
        run_sweep(CASE, factorial.out, vary=AXES[:1], sets=TINY, progress=False)
    with pytest.raises(ValueError, match="its 'sets' differs"):
        run_sweep(CASE, factorial.out, vary=AXES, sets=TINY[:1], progress=False)


def test_diverged_run_recorded_failed_run_exit_code(tmp_path, monkeypatch, capsys):
    """In-process workers (so that the patched solver reaches them) behind --scheduler: at step 20
    the 150 m/s run gets a NaN (diverges) and the 200 m/s run raises (fails after its retries);
    the sweep goes on, records both, and the command returns 1 for the failure."""
    from distributed import LocalCluster
    from projectile.solver import SPHSolver
    drift = SPHSolver.drift

    def poisoned(self, dt):
        drift(self, dt)
        speed = np.abs(self.state.v).max()
        if self.state.step == 20 and 125 < speed < 175:
            self.state.v[5, 0] = np.nan
        elif self.state.step == 20 and speed > 175:
            raise RuntimeError("injected fault")

    monkeypatch.setattr(SPHSolver, "drift", poisoned)
    with LocalCluster(processes=False, n_workers=1, threads_per_worker=1, protocol="tcp://",
                      dashboard_address=":0") as cluster:
        argv = ["--vary", "projectile.velocity=[100,150,200]", *sum((["--set", s] for s in TINY), []),
                "--scheduler", cluster.scheduler_address, "--quiet", "--out", str(tmp_path)]
        args = command(argv)
        assert args.func(args) == 1
        out = capsys.readouterr().out
        assert "3 runs: 1 completed, 1 diverged, 1 failed" in out and "RuntimeError: injected fault" in out
        t = pd.read_csv(tmp_path / "results.csv")
        assert t["status"].tolist() == ["completed", "diverged", "failed"]
        assert "SPH diverged" in t["message"][1]
        again = run_sweep(CASE, tmp_path, vary=["projectile.velocity=[100,150,200]"], sets=TINY,
                          scheduler=cluster.scheduler_address, progress=False)
        assert again.executed == ["002_velocity=200"]           # only the failed run is retried


def wait_for(condition, timeout):
    end = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > end:
            return False
        time.sleep(0.05)
    return True


def test_worker_killed_mid_run_sweep_completes(client, tmp_path):
    """Two workers each running one of four ~1 s runs; one worker process is killed (SIGKILL):
    its run is rescheduled, every run completes once, and a rerun runs nothing."""
    sets = ["projectile.count=2000", "time.end=6e-4"]
    vary = ["projectile.velocity=100:160:4"]
    result = {}
    thread = threading.Thread(target=lambda: result.update(r=run_sweep(
        CASE, tmp_path, vary=vary, sets=sets, client=client, progress=False)))
    thread.start()

    def statuses():
        return {p.parent.name: json.loads(p.read_text())["status"] for p in tmp_path.glob("runs/*/summary.json")}
    assert wait_for(lambda: list(statuses().values()).count("running") == 2, 60), "the runs did not start"
    pids = client.run(os.getpid)
    victim = next(addr for addr, tasks in client.processing().items() if tasks)
    os.kill(pids[victim], signal.SIGKILL)
    done_before = {i for i, status in statuses().items() if status == "completed"}
    thread.join(120)
    r = result["r"]
    assert r.table["status"].tolist() == ["completed"] * 4
    assert len(r.executed) == 4
    assert pids[victim] not in {rec["pid"] for i, rec in r.records.items() if i not in done_before}
    for run_id in r.table["run_id"]:
        assert json.loads((tmp_path / "runs" / run_id / "summary.json").read_text())["status"] == "completed"
    mtimes = [p.stat().st_mtime_ns for p in sorted(tmp_path.glob("runs/*/summary.json"))]
    assert run_sweep(CASE, tmp_path, vary=vary, sets=sets, client=client, progress=False).executed == []
    assert [p.stat().st_mtime_ns for p in sorted(tmp_path.glob("runs/*/summary.json"))] == mtimes


def test_ctrl_c_stops_the_command_as_interrupted(monkeypatch, tmp_path):
    """Ctrl-C in the sweep is the command's Interrupted (exit 130), saying the runs are kept."""
    from coupling.run import Interrupted

    def stopped(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(sweep, "run_sweep", stopped)
    args = command(["--vary", AXES[0], "--out", str(tmp_path)])
    with pytest.raises(Interrupted, match=f"sweep stopped; finished runs kept in {tmp_path}"):
        args.func(args)
