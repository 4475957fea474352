"""Tests of pidob_design.sim.plant: rigid-body dynamics (paper eq. 1) and Euler kinematics."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from pidob_design.sim.plant import (
    angular_acceleration,
    body_acceleration_from_euler,
    body_rates_from_euler_rates,
    euler_rates,
    gyroscopic_acceleration,
)


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20240601)


def _rotation(attitude: np.ndarray) -> np.ndarray:
    # ZYX (yaw-pitch-roll) Euler angles: R = Rz(ψ) Ry(θ) Rx(φ); scipy's intrinsic "ZYX".
    roll, pitch, yaw = attitude
    return Rotation.from_euler("ZYX", [yaw, pitch, roll]).as_matrix()


def _body_rates_by_differences(attitude: np.ndarray, attitude_rates: np.ndarray) -> np.ndarray:
    # [ω]× = Rᵀ Ṙ (body rates), Ṙ by a central difference along Θ(t) = Θ0 + Θ̇ t.
    step = 1e-6
    derivative = (
        _rotation(attitude + step * attitude_rates) - _rotation(attitude - step * attitude_rates)
    ) / (2 * step)
    skew = _rotation(attitude).T @ derivative
    return np.array([skew[2, 1], skew[0, 2], skew[1, 0]])


def test_gyroscopic_term_matches_cross_product(rng: np.random.Generator) -> None:
    rates = rng.normal(size=(50, 3))
    inertia = rng.uniform(0.1, 1.0, size=(50, 3))
    expected = -np.cross(rates, inertia * rates) / inertia  # −J⁻¹(ω × Jω), eq. 1
    np.testing.assert_allclose(
        gyroscopic_acceleration(rates, inertia), expected, rtol=1e-13, atol=1e-15
    )


def test_angular_acceleration_is_eq_1(rng: np.random.Generator) -> None:
    rates, torque, disturbance = rng.normal(size=(3, 3))
    inertia = np.array([0.177, 0.177, 0.334])
    expected = -np.cross(rates, inertia * rates) / inertia + torque / inertia + disturbance
    np.testing.assert_allclose(
        angular_acceleration(rates, torque, disturbance, inertia), expected, rtol=1e-13, atol=0
    )


@pytest.mark.parametrize(
    "attitude",
    [[0.0, 0.0, 0.0], [0.5, 0.5, 0.0], [-0.3, 1.2, 2.0], [1.0, -1.4, -0.7]],
    ids=["level", "paper-initial", "steep", "near-gimbal"],
)
def test_full_kinematics_match_rotation_matrix(attitude: list[float]) -> None:
    attitude = np.asarray(attitude)
    attitude_rates = np.array([0.4, -0.7, 0.9])
    reference = _body_rates_by_differences(attitude, attitude_rates)
    body = body_rates_from_euler_rates(attitude, attitude_rates, "full")
    np.testing.assert_allclose(body, reference, rtol=0, atol=1e-8)
    np.testing.assert_allclose(
        euler_rates(attitude, body, "full"), attitude_rates, rtol=1e-12, atol=1e-12
    )


def test_paper_kinematics_are_identity(rng: np.random.Generator) -> None:
    attitude, rates, acceleration = rng.normal(size=(3, 4, 3))
    np.testing.assert_array_equal(euler_rates(attitude, rates, "paper"), rates)
    np.testing.assert_array_equal(body_rates_from_euler_rates(attitude, rates, "paper"), rates)
    np.testing.assert_array_equal(
        body_acceleration_from_euler(attitude, rates, acceleration, "paper"), acceleration
    )


@pytest.mark.parametrize("seed", [1, 2, 3], ids=["case-1", "case-2", "case-3"])
def test_body_acceleration_is_derivative_of_body_rates(seed: int) -> None:
    # ω(t) = M(Θ(t)) Θ̇(t) along Θ(t) = Θ0 + Θ̇0 t + Θ̈ t²/2; ω̇(0) by a central difference.
    rng = np.random.default_rng(seed)
    attitude = rng.uniform(-1.0, 1.0, 3)
    rates = rng.normal(size=3)
    acceleration = rng.normal(size=3)
    step = 1e-5

    def body(t: float) -> np.ndarray:
        return body_rates_from_euler_rates(
            attitude + rates * t + 0.5 * acceleration * t**2, rates + acceleration * t, "full"
        )

    reference = (body(step) - body(-step)) / (2 * step)
    np.testing.assert_allclose(
        body_acceleration_from_euler(attitude, rates, acceleration, "full"),
        reference,
        rtol=0,
        atol=1e-8,
    )


def test_batched_shapes_broadcast(rng: np.random.Generator) -> None:
    attitude = rng.normal(size=(7, 3)) * 0.5
    rates = rng.normal(size=(7, 3))
    batched = euler_rates(attitude, rates, "full")
    single = np.array([euler_rates(a, w, "full") for a, w in zip(attitude, rates, strict=True)])
    np.testing.assert_allclose(batched, single, rtol=1e-15, atol=0)
