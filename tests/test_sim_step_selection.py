"""Tests of pidob_design.sim.step_selection: the chosen step meets its tolerance.

Reference: scipy's solve_ivp DOP853 at rtol 1e-10, atol 1e-12 on the loop's own right-hand
side (ClosedLoopModel.ode_function), as in tests/test_sim_engine.py.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from pidob_design.design import load_design
from pidob_design.errors import UsageError
from pidob_design.sim import simulate_batch
from pidob_design.sim.closedloop import ClosedLoopModel
from pidob_design.sim.step_selection import RK4_STABILITY_LIMIT, select_step


def test_rk4_stability_limit_is_the_real_root_of_the_stability_polynomial() -> None:
    # |R(z)| = 1 for R(z) = 1 + z + z²/2 + z³/6 + z⁴/24 on the negative real axis
    z = -RK4_STABILITY_LIMIT
    assert abs(1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24) == pytest.approx(1.0, abs=1e-12)
    inside = -0.999 * RK4_STABILITY_LIMIT
    assert abs(1 + inside + inside**2 / 2 + inside**3 / 6 + inside**4 / 24) < 1.0


@pytest.mark.slow
@pytest.mark.parametrize("tolerance", [1e-6, 1e-8], ids=["1e-6", "1e-8"])
def test_chosen_step_meets_the_tolerance_against_dop853(tolerance: float) -> None:
    design = load_design("paper", ["simulation.duration=4.0", "simulation.transient=2.0"])
    choice = select_step(design, tolerance=tolerance)
    assert choice.estimated_error <= tolerance
    assert choice.tried[0][0] > choice.step or len(choice.tried) == 1
    run = simulate_batch(
        load_design("paper", ["simulation.duration=4.0", "simulation.transient=2.0",
                              f"simulation.step={choice.step!r}"]),
        np.zeros((1, 3)),
        record_every=1,
    )  # fmt: skip
    model = ClosedLoopModel(design, "composite", np.zeros((1, 3)))
    reference = solve_ivp(model.ode_function(), (0.0, 4.0), model.initial_state()[0],
                          method="DOP853", rtol=1e-10, atol=1e-12, t_eval=run.time)  # fmt: skip
    error = np.abs(run.traces["attitude"][0] - reference.y[0:3].T).max()
    assert error <= tolerance, (choice.step, error)
    # the next larger candidate did not meet it, so the choice is the largest that does
    assert all(estimate > tolerance for step, estimate in choice.tried if step > choice.step)


@pytest.mark.slow
def test_sampled_lagged_loop_steps_divide_the_period_and_name_their_constraints() -> None:
    design = load_design("analysis/small-quad.toml", ["simulation.duration=2.0",
                                                      "simulation.transient=1.0"])  # fmt: skip
    choice = select_step(design, tolerance=1e-6)
    ratio = (1.0 / 250.0) / choice.step
    assert ratio == pytest.approx(round(ratio), abs=1e-9)
    assert math.log2(round(ratio)) == int(math.log2(round(ratio)))
    assert any(item.startswith("sampling") for item in choice.constraints)
    assert any(item.startswith("motor lag") for item in choice.constraints)
    assert choice.to_dict()["step"] == choice.step


def test_sign_law_in_continuous_time_uses_first_order() -> None:
    design = load_design("paper", ['controller.law="switching"', "simulation.duration=0.5",
                                   "simulation.transient=0.2"])  # fmt: skip
    choice = select_step(design, tolerance=1e-3)
    assert choice.order == 1
    assert any("sign switching" in item for item in choice.constraints)


@pytest.mark.parametrize("tolerance", [0.0, -1e-6, math.nan], ids=["zero", "negative", "nan"])
def test_bad_tolerance_names_the_key(tolerance: float) -> None:
    with pytest.raises(UsageError, match=r"simulation\.tolerance"):
        select_step(load_design("paper"), tolerance=tolerance)
