"""`birdstrike report`: the HTML report of a run (offscreen renderings, plots, tables).

Tiny runs (300 particles, a 1 m tube) made once for the module: a rigid wall, the [Pernas2020]
tube (a structure with a published measurement) and a rigid-wall run that diverges (a NaN
injected at step 20).
"""
import argparse
import dataclasses
import json
import shutil
from html.parser import HTMLParser
from pathlib import Path

import imageio.v3 as iio
import numpy as np
import pytest

from coupling import render, report
from coupling.config import load_case
from coupling.run import run_case
from projectile.solver import Divergence, SPHSolver

pytestmark = pytest.mark.usefixtures("one_thread")

SMALL = ["projectile.count=300", "report.frames=6"]
TUBE = ["target.mesh_params.length=1.0", "target.mesh_params.axial_size=0.05"]
RENDER_BOUND = 20.0   # pixel std of a rendering's scene area (see test_pictures_are_large_and_not_blank)
PLOT_BOUND = 2.0      # std of a plot's pixel chroma (max - min of R, G, B)


def scene(img):
    """The middle of a picture, clear of its title, colour bars, axes widget and tick labels."""
    h, w = img.shape[:2]
    return img[int(0.1 * h):int(0.85 * h), int(0.15 * w):int(0.8 * w), :3]


def chroma(img):
    """Each pixel's colourfulness: black, grey and white (axes, ticks, text) are 0."""
    rgb = img[..., :3].astype(int)
    return rgb.max(axis=2) - rgb.min(axis=2)


def diverging_run(out: Path):
    drift = SPHSolver.drift

    def poisoned(self, dt):
        drift(self, dt)
        if self.state.step == 20:
            self.state.v[5, 0] = np.nan

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(SPHSolver, "drift", poisoned)
        cfg, raw = load_case("pernas2020_rigid_150ms", SMALL)
        with pytest.raises(Divergence):
            run_case(cfg, raw, out, progress=False)


@pytest.fixture(scope="module")
def runs(tmp_path_factory, one_thread):
    """{name: (run folder, report.html)} of the three tiny runs."""
    root = tmp_path_factory.mktemp("report")
    cases = {"rigid": ("pernas2020_rigid_150ms", SMALL + ["time.end=3e-4"]),
             "tube": ("pernas2020_tube_120ms", SMALL + TUBE + ["time.end=3e-4"])}
    out = {}
    for name, (case, sets) in cases.items():
        cfg, raw = load_case(case, sets)
        run_case(cfg, raw, root / name, progress=False, snapshots=True)
    diverging_run(root / "diverged")
    for name in ("rigid", "tube", "diverged"):
        out[name] = root / name, report.write_report(root / name)
    return out


def test_pictures_are_large_and_not_blank(runs):
    """Every PNG is at least 800 x 600 px. Not blank: the pixel std of a rendering's scene area
    (the middle, clear of title, colour bars and axes widget) is above 20; the same picture with
    the camera moved 100 m aside (its title and colour bars but no bird nor target) measures
    below 5 and the renderings of these runs 50 to 100. A plot's curves are coloured, its axes,
    ticks and text black or grey: the std of the pixels' chroma is above 2, where empty axes
    measure 0 and the plots of these runs 6.5 to 35."""
    folder, _ = runs["rigid"]
    summary = json.loads((folder / "summary.json").read_text())
    frames, view = render.report_frames(folder, summary)
    aside = dataclasses.replace(view, camera=tuple(tuple(np.add(c, [100.0, 0, 0])) for c in view.camera[:2])
                                + (view.camera[2],))
    pl = render.plotter(aside)
    assert scene(render.snap(pl, frames[-1], aside, None)).std() < RENDER_BOUND / 4
    pl.close()
    fig, _ = report.axes("empty", "N", "force")
    fig.savefig(folder / "empty_axes.png")
    assert chroma(iio.imread(folder / "empty_axes.png")).std() < PLOT_BOUND / 4
    for _, html in runs.values():
        pictures = sorted((html.parent / "frames").glob("*.png"))
        plots = sorted((html.parent / "plots").glob("*.png"))
        assert pictures and len(plots) >= 5
        for path in pictures + plots:
            img = iio.imread(path)
            assert img.shape[0] >= 600 and img.shape[1] >= 800, path
            assert (scene(img).std() > RENDER_BOUND if path in pictures else chroma(img).std() > PLOT_BOUND), path


class Links(HTMLParser):
    def __init__(self):
        super().__init__()
        self.links = []

    def handle_starttag(self, tag, attrs):
        self.links += [v for k, v in attrs if k in ("src", "href")]


def test_html_links_only_existing_files(runs):
    """Every src/href is a relative path to a file that exists beside the report."""
    for _, html in runs.values():
        parser = Links()
        parser.feed(html.read_text())
        assert parser.links
        for link in parser.links:
            assert "://" not in link and not link.startswith("/"), link
            assert (html.parent / link).is_file(), link


def test_reports_of_a_rigid_wall_and_a_structure(runs):
    """Both report: the frames from first contact on, the animation with one frame per picture,
    the rigid-target theory in the table, the published strain of the tube, the footer's cost."""
    for name, (folder, html) in runs.items():
        text = html.read_text()
        assert "ρ0 A u0²" in text and "m u0" in text
        assert "This report took" in text and "git commit" in text
        gif = iio.imread(html.parent / "frames" / "animation.gif", index=None)
        assert len(gif) == len(list((html.parent / "frames").glob("*.png")))
    frames = list((runs["rigid"][1].parent / "frames").glob("frame_*.png"))
    assert 6 <= len(frames) <= 7
    assert "[Pernas2020] Fig. 8" in runs["tube"][1].read_text()
    assert "Status: completed" in runs["tube"][1].read_text()


def test_diverged_run_says_so_in_red_and_shows_its_last_state(runs):
    text = runs["diverged"][1].read_text()
    assert 'class="alarm" style="color:#fff;background:#c00">This run DIVERGED: SPH diverged' in text
    assert 'src="frames/last_state.png"' in text


def test_running_run_says_it_has_not_finished():
    banner = report.status_banner({"status": "running"}, [])
    assert "background:#c00" in banner and "has not finished" in banner


def one_line_error(match, *args, **kwargs):
    with pytest.raises(ValueError, match=match) as exc:
        report.write_report(*args, **kwargs)
    assert "\n" not in str(exc.value)


def test_bad_inputs_give_one_line_errors(runs, tmp_path):
    one_line_error(r"not a folder, expected the output folder of 'birdstrike run'", tmp_path / "nowhere")
    one_line_error(r"no summary.json, expected the output folder", tmp_path)
    bare = tmp_path / "bare"
    bare.mkdir()
    for name in ("summary.json", "history.csv"):
        shutil.copy(runs["rigid"][0] / name, bare)
    one_line_error(r"no frames to render .* 'birdstrike run \.\.\. --report' or .* time.vtk_interval", bare)
    (tmp_path / "a_file").write_text("")
    one_line_error(r"--out .*a_file/report: cannot create the folder", runs["diverged"][0],
                   tmp_path / "a_file" / "report")
    one_line_error(r"--out .*a_file: is a file, expected a folder", runs["diverged"][0], tmp_path / "a_file")


def test_cli_and_render_at(runs, tmp_path, capsys):
    """``report RUN_DIR --out DIR`` returns 0 and prints where the report is; ``render_at`` makes
    one picture of the frame nearest a time."""
    parser = argparse.ArgumentParser()
    report.register(parser.add_subparsers(dest="command"))
    args = parser.parse_args(["report", str(runs["diverged"][0]), "--out", str(tmp_path / "rep")])
    assert args.func(args) == 0
    assert str(tmp_path / "rep" / "report.html") in capsys.readouterr().out
    path = render.render_at(runs["tube"][0], 2e-4, tmp_path / "at.png", size=(1024, 640))
    assert iio.imread(path).shape[:2] == (640, 1024)


def test_every_built_in_case_fixes_its_camera():
    """Each case file sets the report's camera (position, focal point, up), and the camera looks
    at the impact from the bird's side: the focal point lies in front of the target (within
    half a metre of the origin, where every case puts its impact point) and the camera is not
    on the line of flight (the up vector is not along the view)."""
    from coupling.config import builtin_cases
    for name in builtin_cases():
        rep = load_case(name, [])[0].report
        pos, focal, up = (np.array(v, float) for v in (rep.camera_position, rep.camera_focal_point,
                                                      rep.camera_up))
        assert len(pos) == len(focal) == len(up) == 3, name
        view = (focal - pos) / np.linalg.norm(focal - pos)
        assert np.linalg.norm(focal) < 0.5 and abs(view @ up) < 0.9 * np.linalg.norm(up), name
