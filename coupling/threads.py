"""How many numba threads a run uses.

The default is the number of cores this process may run on (``os.sched_getaffinity``: a job
scheduler's or ``taskset``'s limit, not the machine's core count), so that runs placed side by
side on a shared machine do not each start a thread per core. ``--threads N`` or the environment
variable ``BIRDSTRIKE_THREADS`` set it; more threads than those cores only oversubscribe them
(a numba run with one of its two cores taken by another process was measured 30-50x slower than
on one thread), so such a request is cut to the core count with a one-line warning.
"""
from __future__ import annotations

import os
import sys

from meshes.validation import require

ENV = "BIRDSTRIKE_THREADS"


def usable_cores() -> int:
    """Cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def choose(requested=None) -> int:
    """The thread count for ``requested`` (None: the environment variable, else the usable cores);
    a one-line ValueError for a count below 1."""
    source = "--threads"
    if requested is None and os.environ.get(ENV):
        requested, source = os.environ[ENV], ENV
    cores = usable_cores()
    if requested is None:
        return cores
    try:
        n = int(requested)
    except (TypeError, ValueError):
        n = None
    require(source, n is not None and str(requested).strip() == str(n) and n >= 1, requested, "",
            f"a whole number of threads >= 1 (this process may use {cores} cores)")
    if n > cores:
        print(f"warning: {source} = {n}: more than the {cores} cores this process may use; using {cores}",
              file=sys.stderr)
        n = cores
    return n


def apply(requested=None) -> int:
    """Set numba's thread count (``choose``) and return it."""
    import numba
    n = min(choose(requested), numba.config.NUMBA_NUM_THREADS)
    numba.set_num_threads(n)
    return n
