"""Loop analysis (pidob_design.lti.loop, loop_model, loop_margins, loop_robustness).

References:
- closed forms of docs/theory.md §3 and §8: with ε = 0, no lag, no delay and no sampling the
  closed-loop poles are −α1, −(α2 − α1) and the roots of s² + k1 s + k2;
- python-control (``stability_margins``, ``feedback``, ``c2d``, ``pade``) on a loop assembled
  here independently from transfer-function blocks of paper eqs. 1, 3 and 11;
- the eigenvalues of the assembled closed loop for every stability interval's ends;
- mpmath's matrix exponential at 40 digits for the exact zero-order holds.
"""

from __future__ import annotations

import json
import math
import warnings

import control
import numpy as np
import pytest

from pidob_design.design import load_design
from pidob_design.errors import UsageError
from pidob_design.lti.loop import FACTORS, analyze_loop, axis_loops
from pidob_design.lti.loop_margins import loop_crossings
from pidob_design.lti.loop_model import AxisLoop, _plant_zoh, _zoh_pair
from pidob_design.lti.loop_robustness import (
    epsilon_interval,
    motor_lag_interval,
    sample_period_interval,
)

SMALL_INERTIA = 0.0123
LOOPS = {
    "paper-roll": AxisLoop(0.177, 5.0, 8.0, 10.0, 100.0),
    "paper-yaw": AxisLoop(0.334, 4.0, 6.0, 10.0, 100.0),
    "small-lag": AxisLoop(SMALL_INERTIA, 5.0, 8.0, 80.0, 2500.0, motor_time_constant=0.03),
    "small-lag-250Hz": AxisLoop(
        SMALL_INERTIA, 5.0, 8.0, 80.0, 2500.0, motor_time_constant=0.03, sample_period=0.004
    ),
    "small-250Hz-delay": AxisLoop(
        SMALL_INERTIA, 5.0, 8.0, 40.0, 900.0, motor_time_constant=0.03, sample_period=0.004,
        computation_delay=0.008,
    ),
    "paper-100Hz-mismatch": AxisLoop(0.177, 5.0, 8.0, 10.0, 100.0, epsilon=0.3, sample_period=0.01),
}  # fmt: skip


def _margins(system):
    """python-control's FRD-method margins on a dense grid (every crossing brackets)."""
    sampled = bool(system.dt)
    top = math.pi / system.dt * 0.9999 if sampled else 1e4
    grid = np.logspace(-3, math.log10(top), 4000)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        return control.stability_margins(control.frd(system, grid))


def independent_loop(loop: AxisLoop) -> control.StateSpace:
    """L assembled from named blocks with python-control's ``interconnect``.

    Plant (paper eq. 1 at the set-point): actuator 1/(T_m s + 1), w = τₐ/(J s), x = w/s,
    discretised as a whole by ``c2d(·, T, "zoh")`` when sampled; observer (paper eq. 3) with
    inputs (w, u) and output d̂, ``c2d``-ed on its own (its inputs are held); the law (eq. 11)
    u = J(−α1(α2 − α1) x − α2 w − d̂); a computation delay of n ticks is z⁻ⁿ. The loop is cut
    at the plant input: L = −(u_a → u).
    """
    inertia = loop.inertia
    lag = loop.motor_time_constant
    actuator_tf = control.tf([1.0], [lag, 1.0]) if lag > 0 else control.tf([1.0], [1.0])
    actuator = control.tf2ss(actuator_tf, inputs="ua", outputs="ta", name="actuator")
    rate = control.tf2ss(control.tf([1.0], [inertia, 0.0]), inputs="ta", outputs="w", name="rate")
    angle = control.tf2ss(control.tf([1.0], [1.0, 0.0]), inputs="w", outputs="x", name="angle")
    plant = control.interconnect(
        [actuator, rate, angle], inputs="ua", outputs=["x", "w"], name="plant"
    )
    observer = control.ss(
        [[-loop.k1, 1.0], [-loop.k2, 0.0]],
        [[loop.k1, 1.0 / (inertia * (1.0 + loop.epsilon))], [loop.k2, 0.0]],
        [[0.0, 1.0]],
        [[0.0, 0.0]],
        inputs=["w", "u"],
        outputs="dhat",
        name="observer",
    )
    stiffness = loop.alpha_odd * (loop.alpha_even - loop.alpha_odd)
    timebase = 0
    blocks = []
    plant_input = "ua"
    if loop.sample_period is not None:
        timebase = loop.sample_period
        plant = control.c2d(plant, timebase, "zoh")
        observer = control.c2d(observer, timebase, "zoh")
        ticks = round(loop.computation_delay / timebase)
        assert math.isclose(ticks * timebase, loop.computation_delay)
        if ticks:
            shift = np.eye(ticks, k=-1)
            first = np.eye(ticks, 1)
            last = np.eye(1, ticks, ticks - 1)
            delay = control.ss(shift, first, last, [[0.0]], timebase, inputs="ua", outputs="ud")
            blocks.append(delay)
            plant_input = "ud"
    plant = control.ss(plant, inputs=plant_input, outputs=["x", "w"], name="plant")
    law = control.ss(
        [], [], [], [[-inertia * stiffness, -inertia * loop.alpha_even, -inertia]], timebase,
        inputs=["x", "w", "dhat"], outputs="u", name="law",
    )  # fmt: skip
    open_loop = control.interconnect(
        [plant, observer, law, *blocks], inputs="ua", outputs="u", check_unused=False
    )
    return -open_loop


def _sorted(values) -> np.ndarray:
    values = np.asarray(values, dtype=complex)
    return values[np.lexsort((values.imag, values.real))]


@pytest.mark.parametrize(
    ("inertia", "alpha_odd", "alpha_even", "k1", "k2"),
    [(0.177, 5.0, 8.0, 10.0, 100.0), (0.334, 4.0, 6.0, 10.0, 100.0),
     (0.0123, 5.0, 8.0, 80.0, 2500.0)],
    ids=["paper-roll", "paper-yaw", "small"],
)  # fmt: skip
def test_nominal_loop_poles_are_the_closed_forms(inertia, alpha_odd, alpha_even, k1, k2):
    poles = AxisLoop(inertia, alpha_odd, alpha_even, k1, k2).closed_loop_poles()
    expected = np.concatenate(
        ([-alpha_odd, -(alpha_even - alpha_odd)], np.roots([1.0, k1, k2]))
    )  # docs/theory.md §3, §8
    np.testing.assert_allclose(_sorted(poles), _sorted(expected), rtol=1e-9, atol=1e-9)


def test_nominal_loop_poles_random_gains():
    generator = np.random.default_rng(20240613)
    for _ in range(10):
        alpha_odd = generator.uniform(0.5, 10.0)
        alpha_even = alpha_odd + generator.uniform(0.5, 10.0)
        k1, k2 = generator.uniform(1.0, 100.0), generator.uniform(1.0, 3000.0)
        poles = AxisLoop(generator.uniform(0.01, 1.0), alpha_odd, alpha_even, k1, k2)
        expected = np.concatenate(([-alpha_odd, alpha_odd - alpha_even], np.roots([1, k1, k2])))
        np.testing.assert_allclose(
            _sorted(poles.closed_loop_poles()), _sorted(expected), rtol=1e-8, atol=1e-8
        )


@pytest.mark.parametrize("name", list(LOOPS), ids=list(LOOPS))
def test_poles_match_python_control_feedback_of_independent_loop(name):
    loop = LOOPS[name]
    reference = control.feedback(independent_loop(loop), 1).poles()
    poles = loop.closed_loop_poles()
    assert reference.size == poles.size
    for pole in poles:
        assert np.min(np.abs(reference - pole)) < 1e-6 * max(1.0, abs(pole))
    assert loop.is_stable() == bool(
        np.all(np.abs(reference) < 1.0) if loop.sampled else np.all(reference.real < 0.0)
    )


@pytest.mark.parametrize("name", list(LOOPS), ids=list(LOOPS))
def test_margins_match_python_control_on_independent_loop(name):
    loop = LOOPS[name]
    reference_gain, reference_phase, reference_stability, _, reference_crossover, _ = _margins(
        independent_loop(loop)
    )
    analysis_margins = analyze_loop_axis(loop).margins
    assert analysis_margins.gain_margin == pytest.approx(reference_gain, rel=1e-5)
    assert analysis_margins.phase_margin == pytest.approx(reference_phase, rel=1e-5)
    assert analysis_margins.crossover_frequency == pytest.approx(reference_crossover, rel=1e-5)
    # Ms is the inverse of python-control's stability margin min |1 + L|
    assert analysis_margins.sensitivity_peak == pytest.approx(1.0 / reference_stability, rel=1e-5)


def analyze_loop_axis(loop: AxisLoop):
    from pidob_design.lti.loop import analyze_axis

    return analyze_axis("roll", loop)


def test_complementary_peak_matches_dense_frequency_response():
    loop = LOOPS["small-lag-250Hz"]
    closed = control.feedback(independent_loop(loop), 1)
    frequencies = np.linspace(1e-2, math.pi / loop.sample_period * 0.999, 20_000)
    reference = np.max(np.abs(closed.frequency_response(frequencies).complex))
    result = analyze_loop_axis(loop).margins.complementary_peak
    assert result == pytest.approx(reference, rel=1e-5)
    assert result >= reference * (1 - 1e-12)  # the refined peak is never below a grid value


@pytest.mark.parametrize("name", ["paper-roll", "small-lag"], ids=["paper-roll", "small-lag"])
def test_delay_margin_is_where_a_pade_delayed_loop_loses_stability(name):
    loop = LOOPS[name]
    margin = analyze_loop_axis(loop).margins.delay_margin
    reference = independent_loop(loop)

    def stable(delay: float) -> bool:
        numerator, denominator = control.pade(delay, 12)
        delayed = reference * control.tf2ss(control.tf(numerator, denominator))
        return bool(np.all(control.feedback(delayed, 1).poles().real < 0.0))

    assert stable(0.99 * margin) and not stable(1.01 * margin)


@pytest.mark.parametrize("delay", [0.0015, 0.004, 0.0062], ids=["0.375T", "1T", "1.55T"])
def test_sampled_plant_with_delay_matches_integrated_pulse_response(delay):
    # u₀ = 1 N·m held over one tick reaches the plant D later: integrate the continuous plant
    # (scipy.signal.lsim on a fine grid) and compare the attitude at the ticks
    import scipy.signal

    loop = AxisLoop(SMALL_INERTIA, 5.0, 8.0, 40.0, 900.0, motor_time_constant=0.03,
                    sample_period=0.004, computation_delay=delay)  # fmt: skip
    matrices = loop.matrices()
    state = np.zeros(matrices.A.shape[0])
    attitude = []
    for tick in range(12):
        attitude.append(state[0])
        state = matrices.A @ state + matrices.B[:, 0] * (1.0 if tick == 0 else 0.0)
    lag = loop.motor_time_constant
    plant = scipy.signal.lti([1.0], [SMALL_INERTIA * lag, SMALL_INERTIA, 0.0, 0.0])
    fine = 4000
    times = np.arange(12 * fine + 1) * (loop.sample_period / fine)
    pulse = ((times >= delay - 1e-12) & (times < delay + loop.sample_period - 1e-12)).astype(float)
    _, response, _ = scipy.signal.lsim(plant, pulse, times)
    np.testing.assert_allclose(attitude, response[::fine][:12], rtol=1e-3, atol=1e-9)


def test_integer_tick_delay_matches_z_power_delay():
    loop = LOOPS["small-250Hz-delay"]
    reference_gain, reference_phase, *_ = _margins(independent_loop(loop))
    margins = analyze_loop_axis(loop).margins
    assert margins.gain_margin == pytest.approx(reference_gain, rel=1e-5)
    assert margins.phase_margin == pytest.approx(reference_phase, rel=1e-5)


@pytest.mark.parametrize("name", list(LOOPS), ids=list(LOOPS))
def test_epsilon_interval_ends_are_stability_crossings(name):
    loop = LOOPS[name]
    interval = epsilon_interval(loop)
    low, high = interval.low, interval.high
    assert -1.0 <= low < 0.0 < high

    def stable(epsilon: float) -> bool:
        closed = control.feedback(independent_loop(loop.with_changes(epsilon=epsilon)), 1)
        poles = closed.poles()
        return bool(np.all(np.abs(poles) < 1.0) if loop.sampled else np.all(poles.real < 0.0))

    for epsilon in np.linspace(low, 3.0, 25)[1:]:
        assert stable(epsilon), epsilon
    if low > -1.0:
        assert stable(low + 1e-4 * abs(low)) and not stable(low - 1e-4 * abs(low))
        measure = loop.with_changes(epsilon=low).stability_measure()
        assert abs(measure) < 1e-7
    if math.isfinite(high):
        assert not stable(high * (1 + 1e-4))
    else:
        for epsilon in (10.0, 1e3, 1e6):
            assert stable(epsilon), epsilon


def test_small_vehicle_250hz_loses_stability_near_minus_quarter():
    # k1 = 80, k2 = 2500 with 30 ms motors at 250 Hz: the loop breaks at ε ≈ −0.28
    interval = epsilon_interval(LOOPS["small-lag-250Hz"])
    assert interval.low == pytest.approx(-0.2822, abs=5e-4)
    assert math.isinf(interval.high)


@pytest.mark.parametrize(
    "name", ["paper-roll", "small-lag", "small-lag-250Hz"], ids=["paper", "lag", "lag-250Hz"]
)
def test_motor_lag_and_sample_period_interval_ends(name):
    loop = LOOPS[name]
    lag = motor_lag_interval(loop)
    assert lag.low == 0.0 and loop.motor_time_constant < lag.high < math.inf
    assert loop.with_changes(motor_time_constant=lag.high * 0.999).is_stable()
    assert not loop.with_changes(motor_time_constant=lag.high * 1.001).is_stable()
    period = sample_period_interval(loop)
    assert period.low == 0.0 and (loop.sample_period or 0.0) < period.high < math.inf
    inside = loop.with_changes(sample_period=period.high * 0.999)
    outside = loop.with_changes(sample_period=period.high * 1.001)
    for candidate, expected in ((inside, True), (outside, False)):
        closed = control.feedback(independent_loop(candidate), 1)
        assert bool(np.all(np.abs(closed.poles()) < 1.0)) is expected


def test_analyze_loop_paper_and_dict_layout(paper_design):
    analysis = analyze_loop(paper_design)
    data = json.loads(json.dumps(analysis.to_dict(), allow_nan=False))
    assert list(data["axes"]) == ["roll", "pitch", "yaw"] and data["sample_period"] is None
    roll = data["axes"]["roll"]
    for key in ("gain_margin", "phase_margin", "crossover_frequency", "delay_margin",
                "sensitivity_peak", "complementary_peak", "epsilon_stable", "poles",
                "motor_time_constant_stable", "sample_period_stable", "limiting_factor",
                "disturbance_response"):  # fmt: skip
        assert key in roll
    assert roll["pole_plane"] == "s" and roll["stable"] is True
    assert roll["epsilon_stable"][1] is None  # unbounded above: null
    assert roll["limiting_factor"] == "epsilon"
    assert data["limiting_factor"]["name"] == FACTORS[data["limiting_factor"]["factor"]]
    reference_gain, reference_phase, *_ = _margins(independent_loop(LOOPS["paper-roll"]))
    assert roll["gain_margin"] == pytest.approx(reference_gain, rel=1e-6)
    assert roll["phase_margin"] == pytest.approx(reference_phase, rel=1e-6)
    response = roll["disturbance_response"]
    assert len(response["frequency"]) == len(response["magnitude"]) > 50
    assert "<table>" in analysis._repr_html_()


def test_disturbance_response_matches_python_control_closed_loop():
    loop = LOOPS["small-lag"]
    result = analyze_loop_axis(loop)
    # d enters as an acceleration: x/d = P_w/s · S at the plant input, with P_w/s = 1/s² · lag
    sensitivity = control.feedback(1, independent_loop(loop))
    to_attitude = control.tf([1.0], [1.0, 0.0, 0.0]) * sensitivity
    frequencies = result.response_frequencies[::20]
    reference = np.abs(to_attitude.frequency_response(frequencies).complex).reshape(-1)
    np.testing.assert_allclose(result.disturbance_response[::20], reference, rtol=1e-6)


def test_limiting_factor_is_the_least_headroom():
    # near its lag limit the loop also tolerates almost no inertia error: both factors shrink
    loop = LOOPS["small-lag"]
    lag_limit = motor_lag_interval(loop).high
    near = analyze_loop_axis(loop.with_changes(motor_time_constant=0.99 * lag_limit))
    headroom = near.headroom()
    assert headroom["motor_time_constant"] == pytest.approx(1 / 0.99, rel=1e-6)
    epsilon_low = near.intervals["epsilon"].low
    assert headroom["epsilon"] == pytest.approx(1 / (1 + epsilon_low), rel=1e-12)
    assert near.limiting_factor == min(headroom, key=headroom.get)
    # a continuous loop without lag has only the inertia model to bind
    assert set(analyze_loop_axis(LOOPS["paper-roll"]).headroom()) == {"epsilon"}


def test_design_mapping_and_refusals(paper_design, tmp_path):
    loops, _ = axis_loops(paper_design, k1=80.0, k2=2500.0, epsilon=[0.1, 0.0, -0.1])
    assert [item.k1 for item in loops] == [80.0] * 3 and loops[2].epsilon == -0.1
    assert (loops[2].alpha_odd, loops[2].alpha_even, loops[2].inertia) == (4.0, 6.0, 0.334)
    with pytest.raises(UsageError, match="computation_delay"):
        analyze_loop(paper_design, computation_delay=0.001)
    with pytest.raises(UsageError, match="epsilon"):
        analyze_loop(paper_design, epsilon=-1.0)
    switching = load_design("paper", ("controller.law=switching",))
    with pytest.raises(UsageError, match=r"controller\.switching"):
        analyze_loop(switching)


def _augmented_exponential(state_matrix, input_matrix, duration):
    """e^{[[A, B], [0, 0]] t} by mpmath at 40 digits: the reference ZOH pair."""
    import mpmath

    n, m = input_matrix.shape
    augmented = np.zeros((n + m, n + m))
    augmented[:n, :n], augmented[:n, n:] = state_matrix, input_matrix
    with mpmath.workdps(40):
        exponential = mpmath.expm(mpmath.matrix((augmented * duration).tolist()))
        return np.array(exponential.tolist(), dtype=float)[:n]


@pytest.mark.parametrize("duration", [1e-7, 1e-4, 0.004, 0.1, 3.0], ids=lambda t: f"t={t:g}")
@pytest.mark.parametrize("lag", [0.0, 1e-6, 1e-3, 0.03, 1.0, 1e4], ids=lambda lag: f"lag={lag:g}")
def test_plant_hold_is_the_exact_exponential(lag, duration):
    # the closed-form ZOH of the double integrator with first-order motor lag against the
    # augmented-matrix exponential at 40 digits (mpmath), element by element
    loop = AxisLoop(SMALL_INERTIA, 5.0, 8.0, 80.0, 2500.0, motor_time_constant=lag)
    plant_a, plant_b, plant_e, _ = loop._plant()
    reference = _augmented_exponential(plant_a, np.hstack((plant_b, plant_e)), duration)
    held = _plant_zoh(SMALL_INERTIA, lag, duration)
    result = np.hstack((held.transition, held.integral))
    np.testing.assert_allclose(result, reference, rtol=1e-13, atol=0.0)


@pytest.mark.parametrize(
    ("k1", "k2", "duration"),
    [(10.0, 100.0, 0.004), (80.0, 2500.0, 0.004), (40.0, 900.0, 1e-6), (10.0, 100.0, 0.3),
     (2.0, 1.0, 40.0), (1e3, 1e-6, 0.01)],
    ids=["paper-250Hz", "small-250Hz", "tiny-period", "long-period", "slow-long", "stiff"],
)  # fmt: skip
def test_observer_hold_matches_the_exponential_at_40_digits(k1, k2, duration):
    observer = np.array([[-k1, 1.0], [-k2, 0.0]])
    reference = _augmented_exponential(observer, np.eye(2), duration)
    held = _zoh_pair(observer, np.eye(2), duration)
    result = np.hstack((held.transition, held.integral))
    np.testing.assert_allclose(result, reference, rtol=0.0, atol=1e-13 * np.max(np.abs(reference)))


@pytest.mark.parametrize("name", list(LOOPS), ids=list(LOOPS))
def test_state_space_zeros_and_polynomials_match_python_control(name):
    loop = LOOPS[name]
    transfer = loop.loop_transfer()
    reference = control.ss(
        transfer.A, transfer.B, transfer.C, transfer.D, transfer.sample_period or 0
    )
    zeros, expected = transfer.zeros(), reference.zeros()
    assert zeros.size == expected.size
    for zero in zeros:
        assert np.min(np.abs(expected - zero)) < 1e-7 * max(1.0, abs(zero))
    numerator, denominator = transfer.polynomials()
    points = np.array([0.3 + 2.0j, -1.0 + 7.0j, 0.9 + 0.1j])
    ratio = np.polyval(numerator[::-1], points) / np.polyval(denominator[::-1], points)
    np.testing.assert_allclose(ratio, reference(points), rtol=1e-8)


@pytest.mark.parametrize("name", list(LOOPS), ids=list(LOOPS))
def test_every_crossover_matches_python_control(name):
    # python-control's stability_margins(returnall=True): its polynomial method for the
    # continuous loops, its FRD method on a dense grid for the sampled ones
    loop = LOOPS[name]
    reference_system = independent_loop(loop)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        if loop.sampled:
            top = math.pi / loop.sample_period * 0.9999
            grid = np.logspace(-3, math.log10(top), 4000)
            reference_system = control.frd(reference_system, grid)
        gains, phases, _, phase_frequencies, crossovers, _ = control.stability_margins(
            reference_system, returnall=True
        )
    crossings = loop_crossings(loop.loop_transfer())
    # A loop of relative degree two (the motor lag) tends to −180° as ω → ∞: python-control
    # 0.10.2 on numpy 2.4 resolves that asymptote's rounding as a crossing at 1.1e9 rad/s with
    # |L| = 2e-16 (gain margin 5e15). Points where |L| is below 1e-12 are not crossovers.
    gains, phase_frequencies = np.asarray(gains), np.asarray(phase_frequencies)
    meaningful = gains < 1e12
    gains, phase_frequencies = gains[meaningful], phase_frequencies[meaningful]
    order = np.argsort(phase_frequencies)
    np.testing.assert_allclose(
        crossings.phase_crossover_frequencies, phase_frequencies[order], rtol=1e-6
    )
    np.testing.assert_allclose(crossings.gain_margins, gains[order], rtol=1e-5)
    assert np.all(crossings.gain_margins < 1e12)
    order = np.argsort(crossovers)
    np.testing.assert_allclose(
        crossings.gain_crossover_frequencies, np.asarray(crossovers)[order], rtol=1e-6
    )
    np.testing.assert_allclose(crossings.phase_margins, np.asarray(phases)[order], rtol=1e-5)
