"""A target mesh of your own: write a plate as a Gmsh ``.msh`` file (here with the built-in
builder, ``api.mesh``; a mesh from your own Gmsh script works the same when it carries the
physical groups the case names: ``impact_face``, ``clamped``, ``back_face``, the volume group
``plate`` and the point ``centre_back``), then run the [Zhou2019] gelatine case against it.

    python -m coupling.examples.custom_mesh --size 0.01 --out runs/custom_mesh
"""
from __future__ import annotations

import argparse
from pathlib import Path

from coupling import api
from coupling.config import parse_value


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", type=float, default=0.01, help="element size of the plate [m]")
    ap.add_argument("--out", default="runs/custom_mesh", help="output folder")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="case key")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    msh = out / "plate.msh"
    mesh = api.mesh("bolted_plate", out=msh, size=args.size)
    print(f"wrote {msh}: {mesh.n_elements} elements, groups {sorted(mesh.group_names())}")
    values = {k.strip(): parse_value(v.strip()) for k, v in (s.split("=", 1) for s in args.set)}
    case = api.load_case("zhou2019_plate_gelatine_122ms", **{"target.mesh": str(msh), "target.mesh_params": {},
                                                             **values})
    result = api.run(case, out=out / "run", progress=False)
    peak = result.summary["peaks"]["centre_displacement_m"]
    print(f"peak back-face centre displacement {peak * 1e3:.2f} mm at "
          f"{result.summary['peak_times_s']['centre_displacement_m'] * 1e3:.3f} ms")
    return result


if __name__ == "__main__":
    main()
