"""Tests of pidob_design.sim.actuators: rotor constants, + and x mixers, saturation."""

from __future__ import annotations

import numpy as np
import pytest

from pidob_design.design import load_design
from pidob_design.sim.actuators import (
    GRAVITY,
    RotorMixer,
    build_mixer,
    clip_torque,
    rotor_constants,
)
from pidob_design.sim.closedloop import ClosedLoopModel


def test_paper_rotor_constants() -> None:
    # T = C_T ρ π R² (ΩR)², M = C_M ρ π R² (ΩR)² R with the paper's Table I and ρ = 1.225.
    thrust, torque = rotor_constants(0.008, 0.0013, 0.15, 1.225)
    np.testing.assert_allclose(thrust, 0.008 * 1.225 * np.pi * 0.15**4, rtol=1e-15)
    np.testing.assert_allclose(torque, 0.0013 * 1.225 * np.pi * 0.15**5, rtol=1e-15)
    np.testing.assert_allclose(thrust, 1.5586e-5, rtol=1e-4)
    np.testing.assert_allclose(torque / thrust, 0.0013 * 0.15 / 0.008, rtol=1e-14)


@pytest.fixture(params=["+", "x"], ids=["plus", "cross"])
def mixer(request: pytest.FixtureRequest) -> RotorMixer:
    thrust, torque = rotor_constants(0.008, 0.0013, 0.15, 1.225)
    return RotorMixer(request.param, 0.4, thrust, torque, 1.5 * GRAVITY, 0.0, 800.0)


def test_geometry_by_cross_products(mixer: RotorMixer) -> None:
    # Column i of B from r_i × (0, 0, −T) with FRD axes and spin signs (+, −, +, −).
    angles = np.deg2rad([0, 90, 180, 270]) + (np.pi / 4 if mixer.configuration == "x" else 0.0)
    positions = 0.4 * np.stack((np.cos(angles), np.sin(angles), np.zeros(4)), axis=-1)
    moments = np.cross(positions, [0.0, 0.0, -1.0])
    ratio = mixer.torque_constant / mixer.thrust_constant
    expected = np.vstack(
        (np.ones(4), moments[:, 0], moments[:, 1], ratio * np.array([1, -1, 1, -1]))
    )
    np.testing.assert_allclose(mixer.mixing_matrix, expected, rtol=1e-12, atol=1e-15)


def test_allocation_round_trip_within_limits(mixer: RotorMixer) -> None:
    torque = np.array([[0.3, -0.2, 0.01], [0.0, 0.0, 0.0]])
    allocation = mixer.allocate(torque)
    np.testing.assert_allclose(allocation.torque, torque, rtol=0, atol=1e-12)
    np.testing.assert_allclose(allocation.thrust.sum(axis=-1), 1.5 * GRAVITY, rtol=1e-12)
    np.testing.assert_allclose(
        mixer.torque_from_speeds(allocation.speed), torque, rtol=0, atol=1e-12
    )
    assert not allocation.saturated.any()
    np.testing.assert_allclose(allocation.speed[1], mixer.hover_speed, rtol=1e-12)


def test_saturation_clips_and_flags(mixer: RotorMixer) -> None:
    allocation = mixer.allocate([[20.0, 0.0, 0.0]])
    low, high = mixer.thrust_limits
    assert allocation.saturated.any()
    assert np.all(allocation.thrust >= low - 1e-12)
    assert np.all(allocation.thrust <= high + 1e-12)
    assert allocation.torque[0, 0] < 20.0


def test_build_mixer_needs_mass() -> None:
    mixer, note = build_mixer(load_design("paper").vehicle)
    assert mixer is None
    assert "vehicle.mass" in note
    mixer, note = build_mixer(load_design("paper", ["vehicle.mass=1.5"]).vehicle)
    assert note is None
    np.testing.assert_allclose(mixer.hover_thrust, 1.5 * GRAVITY, rtol=1e-15)
    _, note = build_mixer(
        load_design("paper", ["vehicle.mass=5.0", "vehicle.rotor.speed_max=100.0"]).vehicle
    )
    assert "speed_max" in note


# --- vehicle.max_torque --------------------------------------------------------------------


def test_clip_torque_saturates_each_axis_on_its_own() -> None:
    # sat(τ_i) = min(max(τ_i, −τmax_i), τmax_i), written out per element.
    rng = np.random.default_rng(5)
    torque = rng.normal(scale=1.0, size=(50, 3))
    limit = np.array([0.6, 0.6, 0.15])
    expected = [
        [max(-m, min(m, value)) for value, m in zip(row, limit, strict=True)] for row in torque
    ]
    np.testing.assert_array_equal(clip_torque(torque, limit), expected)


@pytest.mark.parametrize(
    ("overrides", "has_mixer"),
    [([], False), (["vehicle.mass=1.5", "vehicle.rotor.speed_max=700.0"], True)],
    ids=["no-mixer", "with-mixer"],
)
def test_both_limits_apply_to_the_delivered_torque(overrides: list[str], has_mixer: bool) -> None:
    design = load_design("paper", [*overrides, "vehicle.max_torque=[0.5, 0.4, 0.05]"])
    model = ClosedLoopModel(design, "composite", np.zeros((1, 3)))
    command = np.array([[2.0, -3.0, 0.01], [0.1, -0.1, 1.0]])
    delivered, speeds, saturated = model.actuate(command)
    clipped = clip_torque(command, [0.5, 0.4, 0.05])
    if has_mixer:
        # the mixer allocates the clipped command, never the raw one
        reference = model.mixer.allocate(clipped)
        np.testing.assert_array_equal(delivered, reference.torque)
        np.testing.assert_array_equal(speeds, reference.speed)
        np.testing.assert_array_equal(saturated, reference.saturated)
        # within the clipped command's reach the mixer delivers it (rounding only)
        np.testing.assert_allclose(delivered[1], clipped[1], rtol=0, atol=1e-12)
    else:
        np.testing.assert_array_equal(delivered, clipped)
        assert speeds is None and saturated is None
        assert np.all(np.abs(delivered) <= [0.5, 0.4, 0.05])
