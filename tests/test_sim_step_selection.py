"""Tests of pidob_design.sim.step_selection: the chosen step meets its tolerance.

Reference: scipy's solve_ivp DOP853 (rtol 1e-10, atol 1e-12, or 1e-11/1e-13 for the paper's
full run) on the loop's own right-hand side (ClosedLoopModel.ode_function), as in
tests/test_sim_engine.py; docs/theory.md section 14 for the method.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from pidob_design.design import load_design
from pidob_design.design.limits import auto_step_floor
from pidob_design.errors import DesignError, UsageError
from pidob_design.sim import mismatch_epsilon, run_montecarlo, simulate_batch
from pidob_design.sim.closedloop import ClosedLoopModel
from pidob_design.sim.step_selection import (
    RK4_STABILITY_LIMIT,
    _cache_key,
    clear_step_cache,
    resolve_step,
    search_epsilon,
    select_step,
)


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


def _dop853_attitude(design, times: np.ndarray) -> np.ndarray:
    """Reference: solve_ivp DOP853 at rtol 1e-11, atol 1e-13 on the loop's own right-hand side
    (scipy.integrate.solve_ivp), nominal observer, no noise."""
    model = ClosedLoopModel(design, "composite", np.zeros((1, 3)))
    reference = solve_ivp(model.ode_function(), (0.0, float(times[-1])), model.initial_state()[0],
                          method="DOP853", rtol=1e-11, atol=1e-13, t_eval=times)  # fmt: skip
    return reference.y[0:3].T


@pytest.mark.slow
def test_the_auto_step_of_the_paper_meets_its_tolerance_and_twice_it_does_not() -> None:
    # The paper design's default step, on its full 10 s: the actual attitude error against the
    # DOP853 reference is within simulation.tolerance at the chosen h, and above it at 2h.
    design = load_design("paper")
    choice = resolve_step(design)
    assert choice.source == "auto" and choice.tolerance == design.simulation.tolerance == 1e-6
    assert choice.samples == 10  # ε = 0, the mismatch run's ε and the eight interval corners
    errors = {}
    for factor in (1.0, 2.0):
        step = choice.step * factor
        run = simulate_batch(load_design("paper", [f"simulation.step={step!r}"]),
                             np.zeros((1, 3)), record_every=1)  # fmt: skip
        actual = np.abs(run.traces["attitude"][0] - _dop853_attitude(design, run.time)).max()
        errors[factor] = actual
    assert errors[1.0] <= choice.tolerance, errors
    assert errors[2.0] > choice.tolerance, errors
    assert choice.limited_by.startswith("accuracy")
    # the estimate is of the right size: within a factor of 4 of the actual error
    assert errors[1.0] / 4 <= choice.estimated_error <= 4 * errors[1.0], errors


def test_an_explicit_step_wins_without_a_search() -> None:
    design = load_design("paper", ["simulation.step=0.002", "simulation.tolerance=1e-12"])
    choice = resolve_step(design)
    assert (choice.step, choice.source, choice.tried, choice.estimated_error) == (
        0.002, "explicit", (), None)  # fmt: skip
    assert choice.describe() == "step 0.002 s (explicit: simulation.step given in the design)"
    run = simulate_batch(design, np.zeros((1, 3)), record=())
    assert run.step == 0.002 and run.step_choice == choice
    assert run.to_dict()["step_choice"]["source"] == "explicit"


def test_auto_at_250_hz_divides_the_sample_period_and_says_sampling_limited_it() -> None:
    design = load_design("paper", ["simulation.sample_rate=250.0", "simulation.duration=2.0",
                                   "simulation.transient=1.0"])  # fmt: skip
    choice = resolve_step(design)
    ratio = 4e-3 / choice.step
    assert ratio == pytest.approx(round(ratio), abs=1e-9) and round(ratio) >= 1
    assert math.log2(round(ratio)) == int(math.log2(round(ratio)))
    assert choice.tried[0][0] == pytest.approx(4e-3, rel=1e-15)
    assert choice.estimated_error <= 1e-6
    if len(choice.tried) == 1:
        assert choice.limited_by.startswith("sampling")
    line = choice.describe()
    assert line.startswith(f"step {choice.step:g} s (auto: estimated attitude error ")
    assert "≤ 1e-06 rad" in line and "\n" not in line


def test_search_epsilon_is_nominal_mismatch_and_the_interval_corners() -> None:
    design = load_design("paper")
    cases = search_epsilon(design)
    assert cases.shape == (10, 3)
    np.testing.assert_array_equal(cases[0], 0.0)
    np.testing.assert_array_equal(cases[1], mismatch_epsilon(design))
    corners = {tuple(row) for row in cases[2:]}
    assert corners == {(a, b, c) for a in (-0.2, 0.2) for b in (-0.2, 0.2) for c in (-0.2, 0.2)}
    fixed = load_design("paper", ["mismatch.epsilon=[0.0, 0.0, 0.0]"])
    assert search_epsilon(fixed).shape == (9, 3)  # ε = 0 is listed once


def test_the_auto_step_is_a_property_of_the_design_not_of_the_batch() -> None:
    # Monte Carlo of 4 and of 40 samples: the first 4 samples are bit-identical, at one step.
    design = load_design("paper", ["simulation.duration=3.0", "simulation.transient=2.0"])
    clear_step_cache()
    small = run_montecarlo(design, 4, 5)
    clear_step_cache()  # a fresh search gives the same step
    large = run_montecarlo(design, 40, 5, batch_size=7)
    assert small.step_choice == large.step_choice and small.step == large.step
    for name in ("max_error_after_transient", "rms_error", "settling_time"):
        np.testing.assert_array_equal(
            np.asarray(getattr(small.metrics, name)), np.asarray(getattr(large.metrics, name))[:4]
        )
    assert small.to_dict()["step_choice"]["source"] == "auto"


def test_the_cache_ignores_noise_and_names_but_not_the_dynamics() -> None:
    base = ["simulation.sample_rate=250.0", "simulation.duration=1.0", "simulation.transient=0.5"]
    quiet = load_design("paper", base)
    noisy = load_design("paper", [*base, "simulation.noise.gyro=0.01", "name=other"])
    assert _cache_key(quiet) == _cache_key(noisy)
    assert resolve_step(quiet) == resolve_step(noisy)
    stiffer = load_design("paper", [*base, "observer.k1=40.0"])
    assert _cache_key(stiffer) != _cache_key(quiet)


def test_the_sign_law_in_continuous_time_is_refused_with_its_reason() -> None:
    # β = 20 keeps the run inside the region of attraction (docs/theory.md §9): it chatters
    short = ["simulation.duration=2.0", "simulation.transient=1.0"]
    design = load_design("paper", ['controller.law="switching"', "controller.beta=20.0", *short])
    with pytest.raises(DesignError) as caught:
        resolve_step(design)
    assert caught.value.key == "simulation.tolerance"
    assert "first order across the sign law's switchings" in caught.value.message
    assert "set simulation.step" in caught.value.message
    # the search stops at its floor, max(1e-6 s, duration / 400,000)
    assert auto_step_floor(2.0) == 5e-6 and auto_step_floor(1000.0) == 2.5e-3
    assert auto_step_floor(0.1) == 1e-6
    assert "needs a step below 5e-06 s" in caught.value.message
    pinned = load_design("paper", ['controller.law="switching"', "simulation.step=1e-3", *short])
    assert resolve_step(pinned).step == 1e-3
