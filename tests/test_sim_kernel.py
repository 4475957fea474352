"""Tests of the compiled kernel (pidob_design.sim.kernel, sim.compiled_engine).

Reference: the numpy engine's loop (``engine._integrate`` on ``ClosedLoopModel.evaluate``),
itself checked against scipy's DOP853 in tests/test_sim_engine.py. The kernel performs the same
IEEE operations in the same order, so traces, metrics and divergence reports agree to the bit
on these designs; the tolerance below (1e-12 relative) is the contract, leaving room for a C
library's sin/cos rounding differently from numpy's by an ulp.
"""

from __future__ import annotations

import numpy as np
import pytest

from pidob_design.design import load_design
from pidob_design.sim import engine, simulate, simulate_batch
from pidob_design.sim.closedloop import CHANNELS, ClosedLoopModel
from pidob_design.sim.compiled_engine import (
    _zoh_matrices,
    compiled_unavailable,
    integrate_compiled,
)
from pidob_design.sim.integrator import plan_steps
from pidob_design.sim.noise_source import NoiseSource
from pidob_design.sim.sampling import draw_samples

SHORT = ["simulation.duration=1.5", "simulation.transient=0.5", "simulation.step=1e-3"]
SMALL_QUAD = "analysis/small-quad.toml"
NEAR = [
    "simulation.initial_attitude=[0.02, -0.02, 0.01]",
    "simulation.initial_rates=[0.0, 0.0, 0.0]",
    "controller.beta=[3.0, 3.0, 3.0]",
    'controller.law="switching"',
]

CASES = {
    "paper": ("paper", [], "composite"),
    "paper-full-kinematics": ("paper", ['simulation.kinematics="full"'], "composite"),
    "paper-no-compensation": ("paper", [], "none"),
    "paper-ideal": ("paper", [], "ideal"),
    "paper-noise": ("paper", ["simulation.noise.gyro=0.01", "simulation.noise.attitude=0.002"],
                    "composite"),
    "switching-sign": ("paper", NEAR, "composite"),
    "switching-boundary-layer": (
        "paper",
        [*NEAR, 'controller.switching="boundary-layer"', "controller.boundary_layer=0.05"],
        "composite",
    ),
    "switching-saturation": (
        "paper",
        [*NEAR, 'controller.switching="saturation"', "controller.boundary_layer=0.05"],
        "composite",
    ),
    "sampled-torque-lag": (
        "paper",
        ["simulation.sample_rate=200.0", "vehicle.rotor.motor_time_constant=0.02"],
        "composite",
    ),
    "sampled-ideal": ("paper", ["simulation.sample_rate=100.0"], "ideal"),
    "max-torque": ("paper", ["vehicle.max_torque=[0.5, 0.4, 0.09]"], "composite"),
    "max-torque-sampled-mixer": (
        "paper",
        ["vehicle.max_torque=[0.5, 0.4, 0.09]", "vehicle.mass=2.0", "simulation.sample_rate=250.0"],
        "composite",
    ),
    "small-quad": (SMALL_QUAD, [], "composite"),
    "continuous-mixer": ("paper", ["vehicle.mass=2.0", "vehicle.rotor.speed_max=700.0"],
                         "composite"),
    "continuous-rotor-lag": (
        "paper", ["vehicle.mass=2.0", "vehicle.rotor.motor_time_constant=0.02"], "composite"
    ),
    "terms": (
        "paper",
        ['disturbance.model="none"',
         'disturbance.terms=[{kind="step", value=[0.3, -0.2, 0.1], start=0.4}, '
         '{kind="sinusoid", value=[0.2, 0.1, 0.05], frequency=[3.0, 2.0, 1.0], '
         "phase=[0.0, 0.5, 1.0]}, "
         '{kind="ramp", value=[0.1, 0.1, 0.0], start=0.2}, {kind="constant", '
         "value=[0.05, 0.0, -0.05]}]"],
        "composite",
    ),
}  # fmt: skip


def _both(source: str, overrides: list[str], controller: str, samples: int = 4) -> tuple:
    design = load_design(source, [*SHORT, *overrides])
    simulation = design.simulation
    drawn = draw_samples(11, 0, samples, epsilon=design.mismatch.interval,
                         disturbance_scale=(0.8, 1.2), disturbance_bias=(-0.1, 0.1))  # fmt: skip
    plan = plan_steps(simulation.duration, simulation.step, simulation.sample_rate)
    runs = []
    for integrate in (engine._integrate, integrate_compiled):
        model = ClosedLoopModel(
            design,
            controller,
            drawn.epsilon,
            drawn.disturbance_parameters(slice(0, samples)),
            sampled=simulation.sample_rate is not None,
        )
        noisy = simulation.noise.gyro > 0 or simulation.noise.attitude > 0
        noise = (
            NoiseSource(drawn.noise_seeds, simulation.noise.attitude, simulation.noise.gyro)
            if noisy
            else None
        )
        runs.append(
            integrate(
                model, plan, noise, tuple(model.channels), 7, simulation.transient, 1e10, None
            )
        )
    return runs


def _assert_runs_agree(numpy_run: dict, compiled_run: dict) -> None:
    np.testing.assert_array_equal(numpy_run["time"], compiled_run["time"])
    assert numpy_run["traces"].keys() == compiled_run["traces"].keys()
    for name, expected in numpy_run["traces"].items():
        np.testing.assert_allclose(compiled_run["traces"][name], expected, rtol=1e-12,
                                   atol=1e-12, err_msg=name)  # fmt: skip
    # a diverged sample's metrics are NaN in every result (engine._invalidate); the kernel
    # runs on past the point where the numpy loop stops once every sample has diverged
    diverged = numpy_run["monitor"].diverged
    expected_metrics = engine._invalidate(numpy_run["metrics"], diverged)
    actual_metrics = engine._invalidate(compiled_run["metrics"], diverged)
    for name in expected_metrics.__dataclass_fields__:
        expected = getattr(expected_metrics, name)
        actual = getattr(actual_metrics, name)
        if isinstance(expected, np.ndarray):
            np.testing.assert_allclose(actual, expected, rtol=1e-12, atol=1e-15, err_msg=name)
        else:
            assert actual == expected, name
    left, right = numpy_run["monitor"], compiled_run["monitor"]
    np.testing.assert_array_equal(left.diverged, right.diverged)
    np.testing.assert_array_equal(left.cause, right.cause)
    np.testing.assert_array_equal(left.axis, right.axis)
    np.testing.assert_array_equal(left.time, right.time)
    assert numpy_run["stop"] == compiled_run["stop"]
    np.testing.assert_allclose(compiled_run["max_pitch"], numpy_run["max_pitch"], rtol=1e-12)
    np.testing.assert_array_equal(compiled_run["gimbal_warning"], numpy_run["gimbal_warning"])


@pytest.mark.slow
@pytest.mark.parametrize("case", list(CASES), ids=list(CASES))
def test_compiled_kernel_equals_the_numpy_engine(case: str) -> None:
    numpy_run, compiled_run = _both(*CASES[case])
    assert not numpy_run["monitor"].diverged.all()
    _assert_runs_agree(numpy_run, compiled_run)


@pytest.mark.slow
def test_divergences_are_reported_alike() -> None:
    # the pure switching law started at the paper's state leaves the attitude envelope
    # (tests/test_sim_engine.py); a small torque limit makes the others stop on torque
    overrides = ['controller.law="switching"', "controller.beta=[0.5, 0.5, 0.5]"]
    numpy_run, compiled_run = _both("paper", overrides, "composite")
    _assert_runs_agree(numpy_run, compiled_run)
    limited = ["simulation.divergence.torque_limit=[0.2, 0.2, 0.2]"]
    numpy_run, compiled_run = _both("paper", limited, "composite")
    assert numpy_run["monitor"].diverged.all()
    _assert_runs_agree(numpy_run, compiled_run)


@pytest.mark.slow
def test_a_sample_alone_is_bit_identical_to_it_in_a_batch() -> None:
    design = load_design(SMALL_QUAD, SHORT)
    drawn = draw_samples(5, 0, 6, epsilon=design.mismatch.interval)
    batch = simulate_batch(design, drawn.epsilon, drawn.noise_seeds, record=("attitude",))
    for index in (0, 5):
        alone = simulate(design, epsilon=drawn.epsilon[index],
                         noise_seed=int(drawn.noise_seeds[index]), baseline=False)  # fmt: skip
        np.testing.assert_array_equal(
            alone.attitude[::10], batch.traces["attitude"][index, : alone.attitude[::10].shape[0]]
        )
        np.testing.assert_array_equal(
            alone.metrics.max_error_after_transient,
            batch.metrics.max_error_after_transient[index],
        )


def test_expression_disturbances_stay_on_the_numpy_path() -> None:
    expression = 'disturbance.expression={roll="0.1*sin(t)", pitch="0.0", yaw="p*q"}'
    design = load_design("paper", [*SHORT, expression])
    assert "numpy engine" in compiled_unavailable(ClosedLoopModel(design, "composite", [[0, 0, 0]]))
    assert any("numpy engine" in note for note in simulate(design, baseline=False).notes)
    assert compiled_unavailable(ClosedLoopModel(load_design("paper"), "none", [[0, 0, 0]])) is None


def test_channels_cover_the_kernel_signals() -> None:
    from pidob_design.sim import kernel_layout as kernel

    assert set(kernel.CHANNEL_ORDER) == set(CHANNELS)
    assert sum(CHANNELS[name] for name in kernel.CHANNEL_ORDER) == kernel.SIGNAL_WIDTH


def test_sin_cos_matches_mpmath() -> None:
    # reference: mpmath at 40 significant digits; the kernel's sin and cos (kernel_layout.sin_cos)
    # are within 1.5 units in the last place of 1 wherever the dynamics take an angle
    import mpmath

    from pidob_design.sim.kernel_layout import sin_cos

    rng = np.random.default_rng(20)
    special = [0.0, -0.0, 1e-300, 1e-8, np.pi / 4, np.pi / 2, -np.pi, 3.0]
    angles = np.concatenate([rng.uniform(-8.0, 8.0, 400), rng.uniform(-1e4, 1e4, 50), special])
    with mpmath.workdps(40):
        expected = [(float(mpmath.sin(angle)), float(mpmath.cos(angle))) for angle in angles]
    for angle, (sine, cosine) in zip(angles.tolist(), expected, strict=True):
        assert sin_cos(angle) == pytest.approx((sine, cosine), rel=0, abs=1.7e-16), angle
        assert sin_cos.py_func(angle) == sin_cos(angle), angle


def _compiled(design, epsilon, seeds, progress=None) -> dict:
    simulation = design.simulation
    plan = plan_steps(simulation.duration, simulation.explicit_step, simulation.sample_rate)
    model = ClosedLoopModel(
        design, "composite", epsilon, sampled=simulation.sample_rate is not None
    )
    noisy = simulation.noise.gyro > 0 or simulation.noise.attitude > 0
    noise = NoiseSource(seeds, simulation.noise.attitude, simulation.noise.gyro) if noisy else None
    return integrate_compiled(model, plan, noise, tuple(model.channels), 5,
                              simulation.transient, 1e10, progress)  # fmt: skip


@pytest.mark.slow
@pytest.mark.parametrize("source", ["paper", SMALL_QUAD], ids=["paper", "small-quad"])
def test_a_sample_is_bit_identical_alone_in_a_batch_of_1000_and_in_stretches(source) -> None:
    # 1000 samples fill 62 blocks of 16 lanes and part of a 63rd: samples 0, 15, 16 and 999 sit
    # in different lanes and blocks; alone, each is lane 0 of a block it fills with copies;
    # a progress callback cuts the run into stretches of 64 points
    design = load_design(source, SHORT)
    drawn = draw_samples(9, 0, 1000, epsilon=design.mismatch.interval)
    batch = _compiled(design, drawn.epsilon, drawn.noise_seeds)
    for index in (0, 15, 16, 999):
        one = slice(index, index + 1)
        alone = _compiled(design, drawn.epsilon[one], drawn.noise_seeds[one], lambda _: None)
        for name, trace in alone["traces"].items():
            np.testing.assert_array_equal(trace[0], batch["traces"][name][index], err_msg=name)
        for name in alone["metrics"].__dataclass_fields__:
            value = getattr(alone["metrics"], name)
            if isinstance(value, np.ndarray):
                np.testing.assert_array_equal(value[0], getattr(batch["metrics"], name)[index])


def test_shared_observer_discretisation_matches_cont2discrete() -> None:
    """The sampled observer's (Φ, Γ), computed once per gains and period and shared by the
    batches, equal scipy.signal.cont2discrete's zero-order hold of ẋ = A x + u,
    A = [[−k1, 1], [−k2, 0]], and cannot be changed by a caller."""
    from scipy.signal import cont2discrete

    k1, k2, period = (40.0, 35.0, 40.0), (900.0, 700.0, 900.0), 1.0 / 250.0
    transition, integral = _zoh_matrices(k1, k2, period)
    for axis in range(3):
        system = (np.array([[-k1[axis], 1.0], [-k2[axis], 0.0]]), np.eye(2), np.eye(2), 0.0)
        phi, gamma, *_ = cont2discrete(system, period, method="zoh")
        np.testing.assert_allclose(transition[axis], phi, rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(integral[axis], gamma, rtol=1e-12, atol=1e-15)
    assert _zoh_matrices(k1, k2, period)[0] is transition
    with pytest.raises(ValueError):
        transition[0, 0, 0] = 0.0
