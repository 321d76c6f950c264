"""The ``birdstrike`` command.

    birdstrike cases                                   list the built-in cases
    birdstrike run CASE_OR_PATH --out DIR [--set key=value ...] [--report] [--threads N]
                   [--checkpoint-interval S]
    birdstrike resume DIR [--set time.end=T] [--checkpoint-interval S]
    birdstrike report RUN_DIR [--out DIR]
    birdstrike validate [--quick | --full] [--out DIR] [--json] [--only NAME ...]
    birdstrike sweep CASE --vary KEY=START:STOP:N ... | --samples N --dist KEY=... --out DIR
    birdstrike threshold CASE --vary KEY=LO:HI --until CRITERION [--tol T] --out DIR
    birdstrike mesh NAME --out FILE.msh [--set key=value ...]
    birdstrike modal [TARGET|FILE.msh] [--json] [--update] [--vtu DIR] [--png DIR]
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from projectile.solver import Divergence

from . import structure_cli, sweep, threads, threshold, validate
from .config import builtin_cases, load_case
from .outputs import existing_parent
from .report import register as register_report
from .report import write_report
from .run import Interrupted, resume_case, run_case


def _cases(args):
    cases = builtin_cases()
    width = max(map(len, cases))
    for name, text in cases.items():
        print(f"{name:<{width}}  {text}")
    return 0


def _run(args):
    threads.apply(args.threads)
    cfg, raw = load_case(args.case, args.set)
    out = Path(args.out)
    print(f"{cfg.name}: {cfg.description}", flush=True)
    try:
        s = run_case(cfg, raw, out, progress=not args.quiet, snapshots=args.report,
                     checkpoint_interval=args.checkpoint_interval)
    except (Divergence, Interrupted):
        if args.report:                     # the report of a run that stopped shows its last state
            write_report(out)
        raise
    _print_summary(s, out)
    if args.report:
        write_report(out)
    return 0


def _resume(args):
    threads.apply(args.threads)
    out = Path(args.folder)
    s = resume_case(out, args.set, progress=not args.quiet, checkpoint_interval=args.checkpoint_interval)
    _print_summary(s, out)
    return 0


def _print_summary(s, out):
    print(f"{s['particles']} particles, {s['steps']} steps to {s['time_end_s']:.4g} s; "
          f"compile {s['compile_time_s']:.1f} s, stepping {s['stepping_time_s']:.1f} s "
          f"({s['particle_steps_per_s'] / 1e6:.2f} M particle-steps/s)")
    print(f"impulse {s['impulse_Ns']:.4g} N s = {s['impulse_ratio']:.3f} m u0; peak force "
          f"{s['peak_force_N']:.4g} N; mid-pulse force {s['mid_pulse_force_ratio']:.3f} x rho0 A u0^2 "
          f"({s['stagnation_force_theory_N']:.4g} N); energy error {s['energy_error']:.2%}")
    print(f"outputs in {out}/")


def _common(p):
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="override a case key, e.g. projectile.count=15872 (repeatable)")
    p.add_argument("--quiet", action="store_true", help="no progress report")
    p.add_argument("--threads", metavar="N", help=f"numba threads (default: ${threads.ENV}, else the cores "
                   "this process may use)")
    p.add_argument("--checkpoint-interval", type=float, metavar="S",
                   help="write a checkpoint every S seconds of simulated time (for 'birdstrike resume')")


def parser():
    p = argparse.ArgumentParser(prog="birdstrike", description="Bird-strike simulation: an SPH bird "
                                "substitute striking a target (SI units throughout).")
    p.set_defaults(out=None)                  # subcommands without --out
    sub = p.add_subparsers(dest="command", required=True)
    c = sub.add_parser("cases", help="list the built-in cases")
    c.set_defaults(func=_cases)
    r = sub.add_parser("run", help="run a built-in case or a case file")
    r.add_argument("case", help="built-in case name (see 'birdstrike cases') or path to a .toml file")
    r.add_argument("--out", required=True, help="output folder")
    r.add_argument("--report", action="store_true", help="keep frames and write OUT/report/report.html")
    _common(r)
    r.set_defaults(func=_run)
    r = sub.add_parser("resume", help="continue a run from its last checkpoint")
    r.add_argument("folder", help="the run's output folder (made with --checkpoint-interval)")
    _common(r)
    r.set_defaults(func=_resume)
    structure_cli.register(sub)
    register_report(sub)
    validate.register(sub)
    sweep.register(sub)
    threshold.register(sub)
    return p


def main(argv=None):
    args = parser().parse_args(argv)
    try:
        if args.out:                            # every subcommand's --out, before any work
            existing_parent(args.out)
        return args.func(args)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except Divergence as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    except Interrupted as exc:
        print(f"interrupted: {exc}", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
