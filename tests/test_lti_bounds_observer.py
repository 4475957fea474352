"""Observer error bounds (docs/theory.md §7): checked by residuals, python-control and simulation.

References: python-control ``lyap`` (independent Lyapunov solver) for the residual checks; the
worst-case input ζ(t) = bζ sign(h(T − t)) simulated exactly (piecewise-constant input,
scipy.linalg.expm) and with scipy.integrate.solve_ivp at rtol 1e-11 between its switching
times; seeded random, ramp and sinusoidal inputs; docs/theory.md §7 for the paper's ratios
(≈ 0.1713, 0.183 and 9.3–10.3 per unit bζ for k1 = 10, k2 = 100).
"""

from __future__ import annotations

import itertools

import control
import numpy as np
import pytest
import scipy.linalg
from scipy.integrate import solve_ivp

from pidob_design.lti.lyapunov_bounds import (
    ellipsoid_shape,
    invariant_ellipsoid,
    quadratic_lyapunov_bound,
)
from pidob_design.lti.observer_bounds import observer_error_bounds
from pidob_design.symbolic.bridge import observer_error_matrices

GAINS = {
    "paper": (10.0, 100.0),
    "light-damping": (3.0, 100.0),
    "critical": (20.0, 100.0),
    "overdamped": (40.0, 100.0),
    "fast": (60.0, 2500.0),
}
RATE_BOUND = 2.2  # rad/s³: the paper's roll bζ over the default envelope


def _propagate(A, B, switch_times, levels, sample_step, initial=None):
    """Exact response of ẋ = Ax + Bu to a piecewise-constant u, sampled densely.

    ``levels[i]`` holds on [switch_times[i], switch_times[i + 1]). Returns the states at the
    switching times and every ``sample_step`` in between (x(0) = 0 unless ``initial``), with
    their times. Within an interval x(t) + A⁻¹B u = e^{A(t − tᵢ)}(x(tᵢ) + A⁻¹B u).
    """
    B = B.reshape(-1)
    inverse_B = np.linalg.solve(A, B)
    step_transition = scipy.linalg.expm(A * sample_step)
    state = np.zeros(A.shape[0]) if initial is None else np.asarray(initial, dtype=float)
    states, times = [state], [switch_times[0]]
    for start, end, level in zip(switch_times[:-1], switch_times[1:], levels, strict=True):
        shifted = state + inverse_B * level
        steps = int(np.floor((end - start) / sample_step))
        for index in range(steps):
            shifted = step_transition @ shifted
            states.append(shifted - inverse_B * level)
            times.append(start + (index + 1) * sample_step)
        remainder = (end - start) - steps * sample_step
        start_of_interval = state + inverse_B * level
        state = scipy.linalg.expm(A * (end - start)) @ start_of_interval - inverse_B * level
        if remainder > 0.0:
            states.append(state)
            times.append(end)
    return np.asarray(times), np.asarray(states)


def _impulse_zeros(k1: float, k2: float, horizon: float) -> np.ndarray:
    """Zeros of h(t) = e^{−σt}(cos ω t + (σ/ω) sin ω t) up to the horizon (underdamped)."""
    sigma = 0.5 * k1
    omega = np.sqrt(k2 - sigma**2)
    zeros = (np.arctan2(sigma, omega) + np.pi / 2 + np.pi * np.arange(10_000)) / omega
    return zeros[zeros < horizon]


@pytest.mark.parametrize("gains", GAINS.values(), ids=GAINS.keys())
def test_lyapunov_solves_agree_with_python_control(gains: tuple[float, float]) -> None:
    A, B = observer_error_matrices(*gains)
    textbook = quadratic_lyapunov_bound(A, B)
    assert textbook.residual < 1e-12
    reference = control.lyap(A.T, np.eye(2))  # AᵀP + PA + Q = 0
    np.testing.assert_allclose(textbook.P, reference, rtol=1e-10, atol=1e-14)
    ellipsoid = invariant_ellipsoid(A, B, [0.0, 1.0])
    assert ellipsoid.residual < 1e-12
    shifted = A + 0.5 * ellipsoid.decay * np.eye(2)
    reference_X = control.lyap(shifted, B @ B.T / ellipsoid.decay)
    np.testing.assert_allclose(ellipsoid.shape, reference_X, rtol=1e-10, atol=1e-14)
    assert np.all(np.linalg.eigvalsh(ellipsoid.shape) > 0)


@pytest.mark.parametrize("gains", GAINS.values(), ids=GAINS.keys())
def test_ellipsoid_decay_rate_is_the_minimiser(gains: tuple[float, float]) -> None:
    A, B = observer_error_matrices(*gains)
    ellipsoid = invariant_ellipsoid(A, B, [0.0, 1.0])
    margin = -np.max(np.linalg.eigvals(A).real)
    assert 0.0 < ellipsoid.decay < 2.0 * margin
    # brute force over 4000 decay rates never beats the optimum
    decays = np.linspace(1e-4, 1 - 1e-4, 4000) * 2.0 * margin
    brute = min(float(ellipsoid_shape(A, B, a)[0][1, 1]) for a in decays)
    assert ellipsoid.gain**2 <= brute * (1 + 1e-9)
    assert ellipsoid.gain**2 >= brute * (1 - 1e-3)


def test_paper_gains_match_reference_ratios() -> None:
    # docs/theory.md §7: exact ≈ 0.1713, ellipsoid 0.183, textbook Lyapunov about 9.3–10.3.
    bounds = observer_error_bounds(10.0, 100.0, 1.0)
    assert bounds.exact.error == pytest.approx(0.1713, rel=0, abs=5e-5)
    assert bounds.ellipsoid.error == pytest.approx(0.183, rel=0, abs=5e-4)
    assert 9.3 <= bounds.lyapunov.error <= 10.3
    assert bounds.conservativeness["ellipsoid"] == pytest.approx(1.068, rel=0, abs=1e-3)
    assert bounds.conservativeness["lyapunov"] == pytest.approx(59.8, rel=0, abs=0.1)


@pytest.mark.parametrize("gains", GAINS.values(), ids=GAINS.keys())
def test_bounds_are_ordered(gains: tuple[float, float]) -> None:
    bounds = observer_error_bounds(*gains, RATE_BOUND)
    for field in ("error", "rate_error", "state_norm"):
        exact = getattr(bounds.exact, field)
        ellipsoid = getattr(bounds.ellipsoid, field)
        textbook = getattr(bounds.lyapunov, field)
        assert textbook >= ellipsoid >= exact * (1 - 1e-12), field
    # the Euclidean worst case dominates each component's worst case
    assert bounds.exact.state_norm >= max(bounds.exact.error, bounds.exact.rate_error) * (1 - 1e-12)


@pytest.mark.parametrize("gains", [GAINS["paper"], GAINS["light-damping"]], ids=["paper", "light"])
def test_worst_case_input_attains_the_exact_bound(gains: tuple[float, float]) -> None:
    k1, k2 = gains
    bounds = observer_error_bounds(k1, k2, RATE_BOUND)
    A, B = observer_error_matrices(k1, k2)
    horizon = 40.0 / (0.5 * k1)
    # ζ(t) = bζ sign(h(T − t)): switches where T − t is a zero of h
    switches = np.sort(horizon - _impulse_zeros(k1, k2, horizon))
    switch_times = np.concatenate([[0.0], switches, [horizon]])
    # alternating signs, ending with sign(h(0)) = +1 on the last interval
    levels = RATE_BOUND * (-1.0) ** (switches.size - np.arange(switch_times.size - 1))
    _, states = _propagate(A, B, switch_times, levels, sample_step=2e-3)
    final_error = abs(states[-1, 1])
    assert final_error >= 0.99 * bounds.exact.error
    assert final_error == pytest.approx(bounds.exact.error, rel=1e-9, abs=0)
    assert np.max(np.abs(states[:, 1])) <= bounds.exact.error * (1 + 1e-12)
    assert np.max(np.abs(states[:, 0])) <= bounds.exact.rate_error * (1 + 1e-12)
    assert np.max(np.linalg.norm(states, axis=1)) <= bounds.exact.state_norm * (1 + 1e-12)


def test_worst_case_input_with_solve_ivp_between_switches() -> None:
    k1, k2 = GAINS["paper"]
    bounds = observer_error_bounds(k1, k2, RATE_BOUND)
    A, B = observer_error_matrices(k1, k2)
    B = B.reshape(-1)
    horizon = 8.0
    switches = np.sort(horizon - _impulse_zeros(k1, k2, horizon))
    switch_times = np.concatenate([[0.0], switches, [horizon]])
    level = RATE_BOUND * (1.0 if switches.size % 2 == 0 else -1.0)
    state = np.zeros(2)
    peak = 0.0
    for start, end in itertools.pairwise(switch_times):
        solution = solve_ivp(
            lambda _t, x, u=level: A @ x + B * u,
            (start, end),
            state,
            method="DOP853",
            rtol=1e-11,
            atol=1e-13,
            dense_output=True,
        )
        samples = solution.sol(np.linspace(start, end, 50))
        peak = max(peak, float(np.max(np.abs(samples[1]))))
        state = solution.y[:, -1]
        level = -level
    assert abs(state[1]) >= 0.99 * bounds.exact.error
    assert abs(state[1]) == pytest.approx(bounds.exact.error, rel=1e-8, abs=0)
    assert peak <= bounds.exact.error * (1 + 1e-9)


@pytest.mark.parametrize("gains", GAINS.values(), ids=GAINS.keys())
def test_random_bounded_inputs_never_exceed_any_bound(gains: tuple[float, float]) -> None:
    k1, k2 = gains
    bounds = observer_error_bounds(k1, k2, RATE_BOUND)
    A, B = observer_error_matrices(k1, k2)
    rng = np.random.default_rng(int(1000 * k1 + k2))
    for _ in range(3):
        switch_times = np.concatenate([[0.0], np.cumsum(rng.exponential(0.08, 120))])
        levels = rng.uniform(-RATE_BOUND, RATE_BOUND, switch_times.size - 1)
        levels = np.where(rng.random(levels.size) < 0.5, np.sign(levels) * RATE_BOUND, levels)
        _, states = _propagate(A, B, switch_times, levels, sample_step=0.01)
        assert np.max(np.abs(states[:, 1])) <= bounds.exact.error
        assert np.max(np.abs(states[:, 0])) <= bounds.exact.rate_error
        assert np.max(np.linalg.norm(states, axis=1)) <= bounds.exact.state_norm


@pytest.mark.parametrize("frequency", [0.3, 1.0, 8.66, 30.0], ids=lambda w: f"w{w:g}")
def test_sinusoids_and_ramps_stay_within_the_bounds(frequency: float) -> None:
    k1, k2 = GAINS["paper"]
    bounds = observer_error_bounds(k1, k2, RATE_BOUND)
    A, B = observer_error_matrices(k1, k2)
    B = B.reshape(-1)
    solution = solve_ivp(
        lambda t, x: A @ x + B * RATE_BOUND * np.cos(frequency * t),
        (0.0, 20.0),
        np.zeros(2),
        method="DOP853",
        rtol=1e-10,
        atol=1e-12,
        max_step=0.01,
    )
    assert np.max(np.abs(solution.y[1])) <= bounds.exact.error
    # a ramp disturbance d = a t has ζ = a: e → a k1/k2 (docs/theory.md §5), below the bound
    ramp = solve_ivp(
        lambda _t, x: A @ x + B * RATE_BOUND, (0.0, 5.0), np.zeros(2), rtol=1e-10, atol=1e-12
    )
    assert ramp.y[1, -1] == pytest.approx(RATE_BOUND * k1 / k2, rel=1e-7, abs=0)
    assert np.max(np.abs(ramp.y[1])) <= bounds.exact.error


def test_ellipsoid_is_invariant_and_t_e_holds_from_initial_errors() -> None:
    k1, k2 = GAINS["paper"]
    initial = np.array([0.5, 1.3414709848078965])  # paper roll: η(0) = 0.5, e(0) = d(0)
    bounds = observer_error_bounds(k1, k2, RATE_BOUND, initial_error=initial)
    A, B = observer_error_matrices(k1, k2)
    ellipsoid = invariant_ellipsoid(A, B, [0.0, 1.0])
    rng = np.random.default_rng(11)
    switch_times = np.concatenate([[0.0], np.cumsum(rng.exponential(0.05, 200))])
    levels = RATE_BOUND * np.sign(rng.uniform(-1, 1, switch_times.size - 1))
    times, states = _propagate(A, B, switch_times, levels, 0.005, initial=initial)
    worst_after = np.max(np.abs(states[times >= bounds.settling_time, 1]))
    peak = np.max(np.abs(states[:, 1]))
    assert 0.0 < bounds.settling_time < 5.0
    assert worst_after <= (1 + bounds.settling_tolerance) * bounds.ellipsoid.error
    assert peak <= bounds.peak_error
    # starting on the ellipsoid's boundary, V stays ≤ bζ² for any admissible input
    boundary = np.linalg.cholesky(ellipsoid.shape) @ np.array([1.0, 0.0]) * RATE_BOUND
    assert ellipsoid.level(boundary) == pytest.approx(RATE_BOUND**2, rel=1e-12)
    _, shifted = _propagate(A, B, switch_times, levels, 0.01, initial=boundary)
    levels_V = [ellipsoid.level(x) for x in shifted]
    assert max(levels_V) <= RATE_BOUND**2 * (1 + 1e-9)


def test_unknown_or_zero_rate_and_unstable_gains() -> None:
    unknown = observer_error_bounds(10.0, 100.0, None)
    assert unknown.exact.to_dict()["error"] is None
    assert unknown.exact.error_gain == pytest.approx(0.171313743527, rel=1e-10)
    zero = observer_error_bounds(10.0, 100.0, 0.0, initial_error=(0.0, 0.25))
    assert zero.exact.error == 0.0
    assert zero.to_dict()["t_e"] is None
    unstable = observer_error_bounds(-1.0, 0.0, 1.0)
    assert not unstable.stable
    data = unstable.to_dict()
    assert data["exact"]["error"] is None and data["lyapunov"]["error"] is None
    assert "not asymptotically stable" in unstable.notes[0]
    assert "<table>" in unstable._repr_html_()
