"""Velocity study of the [Pernas2020] Hopkinson tube: the peak strain at the 350 mm gauge
against the impact velocity, as the study plots it.

    python -m coupling.examples.velocity_study --velocities 80,120,160,200 --out runs/velocity_study
    python -m coupling.examples.velocity_study --set projectile.count=800 --set time.end=1e-3

Each velocity is one run of the built-in case ``pernas2020_tube_120ms`` with
``projectile.velocity`` changed; the table is printed and written as ``peak_strain.csv``, the
plot as ``peak_strain.png``.
"""
from __future__ import annotations

import argparse
from pathlib import Path

from coupling import api
from coupling.config import parse_value

GAUGE = "strain_gauge_350mm"


def study(velocities, out, **values):
    """[(velocity [m/s], peak |strain| at the gauge [-])] over ``velocities``."""
    base = api.load_case("pernas2020_tube_120ms", **values)
    rows = []
    for v in velocities:
        result = api.run(base.with_(**{"projectile.velocity": v}), out=Path(out) / f"v{v:g}", progress=False)
        rows.append((v, float(result.history[GAUGE].abs().max())))
        print(f"{v:7.1f} m/s   peak strain {rows[-1][1] * 1e6:8.1f} microstrain", flush=True)
    return rows


def write(rows, out):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import pandas as pd
    table = pd.DataFrame(rows, columns=["velocity_m_s", "peak_strain"])
    table.to_csv(Path(out) / "peak_strain.csv", index=False)
    fig, ax = plt.subplots(figsize=(7, 4.5))
    ax.plot(table.velocity_m_s, table.peak_strain * 1e6, "o-")
    ax.set_xlabel("impact velocity [m/s]")
    ax.set_ylabel("peak strain at the 350 mm gauge [microstrain]")
    ax.grid(True, alpha=0.3)
    fig.savefig(Path(out) / "peak_strain.png", dpi=120, bbox_inches="tight")
    plt.close(fig)
    return table


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--velocities", default="80,120,160,200", help="comma-separated velocities [m/s]")
    ap.add_argument("--out", default="runs/velocity_study", help="output folder")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="case key for every run")
    args = ap.parse_args(argv)
    values = {k.strip(): parse_value(v.strip()) for k, v in (s.split("=", 1) for s in args.set)}
    velocities = [float(v) for v in args.velocities.split(",")]
    Path(args.out).mkdir(parents=True, exist_ok=True)
    return write(study(velocities, args.out, **values), args.out)


if __name__ == "__main__":
    main()
