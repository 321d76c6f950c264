"""The step plan of the partitioned scheme (coupling/step_plan.py): the cheaper of the bird-led and
the target-led plan, from the cost per unit of simulated time of each."""
import math

import pytest

from coupling import step_plan
from coupling.step_plan import bird_step


def cost_per_time(dt_bird, dt_target, c_b, c_s):
    """Cost per second of simulated time of bird steps dt_bird with equal substeps of at most
    dt_target: the scheme's own rule (coupling/scheme.py: ceil)."""
    n = math.ceil(dt_bird / dt_target * (1 - 1e-12))
    return (c_b + n * c_s) / dt_bird


@pytest.mark.parametrize("r", [0.3, 1.0, 2.0, 3.0])
def test_no_choice_where_the_bird_step_is_whole_target_steps_or_shorter(r):
    assert bird_step(r * 1e-7, 1e-7, 0.0, 1.0) == r * 1e-7


def test_a_cheap_bird_takes_whole_target_steps_and_a_dear_one_its_own():
    dt_s = 1.46e-7
    dt_b = 2.29 * dt_s                          # the laminate's ratio: 3 substeps of 0.76 dt_s
    assert bird_step(dt_b, dt_s, 0.1, 1.0) == pytest.approx(2 * dt_s, rel=1e-15)
    assert bird_step(dt_b, dt_s, 100.0, 1.0) == dt_b
    # the break-even cost ratio m (n - r) / (r - m) = 2 x 0.71 / 0.29 = 4.9
    rho = 2 * (3 - 2.29) / (2.29 - 2)
    assert bird_step(dt_b, dt_s, 0.99 * rho, 1.0) < dt_b
    assert bird_step(dt_b, dt_s, 1.01 * rho, 1.0) == dt_b


@pytest.mark.parametrize("r", [1.1, 1.5, 1.9, 2.2, 2.9, 3.5, 7.7])
@pytest.mark.parametrize("rho", [0.0, 0.2, 1.0, 3.0, 30.0])
def test_the_plan_is_never_dearer_than_either_plan(r, rho):
    dt_s = 1e-7
    dt = bird_step(r * dt_s, dt_s, rho, 1.0)
    chosen = cost_per_time(dt, dt_s, rho, 1.0)
    m = math.floor(r)
    assert chosen <= cost_per_time(r * dt_s, dt_s, rho, 1.0) * (1 + 1e-12)
    assert chosen <= cost_per_time(m * dt_s, dt_s, rho, 1.0) * (1 + 1e-12)
    assert dt <= r * dt_s                       # never longer than the bird's stable step


def test_costs_from_counts():
    counts = {"dof": 1000, "block": 100, "Prony": 10, "SomeNewModel": 1}
    t = step_plan.TARGET_NS
    assert step_plan.target_cost(counts) == pytest.approx(
        1000 * t["dof"] + 100 * t["block"] + 10 * t["Prony"] + t["other"])
    assert step_plan.bird_cost(1000) == pytest.approx(1000 * step_plan.BIRD_NS["pair"])
