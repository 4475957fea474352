"""Tests of pidob_design.sim.divergence: the physical divergence rule, alone and in the engine."""

from __future__ import annotations

import itertools
import math
from pathlib import Path

import numpy as np
import pytest

from pidob_design.design import load_design
from pidob_design.errors import DesignError
from pidob_design.sim import run_montecarlo, simulate
from pidob_design.sim.actuators import build_mixer, rotor_constants
from pidob_design.sim.divergence import (
    CAUSES,
    DivergenceMonitor,
    DivergenceRule,
    deliverable_torque,
)

SMALL_QUADROTOR = Path(__file__).resolve().parent / "fixtures" / "small_quadrotor.toml"
STIFF = ["observer.k1=128", "observer.k2=6400"]
SHORT = ["simulation.duration=2.0", "simulation.transient=1.0"]


# --- deliverable torque --------------------------------------------------------------------


def _vertex_torques(configuration: str, arm: float, ratio: float, low: float, high: float):
    """τ of every corner of the thrust box, from the geometry of sim/actuators' docstring:
    τx = −y T, τy = x T, τz = s (k_M / k_T) T, spins s = (+, −, +, −)."""
    if configuration == "+":
        positions = arm * np.array([[1, 0], [0, 1], [-1, 0], [0, -1]], dtype=float)
    else:
        positions = arm / math.sqrt(2) * np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]], dtype=float)
    spins = np.array([1.0, -1.0, 1.0, -1.0])
    torques = []
    for corner in itertools.product((low, high), repeat=4):
        thrust = np.array(corner)
        torques.append(
            [-(positions[:, 1] @ thrust), positions[:, 0] @ thrust, ratio * (spins @ thrust)]
        )
    return np.array(torques)


@pytest.mark.parametrize("configuration", ["+", "x"], ids=["plus", "cross"])
@pytest.mark.parametrize("speed_min", [0.0, 300.0], ids=["from-rest", "idle-speed"])
def test_deliverable_torque_is_the_largest_over_the_thrust_box(configuration, speed_min):
    # the torque is linear in the thrusts, so its largest |τ| over the box of rotor thrusts
    # sits at a corner: brute force over the 16 corners is the reference
    design = load_design(
        "paper",
        [
            f'vehicle.configuration="{configuration}"',
            "vehicle.rotor.speed_max=900.0",
            f"vehicle.rotor.speed_min={speed_min}",
        ],
    )
    rotor = design.vehicle.rotor
    k_t, k_m = rotor_constants(
        rotor.thrust_coefficient, rotor.torque_coefficient, rotor.radius, rotor.air_density
    )
    corners = _vertex_torques(
        configuration, design.vehicle.arm_length, k_m / k_t, k_t * speed_min**2, k_t * 900.0**2
    )
    np.testing.assert_allclose(
        deliverable_torque(design.vehicle), np.abs(corners).max(axis=0), rtol=1e-12
    )
    if configuration == "+":  # closed form: l (T_max − T_min) and 2 (k_M/k_T)(T_max − T_min)
        span = k_t * (900.0**2 - speed_min**2)
        expected = [0.4 * span, 0.4 * span, 2 * k_m / k_t * span]
        np.testing.assert_allclose(deliverable_torque(design.vehicle), expected, rtol=1e-12)


def test_the_mixer_never_delivers_more_than_the_deliverable_torque():
    design = load_design("paper", ["vehicle.mass=4.0", "vehicle.rotor.speed_max=900.0"])
    mixer, _ = build_mixer(design.vehicle)
    commands = np.random.default_rng(5).normal(scale=50.0, size=(2000, 3))
    delivered = np.abs(mixer.delivered_torque(commands))
    assert np.all(delivered <= deliverable_torque(design.vehicle) * (1 + 1e-12))


@pytest.mark.parametrize(
    "override",
    [None, "vehicle.rotor.speed_max=900.0"],
    ids=["no-speed-limit", "with-speed-limit"],
)
def test_a_torque_limit_exists_only_where_the_vehicle_states_one(override):
    design = load_design("paper", [] if override is None else [override])
    rule = DivergenceRule.from_design(design)
    if override is None:
        assert deliverable_torque(design.vehicle) is None and rule.torque_limit is None
    else:
        assert rule.torque_limit_source == "rotor-speed limits"
    explicit = DivergenceRule.from_design(
        load_design(
            "paper", [*([override] if override else []), "simulation.divergence.torque_limit=2.5"]
        )
    )
    np.testing.assert_array_equal(explicit.torque_limit, [2.5, 2.5, 2.5])
    assert explicit.torque_limit_source == "simulation.divergence.torque_limit"


# --- the monitor on hand-made states ----------------------------------------------------------


def test_state_checks_report_the_first_cause_once():
    monitor = DivergenceMonitor(4, [0, 1, 2, 0, 1, 2], DivergenceRule(state_limit=1e3))
    state = np.zeros((4, 6))
    assert not monitor.check_state(0.1, state).any()
    state[1, 4] = 2e3  # pitch rate above the backstop
    state[2, 2] = np.nan  # yaw non-finite
    state[3, 0] = 1.6  # roll beyond 90°
    new = monitor.check_state(0.2, state)
    np.testing.assert_array_equal(new, [False, True, True, True])
    assert monitor.cause_names() == (None, "state limit", "non-finite state", "attitude envelope")
    np.testing.assert_array_equal(monitor.axis, [-1, 1, 2, 0])
    np.testing.assert_array_equal(monitor.column, [-1, 4, 2, 0])
    np.testing.assert_allclose(monitor.time[1:], 0.2, rtol=0)
    state[1, 0] = 5e3
    assert not monitor.check_state(0.3, state).any()  # a sample is reported once
    np.testing.assert_allclose(monitor.value[1], 2e3, rtol=0)
    np.testing.assert_allclose(monitor.value[3], 1.6, rtol=0)


def test_yaw_is_free_and_the_envelope_is_the_user_limit():
    monitor = DivergenceMonitor(2, [0, 1, 2], DivergenceRule(attitude_limit=0.5))
    state = np.array([[0.0, 0.0, 3.0], [0.0, -0.51, 0.0]])
    np.testing.assert_array_equal(monitor.check_state(1.0, state), [False, True])
    assert monitor.cause_names()[1] == "attitude envelope"


def test_torque_above_the_limit_diverges_on_its_axis():
    rule = DivergenceRule(torque_limit=np.array([1.0, 1.0, 0.2]))
    monitor = DivergenceMonitor(3, [0, 1, 2], rule)
    torque = np.array([[0.9, -0.9, 0.19], [0.0, 0.0, -0.25], [-1.5, 0.0, 0.0]])
    np.testing.assert_array_equal(monitor.observe(0.5, np.zeros((3, 3)), torque), [0, 1, 1])
    assert monitor.cause_names() == (None, "torque limit", "torque limit")
    np.testing.assert_array_equal(monitor.axis, [-1, 2, 0])
    np.testing.assert_allclose(monitor.value[1:], [-0.25, -1.5], rtol=0)


# --- the growth rule on synthetic errors ------------------------------------------------------

TRANSIENT, DURATION, STEP = 5.0, 10.0, 1e-3
WINDOW = (DURATION - TRANSIENT) / DivergenceRule().growth_windows
CRITICAL_RATE = math.log(DivergenceRule().growth_factor) / WINDOW
"""σ* = ln(growth_factor) / W: the slowest exponential the rule calls divergence (closed form)."""


def _feed(errors: np.ndarray, band: float = 0.01) -> DivergenceMonitor:
    """Run the monitor over roll errors ``errors`` (samples, points) on the standard grid."""
    samples = errors.shape[0]
    monitor = DivergenceMonitor(
        samples, [0, 1, 2], DivergenceRule(), band=band, transient=TRANSIENT, duration=DURATION
    )
    times = np.arange(errors.shape[1]) * STEP
    state = np.zeros((samples, 3))
    for index, t in enumerate(times):
        state[:, 0] = -errors[:, index]  # target 0: error = −attitude
        monitor.observe(t, state, np.zeros((samples, 3)))
    monitor.finish(times[-1])
    return monitor


def _times() -> np.ndarray:
    return np.arange(round(DURATION / STEP) + 1) * STEP


@pytest.mark.parametrize(
    ("rate_factor", "expected"),
    [(1.05, True), (0.95, False), (3.0, True), (-1.0, False)],
    ids=["just-above", "just-below", "fast", "decaying"],
)
def test_exponential_growth_is_caught_from_the_critical_rate(rate_factor, expected):
    t = _times()
    error = 0.02 * np.exp(rate_factor * CRITICAL_RATE * (t - TRANSIENT))
    monitor = _feed(error[None, :])
    assert bool(monitor.diverged[0]) is expected
    if expected:
        assert monitor.cause_names()[0] == "exponential growth" and monitor.axis[0] == 0
        assert monitor.time[0] == t[-1]  # the end of the last growing window
        np.testing.assert_allclose(monitor.value[0], error[-1], rtol=1e-12)


def test_growth_below_the_settling_band_is_not_divergence():
    t = _times()
    tiny = 1e-5 * np.exp(3 * CRITICAL_RATE * (t - TRANSIENT))  # ends at 1e-5·1.2¹⁵ ≈ 1.5e-4 rad
    assert not _feed(tiny[None, :], band=0.01).diverged[0]


@pytest.mark.parametrize("time_constant", [1.0, 4.0], ids=["fast-rise", "slow-rise"])
def test_a_first_order_rise_to_a_new_level_is_not_divergence(time_constant):
    # a disturbance step at the start of the late window: the error rises to a new level as
    # 1 − exp(−t/τ); its window ratios fall towards 1
    t = _times()
    rise = 0.05 * (1 - np.exp(-np.clip(t - TRANSIENT, 0, None) / time_constant)) + 1e-4
    assert not _feed(rise[None, :]).diverged[0]


def test_stationary_noise_is_not_divergence():
    # 200 seeded runs of white and slowly correlated noise around a settled error
    generator = np.random.default_rng(11)
    t = _times()
    white = 0.004 * generator.standard_normal((100, t.size))
    slow = 0.02 * np.sin(0.7 * t[None, :] + generator.uniform(0, 6.3, (100, 1)))
    assert not _feed(np.vstack((white, slow))).diverged.any()


# --- design-file keys -------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("override", "key"),
    [
        ("simulation.divergence.attitude_limit=-1.0", "simulation.divergence.attitude_limit"),
        ("simulation.divergence.torque_limit=[1.0, 2.0]", "simulation.divergence.torque_limit"),
        ("simulation.divergence.torque_limit=0.0", "simulation.divergence.torque_limit"),
        ("simulation.divergence.limit=3.0", "simulation.divergence.limit"),
    ],
    ids=["negative-angle", "two-torques", "zero-torque", "unknown-key"],
)
def test_bad_divergence_keys_are_named(override, key):
    with pytest.raises(DesignError) as caught:
        load_design("paper", [override])
    assert key in str(caught.value)


def test_divergence_settings_default_and_round_trip():
    design = load_design("paper")
    assert design.simulation.divergence.attitude_limit == math.pi / 2
    assert design.simulation.divergence.torque_limit is None
    custom = load_design("paper", ["simulation.divergence.attitude_limit=1.0"])
    assert custom.to_dict()["simulation"]["divergence"] == {"attitude_limit": 1.0}


# --- in the engine ----------------------------------------------------------------------------


def test_a_torque_limit_stops_the_run_where_the_free_run_first_exceeds_it():
    free = simulate(load_design("paper", SHORT), baseline=False)
    limit = 0.5 * float(np.abs(free.torque[:, 0]).max())
    limited = simulate(
        load_design("paper", [*SHORT, f"simulation.divergence.torque_limit=[{limit!r}, 100, 100]"]),
        baseline=False,
    )
    assert limited.diverged and limited.divergence_cause == "torque limit"
    assert limited.diverged_axis == "roll" and "N·m" in limited.divergence_reason
    first = int(np.argmax(np.abs(free.torque[:, 0]) > limit))
    assert limited.diverged_at == free.time[first]
    np.testing.assert_array_equal(limited.torque[-1], free.torque[first])


@pytest.fixture(scope="module")
def stiff_montecarlo():
    """The small quadrotor with a stiff observer: 100 samples of seed 3."""
    return run_montecarlo(load_design(SMALL_QUADROTOR, STIFF), 100, 3)


def test_stiff_small_quadrotor_diverges_and_statistics_are_over_the_survivors(stiff_montecarlo):
    result = stiff_montecarlo
    assert result.diverged_count > 0 and result.survivor_count == 100 - result.diverged_count
    survivors = ~result.diverged
    late = np.asarray(result.metrics.max_error_after_transient)
    assert np.isnan(late[result.diverged]).all() and np.isfinite(late[survivors]).all()
    # percentiles over the survivors, against numpy on the survivors' rows
    np.testing.assert_allclose(
        result.metric_percentiles("max_error_after_transient"),
        np.percentile(late[survivors], result.percentiles, axis=0),
        rtol=1e-15,
    )
    assert result.worst.sample in np.flatnonzero(survivors)
    assert result.worst.max_error_after_transient == np.nanmax(late)
    # the envelopes are finite and inside the attitude envelope (the diverged samples excluded)
    assert np.isfinite(result.attitude_envelope).all()
    assert np.abs(result.attitude_envelope).max() < math.pi / 2
    data = result.to_dict()
    assert data["diverged_count"] == result.diverged_count
    assert set(data["divergence_causes"]) <= set(CAUSES)
    assert all(cause is not None for cause in np.array(result.divergence_cause)[result.diverged])


def test_each_divergence_replays_alone_with_the_same_cause_and_time(stiff_montecarlo):
    result = stiff_montecarlo
    design = load_design(SMALL_QUADROTOR, STIFF)
    for index in np.flatnonzero(result.diverged):
        alone = simulate(
            design,
            epsilon=result.samples.epsilon[index],
            noise_seed=int(result.samples.noise_seeds[index]),
            baseline=False,
        )
        assert alone.diverged
        assert alone.divergence_cause == result.divergence_cause[index]
        assert alone.diverged_at == result.diverged_at[index]
        assert alone.divergence_reason == result.divergence_reason[index]


def _window_peaks(run) -> np.ndarray:
    """Peak |x1ᵈ − x1| per late window and axis, straight from a run's full trace."""
    error = np.abs(run.attitude_error)
    index = np.minimum(((run.time - TRANSIENT) / WINDOW).astype(int), 4)
    late = run.time >= TRANSIENT
    return np.array([error[late & (index == k)].max(axis=0) for k in range(5)])


def test_growth_verdicts_agree_with_the_traces(stiff_montecarlo):
    # the streaming rule against the window peaks of full traces: a growth divergence grows by
    # ≥ 1.2 in every late window on its axis; the worst survivor does not on any axis
    result = stiff_montecarlo
    design = load_design(SMALL_QUADROTOR, STIFF)
    grown = [i for i in np.flatnonzero(result.diverged) if result.divergence_cause[i] == CAUSES[5]]
    assert grown, "the stiff small quadrotor has slowly growing samples"
    for index in [grown[0], result.worst.sample]:
        run = simulate(
            design,
            epsilon=result.samples.epsilon[index],
            noise_seed=int(result.samples.noise_seeds[index]),
            baseline=False,
        )
        peaks = _window_peaks(run)  # growth is detected at the end: the trace is whole
        growing = np.all(peaks[1:] >= 1.2 * peaks[:-1], axis=0) & (peaks[-1] > 0.01)
        if index == result.worst.sample:
            assert not growing.any() and not run.diverged
        else:
            assert run.time[-1] == DURATION
            assert growing[result.diverged_axis[index]]


def test_a_saturating_rotor_model_is_not_a_torque_divergence():
    # with the mixer in the loop the rotors saturate (time_saturated > 0) but the torque they
    # deliver stays within what they can deliver: saturation is physics, not divergence
    design = load_design(
        "paper",
        ["vehicle.mass=4.0", "vehicle.rotor.speed_max=850.0", *SHORT, "simulation.duration=3.0"],
    )
    run = simulate(design, baseline=False)
    assert run.metrics.time_saturated.max() > 0.0
    assert not run.diverged
    assert np.all(np.abs(run.torque).max(axis=0) <= deliverable_torque(design.vehicle))


@pytest.mark.parametrize(
    ("overrides", "source"),
    [
        ([], "vehicle.max_torque"),
        (["vehicle.rotor.speed_max=900.0"], "rotor-speed limits"),
        (["simulation.divergence.torque_limit=2.5"], "simulation.divergence.torque_limit"),
    ],
    ids=["no-actuator-model", "rotor-limits-win", "explicit-limit-wins"],
)
def test_vehicle_max_torque_is_the_deliverable_torque_without_an_actuator_model(overrides, source):
    design = load_design("paper", ["vehicle.max_torque=[0.6, 0.6, 0.15]", *overrides])
    rule = DivergenceRule.from_design(design)
    assert rule.torque_limit_source == source
    if source == "vehicle.max_torque":
        np.testing.assert_array_equal(rule.torque_limit, [0.6, 0.6, 0.15])
    elif source == "rotor-speed limits":
        np.testing.assert_array_equal(rule.torque_limit, deliverable_torque(design.vehicle))
