"""Vectorised observer metrics (pidob_design.lti.observer_metrics) against independent references.

References: the closed forms of docs/theory.md §3–7 (eigenvalues, transfer functions, ramp
error, noise peak, 12.7119 rad/s bandwidth, ‖h‖₁ ≈ 0.1713), python-control 0.10 (``poles``,
``damp``, ``bandwidth``, ``frequency_response``, ``step_info``, ``initial_response``, ``dcgain``,
``lyap``, ``norm``), scipy.linalg.expm, and mpmath at 50 digits for extreme gains.
"""

from __future__ import annotations

import json
import math

import control
import mpmath
import numpy as np
import pytest
import scipy.linalg
import scipy.optimize
import scipy.special

from pidob_design.lti.observer_metrics import (
    BANDWIDTH_LEVEL,
    dhat_peaking,
    evaluate_gains,
    observer_poles,
    rejection_bandwidth,
    settling_time,
    stability_class,
)

mpmath.mp.dps = 50
LEVEL = 10.0 ** (-3.0 / 20.0)  # |G| at −3 dB, python-control's dbdrop = −3

# Named gain sets (k1 in 1/s, k2 in 1/s²) covering under-, critically and overdamped regimes.
CASES = {
    "paper": (10.0, 100.0),  # docs/theory.md §3: ζ = 0.5
    "critical": (20.0, 100.0),  # k1² = 4k2 exactly, double pole −10
    "overdamped": (50.0, 100.0),
    "light": (2e-3, 100.0),  # ζ = 1e-4
    "slow_tiny": (1e-6, 1e-6),
    "fast_huge": (1e6, 1e6),
    "stiff": (1e6, 1e-6),  # ζ = 5e8, poles −1e6 and −1e-12
    "resonant": (1e-6, 1e6),  # ζ = 5e-10
    "near_critical": (20.0 * (1.0 - 1e-9), 100.0),
}


def _mp_roots(k1: float, k2: float) -> list[complex]:
    roots = mpmath.polyroots([1, mpmath.mpf(k1), mpmath.mpf(k2)], maxsteps=200, extraprec=200)
    return [complex(root) for root in roots]


def _sorted(values) -> np.ndarray:
    values = np.asarray(values, dtype=complex)
    return values[np.lexsort((values.imag, values.real))]


def test_paper_gains_match_closed_forms():
    metrics = evaluate_gains(10.0, 100.0)
    # docs/theory.md §3: −5 ± 8.660j, ωn = 10 rad/s, ζ = 0.5 (not the paper's −10 and −9.90).
    np.testing.assert_allclose(
        _sorted(metrics.poles), [-5 - 8.660254037844386j, -5 + 8.660254037844386j], rtol=1e-15
    )
    np.testing.assert_allclose(metrics.natural_frequency, 10.0, rtol=1e-15)
    np.testing.assert_allclose(metrics.damping_ratio, 0.5, rtol=1e-15)
    # docs/theory.md §4: bandwidth 12.7119 rad/s; noise peak k2/k1 = 10 at √k2 = 10 rad/s.
    np.testing.assert_allclose(metrics.bandwidth, 12.7119, atol=5e-5)
    np.testing.assert_allclose(metrics.noise_peak_gain, 10.0, rtol=1e-15)
    np.testing.assert_allclose(metrics.noise_peak_frequency, 10.0, rtol=1e-15)
    # docs/theory.md §5: ramp error a·k1/k2 per unit slope; §7: ‖h‖₁ ≈ 0.1713.
    np.testing.assert_allclose(metrics.ramp_error, 0.1, rtol=1e-15)
    np.testing.assert_allclose(metrics.peak_gain_zeta_to_e, 0.1713, atol=5e-5)
    assert bool(metrics.stable)


@pytest.mark.parametrize("name", list(CASES))
def test_poles_match_mpmath_to_full_precision(name):
    k1, k2 = CASES[name]
    poles = observer_poles(k1, k2)
    reference = _mp_roots(k1, k2)
    # Order-insensitive, per-root relative tolerance; a double root is only √eps-conditioned.
    tolerance = 1e-7 if name == "near_critical" else 1e-13
    for root in reference:
        assert np.min(np.abs(poles - root)) <= tolerance * abs(root)


@pytest.mark.parametrize(
    ("k1", "k2"),
    [(-1e6, 1e-6), (-3.0, 2.0), (-1.0, 4.0), (0.0, 4.0), (5.0, 0.0), (2.0, -3.0), (-2.0, -3.0)],
)
def test_poles_of_unstable_and_marginal_gains(k1, k2):
    poles = observer_poles(k1, k2)
    for root in _mp_roots(k1, k2):
        assert np.min(np.abs(poles - root)) <= 1e-13 * max(abs(root), 1e-300)


def test_double_pole_at_critical_damping_is_exact():
    # k1² = 4k2 exactly: s² + 20 s + 100 = (s + 10)².
    np.testing.assert_array_equal(observer_poles(20.0, 100.0), [-10.0 + 0j, -10.0 + 0j])
    np.testing.assert_array_equal(observer_poles(0.0, 0.0), [0j, 0j])


def test_poles_and_damping_match_python_control():
    rng = np.random.default_rng(4)
    k1 = 10 ** rng.uniform(-1, 2, 20)
    k2 = 10 ** rng.uniform(-1, 3, 20)
    metrics = evaluate_gains(k1, k2)
    for index in range(k1.size):
        system = control.tf([k2[index]], [1.0, k1[index], k2[index]])
        reference = control.poles(system)
        # np.roots in python-control is √eps-accurate near a double root: compare at 1e-7.
        for root in reference:
            assert np.min(np.abs(metrics.poles[index] - root)) <= 1e-7 * abs(root)
        # control.damp gives |λ| and −Re λ/|λ| per pole: for a complex pair these are ωn and
        # ζ; for real poles |λ1||λ2| = k2 = ωn².
        omega, zeta, _ = control.damp(system, doprint=False)
        if metrics.damping_ratio[index] < 1.0:
            np.testing.assert_allclose(omega, metrics.natural_frequency[index], rtol=1e-12)
            np.testing.assert_allclose(zeta, metrics.damping_ratio[index], rtol=1e-12)
        else:
            np.testing.assert_allclose(
                np.prod(omega), metrics.natural_frequency[index] ** 2, rtol=1e-12
            )


def test_stability_classes():
    k1 = np.array([1.0, 0.0, 0.0, 1.0, -1.0, 1.0, 0.0])
    k2 = np.array([1.0, 1.0, 0.0, 0.0, 1.0, -1.0, -1.0])
    expected = ["stable", "marginal", "marginal", "marginal", "unstable", "unstable", "unstable"]
    assert stability_class(k1, k2).tolist() == expected


def test_bandwidth_matches_python_control_bandwidth():
    # control.bandwidth bisects |G(jω)| = |G(0)|·10^(−3/20) with xtol 2e-12 (python-control 0.10).
    rng = np.random.default_rng(7)
    k1 = 10 ** rng.uniform(-0.5, 2.5, 40)
    k2 = 10 ** rng.uniform(-0.5, 3.5, 40)
    bandwidth = evaluate_gains(k1, k2).bandwidth
    reference = [
        control.bandwidth(control.tf([b], [1.0, a, b])) for a, b in zip(k1, k2, strict=True)
    ]
    np.testing.assert_allclose(bandwidth, reference, rtol=1e-9)


@pytest.mark.parametrize("name", list(CASES))
def test_bandwidths_solve_their_definition_in_mpmath(name):
    k1, k2 = CASES[name]
    metrics = evaluate_gains(k1, k2)
    level = mpmath.mpf(10) ** (mpmath.mpf(-3) / 20)

    def tracking(omega):
        s = 1j * omega
        return abs(mpmath.mpf(k2) / (s * s + k1 * s + k2))

    def rejection(omega):
        s = 1j * omega
        return abs(s * (s + k1) / (s * s + k1 * s + k2))

    for function, value in (
        (tracking, metrics.bandwidth),
        (rejection, metrics.rejection_bandwidth),
    ):
        omega = float(value)
        # Solve for the ratio r = ω/ω_computed, which is 1 when the closed form is right.
        ratio = mpmath.findroot(lambda r, f=function, w=omega: f(w * r) - level, (0.999, 1.001))
        np.testing.assert_allclose(float(ratio), 1.0, rtol=1e-12)


def test_rejection_bandwidth_is_the_first_crossing_from_below():
    for k1, k2 in [(10.0, 100.0), (0.2, 100.0), (50.0, 100.0)]:
        crossing = float(rejection_bandwidth(k1, k2))
        system = control.tf([1.0, k1, 0.0], [1.0, k1, k2])
        below = np.geomspace(crossing * 1e-4, crossing * (1 - 1e-9), 2000)
        response = control.frequency_response(system, below)
        assert np.all(np.abs(response.magnitude) < LEVEL)
        np.testing.assert_allclose(np.abs(system(1j * crossing)), LEVEL, rtol=1e-12)


@pytest.mark.parametrize("name", ["paper", "light", "overdamped", "critical"])
def test_noise_peak_matches_a_dense_frequency_grid(name):
    k1, k2 = CASES[name]
    metrics = evaluate_gains(k1, k2)
    system = control.tf([k2, 0.0], [1.0, k1, k2])
    centre = math.sqrt(k2)
    omega = centre * np.geomspace(1e-3, 1e3, 200_001)
    magnitude = np.abs(control.frequency_response(system, omega).magnitude).ravel()
    # The grid maximum approaches the true peak from below (a smooth maximum, grid ratio 1e-4).
    peak = magnitude.max()
    assert peak <= float(metrics.noise_peak_gain) * (1 + 1e-12)
    np.testing.assert_allclose(peak, metrics.noise_peak_gain, rtol=1e-6)
    np.testing.assert_allclose(omega[magnitude.argmax()], metrics.noise_peak_frequency, rtol=1e-3)


def test_ramp_error_is_the_dc_gain_of_zeta_to_e():
    # A ramp d = a t is a step ζ = a: e(∞) = a·(ζ → e)(0) = a k1/k2 (final-value theorem).
    for k1, k2 in [(10.0, 100.0), (1e-3, 7.0), (300.0, 2.0)]:
        reference = control.dcgain(control.tf([1.0, k1], [1.0, k1, k2]))
        np.testing.assert_allclose(evaluate_gains(k1, k2).ramp_error, reference, rtol=1e-14)


@pytest.mark.parametrize("name", ["paper", "light", "overdamped", "critical"])
def test_noise_variance_solves_the_lyapunov_equation(name):
    k1, k2 = CASES[name]
    system = control.ss(control.tf([k2, 0.0], [1.0, k1, k2]))
    covariance = control.lyap(system.A, system.B @ system.B.T)
    residual = system.A @ covariance + covariance @ system.A.T + system.B @ system.B.T
    assert np.max(np.abs(residual)) <= 1e-9 * np.max(np.abs(covariance))
    variance = (system.C @ covariance @ system.C.T)[0, 0]
    metrics = evaluate_gains(k1, k2)
    np.testing.assert_allclose(metrics.noise_variance, variance, rtol=1e-8)
    # The same number is the squared H2 norm of n → d̂.
    np.testing.assert_allclose(metrics.noise_variance, control.norm(system, p=2) ** 2, rtol=1e-8)


def _error_response(k1: float, k2: float, time: float, initial) -> np.ndarray:
    A = np.array([[-k1, 1.0], [-k2, 0.0]])  # docs/theory.md §2, per axis, x = (η, e)
    return scipy.linalg.expm(A * time) @ np.asarray(initial, dtype=float)


DAMPING_FOR_TIME_DOMAIN = [0.01, 0.2, 0.5, 0.7, 0.99, 1 - 1e-5, 1.0, 1 + 1e-5, 1.0001, 1.5, 10.0]


@pytest.mark.parametrize("damping", DAMPING_FOR_TIME_DOMAIN, ids=lambda value: f"zeta={value:g}")
def test_settling_time_is_the_last_two_percent_crossing(damping):
    omega_n = 3.0
    k1, k2 = 2.0 * damping * omega_n, omega_n**2
    settle = float(settling_time(k1, k2))
    # A unit step in d is e(0) = 1, η(0) = 0 (e = d − d̂ jumps with d).
    error = _error_response(k1, k2, settle, [0.0, 1.0])[1]
    np.testing.assert_allclose(abs(error), 0.02, rtol=1e-10)
    later = np.linspace(settle, settle + 40.0 / (min(damping, 1.0) * omega_n), 20_001)[1:]
    step = scipy.linalg.expm(np.array([[-k1, 1.0], [-k2, 0.0]]) * (later[1] - later[0]))
    state = _error_response(k1, k2, later[0], [0.0, 1.0])
    largest = 0.0
    for _ in later:
        largest = max(largest, abs(state[1]))
        state = step @ state
    assert largest <= 0.02 * (1 + 1e-9)


def test_settling_time_agrees_with_python_control_step_info():
    for k1, k2 in [(10.0, 100.0), (2.0, 1.0), (1.0, 100.0), (50.0, 100.0)]:
        settle = float(settling_time(k1, k2))
        grid = np.linspace(0.0, 3.0 * settle, 30_001)
        info = control.step_info(control.tf([k2], [1.0, k1, k2]), grid, SettlingTimeThreshold=0.02)
        np.testing.assert_allclose(info["SettlingTime"], settle, atol=2 * (grid[1] - grid[0]))


def test_settling_time_closed_forms_at_and_beyond_critical_damping():
    # ζ = 1: (1 + u)e^{−u} = 0.02 ⇒ u = −1 − W₋₁(−0.02/e) (Lambert W, scipy.special).
    critical = -1.0 - scipy.special.lambertw(-0.02 / math.e, -1).real
    np.testing.assert_allclose(settling_time(20.0, 100.0), critical / 10.0, rtol=1e-14)
    # Very overdamped: e ≈ e^{−at}(1 + a/b) — check against mpmath's exact two-exponential form.
    for k1, k2 in [(1e6, 1e-6), (2e3, 1.0)]:
        settle = mpmath.mpf(float(settling_time(k1, k2)))
        root = mpmath.sqrt(mpmath.mpf(k1) ** 2 - 4 * mpmath.mpf(k2))
        fast, slow = (-k1 - root) / 2, (-k1 + root) / 2
        error = (
            (slow + k1) * mpmath.exp(slow * settle) - (fast + k1) * mpmath.exp(fast * settle)
        ) / (slow - fast)
        np.testing.assert_allclose(float(error), 0.02, rtol=1e-13)


@pytest.mark.parametrize("damping", DAMPING_FOR_TIME_DOMAIN, ids=lambda value: f"zeta={value:g}")
def test_dhat_peaking_is_the_maximum_of_the_initial_response(damping):
    omega_n = 2.0
    k1, k2 = 2.0 * damping * omega_n, omega_n**2
    peak, peak_time = (float(value) for value in dhat_peaking(k1, k2))
    # d ≡ 0 ⇒ d̂ = −e; initial state η(0) = 1, e(0) = 0.
    system = control.ss([[-k1, 1.0], [-k2, 0.0]], [[0.0], [0.0]], [[0.0, -1.0]], [[0.0]])
    grid = np.linspace(0.0, 5.0 * peak_time, 5_001)
    response = control.initial_response(system, grid, X0=[1.0, 0.0])
    outputs = np.asarray(response.outputs).ravel()
    index = int(np.argmax(np.abs(outputs)))
    np.testing.assert_allclose(grid[index], peak_time, atol=2 * (grid[1] - grid[0]))
    refined = scipy.optimize.minimize_scalar(
        lambda t: -abs(_error_response(k1, k2, t, [1.0, 0.0])[1]),
        bracket=(grid[index - 1], grid[index], grid[index + 1]),
        tol=1e-12,
    )
    np.testing.assert_allclose(peak, -refined.fun, rtol=1e-12)
    np.testing.assert_allclose(peak_time, refined.x, rtol=1e-6)


def test_euler_limit_closed_forms():
    metrics = evaluate_gains([10.0, 50.0, -1.0, 0.0], [100.0, 100.0, 1.0, 4.0])
    fast = 25.0 + math.sqrt(525.0)  # −25 ± √(625 − 100)
    np.testing.assert_allclose(
        metrics.euler_stability_limit, [0.1, 2.0 / fast, 0.0, 0.0], rtol=1e-14
    )


def test_unstable_gains_give_nan_metrics_and_none_in_json():
    metrics = evaluate_gains([-1.0, 0.0, 3.0], [4.0, 1.0, -2.0])
    assert not metrics.stable.any()
    for name in ("bandwidth", "ramp_error", "noise_peak_gain", "settling_time", "dhat_peaking"):
        assert np.isnan(getattr(metrics, name)).all(), name
    np.testing.assert_allclose(metrics.damping_ratio[:2], [-0.25, 0.0], atol=1e-15)
    data = metrics.to_dict()
    assert data["bandwidth"] == [None, None, None]
    json.dumps(data, allow_nan=False)


def test_wide_gain_range_stays_finite_and_vectorised_equals_scalar():
    rng = np.random.default_rng(11)
    k1 = 10 ** rng.uniform(-6, 6, (40, 50))
    k2 = 10 ** rng.uniform(-6, 6, (40, 50))
    metrics = evaluate_gains(k1, k2)
    assert metrics.shape == (40, 50)
    for name in metrics.scalar_names():
        assert np.all(np.isfinite(getattr(metrics, name))), name
    for i, j in [(0, 0), (7, 31), (39, 49)]:
        single = evaluate_gains(k1[i, j], k2[i, j])
        for name in metrics.scalar_names():
            np.testing.assert_allclose(
                getattr(single, name), getattr(metrics, name)[i, j], rtol=1e-15
            )


def test_arrays_are_read_only():
    metrics = evaluate_gains([1.0, 2.0], [3.0, 4.0])
    with pytest.raises(ValueError, match="read-only"):
        metrics.bandwidth[0] = 0.0


def test_bandwidth_level_is_minus_three_decibels():
    np.testing.assert_allclose(10 * math.log10(BANDWIDTH_LEVEL), -3.0, rtol=1e-15)
