"""A package as it was at a git revision, importable beside the current one, for benchmarks
that time the previous implementation side by side with the new one in the same process.

``load("ec4455f", "structure")`` extracts ``structure/`` of that revision (``git archive``) into
``~/.cache/birdstrike-baseline/<rev>/structure_<rev>/`` once and imports it as the package
``structure_<rev>``: its relative imports resolve inside the old copy, its absolute imports
(``meshes``, ``numpy``) to the current environment. Numba caches the old kernels beside them,
so only the first run compiles them.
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


def load(rev: str, package: str = "structure", *modules: str):
    """The package ``package`` as of git revision ``rev`` (a commit-ish), imported as
    ``<package>_<short rev>``, with its submodules ``modules`` imported too."""
    full = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", rev], check=True,
                          capture_output=True, text=True).stdout.strip()
    name = f"{package}_{full}"
    cache = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache"))
    base = cache / "birdstrike-baseline" / full
    target = base / name
    if not (target / "__init__.py").exists():
        data = subprocess.run(["git", "-C", str(ROOT), "archive", full, package], check=True,
                              capture_output=True).stdout
        tmp = base / f".{name}.tmp"
        tmp.mkdir(parents=True, exist_ok=True)
        with tarfile.open(fileobj=io.BytesIO(data)) as tar:
            tar.extractall(tmp, filter="data")
        (tmp / package).rename(target)
        tmp.rmdir()
    if str(base) not in sys.path:
        sys.path.insert(0, str(base))
    for m in modules:
        importlib.import_module(f"{name}.{m}")
    return importlib.import_module(name)
