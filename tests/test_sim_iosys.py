"""Tests of pidob_design.sim.iosys: the closed loop as a python-control NonlinearIOSystem."""

from __future__ import annotations

import control
import numpy as np
import pytest

from pidob_design.design import load_design
from pidob_design.errors import UsageError
from pidob_design.sim import closed_loop_initial_state, closed_loop_iosys, simulate

SHORT = ["simulation.duration=3.0", "simulation.transient=1.0"]
# Tolerance: the engine's RK4 (h = 1e-3 s) is ≈ 1e-11 rad from DOP853 at rtol 1e-10 on this
# model, so both integrations must agree to well within 1e-6 rad (and 1e-6 N·m on torque).
TOLERANCE = 1e-6


@pytest.mark.parametrize(
    ("overrides", "epsilon"),
    [([], None), (['simulation.kinematics="full"'], [0.2, -0.1, 0.1])],
    ids=["paper-nominal", "full-mismatch"],
)
def test_input_output_response_agrees_with_engine(overrides, epsilon) -> None:
    # torque and d̂ agree to 1e-6 as well: at 1e-3 s, finer than the attitude-driven auto step
    design = load_design("paper", [*SHORT, "simulation.step=1e-3", *overrides])
    result = simulate(design, epsilon=epsilon, baseline=False)
    system = closed_loop_iosys(design, epsilon=epsilon)
    assert isinstance(system, control.NonlinearIOSystem)
    response = control.input_output_response(
        system,
        result.time,
        0.0,
        closed_loop_initial_state(design, epsilon=epsilon),
        solve_ivp_method="DOP853",
        solve_ivp_kwargs={"rtol": 1e-10, "atol": 1e-12},
    )
    np.testing.assert_allclose(response.outputs[0:3].T, result.attitude, rtol=0, atol=TOLERANCE)
    np.testing.assert_allclose(response.outputs[3:6].T, result.torque, rtol=0, atol=TOLERANCE)
    np.testing.assert_allclose(
        response.outputs[6:9].T, result.disturbance_estimate, rtol=0, atol=TOLERANCE
    )


def test_external_input_acts_as_added_disturbance() -> None:
    # A constant input d_ext equals a constant disturbance term in the design.
    design = load_design("paper", ["simulation.duration=1.0", "simulation.transient=0.5"])
    shifted = load_design(
        "paper",
        [
            "simulation.duration=1.0",
            "simulation.transient=0.5",
            'disturbance.terms=[{kind="constant", value=[0.1, -0.2, 0.3]}]',
        ],
    )
    result = simulate(shifted, baseline=False)
    inputs = np.tile(np.array([[0.1], [-0.2], [0.3]]), (1, result.time.size))
    response = control.input_output_response(
        closed_loop_iosys(design),
        result.time,
        inputs,
        closed_loop_initial_state(design),
        solve_ivp_method="DOP853",
        solve_ivp_kwargs={"rtol": 1e-10, "atol": 1e-12},
    )
    np.testing.assert_allclose(response.outputs[0:3].T, result.attitude, rtol=0, atol=TOLERANCE)


def test_refuses_what_it_does_not_model() -> None:
    with pytest.raises(UsageError, match="sample_rate"):
        closed_loop_iosys(load_design("paper", ["simulation.sample_rate=100.0"]))
    with pytest.raises(UsageError, match="noise"):
        closed_loop_iosys(
            load_design("paper", ["simulation.step=1e-3", "simulation.noise.gyro=0.01"])
        )
    relaxed = closed_loop_iosys(
        load_design("paper", ["simulation.sample_rate=100.0"]), strict=False
    )
    assert relaxed.nstates == 12 and relaxed.ninputs == 3 and relaxed.noutputs == 9
