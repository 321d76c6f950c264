"""The bolted clamp as built (issue 13, item 5): a static in-plane pull on the clamped Zhou2019
sheet starts to slip at mu times the clamping force and stiffens when the hole clearance has
closed; the three clamp options from a case file; bad clamp input."""
import numpy as np
import pytest

import meshes
from coupling.build import build_target
from coupling.clamps import clamp_supports
from coupling.config import load_case
from structure import Structure
from structure.boundary import Rayleigh
from structure.boundary.clamp import ClampSpec

pytestmark = pytest.mark.usefixtures("one_thread")

SPEC = dict(friction_coefficient=0.3, bolt_torque=2.0, bolt_diameter=0.008, hole_clearance=5e-4)


def pulled_sheet(load_factor, **spec):
    """The coarse [Zhou2019] sheet (elastic 2024-T3, Hex1, 20 mm), clamped with friction, pulled
    in x by a uniform load on its free span ramped to ``load_factor`` x the friction capacity
    2 mu n F_b over 1 ms and held to 2 ms (mass damping alpha = 2e4 /s: quasi-static).
    Returns (load [N], mean x displacement of the clamped border [m] and friction force [N] at
    every step, the clamp, the capacity [N])."""
    mesh = meshes.build("bolted_plate", size=0.02)
    held, make = clamp_supports({"kind": "friction", **SPEC, **spec}, mesh)
    s = Structure(mesh, {"plate": "al2024_t3"}, fixed=held, element="hex1",
                  damping=Rayleigh(alpha=2e4))
    clamp = make(s)
    s.add_contributor(clamp)
    capacity = 2 * clamp.spec.friction_coefficient * clamp.preload_total
    span = s.surface_nodes("impact_face")
    border = s.surface_nodes("clamped")
    f = np.zeros((s.n_nodes, 3))
    dt = s.stable_dt()
    path = []
    for k in range(int(2e-3 / dt)):
        load = load_factor * capacity * min(1.0, k * dt / 1e-3)
        f[span, 0] = load / len(span)
        s.step(dt, f)
        path.append((load, s.u[border, 0].mean(), -clamp.friction_force()[0]))
    return np.array(path), clamp, capacity


def test_sheet_sticks_below_mu_n_and_slips_to_the_clearance_above():
    """Below the capacity 2 mu n F_b the border moves by less than the elastic slip and the
    shanks carry nothing; ramped past it, the friction holds the load (quasi-static) until it
    reaches the capacity, no more, and only then does the sheet slide, to stop when the shanks bear (displacement about the clearance), the shanks then carrying
    what friction does not (equilibrium); twice the clearance, twice the slide."""
    h = np.cbrt(np.abs(meshes.build("bolted_plate", size=0.02).hex_volumes()).mean())
    path, clamp, cap = pulled_sheet(0.8)
    assert abs(path[-1, 1]) < 0.005 * h
    assert np.linalg.norm(clamp.bearing_force()) < 1e-6 * cap
    path, clamp, cap = pulled_sheet(1.5)
    stick = path[:, 0] < 0.95 * cap
    assert np.all(np.abs(path[stick, 1]) < 2 * 0.005 * h)                # no slide before mu N
    # quasi-static: the mass damping and the start-up transient of the sheet take up to 4 %
    assert np.allclose(path[stick, 2], path[stick, 0], rtol=0.05, atol=0.04 * cap)
    assert path[:, 2].max() == pytest.approx(cap, rel=1e-3)              # and no more than it
    slide = path[-1, 1]
    assert 0.8 * SPEC["hole_clearance"] < slide < 1.3 * SPEC["hole_clearance"]
    held = clamp.friction_force()[0] + clamp.bearing_force()[0]
    assert held == pytest.approx(-1.5 * cap, rel=0.03)                # holds the whole load
    assert abs(clamp.friction_force()[0]) <= cap * (1 + 1e-9) and clamp.bearing_force()[0] < -0.4 * cap
    wide, _, _ = pulled_sheet(1.5, hole_clearance=1e-3)
    assert wide[-1, 1] / slide == pytest.approx(2.0, rel=0.15)
    assert clamp.dissipation() > 0


@pytest.mark.parametrize("kind, supports", [
    ("built_in", {("clamped", "xyz")}),
    ("pinned_holes", {("clamped", "z")} | {(f"bolt_hole_{i}", "xyz") for i in range(1, 13)}),
    ("friction", {("clamped", "z")}),
])
def test_clamp_options_from_the_case_file(kind, supports):
    extra = {"built_in": [], "pinned_holes": [], "friction": [f"target.clamp.{k}={v}" for k, v in SPEC.items()]}
    cfg, _ = load_case("zhou2019_plate_gelatine_122ms", ["target.mesh_params.size=0.05",
                                                         f"target.clamp.kind='{kind}'", *extra[kind]])
    s = build_target(cfg).structure
    assert {(f.group, f.components) for f in s.fixed} == supports
    kinds = {type(c).__name__ for c in s.contributors}
    assert ("BoltedClamp" in kinds) == (kind == "friction")


@pytest.mark.parametrize("sets, message", [
    (["target.clamp.hole_clearance=0.006"], "target.clamp.hole_clearance = 0.006 m: not below the hole radius"),
    (["target.clamp.preload=5"], "target.clamp: ClampSpec.__init__() got an unexpected keyword argument 'preload'"),
])
def test_bad_clamp_is_one_line(sets, message):
    """(The kind, friction, torque and clearance signs are in tests/test_bad_input.py.)"""
    with pytest.raises(ValueError) as err:
        cfg, _ = load_case("zhou2019_plate_gelatine_122ms", ["target.mesh_params.size=0.05", *sets])
        build_target(cfg)
    assert str(err.value).startswith(message) and "\n" not in str(err.value)


def test_preload_from_the_torque():
    assert ClampSpec(**SPEC).preload == pytest.approx(2.0 / (0.2 * 0.008))


def test_a_sliding_border_keeps_the_held_border_s_step():
    """With the border free to slide (friction, pinned holes), the small elements around the
    meshed bolt holes would set the stable step (a third of the built-in clamp's at 10 mm);
    the build scales their mass (``Structure.scale_small_elements``) so that the step stays
    within 10 % of the built-in one's. Only nodes of elements touching the clamped faces gain
    mass, and no node loses any."""
    def built(kind):
        cfg, _ = load_case("zhou2019_plate_gelatine_122ms", [f"target.clamp.kind='{kind}'"])
        return build_target(cfg).structure
    held, sliding = built("built_in"), built("friction")
    assert held.added_mass == 0.0 and sliding.added_mass > 0.0
    assert sliding.stable_dt() >= 0.9 * held.stable_dt()
    gained = sliding.node_mass > held.node_mass * (1 + 1e-12)
    strip = np.isin(sliding.disc.conn, sliding.surface_nodes("clamped")).any(axis=1)
    assert np.isin(np.flatnonzero(gained), sliding.disc.conn[strip]).all()
    assert np.all(sliding.node_mass >= held.node_mass * (1 - 1e-12))
    assert sliding.node_mass.sum() - held.node_mass.sum() == pytest.approx(sliding.added_mass, rel=1e-9)
