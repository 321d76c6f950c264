"""`birdstrike validate`: the quick matrix runs once (1-2 minutes on two cores, one numba
thread) and writes its table, CSV and HTML with the plots; the exit status says whether a row
failed; the band logic, the readings of the published figures, the skipped full-only rows, a
diverged run and a bad ``--only`` are checked on fabricated inputs."""
import argparse
import contextlib
import csv
import io
import json
import re

import numpy as np
import pytest

from coupling import validate as v
from coupling import validation_rows as vr
from coupling.reference import MEASUREMENTS, Measurement

FIELDS = ("case", "quantity", "computed", "reference", "source", "band", "pass")


def cli(argv):
    """(exit status, stdout) of ``birdstrike validate ...`` (its ValueError propagates)."""
    p = argparse.ArgumentParser(prog="birdstrike")
    v.register(p.add_subparsers(required=True))
    args = p.parse_args(["validate"] + argv)
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        rc = args.func(args)
    return rc, buf.getvalue()


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("validate")
    rc, text = cli(["--quick", "--json", "--out", str(out)])
    return rc, json.loads(text), out


def test_every_row_is_complete(quick):
    _, rows, _ = quick
    for r in rows:
        assert all(k in r for k in FIELDS), r
        assert r["source"] and r["band"] and r["why"]
        assert r["pass"] in (True, False, None)
        if r["pass"] is not None:   # a row that ran says what resolution gave it
            assert r["settings"] or r["group"] == "modal"
    groups = {r["group"] for r in rows}
    assert groups == set(vr.GROUPS)
    assert sum(r["group"] == "rigid" for r in rows) == 4 * len(vr.RIGID_QUANTITIES)
    assert sum(r["group"] == "modal" for r in rows) == 12
    assert {r["case"] for r in rows} >= {m.case for m in MEASUREMENTS}


def test_rows_pass_exactly_within_their_bands(quick):
    _, rows, _ = quick
    for r in rows:
        if r["pass"] is None or r["computed"] is None:
            continue
        if r["band"].startswith("±"):
            width = float(r["band"][1:].split()[0]) / 100
            assert r["pass"] == (abs(r["computed"] / r["reference"] - 1) <= width), r
            assert r["deviation"] == pytest.approx(r["computed"] / r["reference"] - 1)


def test_exit_status_is_one_iff_a_row_failed(quick):
    rc, rows, _ = quick
    assert rc == (1 if any(r["pass"] is False for r in rows) else 0)


def test_csv_and_html_with_their_images(quick):
    _, rows, out = quick
    with open(out / "validation.csv", newline="") as f:
        table = list(csv.DictReader(f))
    assert len(table) == len(rows)
    assert [t["quantity"] for t in table] == [r["quantity"] for r in rows]
    page = (out / "validation.html").read_text()
    images = re.findall(r'<img src="([^"]+)"', page)
    assert {"modal.png", "rigid_theory.png", "pernas2020_tube_120ms.png"} <= set(images)
    for name in images:
        assert (out / name).is_file() and (out / name).stat().st_size > 1000
    assert page.count("<tr class=") == len(rows)
    for case in ("pernas2020_rigid_150ms", "pernas2020_tube_120ms"):
        assert (out / "runs" / case / "summary.json").is_file()


CHECK = vr.Check("rigid", "some_case", "impulse / m u0", 1.0, "", "theory",
                 vr.Band("relative", 0.03, "because"))


def test_exit_logic_on_a_fabricated_failing_row():
    good = vr.evaluate(CHECK, 1.02)
    bad = vr.evaluate(CHECK, 1.04)
    assert good["pass"] is True and good["status"] == "pass"
    assert bad["pass"] is False and bad["status"] == "FAIL"
    assert v.exit_status([good]) == 0
    assert v.exit_status([good, bad]) == 1
    assert v.exit_status([good, vr.skipped(CHECK)]) == 0      # skipped is no failure
    assert "FAIL" in v.format_table([good, bad])


def test_band_kinds_and_missing_values():
    below = vr.Check("rigid", "c", "energy error", 0.0, "", "s", vr.Band("below", 0.02, "w"))
    assert vr.evaluate(below, 0.019)["pass"] and not vr.evaluate(below, 0.021)["pass"]
    outcome = vr.Check("puncture", "c", "punctured", True, "", "s", vr.Band("equal", None, "w"))
    assert vr.evaluate(outcome, True)["pass"] and not vr.evaluate(outcome, False)["pass"]
    nan = vr.evaluate(CHECK, float("nan"))
    assert nan["pass"] is False and nan["computed"] is None and "nan" in nan["message"]
    assert vr.evaluate(CHECK, None, message="diverged")["pass"] is False
    assert vr.evaluate(CHECK, np.float64(0.98))["computed"] == pytest.approx(0.98)


def test_first_peak_is_read_inside_its_window_as_a_magnitude():
    m = Measurement("c", "gauge", "first_peak", 700e-6, "strain", "s", 0.2, "w", window_s=1e-3)
    t = np.linspace(0, 2e-3, 201)
    strain = np.where(t < 1.2e-3, -650e-6 * np.sin(np.pi * t / 1.2e-3), -900e-6)
    hist = np.rec.fromarrays([t, strain], names="time_s,gauge")
    value, note = vr.read_measurement(m, {"first_contact_s": 1e-4}, hist)
    assert value == pytest.approx(650e-6, rel=0.01)   # the later -900e-6 is outside the window
    assert "signed value -" in note   # compressive
    short = hist[t <= 0.8e-3]
    assert vr.read_measurement(m, {"first_contact_s": 1e-4}, short)[0] is None
    peak = Measurement("c", "gauge", "peak", 1e-3, "strain", "s", 0.2, "w")
    assert vr.read_measurement(peak, {}, hist)[0] == pytest.approx(900e-6)


def test_every_published_figure_has_settings():
    for m in MEASUREMENTS:
        group, quick_sets, full_sets = vr.MEASURED[m.case]
        assert group in vr.GROUPS and full_sets is not None


def test_quick_skips_a_full_only_group(tmp_path, monkeypatch):
    monkeypatch.setitem(vr.MEASURED, "cwiklak2024_pc_plate_50ms",
                        ("puncture", None, vr.MEASURED["cwiklak2024_pc_plate_50ms"][2]))
    rows = vr.GROUPS["puncture"](True, tmp_path, lambda text: None)
    assert rows and all(r["status"] == vr.SKIPPED and r["pass"] is None for r in rows)
    assert not (tmp_path / "runs").exists()
    assert v.exit_status(rows) == 0 and vr.SKIPPED in v.format_table(rows)


def test_a_diverged_run_is_a_failed_row(tmp_path, monkeypatch):
    import coupling.run
    from projectile.solver import Divergence

    def diverging(*args, **kw):
        raise Divergence("bird diverged at t = 1e-4 s")

    monkeypatch.setattr(coupling.run, "run_case", diverging)
    rows = vr.GROUPS["tube"](True, tmp_path, lambda text: None)
    assert len(rows) == 1 and rows[0]["pass"] is False
    assert "diverged" in rows[0]["message"] and v.exit_status(rows) == 1


def test_only_runs_its_groups(tmp_path):
    rc, text = cli(["--only", "modal", "--out", str(tmp_path)])
    rows = list(csv.DictReader(open(tmp_path / "validation.csv", newline="")))
    assert {r["group"] for r in rows} == {"modal"} and len(rows) == 12
    assert rc == (1 if any(r["status"] == "FAIL" for r in rows) else 0)
    assert "f6 updated predicted" in text
    page = (tmp_path / "validation.html").read_text()
    assert re.findall(r'<img src="([^"]+)"', page) == ["modal.png"]


def test_unknown_only_name_is_a_one_line_error(tmp_path):
    with pytest.raises(ValueError) as err:
        cli(["--only", "modal", "--only", "nonsense", "--out", str(tmp_path / "x")])
    message = str(err.value)
    assert "\n" not in message and "'nonsense'" in message
    assert all(name in message for name in vr.GROUPS)
    assert not (tmp_path / "x").exists()
