"""Tests of pidob_design.sim.controllers: the backstepping laws of paper eqs. 8–13."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from pidob_design.design import load_design
from pidob_design.sim.controllers import (
    BacksteppingController,
    BacksteppingLaw,
    CompositeController,
    switching_function,
)
from pidob_design.sim.observer import PIDisturbanceObserver
from pidob_design.sim.plant import angular_acceleration, euler_rates
from pidob_design.symbolic.bridge import backstepping_error_matrices


@pytest.fixture(scope="module")
def law() -> BacksteppingLaw:
    return BacksteppingLaw.from_design(load_design("paper"))


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(11)


def test_law_is_printed_eqs_8_to_10(law: BacksteppingLaw, rng: np.random.Generator) -> None:
    # Paper eqs. 8–10 typed as printed, with x2, x4, x6 = p, q, r (paper kinematics).
    attitude, rates, estimate = rng.normal(size=(3, 3))
    ixx, iyy, izz = law.inertia
    a1, a2, a3, a4, a5, a6 = (5.0, 8.0, 5.0, 8.0, 4.0, 6.0)  # paper section IV.C
    z1, z3, z5 = -attitude
    p, q, r = rates
    z2, z4, z6 = a1 * z1 - p, a3 * z3 - q, a5 * z5 - r
    printed = [
        (izz - iyy) * q * r + ixx * (a2 * z2 - a1**2 * z1 - estimate[0]),
        (ixx - izz) * p * r + iyy * (a4 * z4 - a3**2 * z3 - estimate[1]),
        (iyy - ixx) * p * q + izz * (a6 * z6 - a5**2 * z5 - estimate[2]),
    ]
    np.testing.assert_allclose(law.torque(attitude, rates, estimate), printed, rtol=1e-13)


@pytest.mark.parametrize("seed", [0, 1, 2], ids=["state-0", "state-1", "state-2"])
def test_paper_z_dynamics_match_bridge(law: BacksteppingLaw, seed: int) -> None:
    # ż1 = −α1 z1 + z2 and ż2 = −(α2 − α1) z2 − e (docs/theory.md (8.3)) from the sympy bridge.
    rng = np.random.default_rng(seed)
    attitude, rates, disturbance, estimate = rng.normal(size=(4, 3))
    torque = law.torque(attitude, rates, estimate)
    acceleration = angular_acceleration(rates, torque, disturbance, law.inertia)
    z1, z2 = law.tracking_errors(attitude, rates)
    z1_rate = -rates
    z2_rate = np.asarray(law.alpha_odd) * z1_rate - acceleration
    for axis in range(3):
        a_z, b_z = backstepping_error_matrices(law.alpha_odd[axis], law.alpha_even[axis])
        expected = a_z @ [z1[axis], z2[axis]] + b_z[:, 0] * (disturbance - estimate)[axis]
        np.testing.assert_allclose([z1_rate[axis], z2_rate[axis]], expected, rtol=1e-10)


def test_full_kinematics_z_dynamics(law: BacksteppingLaw, rng: np.random.Generator) -> None:
    # With ZYX kinematics the Euler errors obey ż2 = −(α2 − α1) z2 − (W e); Θ̈ is obtained by a
    # central difference of Θ̇ = W(Θ) ω along the motion, independent of the inverse map.
    full = replace(law, kinematics="full")
    attitude = np.array([0.4, -0.6, 1.1])
    rates, disturbance, estimate = rng.normal(size=(3, 3))
    torque = full.torque(attitude, rates, estimate)
    acceleration = angular_acceleration(rates, torque, disturbance, full.inertia)
    attitude_rate = euler_rates(attitude, rates, "full")
    step = 1e-6

    def euler_rate_at(t: float) -> np.ndarray:
        return euler_rates(attitude + attitude_rate * t, rates + acceleration * t, "full")

    attitude_acceleration = (euler_rate_at(step) - euler_rate_at(-step)) / (2 * step)
    _, z2 = full.tracking_errors(attitude, rates)
    alpha_odd, alpha_even = np.asarray(full.alpha_odd), np.asarray(full.alpha_even)
    z2_rate = -alpha_odd * attitude_rate - attitude_acceleration
    mapped_error = euler_rates(attitude, disturbance - estimate, "full")  # W e
    np.testing.assert_allclose(
        z2_rate, -(alpha_even - alpha_odd) * z2 - mapped_error, rtol=0, atol=1e-7
    )


@pytest.mark.parametrize(
    ("variant", "width", "reference"),
    [
        ("sign", 0.0, np.sign),
        ("boundary-layer", 0.1, lambda z: np.tanh(z / 0.1)),
        ("saturation", 0.1, lambda z: np.clip(z / 0.1, -1, 1)),
    ],
    ids=["sign", "boundary-layer", "saturation"],
)
def test_switching_law_replaces_alpha_even_z2(
    law: BacksteppingLaw, rng: np.random.Generator, variant: str, width: float, reference
) -> None:
    # Section IV.B: α2 = β/|z2|, so α2 z2 = β sign(z2) (or its smoothed forms).
    switching = replace(
        law, law="switching", beta=(1.0, 2.0, 0.5), switching=variant, boundary_layer=width
    )
    attitude, rates = rng.normal(size=(2, 3)) * 0.1
    z1, z2 = switching.tracking_errors(attitude, rates)
    torque = switching.torque(attitude, rates, np.zeros(3))
    gyroscopic = -np.cross(rates, np.asarray(law.inertia) * rates)
    wanted = np.array([1.0, 2.0, 0.5]) * reference(z2) - np.asarray(law.alpha_odd) ** 2 * z1
    np.testing.assert_allclose(
        torque, np.asarray(law.inertia) * wanted - gyroscopic, rtol=1e-12, atol=1e-14
    )
    np.testing.assert_array_equal(switching_function(0.0, variant, max(width, 1.0)), 0.0)


def test_stateless_controller_and_composite_ideal(law: BacksteppingLaw) -> None:
    controller = BacksteppingController(law)
    controller.reset()
    np.testing.assert_allclose(
        controller.update([0.1, 0.0, 0.0], [0.2, 0.0, 0.0]),
        law.torque([0.2, 0.0, 0.0], [0.1, 0.0, 0.0], np.zeros(3)),
        rtol=1e-15,
    )
    observer = PIDisturbanceObserver([10.0] * 3, [100.0] * 3, law.inertia)
    ideal = CompositeController(law, observer, "ideal")
    with pytest.raises(ValueError, match="true disturbance"):
        ideal.update(np.zeros(3), np.zeros(3), 0.01)
    with pytest.raises(ValueError, match="compensation"):
        CompositeController(law, observer, "magic")
