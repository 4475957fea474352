"""Tests of pidob_design.sim.engine: the paper's numbers, accuracy, divergence, embedding API."""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from pidob_design.design import load_design
from pidob_design.errors import UsageError
from pidob_design.sim import (
    BacksteppingLaw,
    CompositeController,
    PIDisturbanceObserver,
    mismatch_epsilon,
    simulate,
    simulate_batch,
)
from pidob_design.sim.actuators import build_mixer
from pidob_design.sim.closedloop import ClosedLoopModel
from pidob_design.sim.disturbances import DisturbanceModel, DisturbanceParameters
from pidob_design.sim.integrator import rk4_step
from pidob_design.sim.metrics import Metrics
from pidob_design.sim.plant import angular_acceleration
from pidob_design.sim.sampling import draw_samples

SHORT = ["simulation.duration=2.0", "simulation.transient=1.0"]


@pytest.fixture(scope="module")
def paper_run():
    """The paper scenario, 10 s, composite controller, with the no-compensation baseline."""
    return simulate(load_design("paper"))


def test_paper_late_error(paper_run) -> None:
    # docs/theory.md §13: late (t > 5 s) attitude error ≈ 5e-2 rad without compensation, 1–3e-3 rad
    # with it; §8: the cascade bound b_e/15 gives ≈ 1.3e-3 rad on roll.
    late = paper_run.metrics.max_error_after_transient
    baseline = paper_run.metrics.baseline_max_error_after_transient
    assert not paper_run.diverged
    assert np.all((late[:2] > 1e-3) & (late[:2] < 3e-3)), late
    np.testing.assert_allclose(late[0], 1.3e-3, rtol=0.05)
    assert np.all((baseline[:2] > 3e-2) & (baseline[:2] < 7e-2)), baseline
    assert np.all(paper_run.metrics.improvement[:2] > 15.0)
    np.testing.assert_allclose(paper_run.metrics.settling_time[:2], 1.55, atol=0.05)


def _dop853_reference(design, times):
    """solve_ivp DOP853 at rtol 1e-11, atol 1e-13 on the loop's own right-hand side."""
    model = ClosedLoopModel(design, "composite", np.zeros((1, 3)))
    return solve_ivp(model.ode_function(), (0.0, float(times[-1])), model.initial_state()[0],
                     method="DOP853", rtol=1e-11, atol=1e-13, t_eval=times)  # fmt: skip


def test_matches_dop853_reference(paper_run) -> None:
    # The fixed-step RK4 at 1e-3 s against solve_ivp DOP853 on the same right-hand side:
    # ≤ 1e-6 rad and rad/s² (measured ≈ 3e-12 rad).
    design = load_design("paper", ["simulation.step=1e-3"])
    run = simulate(design, baseline=False)
    reference = _dop853_reference(design, run.time)
    np.testing.assert_allclose(run.attitude, reference.y[0:3].T, rtol=0, atol=1e-6)
    np.testing.assert_allclose(run.disturbance_estimate, reference.y[9:12].T, rtol=0, atol=1e-6)


def test_auto_step_meets_its_attitude_tolerance_against_dop853(paper_run) -> None:
    # The default step "auto" (docs/theory.md §14) promises the attitude within
    # simulation.tolerance = 1e-6 rad; measured 8.0e-8 rad at the chosen 0.0125 s.
    choice = paper_run.step_choice
    assert choice.source == "auto" and paper_run.step == choice.step
    reference = _dop853_reference(load_design("paper"), paper_run.time)
    error = np.abs(paper_run.attitude - reference.y[0:3].T).max()
    assert error <= choice.tolerance == 1e-6, error
    assert choice.estimated_error <= choice.tolerance
    # the Richardson estimate is of the actual error's size (within a factor of 4 here)
    assert error / 4 <= choice.estimated_error <= 4 * error, (error, choice.estimated_error)
    assert paper_run.to_dict()["step_choice"]["source"] == "auto"


def test_full_kinematics_matches_dop853() -> None:
    design = load_design("paper", ['simulation.kinematics="full"', *SHORT])
    result = simulate(design, epsilon=[0.1, -0.1, 0.2], baseline=False)
    model = ClosedLoopModel(design, "composite", np.array([[0.1, -0.1, 0.2]]))
    reference = solve_ivp(
        model.ode_function(),
        (0.0, 2.0),
        model.initial_state()[0],
        method="DOP853",
        rtol=1e-10,
        atol=1e-12,
        t_eval=result.time,
    )
    np.testing.assert_allclose(result.attitude, reference.y[0:3].T, rtol=0, atol=1e-6)


def test_switching_law_diverges_from_paper_state() -> None:
    # docs/theory.md §9: with β1 = 1 and z2(0) = −3, |z2| > (β1 − b_e)/α1 and the loop diverges;
    # z2 then grows as e^{α1 t} (α1 = 5), so |φ| gains a factor e^5 per second. With the
    # attitude envelope lifted only the numerical backstop (1e10) stops the run.
    # the sign law in continuous time is first order, so the step is pinned (docs/theory.md §14)
    switching = 'controller.law="switching"'
    pinned = "simulation.step=1e-3"
    unlimited = simulate(
        load_design("paper", [switching, pinned, "simulation.divergence.attitude_limit=1e12"]),
        baseline=False,
    )
    assert unlimited.diverged and unlimited.divergence_cause == "state limit"
    assert unlimited.diverged_axis == "roll"
    assert 4.3 < unlimited.diverged_at < 4.8, unlimited.diverged_at
    roll = np.abs(unlimited.attitude[:, 0])
    ratio = roll[np.searchsorted(unlimited.time, 4.0)] / roll[np.searchsorted(unlimited.time, 3.0)]
    np.testing.assert_allclose(ratio, np.exp(5.0), rtol=0.02)
    assert roll[-1] > 1e9
    np.testing.assert_allclose(unlimited.time[-1], unlimited.diverged_at, rtol=1e-12)
    # the physical rule stops it where |φ| first exceeds 90°, on the same trajectory
    result = simulate(load_design("paper", [switching, pinned]), baseline=False)
    assert result.diverged and result.divergence_cause == "attitude envelope"
    assert result.diverged_axis == "roll" and "attitude envelope" in result.divergence_reason
    crossing = int(np.argmax(roll > np.pi / 2))
    assert result.diverged_at == unlimited.time[crossing]
    assert result.time[-1] == result.diverged_at
    np.testing.assert_array_equal(result.attitude, unlimited.attitude[: crossing + 1])
    assert abs(result.diverged_value) > np.pi / 2 > abs(result.attitude[-2, 0])
    assert result.to_dict()["diverged"] is True
    assert result.to_dict()["divergence_cause"] == "attitude envelope"
    assert result.to_dict()["axes"]["roll"]["max_error_after_transient"] is None


def test_chattering_of_pure_sign_and_its_boundary_layer() -> None:
    # β = 20 > α1 |z2(0)| + |e| keeps the paper's start inside the region of attraction; the
    # pure sign then chatters at the step size, the boundary layer does not.
    common = [
        'controller.law="switching"',
        "controller.beta=20.0",
        "simulation.step=1e-3",  # the sign law chatters at the step size
        "simulation.duration=4.0",
        "simulation.transient=2.0",
    ]
    sign = simulate(load_design("paper", common), baseline=False)
    layer = simulate(
        load_design(
            "paper",
            [*common, 'controller.switching="boundary-layer"', "controller.boundary_layer=0.05"],
        ),
        baseline=False,
    )
    assert not sign.diverged and not layer.diverged
    assert sign.metrics.chattering_rate[2] > 100.0
    assert np.all(layer.metrics.chattering_rate < 5.0)
    assert np.all(layer.metrics.max_error_after_transient < 1e-3)


def test_batch_equals_single_runs() -> None:
    design = load_design(
        "paper",
        [
            *SHORT,
            "simulation.step=1e-3",  # continuous-time noise is drawn per step
            "simulation.noise.gyro=0.01",
            "simulation.noise.attitude=0.002",
        ],
    )
    epsilon = np.array([[0.0, 0.0, 0.0], [0.2, -0.1, 0.15], [-0.2, 0.1, -0.05]])
    seeds = [3, 4, 5]
    batch = simulate_batch(design, epsilon, seeds, record=("attitude", "torque"), record_every=1)
    for index in range(3):
        single = simulate(design, epsilon=epsilon[index], noise_seed=seeds[index], baseline=False)
        np.testing.assert_allclose(
            batch.traces["attitude"][index], single.attitude, rtol=1e-12, atol=1e-15
        )
        np.testing.assert_allclose(
            batch.metrics.max_error_after_transient[index],
            single.metrics.max_error_after_transient,
            rtol=1e-12,
        )
    again = simulate_batch(design, epsilon, seeds, record=("attitude",), record_every=1)
    np.testing.assert_array_equal(again.traces["attitude"], batch.traces["attitude"])
    other = simulate_batch(design, epsilon, [6, 7, 8], record=("attitude",), record_every=1)
    assert not np.allclose(other.traces["attitude"], batch.traces["attitude"], rtol=0, atol=1e-9)


def test_engine_equals_plain_loop_of_embedding_objects() -> None:
    # A flight-software style loop: sensors → CompositeController.update → ZOH torque → plant
    # (RK4 substeps), with mismatch and noise; the engine must reproduce it exactly.
    design = load_design(
        "paper",
        [
            *SHORT,
            "simulation.step=1e-3",  # ten RK4 substeps per tick, as the loop below
            "simulation.sample_rate=100.0",
            "simulation.noise.gyro=0.005",
            "simulation.noise.attitude=0.001",
        ],
    )
    epsilon = np.array([0.15, -0.1, 0.05])
    engine = simulate(design, epsilon=epsilon, noise_seed=42, baseline=False)
    law = BacksteppingLaw.from_design(design)
    inertia = np.asarray(design.vehicle.inertia)
    observer = PIDisturbanceObserver(
        design.observer.k1, design.observer.k2, inertia * (1 + epsilon)
    )
    controller = CompositeController(law, observer)
    disturbance = DisturbanceModel(design.disturbance)
    noise = np.random.default_rng(42)
    scale = np.array([0.001] * 3 + [0.005] * 3)
    attitude, rates = np.array([0.5, 0.5, 0.0]), np.array([0.5, 0.5, 0.0])
    period, substeps = 0.01, 10
    step = period / substeps
    time, rolls = 0.0, [attitude.copy()]

    def plant(t: float, state: np.ndarray, torque: np.ndarray) -> np.ndarray:
        d = disturbance(t, state[None, 0:3], state[None, 3:6])[0]
        return np.concatenate((state[3:6], angular_acceleration(state[3:6], torque, d, inertia)))

    state = np.concatenate((attitude, rates))
    for _ in range(200):
        sample = noise.standard_normal(6) * scale
        torque = controller.update(state[3:6] + sample[3:6], state[0:3] + sample[0:3], period)
        for _ in range(substeps):
            state = rk4_step(lambda t, x, held=torque: plant(t, x, held), time, state, step)
            time += step
            rolls.append(state[0:3].copy())
    np.testing.assert_allclose(engine.attitude, np.array(rolls), rtol=0, atol=1e-12)


def test_gimbal_lock_is_detected() -> None:
    design = load_design(
        "paper",
        [
            'simulation.kinematics="full"',
            "simulation.initial_attitude=[0.0, 1.55, 0.0]",
            "simulation.initial_rates=[0.0, 3.0, 0.0]",
            *SHORT,
        ],
    )
    result = simulate(design, baseline=False)
    assert result.diverged and result.diverged_axis == "pitch"
    assert "gimbal" in result.divergence_reason
    assert result.gimbal_warning_at is not None and result.gimbal_warning_at <= result.diverged_at
    assert any("80°" in note for note in result.notes)


def test_actuator_saturation_and_rotor_metrics() -> None:
    design = load_design("paper", [*SHORT, "vehicle.mass=1.5", "vehicle.rotor.speed_max=600.0"])
    result = simulate(design, baseline=False)
    mixer, _ = build_mixer(design.vehicle)
    assert result.rotor_speed is not None
    assert result.rotor_speed.max() <= 600.0 + 1e-9
    np.testing.assert_allclose(result.metrics.peak_rotor_speed, result.rotor_speed.max(axis=0))
    assert result.metrics.time_saturated.max() > 0.0
    np.testing.assert_allclose(
        result.torque, mixer.allocate(result.torque_command).torque, rtol=0, atol=1e-12
    )
    assert result.to_dict()["rotors"]["available"] is True
    paper = simulate(load_design("paper", SHORT), baseline=False)
    assert paper.rotor_speed is None and any("vehicle.mass" in note for note in paper.notes)


def test_results_are_read_only_and_exportable(paper_run, tmp_path) -> None:
    with pytest.raises(ValueError, match="read-only"):
        paper_run.attitude[0, 0] = 1.0
    paper_run.to_csv(tmp_path)
    header = (tmp_path / "traces.csv").read_text().splitlines()[0].split(",")
    assert header[:4] == ["time", "attitude_roll", "attitude_pitch", "attitude_yaw"]
    data = json.loads((tmp_path / "metrics.json").read_text())
    assert set(data) >= {"diverged", "diverged_at", "axes"}
    assert set(data["axes"]) == {"roll", "pitch", "yaw"}
    assert set(data["axes"]["roll"]) >= {
        "settling_time",
        "max_error_after_transient",
        "rms_error",
        "peak_torque",
        "max_estimation_error_after_te",
    }
    assert "<table>" in paper_run._repr_html_()


def test_mismatch_epsilon_rule() -> None:
    fixed = load_design("paper", ["mismatch.epsilon=[0.1, 0.2, -0.1]"])
    np.testing.assert_array_equal(mismatch_epsilon(fixed), [0.1, 0.2, -0.1])
    drawn = mismatch_epsilon(load_design("paper"))
    assert np.all(np.abs(drawn) <= 0.2)
    np.testing.assert_array_equal(drawn, mismatch_epsilon(load_design("paper")))
    # the one Monte Carlo sampler: sample 0 of the root seed simulation.seed, bit for bit
    reseeded = load_design("paper", ["simulation.seed=3"])
    sample = draw_samples(3, 0, 1, epsilon=reseeded.mismatch.interval)
    np.testing.assert_array_equal(mismatch_epsilon(reseeded), sample.epsilon[0])
    assert not np.array_equal(mismatch_epsilon(reseeded), drawn)


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda d: simulate(d, "magic"), "controller"),
        (lambda d: simulate(d, epsilon=[-1.5, 0, 0]), "epsilon"),
        (lambda d: simulate(d, epsilon="random"), "epsilon"),
        (lambda d: simulate_batch(d, np.zeros((2, 2))), "epsilon"),
        (lambda d: simulate_batch(d, np.zeros((1, 3)), record=("nothing",)), "record"),
    ],
    ids=["controller", "epsilon-range", "epsilon-word", "epsilon-shape", "record"],
)
def test_bad_arguments_name_themselves(call, message: str) -> None:
    with pytest.raises(UsageError, match=message):
        call(load_design("paper", SHORT))


@pytest.mark.parametrize(
    "overrides",
    [[], ["vehicle.mass=1.5", "vehicle.rotor.speed_max=700.0"]],
    ids=["torque-lag", "rotor-lag"],
)
def test_motor_lag_is_first_order(overrides: list[str]) -> None:
    # Delivered torque (no actuator model) or rotor speeds (with one) follow ẋ = (x_cmd − x)/T.
    lag = 0.02
    design = load_design("paper", [*SHORT, f"vehicle.rotor.motor_time_constant={lag}", *overrides])
    result = simulate(design, baseline=False)
    step = result.step
    if result.rotor_speed is None:
        delivered, command = result.torque, result.torque_command
        assert any("motor lag" in note for note in result.notes)
    else:
        mixer, _ = build_mixer(design.vehicle)
        delivered = result.rotor_speed
        command = mixer.allocate(result.torque_command).speed
        assert result.rotor_speed.max() <= 700.0 + 1e-9
    rate = (delivered[2:] - delivered[:-2]) / (2 * step)
    np.testing.assert_allclose(
        rate[100:],
        ((command - delivered) / lag)[1:-1][100:],
        rtol=0,
        atol=2e-3 * np.abs(rate).max(),
    )


@pytest.mark.parametrize(
    "overrides",
    [
        ["simulation.step=1e-3", "simulation.noise.gyro=0.01", "simulation.noise.attitude=0.002"],
        ["vehicle.mass=1.5", "vehicle.rotor.speed_max=700.0"],
    ],
    ids=["noisy-observer-loop", "rotor-mixer"],
)
def test_a_sample_alone_has_the_metrics_it_has_in_a_batch(overrides: list[str]) -> None:
    # Bit-identical, not just close: a campaign cuts its samples into chunks of any size.
    design = load_design(
        "paper", ["simulation.duration=1.0", "simulation.transient=0.5", *overrides]
    )
    epsilon = np.array([[0.1, -0.2, 0.05], [-0.15, 0.2, 0.1], [0.2, 0.05, -0.1]])
    seeds = np.array([21, 22, 23])
    parameters = DisturbanceParameters(
        scale=np.array([[1.2, 0.8, 1.0], [0.6, 1.4, 1.1], [1.0, 1.0, 0.5]]),
        bias=np.array([[0.1, -0.1, 0.0], [0.0, 0.2, -0.2], [-0.05, 0.0, 0.1]]),
    )
    batch = simulate_batch(design, epsilon, seeds, parameters, record=("attitude",), record_every=1)
    fields = [*Metrics.PER_AXIS, "settling_band", "peak_rotor_speed", "time_saturated"]
    for index in range(3):
        alone = simulate_batch(
            design,
            epsilon[index : index + 1],
            seeds[index : index + 1],
            DisturbanceParameters(parameters.scale[[index]], parameters.bias[[index]]),
        )
        for name in fields:
            inside = getattr(batch.metrics, name)
            if inside is None:
                assert getattr(alone.metrics, name) is None, name
                continue
            np.testing.assert_array_equal(getattr(alone.metrics, name)[0], inside[index], name)
    # the RMS is the in-order running sum ((e₀² + e₁²) + e₂²) + … (sim.metrics), reproduced
    # here with plain Python floats from the recorded error of every integration point
    error = np.asarray(design.simulation.target) - batch.traces["attitude"][1]
    for axis in range(3):
        total = 0.0
        for value in error[:, axis].tolist():
            total += value * value
        assert batch.metrics.rms_error[1, axis] == (total / error.shape[0]) ** 0.5


# --- torque saturation (vehicle.max_torque) ------------------------------------------------

SATURATED = [*SHORT, "vehicle.max_torque=[0.5, 0.4, 0.09]"]


def _saturated_reference(t: float, x: np.ndarray) -> np.ndarray:
    """The paper loop (eqs. 1, 3, 11, 15; Ĵ = J, paper kinematics) with τ clipped to ±τmax,
    written out from the equations, independently of the simulator."""
    inertia = np.array([0.177, 0.177, 0.334])
    limit = np.array([0.5, 0.4, 0.09])
    alpha = np.array([[5.0, 8.0], [5.0, 8.0], [4.0, 6.0]])
    attitude, rates, rate_estimate, estimate = x[0:3], x[3:6], x[6:9], x[9:12]
    p, q, r = rates
    products = np.array([q * r, p * r, p * q])
    ixx, iyy, izz = inertia
    coefficients = np.array([(iyy - izz) / ixx, (izz - ixx) / iyy, (ixx - iyy) / izz])
    z1 = -attitude
    z2 = alpha[:, 0] * z1 - rates
    command = -coefficients * inertia * products + inertia * (
        alpha[:, 1] * z2 - alpha[:, 0] ** 2 * z1 - estimate
    )
    torque = np.minimum(np.maximum(command, -limit), limit)
    total = attitude[0] + attitude[1]
    disturbance = np.array(
        [0.5 + np.sin(total) + 0.2 * np.sin(t), 0.5 + np.sin(total / 2) + 0.2 * np.sin(2 * t), 0.25]
    )
    acceleration = coefficients * products + torque / inertia + disturbance
    innovation = rates - rate_estimate
    observer = coefficients * products + torque / inertia + 10.0 * innovation + estimate
    return np.concatenate((rates, acceleration, observer, 100.0 * innovation))


def test_saturated_run_matches_the_equations_integrated_by_scipy() -> None:
    # Reference: solve_ivp (LSODA, rtol 1e-10) on the clipped loop written out above. The
    # clip's kinks cost the fixed-step RK4 accuracy near them; 1e-5 rad is far below the
    # 0.1 rad by which ignoring the clip moves the attitude.
    design = load_design("paper", SATURATED)
    run = simulate(design, baseline=False)
    x0 = np.concatenate(([0.5, 0.5, 0.0], [0.5, 0.5, 0.0], np.zeros(6)))
    reference = solve_ivp(
        _saturated_reference, (0.0, 2.0), x0, method="LSODA", rtol=1e-10, atol=1e-12,
        t_eval=run.time, max_step=1e-3,
    )  # fmt: skip
    np.testing.assert_allclose(run.attitude, reference.y[0:3].T, rtol=0, atol=1e-5)
    free = simulate(load_design("paper", [*SHORT, f"simulation.step={run.step!r}"]), baseline=False)
    assert np.abs(free.attitude - run.attitude).max() > 0.1


@pytest.mark.parametrize(
    "overrides",
    [[], ["simulation.sample_rate=250.0"], ["vehicle.rotor.motor_time_constant=0.02"]],
    ids=["continuous", "sampled", "torque-lag"],
)
def test_peak_torque_equals_max_torque_and_the_observer_is_told_the_clipped_torque(
    overrides: list[str],
) -> None:
    # The unsaturated command peaks near 2.5 N·m on roll and pitch and 0.13 N·m on yaw, so
    # every axis must sit on its limit; a simulator (or compiled kernel) that ignores
    # vehicle.max_torque exceeds it. (Yaw needs J d = 0.0835 N·m to hold its set-point.)
    limit = np.array([0.5, 0.4, 0.09])
    design = load_design("paper", [*SATURATED, *overrides])
    run = simulate(design, baseline=False)
    assert not run.diverged
    assert np.all(np.abs(run.torque_command).max(axis=0) > 1.2 * limit)
    np.testing.assert_allclose(run.metrics.peak_torque, limit, rtol=1e-9)
    if "vehicle.rotor.motor_time_constant=0.02" not in overrides:
        np.testing.assert_array_equal(run.torque, np.clip(run.torque_command, -limit, limit))
        # Ĵ = J and the observer told the clipped torque: the lumped disturbance it sees,
        # ω̇ − (Ĵ⁻¹(ω×Ĵω) + Ĵ⁻¹τ), is d itself; told the raw command it would hold
        # (τ − τ_cmd)/J too, up to 11 rad/s² here.
        np.testing.assert_allclose(run.lumped_disturbance, run.disturbance, rtol=0, atol=1e-9)
