"""Benchmark: the [Pernas2020] bird at the published 15 872 particles on the rigid wall.

Prints particle-steps/s and pair-evaluations/s (ordered interacting pairs i, j with r < 2h processed
by the pair loop, per second of stepping) after a warm-up, and the time split between the SPH pair
loop, the rest of the SPH step and the contact. With ``--pysph PYTHON`` it also runs the PySPH
peer (``benchmarks/peers/pysph_gelatine.py``, whose header says how to install PySPH) on the
same bird right after, and prints the ratios.

Two birdstrike models are measured: the case's own (linear EOS, Newtonian viscosity, density
diffusion and artificial stress) and the peer's, the terms of PySPH's WCSPHScheme as the peer
script sets it (Tait EOS gamma = 7, c0 = 1500 m/s, rho0 = 1000, inviscid, alpha = 0.1, beta = 0,
100 m/s; no density diffusion, as its delta_sph=False, and no artificial stress, as its
tensile_correction=False), so that like is compared with like. PySPH adds the XSPH velocity
correction, birdstrike the energy equation. PySPH counts its 3-layer particle wall in its
particles; birdstrike's wall is a mesh. The ratios are therefore given per step of the same bird
(steps/s) and in each code's own particle-steps/s.

With ``--pysph`` each round measures birdstrike before and after PySPH and takes the mean of the
two, so that a steady drift of the machine's speed cancels in the ratios.

``--baseline REV`` times the SPH solver of git revision REV (``projectile/`` as it was there,
``baseline.py``) on the same bird in each round, between two runs of the current one (the mean of
those two against it, so that a steady drift cancels), and prints the ratios' median and range.

    python benchmarks/bench_sph_rigid_wall.py [--count 15872] [--steps 200] [--pysph pysph-venv/bin/python]
        [--repeat N] [--baseline REV]
"""
from __future__ import annotations

import argparse
import re
import resource
import subprocess
import time
from pathlib import Path

import numpy as np

from coupling.build import build_bird
from coupling.config import apply_sets, case_from_dict, load_raw
from coupling.contact import ContactSurface
from coupling.rigid_wall import RigidWall


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--count", type=int, default=15872)
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--pysph", default="", help="python of a PySPH 1.0b2 venv to run the peer")
    ap.add_argument("--repeat", type=int, default=1,
                    help="rounds of (birdstrike, PySPH) run back to back; the ratios' median and range at the end")
    ap.add_argument("--baseline", default="", metavar="REV",
                    help="also time projectile/ as of git revision REV, side by side in each round")
    args = ap.parse_args()
    runs = {"case model": [], "peer model": PEER_MODEL}
    if args.baseline:
        return compare_baseline(args, runs)
    ratios = {name: [] for name in runs}
    for _ in range(args.repeat):
        ours = {name: measure(args, sets) for name, sets in runs.items()}
        peer = run_pysph(args) if args.pysph else None
        if peer:
            pps, sps = peer
            # birdstrike again right after PySPH, and the mean of the two: the machine's speed
            # drifts from minute to minute, and bracketing PySPH's run cancels a steady drift
            after = {name: measure(args, sets) for name, sets in runs.items()}
            ours = {name: tuple(0.5 * (a + b) for a, b in zip(ours[name], after[name])) for name in runs}
            for name, (ps, steps_s) in ours.items():
                print(f"  birdstrike ({name}), mean of the runs before and after PySPH: {ps / 1e6:.3f} M particle-steps/s")
                ratios[name].append((steps_s / sps, ps / 1e6 / pps))
                print(f"  ratio birdstrike ({name}) / PySPH: {steps_s / sps:.2f}x steps/s of the same bird, "
                      f"{ps / 1e6 / pps:.2f}x particle-steps/s (PySPH's count includes its wall)")
    if args.repeat > 1 and args.pysph:
        for name, r in ratios.items():
            per_step, per_particle = np.array(r).T
            print(f"over {len(r)} rounds, birdstrike ({name}) / PySPH: median {np.median(per_step):.2f}x steps/s "
                  f"({per_step.min():.2f}-{per_step.max():.2f}), median {np.median(per_particle):.2f}x "
                  f"particle-steps/s ({per_particle.min():.2f}-{per_particle.max():.2f})")


def run_pysph(args):
    """Run the PySPH peer on the same bird; print its line and return (M particle-steps/s, steps/s),
    or None if it printed no result."""
    peer = Path(__file__).resolve().parent / "peers" / "pysph_gelatine.py"
    cmd = [args.pysph, str(peer), str(args.count), "--openmp", "--max-steps", str(args.steps),
           "--disable-output", "-d", "/tmp/pysph-bench-out"]
    text = subprocess.run(cmd, capture_output=True, text=True).stdout
    line = [s for s in text.splitlines() if s.startswith("pysph:")]
    print(line[0] if line else text[-2000:])
    m = re.search(r"([\d.]+) M particle-steps/s, ([\d.]+) steps/s", line[0]) if line else None
    return (float(m.group(1)), float(m.group(2))) if m else None


PEER_MODEL = ["projectile.density=1000", "projectile.velocity=100", "projectile.eos.kind='murnaghan'",
              "projectile.eos.rho0=1000", f"projectile.eos.k0={1000 * 1500 ** 2 / 7}",
              "projectile.eos.gamma=7", "projectile.strength.kind='none'", "projectile.numerics.alpha=0.1",
              "projectile.numerics.beta=0", "projectile.numerics.cfl=0.25", "projectile.numerics.delta=0",
              "projectile.numerics.artificial_stress=0"]


def compare_baseline(args, runs):
    """Each round: current, revision ``args.baseline``, current; print the current / baseline ratio
    of particle-steps/s (the mean of the two current runs against the baseline's) per model."""
    import baseline
    old = baseline.load(args.baseline, "projectile", "solver").solver.SPHSolver
    ratios = {name: [] for name in runs}
    for r in range(args.repeat):
        for name, sets in runs.items():
            a = measure(args, sets)[0]
            b = measure(args, sets, old, f"{name}, {args.baseline}")[0]
            c = measure(args, sets)[0]
            ratios[name].append(0.5 * (a + c) / b)
            print(f"round {r + 1} ({name}): current / {args.baseline} = {ratios[name][-1]:.3f}")
    for name, q in ratios.items():
        q = np.array(q)
        print(f"over {len(q)} rounds ({name}): current / {args.baseline} particle-steps/s median {np.median(q):.3f} "
              f"({q.min():.3f}-{q.max():.3f})")


def measure(args, sets, solver_class=None, label=None):
    """Run the bird into the wall, then time ``args.steps`` steps in contact; print and return
    (particle-steps/s, steps/s). ``solver_class``: another SPH solver (``--baseline``)."""
    import coupling.build
    current = coupling.build.SPHSolver
    coupling.build.SPHSolver = solver_class or current
    try:
        return _measure(args, sets, label or ("peer model" if sets else "case model"))
    finally:
        coupling.build.SPHSolver = current


def _measure(args, sets, label):
    raw = apply_sets(load_raw("pernas2020_rigid_150ms"), [f"projectile.count={args.count}"] + sets)
    if sets:  # the peer's model replaces the case's: drop the case's own constants
        raw["projectile"]["eos"].pop("C1")
        raw["projectile"]["strength"].pop("viscosity")
    cfg = case_from_dict(raw)
    t0 = time.perf_counter()
    wall = RigidWall(cfg.target.size, cfg.target.segment, cfg.target.sensor_radius)
    solver, info, d0 = build_bird(cfg, wall)
    surface = ContactSurface(wall.nodes, wall.tris, d0)
    st = solver.state
    dt = solver.stable_dt()
    k = cfg.contact.penalty * st.m / dt ** 2
    # advance to contact so that the contact and the compressed bird are part of the measurement
    steps_to_wall = int(np.ceil(2 * info["spacing_m"] / (cfg.projectile.velocity * dt)))
    for _ in range(steps_to_wall + 20):
        solver.drift(dt)
        solver.kick(dt, surface.penalty(st.x, st.v, st.m, k, cfg.contact.damping).particle_force)
    warm = time.perf_counter() - t0
    t_pair = t_contact = 0.0
    pairs = 0
    renewals = solver.rebuilds
    t1 = time.perf_counter()
    for _ in range(args.steps):
        solver.drift(dt)
        a = time.perf_counter()
        res = surface.penalty(st.x, st.v, st.m, k, cfg.contact.damping)
        b = time.perf_counter()
        solver.kick(dt, res.particle_force)
        t_contact += b - a
        t_pair += solver.last_pair_time
        pairs += solver.pairs
    total = time.perf_counter() - t1
    renewals = solver.rebuilds - renewals
    n = st.n
    ps = n * args.steps / total
    print(f"birdstrike ({label}): {n} particles, {args.steps} steps, {total:.2f} s stepping "
          f"(set-up + compile/cache load + approach {warm:.1f} s)")
    print(f"  {ps / 1e6:.3f} M particle-steps/s, {pairs / total / 1e6:.1f} M pair-evaluations/s "
          f"({pairs / n / args.steps:.1f} neighbours per particle)")
    print(f"  split: pair loop {t_pair / total:.0%}, contact {t_contact / total:.0%}, "
          f"rest of SPH step {(total - t_pair - t_contact) / total:.0%} "
          f"(with {renewals} neighbour-list renewals)")
    return ps, args.steps / total


def peak_memory():
    print(f"peak resident memory (ru_maxrss): {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.0f} MiB")


if __name__ == "__main__":
    main()
    peak_memory()
