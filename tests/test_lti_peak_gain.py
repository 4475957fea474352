"""Exact L1 norms of impulse responses against independent quadrature and mpmath.

References: mpmath.quad at 30 digits over the lobes between zeros located with
mpmath.findroot (the impulse responses are written out independently here, from the partial
fractions of the transfer functions of docs/theory.md §4 and §8); scipy.integrate.quad at
epsabs 1e-14 on the same lobes; docs/theory.md §7 (‖h‖₁ ≈ 0.1713 for k1 = 10, k2 = 100) and §8
(1/15 for the roll gains α1 = 5, α2 = 8).
"""

from __future__ import annotations

import itertools

import mpmath
import numpy as np
import pytest
import scipy.linalg
from scipy.integrate import quad

from pidob_design.lti.peak_gain import (
    backstepping_l1_norm,
    backstepping_z2_l1_norm,
    damped_sinusoid_l1_norm,
    euclidean_peak_gain_2d,
    exponential_2d,
    free_response_peak,
    zeta_to_error_l1_norm,
    zeta_to_rate_error_l1_norm,
)
from pidob_design.symbolic import bridge
from tests.references import impulse_response_l1_norm, l1_norm_of_transfer

mpmath.mp.dps = 30

# (k1, k2) by damping ratio ζ = k1/(2√k2) with ω_n = √k2 = 10 rad/s except where noted.
GAINS = {
    "zeta-0.05": (1.0, 100.0),
    "zeta-0.3": (6.0, 100.0),
    "paper-zeta-0.5": (10.0, 100.0),
    "zeta-0.9": (18.0, 100.0),
    "zeta-0.999": (19.98, 100.0),
    "critical": (20.0, 100.0),
    "zeta-1.001": (20.02, 100.0),
    "overdamped-3": (60.0, 100.0),
    "fast-zeta-0.7": (140.0, 1e4),
}


def _mp_lobe_l1(response, zeros, tail_end) -> mpmath.mpf:
    """∫|h| as the sum of |∫h| over the lobes [0, z1], [z1, z2], …, [z_last, tail_end]."""
    points = [mpmath.mpf(0), *zeros, tail_end]
    return sum(abs(mpmath.quad(response, [a, b])) for a, b in itertools.pairwise(points))


def _mp_zeta_to_error_l1(k1: float, k2: float, field: str = "e") -> mpmath.mpf:
    """mpmath reference of ‖h‖₁ for ζ → e (field "e") or ζ → η (field "eta")."""
    k1, k2 = mpmath.mpf(k1), mpmath.mpf(k2)
    disc = k1**2 - 4 * k2
    sigma = k1 / 2
    if disc < 0:
        omega = mpmath.sqrt(-disc) / 2
        if field == "e":

            def response(t):
                return mpmath.exp(-sigma * t) * (
                    mpmath.cos(omega * t) + sigma / omega * mpmath.sin(omega * t)
                )
        else:

            def response(t):
                return mpmath.exp(-sigma * t) * mpmath.sin(omega * t) / omega

        horizon = 75 / sigma
        zeros = []
        # zeros are π/ω apart; locate each from a sign change on a grid, then refine
        grid = mpmath.linspace(
            mpmath.mpf("1e-12"), horizon, int(horizon * omega / mpmath.pi * 4) + 2
        )
        values = [response(t) for t in grid]
        for (a, fa), (b, fb) in itertools.pairwise(zip(grid, values, strict=True)):
            if fa * fb < 0:
                zeros.append(mpmath.findroot(response, (a, b), solver="anderson"))
        return _mp_lobe_l1(response, zeros, mpmath.inf)
    if disc == 0:
        lam = sigma
        if field == "e":
            return mpmath.quad(lambda t: abs((1 + lam * t) * mpmath.exp(-lam * t)), [0, mpmath.inf])
        return mpmath.quad(lambda t: abs(t * mpmath.exp(-lam * t)), [0, mpmath.inf])
    root = mpmath.sqrt(disc) / 2
    slow, fast = sigma - root, sigma + root
    if field == "e":

        def response(t):
            return (fast * mpmath.exp(-slow * t) - slow * mpmath.exp(-fast * t)) / (fast - slow)
    else:

        def response(t):
            return (mpmath.exp(-slow * t) - mpmath.exp(-fast * t)) / (fast - slow)

    return mpmath.quad(lambda t: abs(response(t)), [0, 1 / fast, 1 / slow, mpmath.inf])


SLOW_GAINS = {"zeta-0.05"}  # many lobes: the mpmath reference takes seconds
GAIN_CASES = [
    pytest.param(value, id=key, marks=[pytest.mark.slow] if key in SLOW_GAINS else [])
    for key, value in GAINS.items()
]


@pytest.mark.parametrize("gains", GAIN_CASES)
def test_zeta_to_error_matches_mpmath_lobe_quadrature(gains: tuple[float, float]) -> None:
    reference = float(_mp_zeta_to_error_l1(*gains, field="e"))
    assert float(zeta_to_error_l1_norm(*gains)) == pytest.approx(reference, rel=1e-12, abs=0)


@pytest.mark.parametrize("gains", GAIN_CASES)
def test_zeta_to_rate_error_matches_mpmath_lobe_quadrature(gains: tuple[float, float]) -> None:
    reference = float(_mp_zeta_to_error_l1(*gains, field="eta"))
    assert float(zeta_to_rate_error_l1_norm(*gains)) == pytest.approx(reference, rel=1e-12, abs=0)


def test_paper_gains_match_closed_form_and_scipy_quad() -> None:
    # docs/theory.md §7: ‖h‖₁ ≈ 0.1713 for k1 = 10, k2 = 100.
    sigma, omega = 5.0, np.sqrt(75.0)

    def response(t: float) -> float:
        return np.exp(-sigma * t) * (np.cos(omega * t) + sigma / omega * np.sin(omega * t))

    # zeros of cos(ωt − φ), φ = atan(σ/ω), at ωt = φ + π/2 + nπ
    zeros = (np.arctan(sigma / omega) + np.pi / 2 + np.pi * np.arange(40)) / omega
    points = np.concatenate([[0.0], zeros])
    lobes = [
        quad(response, a, b, epsabs=1e-15, epsrel=1e-13)[0] for a, b in itertools.pairwise(points)
    ]
    tail = quad(response, points[-1], np.inf, epsabs=1e-15)[0]
    reference = float(np.sum(np.abs(lobes)) + abs(tail))
    value = float(zeta_to_error_l1_norm(10.0, 100.0))
    assert value == pytest.approx(reference, rel=1e-11, abs=0)
    assert value == pytest.approx(0.1713, rel=0, abs=5e-5)


def test_vectorised_over_large_arrays_and_broadcasting() -> None:
    rng = np.random.default_rng(5)
    k1 = rng.uniform(0.2, 80.0, 100_000)
    k2 = rng.uniform(1.0, 2000.0, 100_000)
    values = zeta_to_error_l1_norm(k1, k2)
    assert values.shape == k1.shape
    assert np.all(np.isfinite(values))
    # the worst case is never below the DC gain k1/k2 (a constant input attains it)
    assert np.all(values >= k1 / k2 * (1 - 1e-14))
    for index in rng.choice(k1.size, 3, replace=False):
        A, B = bridge.observer_error_matrices(k1[index], k2[index])
        reference = impulse_response_l1_norm(A, B, np.array([0.0, 1.0]))
        assert values[index] == pytest.approx(reference, rel=1e-9, abs=0)
    grid = zeta_to_error_l1_norm(np.array([[5.0], [10.0]]), np.array([50.0, 100.0, 200.0]))
    assert grid.shape == (2, 3)
    assert grid[1, 1] == pytest.approx(float(zeta_to_error_l1_norm(10.0, 100.0)), rel=1e-15, abs=0)


def test_continuous_and_cancellation_free_at_critical_damping() -> None:
    # k1/k2 is exact for ζ ≥ 1 (h ≥ 0); the underdamped correction vanishes as ζ → 1⁻.
    k2 = 100.0
    k1 = 20.0 * (1.0 + np.array([-1e-6, -1e-9, -1e-13, 0.0, 1e-13, 1e-9]))
    values = zeta_to_error_l1_norm(k1, k2)
    np.testing.assert_allclose(values, k1 / k2, rtol=1e-12, atol=0)
    assert np.all(np.diff(values) >= 0)


def test_unstable_gains_are_infinite_and_nan_propagates() -> None:
    values = zeta_to_error_l1_norm([-1.0, 0.0, 10.0, 10.0, np.nan], [100.0, 100.0, 0.0, -5.0, 1.0])
    assert np.all(np.isinf(values[:4]))
    assert np.isnan(values[4])
    assert np.all(np.isinf(zeta_to_rate_error_l1_norm([0.0, 1.0], [1.0, -1.0])))


@pytest.mark.parametrize(
    "alphas",
    [(5.0, 8.0), (4.0, 6.0), (3.0, 6.0), (0.7, 9.1)],
    ids=["roll-pitch", "yaw", "repeated-pole", "slow-fast"],
)
def test_backstepping_norms_match_quadrature(alphas: tuple[float, float]) -> None:
    a, b = alphas[0], alphas[1] - alphas[0]
    if a == b:

        def response(t: float) -> float:
            return -t * np.exp(-a * t)
    else:

        def response(t: float) -> float:
            return -(np.exp(-a * t) - np.exp(-b * t)) / (b - a)

    reference = quad(lambda t: abs(response(t)), 0, np.inf, epsabs=1e-14, epsrel=1e-12)[0]
    assert float(backstepping_l1_norm(*alphas)) == pytest.approx(reference, rel=1e-10, abs=0)
    # the symbolic bridge derives the same closed form (docs/theory.md §8)
    assert float(backstepping_l1_norm(*alphas)) == pytest.approx(
        float(bridge.backstepping_l1_norm(*alphas)), rel=1e-14, abs=0
    )
    z2_reference = quad(lambda t: np.exp(-b * t), 0, np.inf, epsabs=1e-14)[0]
    assert float(backstepping_z2_l1_norm(*alphas)) == pytest.approx(z2_reference, rel=1e-10, abs=0)


def test_backstepping_roll_value_and_unstable_flag() -> None:
    # docs/theory.md §8: ‖e → z1‖₁ = 1/(α1(α2 − α1)) = 1/15 for roll.
    assert float(backstepping_l1_norm(5.0, 8.0)) == pytest.approx(1 / 15, rel=1e-15, abs=0)
    assert np.all(np.isinf(backstepping_l1_norm([5.0, 5.0, -1.0], [5.0, 4.0, 3.0])))
    assert np.all(np.isinf(backstepping_z2_l1_norm([5.0, 0.0], [4.0, 3.0])))


@pytest.mark.parametrize("name", ["zeta_to_e", "d_to_dhat"])
def test_generic_transfer_norm_agrees_with_bridge_coefficients(name: str) -> None:
    numerator, denominator = bridge.transfer_function_coefficients(name, 10.0, 100.0)
    value = l1_norm_of_transfer(numerator, denominator)
    if name == "zeta_to_e":
        assert value == pytest.approx(float(zeta_to_error_l1_norm(10.0, 100.0)), rel=1e-10, abs=0)
    else:
        # d → d̂ = k2 · (ζ → η) up to the integrator: its impulse response is k2 h_η
        assert value == pytest.approx(100 * float(zeta_to_rate_error_l1_norm(10, 100)), rel=1e-10)


def test_generic_norm_third_order_against_mpmath() -> None:
    # (s + 2)/((s + 1)(s² + 0.8 s + 16)): oscillatory with a slow real mode.
    numerator = [1.0, 2.0]
    denominator = np.polymul([1.0, 1.0], [1.0, 0.8, 16.0])
    poles = np.roots(denominator)
    residues = [np.polyval(numerator, p) / np.polyval(np.polyder(denominator), p) for p in poles]

    def response(t):
        return sum(
            mpmath.re(complex(r) * mpmath.exp(complex(p) * t))
            for r, p in zip(residues, poles, strict=True)
        )

    grid = np.linspace(1e-9, 60.0, 1_200)
    values = np.array([float(response(t)) for t in grid])
    brackets = np.flatnonzero(values[:-1] * values[1:] < 0)
    zeros = [mpmath.findroot(response, (grid[i], grid[i + 1]), solver="anderson") for i in brackets]
    reference = float(_mp_lobe_l1(response, zeros, mpmath.inf))
    assert l1_norm_of_transfer(numerator, denominator) == pytest.approx(reference, rel=1e-9, abs=0)
    with pytest.raises(ValueError, match="strictly proper"):
        l1_norm_of_transfer([1.0, 0.0], [1.0, 1.0])


def test_damped_sinusoid_special_cases() -> None:
    # sin: lobes from t = 0, coth(σπ/(2ω))/(σ² + ω²) · ω
    sigma, omega = 0.3, 2.0
    expected = omega / (sigma**2 + omega**2) / np.tanh(sigma * np.pi / (2 * omega))
    assert float(damped_sinusoid_l1_norm(sigma, omega, 0.0, 1.0)) == pytest.approx(
        expected, rel=1e-13
    )
    # a negative weight only flips the sign
    assert float(damped_sinusoid_l1_norm(sigma, omega, -1.0, -0.4)) == pytest.approx(
        float(damped_sinusoid_l1_norm(sigma, omega, 1.0, 0.4)), rel=1e-14
    )
    assert float(damped_sinusoid_l1_norm(sigma, omega, 0.0, 0.0)) == 0.0
    assert np.isinf(damped_sinusoid_l1_norm(0.0, omega, 1.0, 0.0))


@pytest.mark.parametrize("gains", [(10.0, 100.0), (30.0, 100.0)], ids=["paper", "overdamped"])
def test_euclidean_peak_gain_is_the_maximum_over_directions(gains: tuple[float, float]) -> None:
    A, B = bridge.observer_error_matrices(*gains)
    value = euclidean_peak_gain_2d(A, B)
    angles = np.linspace(0.0, np.pi, 25, endpoint=False)
    rows = np.stack([np.cos(angles), np.sin(angles)], axis=-1)
    brute = impulse_response_l1_norm(A, B, rows)
    assert value >= np.max(brute) * (1 - 1e-12)
    assert value <= np.max(brute) * (1 + 2e-2)
    # it dominates the component norms (c = e_η, e_e)
    assert value >= float(zeta_to_error_l1_norm(*gains)) * (1 - 1e-12)
    assert value >= float(zeta_to_rate_error_l1_norm(*gains)) * (1 - 1e-12)


def _random_stable_matrices(seed: int) -> dict[str, np.ndarray]:
    """Observer matrices at seeded random ωn, ζ (ζ = 1 and ζ = 0.01 included) and two others."""
    rng = np.random.default_rng(seed)
    matrices = {}
    for natural, damping in zip(
        10.0 ** rng.uniform(-0.5, 2.5, 8), rng.uniform(0.02, 3.0, 8), strict=True
    ):
        matrices[f"wn={natural:.3g}-zeta={damping:.3g}"] = bridge.observer_error_matrices(
            2.0 * damping * natural, natural**2
        )[0]
    matrices["critical"] = bridge.observer_error_matrices(20.0, 100.0)[0]
    matrices["zeta-0.01"] = bridge.observer_error_matrices(0.2, 100.0)[0]
    matrices["backstepping-repeated"] = np.array([[-3.0, 1.0], [0.0, -3.0]])
    matrices["stiff"] = np.array([[-1.0, 1.0], [0.0, -2000.0]])
    return matrices


STABLE_MATRICES = _random_stable_matrices(seed=5)


@pytest.mark.parametrize("A", STABLE_MATRICES.values(), ids=STABLE_MATRICES.keys())
def test_exponential_2d_matches_scipy_expm(A: np.ndarray) -> None:
    slowest = -np.max(np.linalg.eigvals(A).real)
    times = np.concatenate([[0.0, 1e-9], np.geomspace(1e-4, 40.0, 60) / slowest])
    ours = exponential_2d(A, times)
    for time, value in zip(times, ours, strict=True):
        reference = scipy.linalg.expm(A * time)
        np.testing.assert_allclose(
            value, reference, rtol=0.0, atol=1e-12 * max(1.0, np.abs(reference).max())
        )


def test_exponential_2d_is_continuous_through_the_repeated_root() -> None:
    # ν² = k1²/4 − k2 crosses zero at ζ = 1; the coefficients are even in ν, so no jump.
    times = np.linspace(0.0, 2.0, 41)
    at_critical = exponential_2d(bridge.observer_error_matrices(20.0, 100.0)[0], times)
    for k2 in (100.0 * (1.0 - 1e-12), 100.0 * (1.0 + 1e-12)):
        nearby = exponential_2d(bridge.observer_error_matrices(20.0, k2)[0], times)
        np.testing.assert_allclose(nearby, at_critical, rtol=0.0, atol=1e-10)


@pytest.mark.parametrize("A", STABLE_MATRICES.values(), ids=STABLE_MATRICES.keys())
def test_two_state_free_response_peak_matches_the_generic_path(A: np.ndarray) -> None:
    # The same response through a 3-state block-diagonal system takes the scipy.linalg.expm
    # path; a dense brute-force sampling with scipy.linalg.expm never exceeds the peak.
    initial, row = np.array([0.3, -1.2]), np.array([0.0, 1.0])
    peak = free_response_peak(A, initial, row)
    embedded = np.zeros((3, 3))
    embedded[:2, :2] = A
    embedded[2, 2] = -1.0
    generic = free_response_peak(embedded, [*initial, 0.0], [*row, 0.0])
    assert peak == pytest.approx(generic, rel=1e-12, abs=0.0)
    slowest = -np.max(np.linalg.eigvals(A).real)
    transition = scipy.linalg.expm(A * 3.0 / slowest / 20_000)
    state, brute = initial.copy(), abs(row @ initial)
    for _ in range(20_000):
        state = transition @ state
        brute = max(brute, abs(row @ state))
    assert brute <= peak * (1.0 + 1e-12)
    assert peak <= brute * (1.0 + 2e-3)
