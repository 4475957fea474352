"""The batched invariant-ellipsoid solve and its decay-rate search (docs/theory.md §7, §8).

References: scipy.linalg.solve_continuous_lyapunov (Bartels–Stewart, an independent solver)
at seeded random stable gains; the Lyapunov residual at the optimum; a dense brute-force grid
over the decay rate; mpmath at 50 digits for the paper gains; docs/theory.md §7 for the
paper's ellipsoid bound 0.182929 per unit bζ (k1 = 10, k2 = 100).
"""

from __future__ import annotations

import mpmath
import numpy as np
import pytest
import scipy.linalg

from pidob_design.lti.controller_bounds import backstepping_error_matrices
from pidob_design.lti.lyapunov_bounds import ellipsoid_shape, invariant_ellipsoid
from pidob_design.lti.peak_gain import zeta_to_error_l1_norm
from pidob_design.symbolic.bridge import observer_error_matrices

ERROR_ROW = np.array([0.0, 1.0])
RATE_ROW = np.array([1.0, 0.0])
OUTPUTS = {"error": ERROR_ROW, "rate": RATE_ROW, "norm": None}


def _random_observer_gains(count: int, seed: int) -> list[tuple[float, float]]:
    """Stable (k1, k2) with ωn over 0.3–300 rad/s and ζ over 0.02–3, plus ζ = 1 exactly."""
    rng = np.random.default_rng(seed)
    natural = 10.0 ** rng.uniform(-0.5, 2.5, count)
    damping = rng.uniform(0.02, 3.0, count)
    gains = [(2.0 * z * w, w * w) for z, w in zip(damping, natural, strict=True)]
    return [*gains, (20.0, 100.0), (2.0, 1.0), (0.02, 1.0), (0.2, 100.0)]


OBSERVER_GAINS = _random_observer_gains(12, seed=7)
OBSERVER_IDS = [f"k1={k1:.4g}-k2={k2:.4g}" for k1, k2 in OBSERVER_GAINS]
CONTROLLER_GAINS = {"paper-roll": (5.0, 8.0), "wide": (1.0, 50.0), "close": (3.0, 3.5)}


def _scipy_shape(A: np.ndarray, B: np.ndarray, decay: float) -> np.ndarray:
    shifted = A + 0.5 * decay * np.eye(A.shape[0])
    return scipy.linalg.solve_continuous_lyapunov(shifted, -np.outer(B, B) / decay)


def _scale(A: np.ndarray, X: np.ndarray, B: np.ndarray, decay: float) -> float:
    """‖A + a/2‖·‖X‖ + ‖BBᵀ/a‖: the size of the terms whose sum the residual measures."""
    shifted = A + 0.5 * decay * np.eye(A.shape[0])
    return 2.0 * np.linalg.norm(shifted) * np.linalg.norm(X) + np.linalg.norm(np.outer(B, B))


@pytest.mark.parametrize("gains", OBSERVER_GAINS, ids=OBSERVER_IDS)
@pytest.mark.parametrize("output", OUTPUTS.values(), ids=OUTPUTS.keys())
def test_optimum_solves_the_lyapunov_equation(gains, output) -> None:
    A, B = observer_error_matrices(*gains)
    B = B.reshape(-1)
    ellipsoid = invariant_ellipsoid(A, B, output)
    decay, X = ellipsoid.decay, ellipsoid.shape
    shifted = A + 0.5 * decay * np.eye(2)
    residual = np.linalg.norm(shifted @ X + X @ shifted.T + np.outer(B, B) / decay)
    assert residual <= 1e-12 * _scale(A, X, B, decay)
    assert ellipsoid.residual <= 1e-12 * _scale(A, X, B, decay) / np.linalg.norm(np.outer(B, B))
    np.testing.assert_array_equal(X, X.T)
    assert np.all(np.linalg.eigvalsh(X) > 0.0)


@pytest.mark.parametrize("gains", OBSERVER_GAINS, ids=OBSERVER_IDS)
@pytest.mark.parametrize("output", OUTPUTS.values(), ids=OUTPUTS.keys())
def test_gain_agrees_with_scipy_lyapunov_at_the_same_decay(gains, output) -> None:
    A, B = observer_error_matrices(*gains)
    B = B.reshape(-1)
    ellipsoid = invariant_ellipsoid(A, B, output)
    reference = _scipy_shape(A, B, ellipsoid.decay)
    np.testing.assert_allclose(
        ellipsoid.shape, reference, rtol=1e-12, atol=1e-12 * abs(reference).max()
    )
    if output is None:
        expected = np.sqrt(np.linalg.eigvalsh(reference)[-1])
    else:
        expected = np.sqrt(output @ reference @ output)
    assert ellipsoid.gain == pytest.approx(expected, rel=1e-12, abs=0.0)


@pytest.mark.parametrize("gains", CONTROLLER_GAINS.values(), ids=CONTROLLER_GAINS.keys())
@pytest.mark.parametrize("output", OUTPUTS.values(), ids=OUTPUTS.keys())
def test_backstepping_shapes_agree_with_scipy(gains, output) -> None:
    A, B = backstepping_error_matrices(*gains)
    B = np.asarray(B, dtype=float).reshape(-1)
    ellipsoid = invariant_ellipsoid(A, B, output)
    reference = _scipy_shape(A, B, ellipsoid.decay)
    np.testing.assert_allclose(
        ellipsoid.shape, reference, rtol=1e-12, atol=1e-12 * abs(reference).max()
    )


@pytest.mark.parametrize("gains", OBSERVER_GAINS[:6], ids=OBSERVER_IDS[:6])
@pytest.mark.parametrize("output", OUTPUTS.values(), ids=OUTPUTS.keys())
def test_no_decay_rate_on_a_dense_grid_beats_the_optimum(gains, output) -> None:
    A, B = observer_error_matrices(*gains)
    B = B.reshape(-1)
    ellipsoid = invariant_ellipsoid(A, B, output)
    upper = -2.0 * np.max(np.linalg.eigvals(A).real)
    assert 0.0 < ellipsoid.decay < upper
    values = []
    for decay in np.linspace(1e-4, 1.0 - 1e-4, 2000) * upper:
        X = _scipy_shape(A, B, decay)
        values.append(np.linalg.eigvalsh(X)[-1] if output is None else output @ X @ output)
    assert ellipsoid.gain**2 <= min(values) * (1.0 + 1e-12)


def test_ellipsoid_shape_matches_scipy_over_the_whole_decay_range() -> None:
    A, B = observer_error_matrices(10.0, 100.0)
    B = B.reshape(-1)
    for decay in np.linspace(0.05, 9.95, 25):
        X, residual = ellipsoid_shape(A, B, decay)
        np.testing.assert_allclose(X, _scipy_shape(A, B, decay), rtol=1e-11, atol=0.0)
        assert residual < 1e-13


def test_three_state_system_uses_the_same_solve() -> None:
    # ẋ = Ax + Bu with three real modes: the symmetric basis has six unknowns.
    rng = np.random.default_rng(11)
    basis = rng.normal(size=(3, 3))
    A = basis @ np.diag([-1.0, -2.5, -7.0]) @ np.linalg.inv(basis)
    B = rng.normal(size=3)
    X, residual = ellipsoid_shape(A, B, 1.2)
    np.testing.assert_allclose(X, _scipy_shape(A, B, 1.2), rtol=1e-10, atol=1e-12)
    assert residual < 1e-12
    ellipsoid = invariant_ellipsoid(A, B, [1.0, 0.0, 0.0])
    assert 0.0 < ellipsoid.decay < 2.0 and ellipsoid.residual < 1e-12


def _mpmath_error_gain(k1: float, k2: float, decay: float) -> mpmath.mpf:
    """√X22 from the three scalar equations of (A + a/2)X + X(A + a/2)ᵀ + BBᵀ/a = 0."""
    a = mpmath.mpf(decay)
    shift = a / 2
    # A = [[-k1, 1], [-k2, 0]], B = (0, 1): rows (1,1), (1,2), (2,2) of the equation.
    system = mpmath.matrix(
        [
            [2 * (-k1 + shift), 2, 0],
            [-k2, -k1 + 2 * shift, 1],
            [0, -2 * k2, 2 * shift],
        ]
    )
    solution = mpmath.lu_solve(system, mpmath.matrix([0, 0, -1 / a]))
    return mpmath.sqrt(solution[2])


def test_paper_value_and_high_precision_reference() -> None:
    A, B = observer_error_matrices(10.0, 100.0)
    ellipsoid = invariant_ellipsoid(A, B.reshape(-1), ERROR_ROW)
    assert round(ellipsoid.gain, 6) == 0.182929  # docs/theory.md §7
    # the exact worst case ‖h‖₁ = 0.171314 (docs/theory.md §7) lies below the ellipsoid bound
    assert round(float(zeta_to_error_l1_norm(10.0, 100.0)), 6) == 0.171314
    assert ellipsoid.gain / float(zeta_to_error_l1_norm(10.0, 100.0)) == pytest.approx(
        1.0678, rel=0.0, abs=1e-4
    )
    with mpmath.workdps(50):
        reference = _mpmath_error_gain(10.0, 100.0, ellipsoid.decay)
        # the 50-digit objective on a fine grid of decay rates around ours is nowhere lower
        grid = [ellipsoid.decay * (1.0 + step * 1e-6) for step in range(-20, 21)]
        lowest = min(_mpmath_error_gain(10.0, 100.0, a) for a in grid)
    assert ellipsoid.gain == pytest.approx(float(reference), rel=1e-14, abs=0.0)
    assert ellipsoid.gain <= float(lowest) * (1.0 + 1e-13)


def test_unstable_system_has_infinite_gain() -> None:
    A, B = observer_error_matrices(-1.0, 100.0)
    ellipsoid = invariant_ellipsoid(A, B.reshape(-1), ERROR_ROW)
    assert ellipsoid.gain == np.inf and np.isnan(ellipsoid.decay)
