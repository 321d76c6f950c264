"""A package as it was at a git revision, importable beside the current one, for benchmarks
that time the previous implementation side by side with the new one in the same process.

``load("ec4455f", "structure")`` extracts ``structure/`` of that revision (``git archive``) into
``~/.cache/birdstrike-baseline/<rev>/structure_<rev>/`` once and imports it as the package
``structure_<rev>``: its relative imports resolve inside the old copy, its absolute imports
(``meshes``, ``numpy``) to the current environment. Numba caches the old kernels beside them,
so only the first run compiles them.

``structure/`` was one flat folder of modules until it was grouped into subpackages (issue 16);
``submodule(package, "large_deformation")`` finds a module of either layout by its flat name
(``STRUCTURE_MOVED``), so a benchmark can load a revision from before or after the move.
"""
from __future__ import annotations

import importlib
import io
import os
import subprocess
import sys
import tarfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

# structure/'s flat module names -> their paths in the subpackages (issue 16)
STRUCTURE_MOVED = {
    "material_point": "materials.material_point", "linear_elastic": "materials.linear_elastic",
    "johnson_cook": "materials.johnson_cook", "polycarbonate": "materials.polycarbonate",
    "prony": "materials.prony", "mooney_rivlin": "materials.mooney_rivlin",
    "assembly": "discretisation.assembly", "element_loop": "discretisation.element_loop",
    "large_deformation": "discretisation.large_deformation",
    "explicit": "stepping.explicit", "kernels": "stepping.kernels",
    "stable_step": "stepping.stable_step", "mass_scaling": "stepping.mass_scaling",
    "accounting": "stepping.accounting", "boundary": "boundary.conditions",
    "clamp": "boundary.clamp", "erosion": "failure.erosion",
    "through_thickness": "failure.through_thickness",
    "regularisation": "failure.regularisation", "readout": "analysis.readout",
    "modal": "analysis.modal", "model_update": "analysis.model_update",
    "mode_output": "analysis.mode_output", "springback": "analysis.springback",
}


def submodule(package, name: str):
    """Module ``name`` of the imported ``package`` (a module or its name): ``package.name`` if
    the revision has it as a flat module, else its path after the move (``STRUCTURE_MOVED``)."""
    pkg = importlib.import_module(package) if isinstance(package, str) else package
    flat = any((Path(d) / f"{name}.py").exists() for d in pkg.__path__)   # in its own folder
    if name not in STRUCTURE_MOVED or flat:
        return importlib.import_module(f"{pkg.__name__}.{name}")
    return importlib.import_module(f"{pkg.__name__}.{STRUCTURE_MOVED[name]}")


def _short(rev: str) -> str:
    return subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", rev], check=True,
                          capture_output=True, text=True).stdout.strip()


def _extract(full: str, paths: list[str], folder: str) -> Path:
    """``git archive`` of ``paths`` (all: []) at the short revision ``full``, extracted once into
    ``~/.cache/birdstrike-baseline/<full>/<folder>``; returns that folder."""
    cache = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache"))
    target = cache / "birdstrike-baseline" / full / folder
    if not target.exists():
        data = subprocess.run(["git", "-C", str(ROOT), "archive", full, *paths], check=True,
                              capture_output=True).stdout
        tmp = target.with_name(f".{folder}.tmp")
        tmp.mkdir(parents=True, exist_ok=True)
        with tarfile.open(fileobj=io.BytesIO(data)) as tar:
            tar.extractall(tmp, filter="data")
        (tmp / paths[0] if len(paths) == 1 else tmp).rename(target)
        if tmp.exists():
            tmp.rmdir()
    return target


def load(rev: str, package: str = "structure", *modules: str):
    """The package ``package`` as of git revision ``rev`` (a commit-ish), imported as
    ``<package>_<short rev>``, with its submodules ``modules`` (flat names, ``submodule``)
    imported too."""
    full = _short(rev)
    name = f"{package}_{full}"
    base = str(_extract(full, [package], name).parent)
    if base not in sys.path:
        sys.path.insert(0, base)
    for m in modules:
        submodule(name, m)
    return importlib.import_module(name)


def tree(rev: str) -> Path:
    """The whole repository as of git revision ``rev``, extracted once (``git archive``) into
    ``~/.cache/birdstrike-baseline/<rev>/tree``, for running that revision's command line in a
    separate process (``cwd`` and ``PYTHONPATH`` there). Returns the folder."""
    return _extract(_short(rev), [], "tree")
