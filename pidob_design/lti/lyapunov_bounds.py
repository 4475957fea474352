"""Quadratic Lyapunov and invariant-ellipsoid bounds for ẋ = A x + B u with |u| ≤ b.

Two guaranteed ultimate bounds of a stable single-input system, used for the observer error
dynamics (paper eq. 4, docs/theory.md §7) and for the backstepping error dynamics (§8):

- the textbook quadratic Lyapunov bound: with AᵀP + PA = −Q, V = xᵀPx decreases whenever
  ‖x‖ > r = 2‖PB‖b/λmin(Q), so x ends up in the smallest level set containing that ball,
  ‖x‖ ≤ r·√cond(P);
- the invariant ellipsoid: for 0 < a < 2 min|Re λ(A)| the solution X of
  (A + a/2 I)X + X(A + a/2 I)ᵀ + BBᵀ/a = 0 makes V = xᵀX⁻¹x satisfy V̇ ≤ −a(V − b²), so
  the ellipsoid V ≤ b² is invariant and attracts every trajectory; |c x| ≤ b√(c X cᵀ) on it.
  The decay rate a is chosen by a one-dimensional search that minimises the bound.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike, NDArray

from pidob_design.lazy import lazy_import

scipy_optimize = lazy_import("scipy.optimize")

__all__ = [
    "InvariantEllipsoid",
    "QuadraticLyapunovBound",
    "ellipsoid_shape",
    "invariant_ellipsoid",
    "quadratic_lyapunov_bound",
]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class QuadraticLyapunovBound:
    """The textbook quadratic Lyapunov ultimate bound per unit input bound.

    Attributes
    ----------
    Q : ndarray
        The positive-definite right-hand side used, AᵀP + PA = −Q.
    P : ndarray
        The Lyapunov matrix (NaN-filled when A is not Hurwitz).
    level_radius : float
        r = 2‖PB‖/λmin(Q): V̇ < 0 outside the ball ‖x‖ > r·b.
    condition_number : float
        cond(P) = λmax(P)/λmin(P).
    state_gain : float
        Ultimate bound ‖x‖ ≤ state_gain·b with state_gain = r·√cond(P); ∞ if A is not Hurwitz.
    residual : float
        ‖AᵀP + PA + Q‖_F/‖Q‖_F of the Lyapunov solve.
    """

    Q: FloatArray
    P: FloatArray
    level_radius: float
    condition_number: float
    state_gain: float
    residual: float


@dataclass(frozen=True)
class InvariantEllipsoid:
    """An attracting invariant ellipsoid {x : xᵀX⁻¹x ≤ b²} per unit input bound.

    Attributes
    ----------
    decay : float
        The rate a in 1/s: V = xᵀX⁻¹x satisfies V̇ ≤ −a(V − b²).
    shape : ndarray
        X, the ellipsoid per unit input bound squared.
    gain : float
        The minimised bound per unit b on the chosen output: √(c X cᵀ) for a row c, or
        √λmax(X) for the Euclidean norm of x; ∞ if A is not Hurwitz.
    residual : float
        Relative Frobenius residual of the Lyapunov equation at ``decay``.
    """

    decay: float
    shape: FloatArray
    gain: float
    residual: float

    def output_gain(self, row: ArrayLike) -> float:
        """Return √(c X cᵀ): the bound per unit b on c x for this ellipsoid."""
        row = np.asarray(row, dtype=float).reshape(-1)
        return float(np.sqrt(max(row @ self.shape @ row, 0.0)))

    def level(self, state: ArrayLike) -> float:
        """Return V = xᵀX⁻¹x at ``state`` (per unit b², compare with b²)."""
        state = np.asarray(state, dtype=float).reshape(-1)
        return float(state @ np.linalg.solve(self.shape, state))


def _hurwitz_margin(A: FloatArray) -> float:
    """Return min |Re λ| if A is Hurwitz, else 0."""
    largest = float(np.max(np.linalg.eigvals(A).real))
    return -largest if largest < 0.0 else 0.0


def quadratic_lyapunov_bound(
    A: ArrayLike, B: ArrayLike, Q: ArrayLike | None = None
) -> QuadraticLyapunovBound:
    """Return the textbook quadratic Lyapunov ultimate bound of ẋ = A x + B u, |u| ≤ 1.

    V = xᵀPx with AᵀP + PA = −Q gives V̇ ≤ −λmin(Q)‖x‖² + 2‖PB‖‖x‖|u| < 0 for
    ‖x‖ > r = 2‖PB‖/λmin(Q); the trajectory ends in the level set of V through that ball,
    where ‖x‖ ≤ r √(λmax(P)/λmin(P)). This is the argument in the style of the paper's
    proof; it is conservative (for the observer with k1 = 10, k2 = 100 and Q = I it gives
    10.25 per unit bζ against the exact 0.1713, docs/theory.md §7).

    Parameters
    ----------
    A : array_like, shape (n, n)
        State matrix.
    B : array_like, shape (n,) or (n, 1)
        Input vector.
    Q : array_like, shape (n, n), optional
        Symmetric positive-definite weight; the identity by default.

    Returns
    -------
    QuadraticLyapunovBound
        With ``state_gain`` = ∞ if A is not Hurwitz.
    """
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float).reshape(-1, 1)
    Q = np.eye(A.shape[0]) if Q is None else np.asarray(Q, dtype=float)
    if _hurwitz_margin(A) <= 0.0:
        nan = np.full_like(A, np.nan)
        return QuadraticLyapunovBound(Q, nan, np.inf, np.inf, np.inf, np.nan)
    P = scipy.linalg.solve_continuous_lyapunov(A.T, -Q)
    P = 0.5 * (P + P.T)
    residual = float(np.linalg.norm(A.T @ P + P @ A + Q) / np.linalg.norm(Q))
    eigenvalues_P = np.linalg.eigvalsh(P)
    level_radius = float(2.0 * np.linalg.norm(P @ B) / np.min(np.linalg.eigvalsh(Q)))
    condition = float(eigenvalues_P[-1] / eigenvalues_P[0])
    return QuadraticLyapunovBound(
        Q=Q,
        P=P,
        level_radius=level_radius,
        condition_number=condition,
        state_gain=level_radius * float(np.sqrt(condition)),
        residual=residual,
    )


def ellipsoid_shape(A: ArrayLike, B: ArrayLike, decay: float) -> tuple[FloatArray, float]:
    """Solve (A + a/2 I)X + X(A + a/2 I)ᵀ + BBᵀ/a = 0 for X; return X and its residual.

    Parameters
    ----------
    A : array_like, shape (n, n)
        Hurwitz state matrix.
    B : array_like, shape (n,) or (n, 1)
        Input vector.
    decay : float
        a in (0, 2 min|Re λ(A)|), 1/s.

    Returns
    -------
    shape : ndarray, shape (n, n)
        X (symmetric positive definite inside the admissible range of a).
    residual : float
        Relative Frobenius residual ‖(A + a/2)X + X(A + a/2)ᵀ + BBᵀ/a‖/‖BBᵀ/a‖.
    """
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float).reshape(-1, 1)
    shifted = A + 0.5 * decay * np.eye(A.shape[0])
    right = B @ B.T / decay
    X = scipy.linalg.solve_continuous_lyapunov(shifted, -right)
    X = 0.5 * (X + X.T)
    residual = float(np.linalg.norm(shifted @ X + X @ shifted.T + right) / np.linalg.norm(right))
    return X, residual


def invariant_ellipsoid(
    A: ArrayLike, B: ArrayLike, output: ArrayLike | None = None, *, grid: int = 48
) -> InvariantEllipsoid:
    """Return the invariant ellipsoid whose bound on ``output`` is smallest.

    Minimises √(c X(a) cᵀ) (or √λmax X(a) when ``output`` is None) over
    0 < a < 2 min|Re λ(A)|: a coarse grid brackets the minimum and bounded Brent
    minimisation (:func:`scipy.optimize.minimize_scalar`) refines it. Each point is one
    Lyapunov solve (:func:`scipy.linalg.solve_continuous_lyapunov`); the residual of the
    final solve is returned.

    Parameters
    ----------
    A : array_like, shape (n, n)
        State matrix.
    B : array_like, shape (n,) or (n, 1)
        Input vector.
    output : array_like, shape (n,), optional
        Row c of the bounded output; None bounds the Euclidean norm of x.
    grid : int
        Size of the bracketing grid in a.

    Returns
    -------
    InvariantEllipsoid
        With ``gain`` = ∞ (and NaN shape) if A is not Hurwitz.
    """
    A = np.asarray(A, dtype=float)
    margin = _hurwitz_margin(A)
    if margin <= 0.0:
        return InvariantEllipsoid(np.nan, np.full_like(A, np.nan), np.inf, np.nan)
    row = None if output is None else np.asarray(output, dtype=float).reshape(-1)

    def objective(decay: float) -> float:
        X, _ = ellipsoid_shape(A, B, decay)
        value = float(np.linalg.eigvalsh(X)[-1]) if row is None else float(row @ X @ row)
        return value if np.isfinite(value) and value > 0.0 else np.inf

    upper = 2.0 * margin
    candidates = upper * (np.arange(1, grid) / grid)
    values = np.array([objective(a) for a in candidates])
    best = int(np.argmin(values))
    low = candidates[best - 1] if best > 0 else upper * 1e-9
    high = candidates[best + 1] if best + 1 < candidates.size else upper * (1.0 - 1e-9)
    refined = scipy_optimize.minimize_scalar(
        objective, bounds=(low, high), method="bounded", options={"xatol": 1e-10 * upper}
    )
    decay = float(refined.x) if refined.fun <= values[best] else float(candidates[best])
    X, residual = ellipsoid_shape(A, B, decay)
    value = float(np.linalg.eigvalsh(X)[-1]) if row is None else float(row @ X @ row)
    return InvariantEllipsoid(decay=decay, shape=X, gain=float(np.sqrt(value)), residual=residual)
