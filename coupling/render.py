"""Offscreen PyVista pictures of a run: the bird and the deformed target at chosen instants.

A run keeps its frames as two VTU series (``vtk/`` when the case sets ``time.vtk_interval``, else
``snapshots/`` when it was run to be reported) and, when it stopped early, its last state beside
the history. Every picture of a run shares one ``View``: the case's fixed camera (``[report]``, or
one chosen from the bounds of the bird and the impact region, oblique from the bird's side), and
colour limits fixed over the frames (particle pressure [Pa], target displacement magnitude [m]),
so that the frames compare. The target is warped by its displacement, magnified (and said so in
the picture) only when the largest displacement would not show at true scale.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pyvista as pv

SIZE = (1280, 800)                      # picture size [px]: at least 800 x 600 for a test report
SERIES = ("vtk", "snapshots")           # the folders a run keeps its VTU series in, in this order
FLAT = dict(ambient=0.45, diffuse=0.55, specular=0.0)   # target shading: colours read as on the bar
VIEW_ANGLE_DEG = 30.0                   # the camera's (VTK's default) vertical view angle
EDGES_UP_TO = 5000                      # cells: a finer mesh's edges would hide its colours
NO_FRAMES = ("no frames to render (no vtk/ or snapshots/ series, no last state): expected a run "
             "made with 'birdstrike run ... --report' or a case with time.vtk_interval > 0")


@dataclass(frozen=True)
class Frame:
    """One instant of a run: its time [s], the particle and target VTU files, and whether it is
    the last state of a run that stopped early."""
    time_s: float
    particles: Path
    target: Path
    last_state: bool = False


@dataclass(frozen=True)
class View:
    """What every picture of a run shares: camera (position, focal point, up), colour limits of
    the particle pressure [Pa] and target displacement magnitude [m], the target's displacement
    scale factor, the particle radius [m] and the title's case name."""
    camera: tuple
    pressure_clim: tuple
    displacement_clim: tuple | None     # None: a target without displacement (rigid wall)
    warp_scale: float
    particle_radius: float
    case: str
    first_contact_s: float


def read_series(pvd: Path) -> list[tuple[float, Path]]:
    """(time [s], file) of each entry of a PVD collection."""
    return [(float(d.time), pvd.parent / d.path) for d in pv.get_reader(str(pvd)).datasets]


def find_frames(run_dir: Path) -> list[Frame]:
    """Every frame a run kept, in time order: its VTU series, then its last state (if any)."""
    run_dir = Path(run_dir)
    frames = []
    for name in SERIES:
        folder = run_dir / name
        if (folder / "particles.pvd").is_file() and (folder / "target.pvd").is_file():
            pairs = zip(read_series(folder / "particles.pvd"), read_series(folder / "target.pvd"))
            frames = [Frame(t, p, q) for (t, p), (_, q) in pairs if p.is_file() and q.is_file()]
            break
    last = run_dir / "last_state.pvd", run_dir / "last_state_target.pvd"
    if all(p.is_file() for p in last):
        (t, p), (_, q) = read_series(last[0])[-1], read_series(last[1])[-1]
        frames.append(Frame(t, p, q, last_state=True))
    if not frames:
        raise ValueError(f"{run_dir}: {NO_FRAMES}")
    return frames


def pick_frames(frames: list[Frame], t_from: float, n: int) -> list[Frame]:
    """About ``n`` frames evenly spaced from ``t_from`` (first contact) to the last frame: the
    nearest kept frame to each instant, each once; a last state is always kept."""
    series = [f for f in frames if not f.last_state]
    picked = []
    if series:
        times = np.array([f.time_s for f in series])
        t_from = min(max(t_from, times[0]), times[-1])
        for t in np.linspace(t_from, times[-1], n):
            f = series[int(np.argmin(np.abs(times - t)))]
            if f not in picked:
                picked.append(f)
    return picked + [f for f in frames if f.last_state]


def read_frame(frame: Frame):
    """(particles, target) of a frame as PyVista datasets, non-finite values as 0."""
    meshes = pv.read(frame.particles), pv.read(frame.target)
    for m in meshes:
        m.points = np.nan_to_num(m.points, posinf=0.0, neginf=0.0)
        for k in m.point_data.keys():
            m.point_data[k] = np.nan_to_num(m.point_data[k], posinf=0.0, neginf=0.0)
    return meshes


def displacement(target) -> np.ndarray | None:
    return target.point_data["displacement_m"] if "displacement_m" in target.point_data else None


def nice_factor(x: float) -> float:
    """The largest of 1, 2, 5, 10, 20, 50 ... at or below ``x`` (at least 1)."""
    if x < 1:
        return 1.0
    k = 10 ** math.floor(math.log10(x))
    return float(max(m * k for m in (1, 2, 5) if m * k <= x))


def flight_direction(particles, target) -> np.ndarray:
    """The bird's mean velocity direction, or (a bird at rest) from its centroid to the target's."""
    v = particles.point_data["velocity_m_s"].mean(axis=0) if "velocity_m_s" in particles.point_data else 0
    if np.linalg.norm(v) == 0:
        v = np.asarray(target.center) - np.asarray(particles.center)
    n = np.linalg.norm(v)
    return v / n if n > 0 else np.array([0.0, 0.0, -1.0])


def impact_point(particles, target, d: np.ndarray) -> np.ndarray:
    """Where the bird's line of flight first meets the target (its nodes within a bird radius of
    the line; the nearest node to the bird when none is)."""
    c = particles.points.mean(axis=0)
    rel = target.points - c
    along = rel @ d
    lateral = np.linalg.norm(rel - np.outer(along, d), axis=1)
    radius = 0.5 * np.ptp(particles.points - np.outer(particles.points @ d, d), axis=0).max()
    hit = (lateral <= max(radius, 1e-12)) & (along > 0)
    if hit.any():
        return c + d * along[hit].min()
    return target.points[np.argmin(np.linalg.norm(rel, axis=1))]


def auto_camera(first, picked) -> tuple:
    """A view of the impact from the bird's side: the box holding the bird (all picked frames,
    1-99 % of its particles) and the target within 2.2 bird lengths of the impact point,
    seen obliquely, the flight direction across the picture."""
    particles, target = first
    d = flight_direction(particles, target)
    hit = impact_point(particles, target, d)
    reach = 2.2 * np.ptp(particles.points, axis=0).max()
    pts = [np.percentile(p.points, [1, 99], axis=0) for p, _ in picked]
    near = target.points[np.abs(target.points - hit).max(axis=1) <= reach]
    pts.append(near if len(near) else target.points)
    allp = np.vstack(pts)
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    focal = 0.5 * (lo + hi)
    up = next(a for a in np.eye(3)[[2, 1, 0]] if abs(a @ d) < 0.9)
    up = up - (up @ d) * d
    up /= np.linalg.norm(up)
    side = np.cross(d, up)
    look = -0.5 * d + 0.8 * side + 0.35 * up
    look /= np.linalg.norm(look)
    distance = 0.5 * np.linalg.norm(hi - lo) / math.sin(math.radians(0.5 * VIEW_ANGLE_DEG))
    return tuple(focal + distance * look), tuple(focal), tuple(up)


def choose_view(frames: list[Frame], summary: dict) -> View:
    """The view the pictures of ``frames`` share (see ``View``); the case's ``[report]`` camera
    when it gives one."""
    data = [read_frame(f) for f in frames]
    cam = auto_camera(data[0], data)
    rep = (summary.get("inputs") or {}).get("report", {})
    given = [rep.get(k) or None for k in ("camera_position", "camera_focal_point", "camera_up")]
    cam = tuple(tuple(g) if g else c for g, c in zip(given, cam))
    p = np.concatenate([b.point_data["pressure_Pa"] for b, _ in data])
    lo, hi = min(0.0, float(np.percentile(p, 1))), float(np.percentile(p, 99.5))
    u = [displacement(t) for _, t in data]
    clim_u, scale = None, 1.0
    if all(a is not None for a in u):
        umax = max(float(np.linalg.norm(a, axis=1).max()) for a in u)
        clim_u = (0.0, umax if umax > 0 else 1e-9)
        span = np.linalg.norm(np.subtract(cam[0], cam[1])) * math.sin(math.radians(0.5 * VIEW_ANGLE_DEG))
        scale = nice_factor(0.03 * span / umax) if 0 < umax < 0.01 * span else 1.0
    spacing = (summary.get("bird") or {}).get("spacing_m") or spacing_of(data[0][0])
    return View(cam, (lo, hi if hi > lo else lo + 1.0), clim_u, scale, 0.5 * spacing,
                summary.get("case", "?"), summary.get("first_contact_s") or 0.0)


def spacing_of(particles) -> float:
    """The median nearest-neighbour distance of the particles [m]."""
    from scipy.spatial import cKDTree
    pts = particles.points
    if len(pts) < 2:
        return 1e-3
    return float(np.median(cKDTree(pts).query(pts, k=2)[0][:, 1])) or 1e-3


def bar(title: str, y: float) -> dict:
    """A vertical colour bar on the right of the picture at height fraction ``y``."""
    return dict(title=title, vertical=True, position_x=0.86, position_y=y, height=0.38, width=0.05,
                fmt="%.3g", n_labels=5, title_font_size=18, label_font_size=16, color="black")


def caption(frame: Frame, view: View) -> str:
    """The picture's title: case, time [ms] and time after first contact [ms]."""
    t_ms, after = 1e3 * frame.time_s, 1e3 * (frame.time_s - view.first_contact_s)
    head = "LAST STATE (run stopped early)  " if frame.last_state else ""
    return f"{head}{view.case}\nt = {t_ms:.3f} ms  ({after:+.3f} ms from first contact)"


def point_pixels(pl: pv.Plotter, view: View) -> float:
    """A particle's diameter in pixels at the focal distance (particles drawn as shaded sprites:
    sphere glyphs cost seconds a frame on a software renderer at 10 000 particles)."""
    distance = np.linalg.norm(np.subtract(view.camera[0], view.camera[1]))
    height = 2.0 * distance * math.tan(math.radians(0.5 * VIEW_ANGLE_DEG))
    return max(2.0, 2.0 * view.particle_radius / height * pl.window_size[1])


def draw(pl: pv.Plotter, frame: Frame, view: View) -> None:
    """Put one frame on the plotter (replacing the previous one's actors by name)."""
    particles, target = read_frame(frame)
    pl.add_mesh(particles, scalars="pressure_Pa", cmap="turbo", clim=view.pressure_clim, name="bird",
                style="points", render_points_as_spheres=True, point_size=point_pixels(pl, view),
                scalar_bar_args=bar("particle pressure [Pa]", 0.55))
    if "eroded" in target.cell_data:                    # hide eroded elements (when marked)
        target = target.extract_cells(np.flatnonzero(target.cell_data["eroded"] == 0))
    u = displacement(target)
    if u is None:
        pl.add_mesh(target, color="silver", name="target", **FLAT)
        note = "rigid wall (grey)"
    else:
        target.point_data["displacement magnitude"] = np.linalg.norm(u, axis=1)
        target.points = target.points + view.warp_scale * u
        pl.add_mesh(target, scalars="displacement magnitude", cmap="viridis", name="target",
                    clim=view.displacement_clim, show_edges=target.n_cells <= EDGES_UP_TO, edge_color="dimgrey",
                    edge_opacity=0.5, **FLAT,
                    scalar_bar_args=bar("target displacement [m]", 0.08))
        note = ("target warped by its displacement x 1" if view.warp_scale == 1 else
                f"target displacement magnified x {view.warp_scale:g} (bird to scale)")
    pl.add_text(caption(frame, view), position="upper_left", font_size=14, name="title",
                color="darkred" if frame.last_state else "black")
    pl.add_text(note, position="lower_left", font_size=11, name="note", color="black")


def plotter(view: View, size=SIZE) -> pv.Plotter:
    """An offscreen plotter with the run's fixed camera on a white background."""
    pl = pv.Plotter(off_screen=True, window_size=list(size), lighting="three lights")
    pl.set_background("white")
    pl.add_axes(color="black")
    return pl


def snap(pl: pv.Plotter, frame: Frame, view: View, path: Path | None) -> np.ndarray:
    """Draw a frame with one render (none while the actors are replaced), the scene shifted left
    of the colour bars; save it to ``path`` and return the image."""
    pl.suppress_rendering = True
    draw(pl, frame, view)
    pl.camera_position = list(view.camera)
    pl.camera.SetWindowCenter(0.12, 0.0)
    pl.suppress_rendering = False
    pl.render()
    return pl.screenshot(None if path is None else str(path), return_img=True)


def render_frames(frames: list[Frame], view: View, folder: Path, size=SIZE) -> list[tuple[Path, np.ndarray]]:
    """One PNG per frame in ``folder`` (``frame_00.png`` ..., ``last_state.png``, an earlier
    report's removed); returns (path, image) pairs."""
    folder.mkdir(parents=True, exist_ok=True)
    for old in [*folder.glob("frame_*.png"), *folder.glob("last_state.png")]:
        old.unlink()
    pl = plotter(view, size)
    out = []
    try:
        for k, f in enumerate(frames):
            path = folder / (f"frame_{k:02d}.png" if not f.last_state else "last_state.png")
            out.append((path, snap(pl, f, view, path)))
    finally:
        pl.close()
    return out


def write_animation(images: list[np.ndarray], path: Path, seconds_per_frame=0.6) -> Path:
    """The frames as a looping GIF at half size (kept small for the report)."""
    import imageio.v3 as iio
    from PIL import Image
    small = [np.asarray(Image.fromarray(a).reduce(2)) for a in images]
    iio.imwrite(path, small, duration=int(1000 * seconds_per_frame), loop=0)
    return path


def report_frames(run_dir, summary: dict) -> tuple[list[Frame], View]:
    """The frames a report shows (``report.frames`` instants from first contact to the end, and
    the last state of a run stopped early) and the view they share."""
    n = int(((summary.get("inputs") or {}).get("report") or {}).get("frames", 8))
    picked = pick_frames(find_frames(run_dir), summary.get("first_contact_s") or 0.0, n)
    return picked, choose_view(picked, summary)


def render_at(run_dir, t: float, path, size=SIZE) -> Path:
    """One picture of the run's frame nearest time ``t`` [s], in the view of its report (the same
    camera and colour limits)."""
    import json
    run_dir, path = Path(run_dir), Path(path)
    summary = json.loads((run_dir / "summary.json").read_text()) if (run_dir / "summary.json").is_file() else {}
    _, view = report_frames(run_dir, summary)
    nearest = min(find_frames(run_dir), key=lambda f: abs(f.time_s - t))
    path.parent.mkdir(parents=True, exist_ok=True)
    pl = plotter(view, size)
    try:
        snap(pl, nearest, view, path)
    finally:
        pl.close()
    return path
