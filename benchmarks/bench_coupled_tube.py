"""Benchmark: the coupled [Pernas2020] tube strike at the published resolution (issue 5 sec. 5).

Runs ``pernas2020_tube_120ms`` with 15 872 particles on a tube and end plates at least as fine as
the published 6 400 + 15 776 hexahedra (Hex1: 32 around x 200 axially (30 mm) x 1 through the
2 mm wall = 6 400; each 25 mm end plate 8 layers x 986 = 7 888, 15 776 for the two), to 4 ms of
simulated time. Goal: at most 10 minutes of wall time. Prints the counts, steps, times and the
stepping time split between SPH, contact and structure (``time_split_s`` of the summary).

    python benchmarks/bench_coupled_tube.py [--count 15872] [--end 4e-3] [--out DIR] [--set key=value ...]
    python benchmarks/bench_coupled_tube.py --quick      # smoke run: 2 500 particles to 0.2 ms

``--set`` keys go to the case after the published-resolution mesh parameters (so they override
them), e.g. ``--set target.mesh_params.plate_layers=10``.
"""
from __future__ import annotations

import argparse
import resource
import tempfile

from coupling.build import build_target
from coupling.config import load_case
from coupling.run import run_case

CASE = "pernas2020_tube_120ms"
PUBLISHED_MESH = {"n_circ": 32, "axial_size": 0.03, "n_wall": 1, "plate_layers": 8, "plate_radial": 27}
GOAL_S = 600.0


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--count", type=int, default=None, help="particles (default 15872; --quick 2500)")
    ap.add_argument("--end", type=float, default=None, help="simulated time [s] (default 4e-3; --quick 2e-4)")
    ap.add_argument("--out", default="", help="output folder (default: a temporary folder)")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="case override (repeatable)")
    ap.add_argument("--quick", action="store_true", help="short smoke run")
    a = ap.parse_args()
    count = a.count or (2500 if a.quick else 15872)
    end = a.end or (2e-4 if a.quick else 4e-3)
    sets = ([f"target.mesh_params.{k}={v}" for k, v in PUBLISHED_MESH.items()]
            + [f"projectile.count={count}", f"time.end={end}"] + a.set)
    cfg, raw = load_case(CASE, sets)
    s = build_target(cfg).structure  # counts and stable step, outside the timed run
    mesh = s.mesh
    tube = len(mesh.region("tube"))
    plates = sum(len(mesh.region(r)) for r in ("end_plate_impact", "end_plate_far"))
    print(f"{CASE}: mesh {cfg.target.mesh_params}")
    print(f"  tube {tube} hexahedra (published 6400), end plates {plates} (published 15776), "
          f"{mesh.n_nodes} nodes; structure stable step {s.stable_dt():.4g} s")
    out = a.out or tempfile.mkdtemp(prefix="bench_coupled_tube_")
    r = run_case(cfg, raw, out, progress=False)
    t_end, step = r["time_end_s"], r["stepping_time_s"]
    split = dict(r["time_split_s"])
    split["other_s"] = step - sum(split.values())
    print(f"  {r['particles']} particles; {r['steps']} bird steps (mean {t_end / r['steps']:.4g} s), "
          f"{r['target_steps']} structure steps (mean {t_end / r['target_steps']:.4g} s) to {t_end:.4g} s")
    print(f"  wall {r['wall_time_s']:.1f} s = {r['wall_time_s'] / 60:.2f} min "
          f"({r['wall_time_s'] / GOAL_S:.2f} x the 10-minute goal{'' if end >= 4e-3 else ', for a shorter run'}); "
          f"compile {r['compile_time_s']:.1f} s, stepping {step:.1f} s")
    print("  split: " + ", ".join(f"{k[:-2]} {v:.1f} s ({v / step:.0%})" for k, v in split.items()))
    print(f"  impulse ratio {r['impulse_ratio']:.3f}, energy error {r['energy_error']:.2%}, "
          f"status {r['status']}; outputs in {out}")
    print(f"  peak resident memory (ru_maxrss): {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.0f} MiB "
          "(goal: under 2 GB at the published resolution)")


if __name__ == "__main__":
    main()
