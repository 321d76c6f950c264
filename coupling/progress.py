"""Progress of a run in simulated time: "0.80/1.60 ms" with steps/s.

On a terminal a tqdm bar; anywhere else (a log file, a CI job, a Dask worker) no carriage-return
bar but a plain line at most every ``every`` seconds of wall time, so a log holds a few readable
lines instead of thousands of bar updates.
"""
from __future__ import annotations

import sys
import time


class Progress:
    """Progress of case ``name`` towards ``t_end`` [s]; ``update(t, step)`` after each step."""

    def __init__(self, name: str, t_end: float, stream=None, every: float = 5.0):
        self.name, self.t_end, self.every = name, t_end, every
        self.stream = stream if stream is not None else sys.stderr
        self.t0 = self.last = time.perf_counter()
        self.step0 = None                   # the first step reported (a resumed run starts late)
        self.bar = None
        isatty = getattr(self.stream, "isatty", None)
        if isatty is not None and isatty():
            from tqdm import tqdm
            self.bar = tqdm(total=t_end * 1e3, desc=name, file=self.stream, leave=False,
                            bar_format="{desc}: {percentage:3.0f}%|{bar}| {n:.2f}/{total:.2f} ms "
                                       "[{elapsed}<{remaining}{postfix}]")

    def update(self, t: float, step: int) -> None:
        now = time.perf_counter()
        if self.step0 is None:
            self.step0 = step - 1
        rate = (step - self.step0) / (now - self.t0) if now > self.t0 else 0.0
        if self.bar is not None:
            self.bar.set_postfix_str(f"{rate:.0f} steps/s", refresh=False)
            self.bar.update(t * 1e3 - self.bar.n)
        elif now - self.last >= self.every:
            self.last = now
            print(f"{self.name}: {t * 1e3:.3f}/{self.t_end * 1e3:.3f} ms, step {step}, {rate:.0f} steps/s",
                  file=self.stream, flush=True)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
