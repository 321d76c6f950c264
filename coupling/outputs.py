"""Run outputs: history.csv (one row per output time, units in the column names), summary.json,
and VTU/PVD series for ParaView (written with meshio)."""
from __future__ import annotations

import csv
import json
import os
import shutil
import sys
from pathlib import Path

import meshio
import numpy as np

EARLIER_OUTPUTS = ("vtk", "snapshots", "fields", "report", "residual_deflection.csv", "last_state*", "checkpoint.pkl")


class History:
    """Rows written to ``history.csv`` as they come (flushed, so a crash keeps what was written).
    Pickled without its file (a checkpoint); ``reopen`` writes the rows it holds anew and goes on
    appending, so a resumed run's file has exactly the rows up to its checkpoint."""

    def __init__(self, path: Path, columns):
        self.path = Path(path)
        self.columns = list(columns)
        self.rows = []
        self._open()

    def _open(self):
        self._file = open(self.path, "w", newline="")
        self._csv = csv.writer(self._file)
        self._csv.writerow(self.columns)
        self._csv.writerows([self._format(r) for r in self.rows])
        self._file.flush()

    @staticmethod
    def _format(values):
        return [f"{v:.9g}" for v in values]

    def add(self, row: dict):
        values = [row[c] for c in self.columns]
        self.rows.append(values)
        self._csv.writerow(self._format(values))
        self._file.flush()

    def column(self, name):
        return np.array([r[self.columns.index(name)] for r in self.rows])

    def close(self):
        self._file.close()

    def reopen(self):
        """After unpickling: the file holds the header and this history's rows, open to append."""
        self._open()

    def __getstate__(self):
        state = dict(self.__dict__)
        state.pop("_file", None)
        state.pop("_csv", None)
        return state


class VTKSeries:
    """A PVD collection of VTU files, one per call of ``write``."""

    def __init__(self, folder: Path, name: str):
        self.folder = folder
        self.name = name
        self.entries = []
        folder.mkdir(parents=True, exist_ok=True)

    def write(self, t, points, point_data, cells=None):
        fname = f"{self.name}_{len(self.entries):05d}.vtu"
        if cells is None:
            cells = [("vertex", np.arange(len(points)).reshape(-1, 1))]
        meshio.write(self.folder / fname, meshio.Mesh(points, cells, point_data=point_data))
        self.entries.append((t, fname))
        self._write_pvd()

    def _write_pvd(self):
        lines = ['<?xml version="1.0"?>',
                 '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">', "<Collection>"]
        lines += [f'<DataSet timestep="{t:.9g}" group="" part="0" file="{f}"/>' for t, f in self.entries]
        lines += ["</Collection>", "</VTKFile>"]
        (self.folder / f"{self.name}.pvd").write_text("\n".join(lines) + "\n")


def particle_fields(state):
    return {"velocity_m_s": state.v, "density_kg_m3": state.rho, "pressure_Pa": state.p,
            "internal_energy_J_kg": state.e, "plastic_strain": state.eps_p,
            "particle_id": state.ids.astype(np.float64)}


def write_json(path: Path, data: dict):
    """``data`` as JSON (non-finite floats as null), written atomically: a temporary file renamed
    over ``path``, so a reader never sees half a file."""
    def clean(v):
        if isinstance(v, dict):
            return {k: clean(x) for k, x in v.items()}
        if isinstance(v, (list, tuple)):
            return [clean(x) for x in v]
        if isinstance(v, np.generic):
            return v.item()
        if isinstance(v, float) and not np.isfinite(v):
            return None
        return v
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(json.dumps(clean(data), indent=2) + "\n")
    os.replace(tmp, path)


def write_field(path: Path, t, X, w):
    """One field snapshot: reference coordinates and displacement [m] of its nodes at time t [s]."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", newline="") as f:
        f.write(f"# time_s = {t:.9g}\n")
        writer = csv.writer(f)
        writer.writerow(["x_m", "y_m", "z_m", "displacement_m"])
        writer.writerows([[f"{a:.9g}" for a in (*x, wi)] for x, wi in zip(X, w)])


def write_lines(path: Path, lines):
    """Residual deflection along the two springback lines: columns line, s_m, deflection_m."""
    with open(path, "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(["line", "s_m", "deflection_m"])
        for k, (sv, wv) in enumerate(lines, start=1):
            writer.writerows([[k, f"{a:.9g}", f"{b:.9g}"] for a, b in zip(sv, wv)])


def existing_parent(out) -> None:
    """The command line's ``--out``: a one-line error when the folder it would go in does not
    exist (a mistyped path is refused before any work, instead of a new tree of folders; the
    Python API creates missing parents, as ``Path.mkdir(parents=True)`` does)."""
    parent = Path(out).absolute().parent
    if not parent.is_dir():
        raise ValueError(f"--out {out}: the folder {parent} does not exist, expected --out in an "
                         "existing folder (create it first)")


def output_folder(out, holds: str = "the run's outputs") -> Path:
    """An output folder, created if new; a one-line error when it cannot be written."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out {out}: is a file, expected a folder for {holds}")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ValueError(f"--out {out}: cannot create the folder ({exc.strerror}), expected a writable path") from None
    if not os.access(out, os.W_OK | os.X_OK):
        raise ValueError(f"--out {out}: not writable, expected a folder this user can write to")
    return out


def remove_earlier_outputs(out: Path, patterns=EARLIER_OUTPUTS) -> None:
    """Remove the outputs of an earlier run in ``out`` that this run would not overwrite (VTU
    frames, field snapshots, report, residual deflection, last state, checkpoint): they would be
    read as this run's. Says so on stderr."""
    gone = sorted({p for pattern in patterns for p in out.glob(pattern)})
    for p in gone:
        shutil.rmtree(p) if p.is_dir() else p.unlink()
    if gone:
        print(f"{out}: removed the outputs of an earlier run ({', '.join(p.name for p in gone)})",
              file=sys.stderr)
