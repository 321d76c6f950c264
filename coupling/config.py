"""Case configuration: frozen dataclasses that map one-to-one onto TOML case files.

A case file has the tables [case], [projectile] (with [projectile.eos], [projectile.strength],
[projectile.numerics]), [target], [contact], [time] and [output]. Every key can be overridden with
``--set section.key=value``; an unknown key or a bad value is a one-line error naming it.
Built-in cases live in ``coupling/cases/`` and are named after their study.
"""
from __future__ import annotations

import copy
import dataclasses
import hashlib
import json
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from projectile.eos import EOS_KINDS, Polynomial
from projectile.particles import BirdGeometry
from projectile.solver import Numerics
from projectile.strength import STRENGTH_KINDS

from meshes.validation import fail, require

from .checks import build, check_direction, check_table, is_number

CASES_DIR = Path(__file__).parent / "cases"
EOS_CHOICES = sorted(EOS_KINDS) + ["linear", "cubic"]


MAX_VELOCITY = 400.0  # m/s: above the bird-strike range (certification 50-180 m/s, gas guns to 300 m/s)


@dataclass(frozen=True)
class ProjectileConfig:
    """The bird: geometry (see ``projectile.particles.BirdGeometry``), velocity [m/s], impact angle
    between trajectory and target plane [deg] (90: normal), standoff of the nearest particle from the
    target [m] (0: automatic, just outside the contact thickness), and its material and numerics."""
    geometry: BirdGeometry
    velocity: float
    eos: object
    strength: object
    numerics: Numerics
    angle_deg: float = 90.0
    standoff: float = 0.0
    aim: list = field(default_factory=lambda: [0.0, 0.0])
    allow_high_velocity: bool = False

    def __post_init__(self):
        top = math.inf if self.allow_high_velocity else MAX_VELOCITY
        require("projectile.velocity", is_number(self.velocity) and 0 < self.velocity <= top, self.velocity, "m/s",
                f"a positive impact speed in m/s up to {MAX_VELOCITY:g} (bird strike: 50-300 m/s; km/h or mm/s "
                "given?), or projectile.allow_high_velocity = true for a faster one")
        require("projectile.aim", len(self.aim) == 2 and all(isinstance(a, (int, float)) for a in self.aim),
                self.aim, "m", "[a, b], the aim point's offset from the target's impact point along its "
                "tangent and the second in-plane axis")
        require("projectile.angle_deg", 0 < self.angle_deg <= 90, self.angle_deg, "deg",
                "an angle between trajectory and target in (0, 90]")
        require("projectile.standoff", self.standoff >= 0, self.standoff, "m", "a distance >= 0")


@dataclass(frozen=True)
class TargetConfig:
    """``kind = "rigid_wall"``: square of edge ``size`` [m] in segments of ``segment`` [m]; the
    centre pressure read-outs use a sensor of radius ``sensor_radius`` [m].

    ``kind = "structure"``: the explicit FE structure of ``mesh`` (a built-in target name or a
    ``.msh`` path) built with ``mesh_params``; ``impact_face`` the surface group the bird meets;
    ``fixed`` groups clamped; ``materials`` {region: library name or {model, preset, ...}}
    overriding the mesh's defaults (see ``coupling.materials``); ``joint_stiffness`` [Pa/m] of tube-to-plate ties (0: default);
    ``rayleigh_alpha`` [1/s], ``rayleigh_beta`` [s] damping; sensors as tables:
    ``strain_gauges``/``probes`` {column: {at = point or gauge name, direction = [x, y, z]}},
    ``reactions`` {column: {group = name, direction = [x, y, z]}}, ``gauge_forces``
    {column: {gauge = strain-gauge column, factor = E A [N]}} (a force read from a strain, as the
    [Pernas2020] bridge: F = E eps A), ``fields`` {name: {group, x = [min, max], y = [min, max],
    direction, interval}}: the displacement of a face's nodes inside a window, one CSV per
    ``interval`` [s] (the [Zhou2019] DIC strip). ``springback_face``: after the impact the
    structure relaxes (kinetic damping, [Delsart2017]'s relaxation phase) and the residual
    deflection of that face along ``springback_direction`` is read on two lines through its
    largest value.

    ``fixed`` entries: a group name (all components) or {group, components = "xyz" subset}.
    ``reactions.*.group`` may be a list of groups (their reactions add up, e.g. all the bolts
    and the frame support of [Delsart2017]: the load sensors' sum). ``bolts`` {k_normal [N/m],
    k_shear [N/m]}: a spring to ground per mesh group ``bolt_<i>`` (a bolt's shear compliance,
    [Delsart2017]); history column ``bolt_shear_elongation_max_m``, the largest in-plane
    displacement of a bolt patch. ``mass_scaling`` (dimensionless beta >= 0, 0: off):
    selective mass scaling of the through-thickness modes of thin plates along
    ``mass_scaling_axis`` (``structure/stepping/mass_scaling.py``), ``mass_scaling_columns`` "flat" (a
    plate normal to the axis) or "radial" (a tube wall about it), over the nodes of
    ``mass_scaling_region`` (default: all). ``clamp`` {kind = "built_in" | "pinned_holes" |
    "friction", ...}: how a plate bolted between frames is held (``coupling/clamps.py``).
    ``thin_layers``: regions meshed with one Hex2 element through their thickness that take the
    3 x 3 x 2 thin-layer rule instead of 3 x 3 x 3 (``structure/discretisation/thin_layer_rule.py``).
    ``small_strain``: Prony regions stepped at small strain through two linear operators
    (``structure/discretisation/linear_viscoelastic.py``) instead of the large-deformation pass."""
    kind: str = "rigid_wall"
    size: float = 0.5
    segment: float = 0.01
    sensor_radius: float = 0.01
    mesh: str = ""
    mesh_params: dict = field(default_factory=dict)
    impact_face: str = "impact_face"
    fixed: list = field(default_factory=list)
    joint_stiffness: float = 0.0
    rayleigh_alpha: float = 0.0
    rayleigh_beta: float = 0.0
    strain_gauges: dict = field(default_factory=dict)
    probes: dict = field(default_factory=dict)
    reactions: dict = field(default_factory=dict)
    gauge_forces: dict = field(default_factory=dict)
    materials: dict = field(default_factory=dict)
    fields: dict = field(default_factory=dict)
    springback_face: str = ""
    springback_direction: list = field(default_factory=lambda: [0.0, 0.0, -1.0])
    bolts: dict = field(default_factory=dict)
    mass_scaling: float = 0.0
    mass_scaling_axis: list = field(default_factory=lambda: [0.0, 0.0, 1.0])
    mass_scaling_region: str = ""
    mass_scaling_columns: str = "flat"
    clamp: dict = field(default_factory=dict)
    thin_layers: list = field(default_factory=list)
    small_strain: list = field(default_factory=list)

    def __post_init__(self):
        require("target.kind", self.kind in ("rigid_wall", "structure"), self.kind, "",
                "'rigid_wall' or 'structure'")
        if self.kind == "rigid_wall":
            for name in ("size", "segment", "sensor_radius"):
                v = getattr(self, name)
                require(f"target.{name}", v > 0, v, "m", "a positive length")
            require("target.segment", self.segment <= self.size, self.segment, "m",
                    f"a segment no larger than the wall (target.size = {self.size} m)")
            require("target.sensor_radius", self.sensor_radius <= self.size / 2, self.sensor_radius, "m",
                    f"a sensor inside the wall (radius up to target.size / 2 = {self.size / 2} m)")
        else:
            require("target.mesh", bool(self.mesh), self.mesh, "", "a built-in target name or a .msh path")
            for name, unit in (("joint_stiffness", "Pa/m"), ("rayleigh_alpha", "1/s"), ("rayleigh_beta", "s")):
                v = getattr(self, name)
                require(f"target.{name}", v >= 0, v, unit, "a value >= 0")
            require("target.mass_scaling", self.mass_scaling >= 0, self.mass_scaling, "(dimensionless)",
                    "a value >= 0 (0: off)")
            require("target.mass_scaling_columns", self.mass_scaling_columns in ("flat", "radial"),
                    self.mass_scaling_columns, "", "'flat' or 'radial'")
            if self.bolts:
                ok = set(self.bolts) == {"k_normal", "k_shear"} and all(
                    isinstance(v, (int, float)) and v >= 0 for v in self.bolts.values())
                require("target.bolts", ok, self.bolts, "N/m", "a table with k_normal and k_shear >= 0")
            for f in self.fixed:
                ok = isinstance(f, str) or (isinstance(f, dict) and set(f) <= {"group", "components"}
                                            and "group" in f)
                require("target.fixed", ok, f, "", "a group name or a table {group, components}")
            for table, key in (("strain_gauges", "at"), ("probes", "at"), ("reactions", "group")):
                for col, spec in getattr(self, table).items():
                    ok = isinstance(spec, dict) and set(spec) == {key, "direction"}
                    require(f"target.{table}.{col}", ok, spec, "", f"a table with {key} and direction = [x, y, z]")
                    check_direction(f"target.{table}.{col}.direction", spec["direction"])
            for name in ("thin_layers", "small_strain"):
                v = getattr(self, name)
                require(f"target.{name}", isinstance(v, list) and all(isinstance(r, str) for r in v), v, "",
                        "a list of region names")
            check_direction("target.springback_direction", self.springback_direction)
            check_direction("target.mass_scaling_axis", self.mass_scaling_axis)
            for name, spec in self.fields.items():
                ok = (isinstance(spec, dict) and set(spec) == {"group", "x", "y", "direction", "interval"}
                      and spec["interval"] > 0)
                require(f"target.fields.{name}", ok, spec, "",
                        "a table with group, x = [min, max], y = [min, max] [m], direction and interval > 0 [s]")
            for col, spec in self.gauge_forces.items():
                ok = isinstance(spec, dict) and set(spec) == {"gauge", "factor"} and spec["gauge"] in self.strain_gauges
                require(f"target.gauge_forces.{col}", ok, spec, "",
                        "a table with gauge = a strain_gauges column and factor = E A [N]")


@dataclass(frozen=True)
class ContactConfig:
    """Penalty contact: thickness d0 in particle spacings, penalty factor kappa (k = kappa m/dt^2),
    normal damping as a fraction of critical."""
    thickness: float = 0.5
    penalty: float = 0.1
    damping: float = 0.2

    def __post_init__(self):
        require("contact.thickness", 0 < self.thickness <= 2, self.thickness, "(spacings)", "a value in (0, 2]")
        require("contact.penalty", 0 < self.penalty <= 0.5, self.penalty, "(dimensionless)",
                "a value in (0, 0.5] (stability of the penalty spring)")
        require("contact.damping", 0 <= self.damping <= 1, self.damping, "(fraction of critical)",
                "a value in [0, 1]")


@dataclass(frozen=True)
class TimeConfig:
    """end [s]; dt [s] (0: automatic stable step); max_steps (0: no limit); output_interval [s]
    for history rows; vtk_interval [s] for particle VTU files (0: none)."""
    end: float = 2e-3
    dt: float = 0.0
    max_steps: int = 0
    output_interval: float = 1e-5
    vtk_interval: float = 0.0

    def __post_init__(self):
        require("time.end", self.end > 0, self.end, "s", "a positive end time")
        require("time.dt", self.dt >= 0, self.dt, "s", "a step >= 0 (0: automatic)")
        require("time.max_steps", self.max_steps >= 0 and int(self.max_steps) == self.max_steps,
                self.max_steps, "", "a whole number >= 0")
        require("time.end", self.end <= 1.0, self.end, "s", "an end time in s up to 1 (an impact lasts "
                "milliseconds; ms given?)")
        require("time.output_interval", 0 < self.output_interval <= self.end, self.output_interval, "s",
                "a positive interval up to time.end")
        require("time.vtk_interval", self.vtk_interval >= 0, self.vtk_interval, "s", "an interval >= 0")


@dataclass(frozen=True)
class ReportConfig:
    """The report's renderings (``birdstrike report``): a fixed camera per case, ``camera_position``
    and ``camera_focal_point`` [m] and ``camera_up`` (empty: a view along the target's diagonal
    chosen from the bounds), and the number of ``frames`` (instants from first contact to the end)."""
    camera_position: list = field(default_factory=list)
    camera_focal_point: list = field(default_factory=list)
    camera_up: list = field(default_factory=list)
    frames: int = 8

    def __post_init__(self):
        for name in ("camera_position", "camera_focal_point", "camera_up"):
            v = getattr(self, name)
            ok = v == [] or (len(v) == 3 and all(isinstance(a, (int, float)) and not isinstance(a, bool)
                                                 and math.isfinite(a) for a in v))
            require(f"report.{name}", ok, v, "m" if name != "camera_up" else "", "[x, y, z] (or [] for automatic)")
        require("report.frames", 6 <= self.frames <= 100, self.frames, "", "a number of frames in [6, 100]")


@dataclass(frozen=True)
class CaseConfig:
    name: str
    projectile: ProjectileConfig
    target: TargetConfig = field(default_factory=TargetConfig)
    contact: ContactConfig = field(default_factory=ContactConfig)
    time: TimeConfig = field(default_factory=TimeConfig)
    report: ReportConfig = field(default_factory=ReportConfig)
    study: str = ""
    description: str = ""


# ---------------------------------------------------------------------------------------------
RHO0_TOLERANCE = 1e-3   # EOS rho0 against the bird's density: 0.1 % is a 2 MPa start (c 1480 m/s)


def _eos(data: dict, density: float):
    data = dict(data)
    kind = data.pop("kind", None)
    if kind not in EOS_CHOICES:
        fail("projectile.eos.kind", kind, "", f"one of {EOS_CHOICES}")
    data.setdefault("rho0", density)
    if is_number(data["rho0"]) and abs(data["rho0"] / density - 1) > RHO0_TOLERANCE:
        raise ValueError(f"projectile.eos.rho0 = {data['rho0']!r} kg/m^3: the bird starts at {density:.6g} "
                         "kg/m^3 (projectile.density, or mass / volume with fit = 'density'), expected "
                         "the EOS reference density equal to it (leave rho0 out), not a bird that "
                         "starts compressed or stretched")
    if kind == "linear":
        return build(Polynomial, data, "projectile.eos")
    if kind == "cubic":
        rest = set(data) - {"rho0", "c0", "k"}
        if rest or "c0" not in data or "k" not in data:
            raise ValueError("projectile.eos: kind 'cubic' takes exactly rho0 [kg/m^3], c0 [m/s] and k [-]"
                             f" (got {sorted(data)})")
        return Polynomial.cubic_from_usup(float(data["rho0"]), float(data["c0"]), float(data["k"]))
    return build(EOS_KINDS[kind], data, "projectile.eos")


def _strength(data: dict):
    data = dict(data)
    kind = data.pop("kind", "none")
    if kind not in STRENGTH_KINDS:
        fail("projectile.strength.kind", kind, "", f"one of {sorted(STRENGTH_KINDS)}")
    return build(STRENGTH_KINDS[kind], data, "projectile.strength")


def case_from_dict(raw: dict) -> CaseConfig:
    raw = copy.deepcopy(raw)
    top = {"case", "projectile", "target", "contact", "time", "report"}
    for k in raw:
        if k not in top:
            raise ValueError(f"{k}: unknown section (expected one of {sorted(top)})")
        check_table(k, raw[k])
    case = raw.get("case", {})
    p = dict(raw.get("projectile", {}))
    if not p:
        raise ValueError("projectile: missing section")
    sub = {k: check_table(f"projectile.{k}", p.pop(k, {})) for k in ("eos", "strength", "numerics")}
    geo_names = {f.name for f in dataclasses.fields(BirdGeometry)}
    allowed = geo_names | {"velocity", "angle_deg", "standoff", "aim", "allow_high_velocity", "eos", "strength",
                           "numerics"}
    unknown = sorted(set(raw["projectile"]) - allowed)
    if unknown:
        raise ValueError(f"projectile.{unknown[0]}: unknown key (expected one of {sorted(allowed)})")
    geo = {k: p.pop(k) for k in list(p) if k in geo_names}
    geometry = build(BirdGeometry, geo, "projectile")
    eos = _eos(sub["eos"], geometry.density)
    proj = build(ProjectileConfig, p, "projectile", geometry=geometry, eos=eos,
                  strength=_strength(sub["strength"]), numerics=build(Numerics, sub["numerics"],
                                                                        "projectile.numerics"))
    unknown = sorted(set(case) - {"name", "study", "description"})
    if unknown:
        raise ValueError(f"case.{unknown[0]}: unknown key (expected name, study, description)")
    return CaseConfig(name=case.get("name", "case"), study=case.get("study", ""),
                      description=case.get("description", ""), projectile=proj,
                      target=build(TargetConfig, raw.get("target", {}), "target"),
                      contact=build(ContactConfig, raw.get("contact", {}), "contact"),
                      time=build(TimeConfig, raw.get("time", {}), "time"),
                      report=build(ReportConfig, raw.get("report", {}), "report"))


def builtin_cases():
    """{name: first line of its description} for the cases shipped in ``coupling/cases``."""
    out = {}
    for path in sorted(CASES_DIR.glob("*.toml")):
        with open(path, "rb") as f:
            out[path.stem] = tomllib.load(f).get("case", {}).get("description", "")
    return out


def load_raw(name_or_path: str) -> dict:
    path = Path(name_or_path)
    if not path.suffix:
        path = CASES_DIR / f"{name_or_path}.toml"
    if not path.is_file():
        raise ValueError(f"case {name_or_path!r}: no such built-in case or file "
                         f"(built-in: {', '.join(builtin_cases())})")
    with open(path, "rb") as f:
        try:
            return tomllib.load(f)
        except tomllib.TOMLDecodeError as exc:
            raise ValueError(f"case file {path}: {exc}") from None


def parse_value(text: str):
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text


def apply_sets(raw: dict, sets) -> dict:
    """Apply ``key=value`` overrides (dotted keys, TOML values) to a raw case dictionary."""
    values = {}
    for item in sets or ():
        if "=" not in item:
            raise ValueError(f"--set {item!r}: expected key=value, e.g. projectile.velocity=120")
        key, text = item.split("=", 1)
        values[key.strip()] = parse_value(text.strip())
    return set_values(raw, values)


def set_values(raw: dict, values: dict) -> dict:
    """A copy of ``raw`` with ``{dotted key: value}`` set; a table (section) cannot be replaced by
    a value. Setting the particle count drops the spacing and the other way round."""
    raw = copy.deepcopy(raw)
    for key, value in values.items():
        parts = key.split(".")
        node = raw
        for part in parts[:-1]:
            node = node.setdefault(part, {})
            if not isinstance(node, dict):
                raise ValueError(f"--set {key}: {part} is not a section")
        if isinstance(node.get(parts[-1]), dict) and not isinstance(value, dict):
            raise ValueError(f"--set {key} = {value!r}: {key} is a section, expected a value for one of its keys "
                             f"({', '.join(f'{key}.{k}' for k in node[parts[-1]])})")
        node[parts[-1]] = value
        if key == "projectile.count":
            raw["projectile"].pop("spacing", None)
        elif key == "projectile.spacing":
            raw["projectile"].pop("count", None)
    return raw


def load_case(name_or_path: str, sets=()) -> tuple[CaseConfig, dict]:
    """The validated case and the raw dictionary it came from (after the overrides)."""
    raw = apply_sets(load_raw(name_or_path), sets)
    return case_from_dict(raw), raw


def inputs_hash(raw: dict) -> str:
    return hashlib.sha256(json.dumps(raw, sort_keys=True, default=str).encode()).hexdigest()[:16]


