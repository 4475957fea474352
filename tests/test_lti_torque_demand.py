"""Tests of pidob_design.lti.torque_demand: the holding torque and t = 0 command against
vehicle.max_torque, and the saturation they signal to the loop analysis and the bounds."""

from __future__ import annotations

import numpy as np
import pytest

from pidob_design.design import load_design
from pidob_design.lti.assumptions import SATURATION, design_broken_assumptions
from pidob_design.lti.loop import analyze_loop
from pidob_design.lti.torque_demand import torque_demand
from pidob_design.sim import simulate

SHORT = ["simulation.duration=0.2", "simulation.transient=0.1"]


@pytest.mark.parametrize(
    "overrides",
    [
        [],
        ["simulation.initial_rates=[0.5, -0.4, 0.3]", "simulation.target=[0.1, 0.0, 0.2]"],
        [
            'controller.law="switching"',
            'controller.switching="boundary-layer"',
            "controller.boundary_layer=0.5",
        ],
        ["simulation.initial_disturbance_estimate=[0.3, -0.2, 0.1]"],
    ],
    ids=["paper", "rates-and-target", "boundary-layer", "initial-estimate"],
)
def test_initial_command_is_the_simulators_first_torque(overrides):
    # Reference: the simulator's law (sim.controllers, a separate implementation of eq. 11).
    design = load_design("paper", [*SHORT, *overrides])
    run = simulate(design, baseline=False)
    np.testing.assert_allclose(
        torque_demand(design).initial_command, np.abs(run.torque_command[0]), rtol=1e-12, atol=1e-15
    )


def test_holding_torque_is_j_times_the_disturbance_at_the_set_point():
    # Reference: the simulator's disturbance (eq. 15) at a run started at rest on the target.
    design = load_design("paper", [*SHORT, "simulation.target=[0.2, -0.1, 0.0]"])
    at_rest = load_design(
        "paper",
        [
            *SHORT,
            "simulation.target=[0.2, -0.1, 0.0]",
            "simulation.initial_attitude=[0.2, -0.1, 0.0]",
            "simulation.initial_rates=[0.0, 0.0, 0.0]",
        ],
    )
    run = simulate(at_rest, baseline=False)
    expected = np.abs(np.asarray(design.vehicle.inertia) * run.disturbance[0])
    np.testing.assert_allclose(torque_demand(design).holding_torque, expected, rtol=1e-12)


@pytest.mark.parametrize(
    ("limit", "at_rest", "initially"),
    [
        ("3.0", (), ()),
        ("0.6", (), ("roll", "pitch")),
        ("[0.6, 0.6, 0.05]", ("yaw",), ("roll", "pitch")),
    ],
    ids=["inactive", "first-transient", "set-point"],
)
def test_saturation_is_reported_to_the_loop_analysis_and_the_bounds(limit, at_rest, initially):
    # paper: holding torque 0.177·0.5 = 0.0885 N·m (roll), 0.334·0.25 = 0.0835 N·m (yaw); the
    # t = 0 command is 0.177·|8·(−3) − 25·(−0.5)| = 2.0355 N·m on roll and pitch.
    design = load_design("paper", [f"vehicle.max_torque={limit}"])
    demand = torque_demand(design)
    np.testing.assert_allclose(demand.holding_torque, [0.0885, 0.0885, 0.0835], rtol=1e-12)
    np.testing.assert_allclose(demand.initial_command, [2.0355, 2.0355, 0.0], rtol=1e-12)
    assert demand.saturated_at_set_point == at_rest
    assert demand.saturated_initially == initially
    analysis = analyze_loop(design)
    data = analysis.to_dict()["torque_demand"]
    assert data["saturated_at_set_point"] == list(at_rest)
    note = demand.note()
    assert note in analysis.notes
    broken = design_broken_assumptions(design)
    assert (SATURATION in broken.cascade) == bool(at_rest or initially)
    assert SATURATION not in broken.observer


def test_without_max_torque_nothing_is_claimed():
    design = load_design("paper")
    assert torque_demand(design).note() is None
    assert SATURATION not in design_broken_assumptions(design).cascade
    assert any("no vehicle.max_torque" in note for note in analyze_loop(design).notes)


def test_full_kinematics_has_no_initial_command():
    demand = torque_demand(load_design("paper", ['simulation.kinematics="full"']))
    assert demand.initial_command is None and demand.saturated_initially == ()
