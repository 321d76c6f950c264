"""`birdstrike mesh` and `birdstrike modal` subcommands (structure side of the CLI).

    birdstrike mesh NAME --out FILE.msh [--set key=value ...]
    birdstrike mesh FILE.step --thickness T --out FILE.msh [--set key=value ...]   (.stp, .iges, .igs)
    birdstrike modal [TARGET|FILE.msh] [--set key=value ...] [--material region=name ...]
                     [--fixed GROUP ...] [--modes N] [--json] [--update] [--vtu DIR] [--png DIR]

``modal`` defaults to the [Pernas2020] tube with its end plates (free-free) and compares its
first six longitudinal modes with the measured ones; ``--update`` fits the joint stiffness, the
effective tube modulus and the end-plate density to them.
"""
from __future__ import annotations

import json
import sys
import time

from meshes.validation import require


def _kv(items, what):
    out = {}
    for it in items or []:
        if "=" not in it:
            raise ValueError(f"--{what} '{it}': expected key=value")
        k, v = it.split("=", 1)
        out[k.strip()] = v.strip()
    return out


def register(subparsers) -> None:
    p = subparsers.add_parser("mesh", help="build a target mesh and write it (.msh, .vtu ...)")
    p.add_argument("name", help="tube, bolted_plate, laminate, polycarbonate_plate, rigid_plate, "
                   "windshield, or a STEP/IGES file (.step, .stp, .iges, .igs) of a panel")
    p.add_argument("--out", required=True, help="output file (.msh keeps physical groups)")
    p.add_argument("--thickness", type=float, metavar="T",
                   help="panel thickness [m] of a STEP/IGES surface (a solid: its own by default)")
    p.add_argument("--set", action="append", metavar="KEY=VALUE",
                   help="builder parameter, e.g. --set n_circ=24 --set axial_size=0.05")
    p.set_defaults(func=mesh_command)

    p = subparsers.add_parser("modal", help="free-free modal analysis and check against "
                              "measured frequencies")
    p.add_argument("target", nargs="?", default="tube",
                   help="built-in target name or .msh file (default: tube, [Pernas2020])")
    p.add_argument("--set", action="append", metavar="KEY=VALUE", help="builder parameter")
    p.add_argument("--material", action="append", metavar="REGION=NAME",
                   help="material of a region (library name)")
    p.add_argument("--fixed", action="append", metavar="GROUP", help="clamp a group")
    p.add_argument("--element", choices=("hex1", "hex2"), help="element (default: mesh's)")
    p.add_argument("--joint-stiffness", type=float, help="tube-plate tie [Pa/m]")
    p.add_argument("--modes", type=int, default=80, help="number of modes computed")
    p.add_argument("--json", action="store_true", help="print the table as JSON")
    p.add_argument("--update", action="store_true",
                   help="least-squares model updating on the measured frequencies (tube)")
    p.add_argument("--vtu", metavar="DIR", help="write mode shapes as VTU")
    p.add_argument("--png", metavar="DIR", help="offscreen PyVista pictures of mode shapes")
    p.set_defaults(func=modal_command)


def mesh_command(args) -> int:
    import meshes
    from meshes.target import check_mesh_path
    check_mesh_path(args.out)
    params = _kv(args.set, "set") | ({} if args.thickness is None else {"thickness": args.thickness})
    cad = args.name.lower().endswith(meshes.CAD_SUFFIXES)
    m = meshes.load_cad(args.name, **params) if cad else meshes.build(args.name, **params)
    meshes.write_msh(m, args.out)
    print(m.summary())
    if "axis" in m.info and cad:
        print(f"thickness axis (target.mass_scaling_axis): {[round(a, 6) for a in m.info['axis']]}")
    print(f"wrote {args.out}")
    return 0


def _rows_for(modes, structure, measured):
    from structure import longitudinal_table
    if measured is not None:
        return longitudinal_table(modes, measured)
    return [{"n": m["index"], "frequency_hz": round(m["frequency_hz"], 2), "kind": m["kind"],
             "measured_hz": None, "error": None} for m in modes if m["kind"] != "rigid-body"]


def modal_rows(target="tube", params=None, materials=None, fixed=(), element=None, joint_stiffness=None,
               n_modes=80, say=print):
    """Free-free (or clamped at ``fixed``) modal analysis of a built-in target or ``.msh`` file;
    for the [Pernas2020] tube the longitudinal modes against the measured ones. Returns
    (structure, modes, shapes, rows, measured or None)."""
    import meshes
    from structure import PERNAS2020_MEASURED_HZ, default_structure, format_table, modal_analysis
    t0 = time.perf_counter()
    require("--modes", n_modes >= 7, n_modes, "", "at least 7 (six rigid-body modes)")
    mesh = meshes.load(target, **(params or {}))
    s = default_structure(mesh, materials or {}, fixed or (), joint_stiffness=joint_stiffness, element=element)
    pernas = mesh.info.get("builder") == "tube" and mesh.info.get("end_plates")   # the rig measured
    measured = PERNAS2020_MEASURED_HZ if pernas and not fixed else None
    modes, shapes = modal_analysis(s, n_modes)
    rows = _rows_for(modes, s, measured)
    n_rigid = sum(m["kind"] == "rigid-body" for m in modes)
    say(s.summary())
    say(f"{len(modes)} modes up to {modes[-1]['frequency_hz']:.0f} Hz, {n_rigid} rigid-body, "
        f"computed in {time.perf_counter() - t0:.1f} s")
    if measured is not None:
        say(format_table(rows, "longitudinal modes, nominal model [Pernas2020]:"))
    else:
        for r in rows[:20]:
            say(f"{r['n']:>4} {r['frequency_hz']:>11.1f} Hz  {r['kind']}")
    return s, modes, shapes, rows, measured


def updated_tube(s, n_modes, measured, say=print) -> dict:
    """Model updating of the tube on its measured modes (``structure.TubeUpdater``): the fitted
    parameters, the updated modes against the measured ones and the joint-stiffness profile."""
    from structure import TubeUpdater, format_table
    PARAMS = TubeUpdater.PARAMS
    u = TubeUpdater(s, n_modes=n_modes)
    say("model updating (least squares on the six measured longitudinal modes):")
    fit = u.fit(log=say)
    units = {"joint_stiffness_Pa_per_m": "Pa/m", "tube_E_Pa": "Pa", "plate_rho_kg_per_m3": "kg/m^3"}
    nominal = {PARAMS[0]: u.k0, PARAMS[1]: u.E0, PARAMS[2]: u.rho0}
    for k, v in fit.items():
        lo, hi = u.bounds[k]
        say(f"  {k:<26} {v:11.4g} {units[k]:<7} (nominal {nominal[k]:.4g}, bounds [{lo:.3g}, {hi:.3g}])")
    say("  joint-stiffness profile (E, rho_p refitted at each fixed k, reduced model):")
    for k, E, rho, err in u.profile:
        say(f"    k = {k:8.1e} Pa/m: E = {E / 1e9:5.1f} GPa, rho_p = {rho:6.0f} kg/m^3, "
            f"max |error| = {100 * err:4.1f} %")
    ff, lf = u.full_result
    umodes = [{"frequency_hz": float(ff[i]), "kind": "longitudinal" if lf[i] else "other"} for i in range(len(ff))]
    urows = _rows_for(umodes, s, measured)
    say(format_table(urows, "longitudinal modes, updated model (full eigen-solve):"))
    return {"parameters": {k: float(v) for k, v in fit.items()}, "modes": urows,
            "joint_profile": [dict(zip(PARAMS + ("max_error",), map(float, p))) for p in u.profile]}


def modal_command(args) -> int:
    t0 = time.perf_counter()
    say = (lambda *a: print(*a, file=sys.stderr)) if args.json else print
    s, modes, shapes, rows, measured = modal_rows(
        args.target, _kv(args.set, "set"), _kv(args.material, "material"), args.fixed or (), args.element,
        args.joint_stiffness, args.modes, say)
    result = {"modes": rows}
    if args.update:
        if measured is None:
            raise ValueError(f"--update: target '{args.target}' has no tube region, expected "
                             "the [Pernas2020] tube with its end plates")
        result["updated"] = updated_tube(s, args.modes, measured, say)
    say(f"total time {time.perf_counter() - t0:.1f} s")
    if args.vtu or args.png:
        _write_shapes(args, s, modes, shapes, measured, say)
    if args.json:
        print(json.dumps(result))
    return 0


def _write_shapes(args, s, modes, shapes, measured, say):
    from structure.analysis.mode_output import write_png, write_vtu   # meshio, PyVista: not in `import structure`
    pick = [i for i, m in enumerate(modes) if m["kind"] != "rigid-body"]
    if measured is not None:
        pick = [i for i, m in enumerate(modes) if m["kind"] == "longitudinal"][:6]
    if args.vtu:
        say(f"wrote {write_vtu(s, modes, shapes, pick, args.vtu)}")
    if args.png:
        for path in write_png(s, modes, shapes, pick[:6], args.png):
            say(f"wrote {path}")
