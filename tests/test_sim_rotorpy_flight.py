"""The design flown in rotorpy's Multirotor, an independent 6-DoF simulator.

What rotorpy models that the toolbox's plant does not, and what the checks therefore allow:

- quaternion attitude kinematics, where the paper's model takes Euler rates equal to body rates
  (eq. 6). From the paper's 0.5 rad initial tilt the true kinematics ψ̇ = (q sin φ + r cos φ)/cos θ
  swing yaw by about 0.09 rad during the transient, which the yaw loop (slowest pole −2 1/s)
  has not fully removed at t = 5 s: the late yaw error is compared with an absolute allowance
  (5 % of the late roll error), not a relative one. Near the set-point both kinematics agree
  to second order in the angles, so the late roll and pitch errors agree within 15 %.
- translation under gravity with an altitude-holding thrust loop, first-order motors
  (5 ms stand-in when the design has none), rotorpy's own allocation and rotor-speed clipping;
- frame drag, rotor drag, induced inflow and translational lift (rotorpy's Hummingbird
  coefficients). They act through the horizontal drift the initial tilt causes and through
  the body rates; the observer lumps them into d̂, so they move the late errors by ~1 %.

The frames and rotor constants are checked against scipy's rotations and the toolbox's mixer.
"""

from __future__ import annotations

import sys
from dataclasses import replace

import numpy as np
import pytest
from scipy.signal import cont2discrete
from scipy.spatial.transform import Rotation

from pidob_design.design import load_design
from pidob_design.design.schema import Design
from pidob_design.errors import PidobError, UsageError
from pidob_design.sim.actuators import SPIN_DIRECTIONS, RotorMixer
from pidob_design.sim.disturbances import DisturbanceModel
from pidob_design.sim.engine import simulate
from pidob_design.sim.rotorpy_comparison import compare_flight
from pidob_design.sim.rotorpy_flight import DEFAULT_FLIGHT_RATE, fly, uncompensated_inputs
from pidob_design.sim.rotorpy_vehicle import (
    DEFAULT_MASS,
    FRAME_FLIP,
    INSTALL_COMMAND,
    RotorpyUnavailableError,
    disturbed_multirotor_class,
    flight_vehicle,
    require_rotorpy,
    rotorpy_quaternion,
    toolbox_attitude,
)

multirotor = pytest.importorskip("rotorpy.vehicles.multirotor")

SHORT = ("simulation.duration=3.0", "simulation.transient=2.0")
LATE_RTOL = 0.15
"""Late roll/pitch error: rotorpy against the toolbox (quaternion kinematics, aerodynamics)."""
YAW_ALLOWANCE = 0.05
"""Late yaw error allowed in rotorpy, as a fraction of the late roll error (module docstring)."""


# ----------------------------------------------------------------------------- conversions


def test_attitude_conversion_matches_scipy_rotations() -> None:
    """R_toolbox = Rz(ψ) Ry(θ) Rx(φ) (scipy 'ZYX'); rotorpy's R = F R_toolbox F."""
    generator = np.random.default_rng(11)
    flip = np.diag(FRAME_FLIP)
    for _ in range(50):
        attitude = generator.uniform([-3.0, -1.5, -3.0], [3.0, 1.5, 3.0])
        quaternion = rotorpy_quaternion(attitude)
        expected = Rotation.from_euler("ZYX", attitude[::-1]).as_matrix()
        np.testing.assert_allclose(
            flip @ Rotation.from_quat(quaternion).as_matrix() @ flip, expected, atol=1e-12
        )
        np.testing.assert_allclose(toolbox_attitude(quaternion), attitude, atol=1e-10)


@pytest.mark.parametrize("configuration", ["+", "x"], ids=["plus", "cross"])
def test_rotorpy_wrench_equals_the_toolbox_mixer(paper_design: Design, configuration: str) -> None:
    """Thrust and torque of four rotor speeds: rotorpy's rigid-body wrench (no aerodynamics)
    against the toolbox's mixer (FRD), with k_T = C_T ρ π R⁴ and k_M = C_M ρ π R⁵."""
    design = replace(
        paper_design, vehicle=replace(paper_design.vehicle, configuration=configuration)
    )
    vehicle = flight_vehicle(design, aerodynamics=False)
    rotor = design.vehicle.rotor
    disc = rotor.air_density * np.pi * rotor.radius**4
    assert vehicle.thrust_constant == pytest.approx(rotor.thrust_coefficient * disc, rel=1e-14)
    assert vehicle.torque_constant == pytest.approx(
        rotor.torque_coefficient * disc * rotor.radius, rel=1e-14
    )
    assert vehicle.mass == DEFAULT_MASS and vehicle.mass_assumed
    plant = multirotor.Multirotor(vehicle.quad_params(), aero=False)
    mixer = RotorMixer(
        configuration,
        design.vehicle.arm_length,
        vehicle.thrust_constant,
        vehicle.torque_constant,
        1.0,
    )
    generator = np.random.default_rng(3)
    for _ in range(10):
        speeds = generator.uniform(300.0, 900.0, 4)
        force, moment = plant.compute_body_wrench(np.zeros(3), speeds, np.zeros(3))
        np.testing.assert_allclose(force, [0, 0, vehicle.thrust_constant * np.sum(speeds**2)])
        np.testing.assert_allclose(
            FRAME_FLIP * moment, mixer.torque_from_speeds(speeds), atol=1e-12
        )
    np.testing.assert_array_equal(vehicle.spin_directions, SPIN_DIRECTIONS)


def test_disturbance_enters_as_body_torque(paper_design: Design) -> None:
    """The subclass adds exactly F d(t, Θ) to rotorpy's angular acceleration (J d / J)."""
    vehicle = flight_vehicle(paper_design)
    plant = disturbed_multirotor_class(multirotor.Multirotor)(vehicle.quad_params())
    plant.time_offset = 1.3
    attitude, rates = np.array([0.3, -0.2, 0.1]), np.array([0.4, 0.1, -0.3])
    state = np.zeros(20)
    state[6:10] = rotorpy_quaternion(attitude)
    state[10:13] = FRAME_FLIP * rates
    state[16:] = vehicle.hover_speed
    speeds = np.full(4, vehicle.hover_speed)
    plain = plant._s_dot_fn(0.2, state, speeds)
    plant.disturbance = DisturbanceModel(paper_design.disturbance)
    disturbed = plant._s_dot_fn(0.2, state, speeds)
    expected = plant.disturbance(1.5, attitude[None], rates[None])[0]
    np.testing.assert_allclose(FRAME_FLIP * (disturbed[10:13] - plain[10:13]), expected, atol=1e-12)
    np.testing.assert_array_equal(
        np.delete(disturbed, [10, 11, 12]), np.delete(plain, [10, 11, 12])
    )


# ----------------------------------------------------------------------------- hand-written


class HandWrittenController:
    """The paper's controller written out by hand: law (8)/(11)–(13), observer (3).

    The observer per axis, x = (ω̂, d̂), ẋ = A x + B (f, ω), A = [[−k1, 1], [−k2, 0]],
    B = [[1, k1], [0, k2]], f = ((Iyy − Izz) q r + τx)/Ixx, …, is discretised by scipy's
    zero-order hold (scipy.signal.cont2discrete), the reference for the toolbox's own.
    """

    def __init__(self, design: Design, period: float) -> None:
        self.alpha = np.asarray(design.controller.alpha, dtype=float).reshape(3, 2)
        self.inertia = np.asarray(design.vehicle.inertia, dtype=float)
        self.matrices = []
        for k1, k2 in zip(design.observer.k1, design.observer.k2, strict=True):
            a = np.array([[-k1, 1.0], [-k2, 0.0]])
            b = np.array([[1.0, k1], [0.0, k2]])
            ad, bd, *_ = cont2discrete((a, b, np.eye(2), np.zeros((2, 2))), period, "zoh")
            self.matrices.append((ad, bd))
        self.state = np.zeros((3, 2))

    def update(self, measured_rates, measured_attitude, dt):
        p, q, r = measured_rates
        ixx, iyy, izz = self.inertia
        z1 = -np.asarray(measured_attitude)
        z2 = self.alpha[:, 0] * z1 - np.asarray(measured_rates)
        estimate = self.state[:, 1]
        wanted = self.alpha[:, 1] * z2 - self.alpha[:, 0] ** 2 * z1 - estimate
        torque = np.array(
            [
                (izz - iyy) * q * r + ixx * wanted[0],
                (ixx - izz) * p * r + iyy * wanted[1],
                (iyy - ixx) * p * q + izz * wanted[2],
            ]
        )
        model = np.array(
            [
                ((iyy - izz) * q * r + torque[0]) / ixx,
                ((izz - ixx) * p * r + torque[1]) / iyy,
                ((ixx - iyy) * p * q + torque[2]) / izz,
            ]
        )
        for axis, (ad, bd) in enumerate(self.matrices):
            self.state[axis] = ad @ self.state[axis] + bd @ [model[axis], measured_rates[axis]]
        return torque


# ----------------------------------------------------------------------------- the paper


@pytest.fixture(scope="module")
def paper_flights(paper_design: Design) -> dict:
    """The paper design flown in rotorpy three ways and simulated as ``pidob simulate``."""
    period = 1.0 / DEFAULT_FLIGHT_RATE
    return {
        "composite": fly(paper_design, baseline=False),
        "none": fly(paper_design, "none", baseline=False),
        "hand": fly(
            paper_design,
            baseline=False,
            flight_controller=HandWrittenController(paper_design, period),
        ),
        "simulate": simulate(paper_design, baseline=False),
        "simulate_none": simulate(paper_design, "none", baseline=False),
    }


@pytest.mark.slow
@pytest.mark.parametrize(
    "flight", ["composite", "hand"], ids=["composite-controller", "hand-written"]
)
def test_paper_late_error_in_rotorpy_agrees_with_simulate(paper_flights: dict, flight: str) -> None:
    """Roll and pitch within 15 % of ``pidob simulate``; yaw within the kinematic allowance."""
    flown = paper_flights[flight].metrics.max_error_after_transient
    toolbox = paper_flights["simulate"].metrics.max_error_after_transient
    np.testing.assert_allclose(flown[:2], toolbox[:2], rtol=LATE_RTOL)
    assert flown[2] <= YAW_ALLOWANCE * flown[0]
    assert 1e-3 < toolbox[0] < 3e-3  # the composite figure of the paper's Fig. 4


@pytest.mark.slow
def test_hand_written_controller_flies_the_same(paper_flights: dict) -> None:
    """The embedded CompositeController and the hand-written one give the same flight."""
    composite, hand = paper_flights["composite"], paper_flights["hand"]
    np.testing.assert_allclose(hand.attitude, composite.attitude, rtol=0, atol=1e-8)
    np.testing.assert_allclose(hand.torque_command, composite.torque_command, rtol=0, atol=1e-7)
    assert np.isnan(hand.disturbance_estimate).all()
    assert np.isfinite(composite.metrics.max_estimation_error_after_te).all()


@pytest.mark.slow
def test_without_compensation_the_error_is_the_uncompensated_figure(paper_flights: dict) -> None:
    """No compensation: the toolbox's uncompensated late error, about 40× the composite on roll."""
    flown = paper_flights["none"].metrics.max_error_after_transient
    toolbox = paper_flights["simulate_none"].metrics.max_error_after_transient
    np.testing.assert_allclose(flown, toolbox, rtol=LATE_RTOL)
    flown_ratio = flown[0] / paper_flights["composite"].metrics.max_error_after_transient[0]
    toolbox_ratio = toolbox[0] / paper_flights["simulate"].metrics.max_error_after_transient[0]
    assert 30.0 < flown_ratio < 50.0
    assert flown_ratio == pytest.approx(toolbox_ratio, rel=LATE_RTOL)


@pytest.mark.slow
def test_paper_flight_holds_altitude_and_reports_assumptions(paper_flights: dict) -> None:
    flight = paper_flights["composite"]
    assert abs(flight.position[:, 2]).max() < 0.05  # m, the thrust loop holds altitude
    assert np.hypot(*flight.position[-1, :2]) > 1.0  # m, the initial tilt drove it sideways
    assert flight.sample_rate == DEFAULT_FLIGHT_RATE and flight.sample_rate_source == "default"
    assert any("assumed 2 kg" in note for note in flight.notes)
    assert any("τ_m = 0.005 s" in note for note in flight.notes)
    assert flight.rotor_speed.min() > 0 and not flight.diverged


# ----------------------------------------------------------------------------- other designs


@pytest.mark.slow
def test_small_quadrotor_compares_at_its_own_rate(repository) -> None:
    """A 250 Hz vehicle with 30 ms motors, speed limits and gyro noise: same rate, same noise."""
    design = load_design(
        str(repository / "analysis" / "small-quad.toml"),
        ["simulation.duration=5.0", "simulation.transient=3.0"],
    )
    comparison = compare_flight(design, baseline=False)
    flight = comparison.flight
    assert flight.sample_rate_source == "design" and not comparison.toolbox_sample_rate_changed
    assert not flight.vehicle.mass_assumed and not flight.vehicle.motor_time_constant_assumed
    np.testing.assert_allclose(
        flight.metrics.max_error_after_transient[:2],
        comparison.toolbox.metrics.max_error_after_transient[:2],
        rtol=LATE_RTOL,
    )
    ratios = comparison.ratios
    assert ratios["roll"]["max_error_after_transient"] == pytest.approx(
        flight.metrics.max_error_after_transient[0]
        / comparison.toolbox.metrics.max_error_after_transient[0]
    )
    assert flight.rotor_speed.max() <= 1100.0 + 1e-9


def test_switching_law_flight_diverges_and_voids_its_metrics(paper_design: Design) -> None:
    """The proof's pure switching law leaves its region of attraction in rotorpy too."""
    design = load_design("paper", ["controller.law=switching", *SHORT])
    flight = fly(design, baseline=False, aerodynamics=False)
    assert flight.diverged and flight.diverged_at < 1.0
    assert "tipped past 90°" in flight.divergence_reason
    assert np.isnan(flight.metrics.max_error_after_transient).all()
    assert flight.to_dict()["axes"]["roll"]["max_error_after_transient"] is None


def test_the_design_sample_rate_and_a_given_one(paper_design: Design) -> None:
    design = load_design(
        "paper",
        ["simulation.sample_rate=200", "simulation.duration=0.5", "simulation.transient=0.2"],
    )
    flight = fly(design, baseline=False)
    assert flight.sample_rate == 200.0 and flight.sample_rate_source == "design"
    np.testing.assert_allclose(np.diff(flight.time), 1 / 200.0)
    given = fly(design, baseline=False, sample_rate=100.0)
    assert given.sample_rate_source == "given" and given.time.size == 51


@pytest.mark.slow
@pytest.mark.parametrize(
    "overrides",
    [
        pytest.param((), id="observer-mismatch"),
        pytest.param(("vehicle.max_torque=[0.05, 0.05, 0.05]",), id="mismatch-and-torque-limit"),
    ],
)
def test_the_flight_flies_the_toolbox_loop_with_epsilon_and_torque_limit(overrides) -> None:
    """ε reaches the flown observer (Ĵ = J(1 + ε)) and ``vehicle.max_torque`` clips the flown
    command, as in the toolbox's sampled loop: the reference is ``pidob simulate`` of the same
    design at the same ε, within the kinematic allowance LATE_RTOL."""
    epsilon = np.array([0.4, -0.3, 0.2])
    design = load_design("paper", [*SHORT, *overrides])
    comparison = compare_flight(design, baseline=False, epsilon=epsilon)
    flight, toolbox = comparison.flight, comparison.toolbox
    assert flight.epsilon == tuple(epsilon) and flight.to_dict()["epsilon"] == list(epsilon)
    np.testing.assert_array_equal(toolbox.epsilon, epsilon)
    np.testing.assert_allclose(
        flight.metrics.max_error_after_transient[:2],
        toolbox.metrics.max_error_after_transient[:2],
        rtol=LATE_RTOL,
    )
    nominal = fly(design, baseline=False)
    assert not np.allclose(flight.attitude, nominal.attitude, rtol=0, atol=1e-6)
    if overrides:
        assert np.abs(flight.torque_command).max() <= 0.05
        assert np.isclose(np.abs(flight.torque_command[:, :2]).max(), 0.05, rtol=0, atol=1e-15)
    else:
        assert np.abs(flight.torque_command[:, :2]).max() > 0.05


# ----------------------------------------------------------------------------- the baseline

OBSERVER_ONLY = (
    "observer.k1=30",
    "observer.k2=900",
    "simulation.initial_disturbance_estimate=[0.2, -0.1, 0.05]",
    "simulation.initial_rate_estimate=[0.01, 0.0, -0.02]",
    "mismatch.interval=[-0.3, 0.3]",
)
"""Changes that reach the observer alone."""


def test_the_uncompensated_inputs_leave_out_the_observer_alone(repository) -> None:
    paper = load_design("paper")
    high_gain = load_design(str(repository / "analysis" / "high-gain.toml"))
    assert uncompensated_inputs(load_design("paper", list(OBSERVER_ONLY))) == (
        uncompensated_inputs(paper)
    )
    assert uncompensated_inputs(high_gain) == uncompensated_inputs(paper)
    for change in (
        "controller.alpha=[6, 8, 5, 8, 4, 6]",
        "simulation.seed=8",
        "simulation.target=[0.1, 0.0, 0.0]",
        "vehicle.inertia=[0.2, 0.177, 0.334]",
        "disturbance.envelope_rate=2.0",
    ):
        assert uncompensated_inputs(load_design("paper", [change])) != (
            uncompensated_inputs(paper)
        ), change


@pytest.mark.slow
def test_designs_with_equal_uncompensated_inputs_fly_the_same_baseline() -> None:
    """The claim the report's shared baseline rests on: with no compensation, another
    observer (gains, initial estimates) and another ε leave every state and torque of the
    flight bit for bit as they were; only the estimate differs."""
    noisy = (*SHORT, "simulation.sample_rate=250", "simulation.noise.gyro=0.002")
    design = load_design("paper", list(noisy))
    other = load_design("paper", [*noisy, *OBSERVER_ONLY])
    first = fly(design, "none", baseline=False)
    second = fly(other, "none", baseline=False, epsilon=[0.3, -0.2, 0.1])
    for name in ("attitude", "rates", "torque_command", "torque", "rotor_speed", "position"):
        np.testing.assert_array_equal(getattr(second, name), getattr(first, name), err_msg=name)
    np.testing.assert_array_equal(
        first.metrics.max_error_after_transient, second.metrics.max_error_after_transient
    )
    assert not np.allclose(first.disturbance_estimate, second.disturbance_estimate)


# ----------------------------------------------------------------------------- refusals


def test_bad_requests_are_refused(paper_design: Design) -> None:
    with pytest.raises(UsageError, match="controller"):
        fly(paper_design, "ideal")
    with pytest.raises(UsageError, match="sample_rate"):
        fly(paper_design, sample_rate=0.0)
    no_rotor = replace(paper_design, vehicle=replace(paper_design.vehicle, rotor=None))
    with pytest.raises(PidobError, match=r"vehicle\.rotor"):
        fly(no_rotor)


def test_without_rotorpy_the_error_names_the_install_command(
    monkeypatch: pytest.MonkeyPatch, paper_design: Design
) -> None:
    monkeypatch.setitem(sys.modules, "rotorpy", None)
    with pytest.raises(RotorpyUnavailableError, match="pidob-design\\[rotorpy\\]"):
        require_rotorpy()
    with pytest.raises(RotorpyUnavailableError) as error:
        fly(paper_design)
    assert INSTALL_COMMAND in str(error.value)
