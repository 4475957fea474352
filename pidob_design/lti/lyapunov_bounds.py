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

from pidob_design.lti.scalar_search import minimize_bounded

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


@dataclass(frozen=True)
class _EllipsoidFamily:
    """X(a) of (A + a/2 I)X + X(A + a/2 I)ᵀ + BBᵀ/a = 0 (docs/theory.md eq. 7.4), many a at once.

    In the basis of symmetric matrices, with y = vech X (the n(n+1)/2 entries on and above
    the diagonal), AX + XAᵀ is a matrix L times y and aX is a·y, so the equation reads
    (L + aI) y = −vech(BBᵀ)/a: one small linear system per a (3 unknowns for two states),
    solved for every a in one batched LU. L + aI is nonsingular for 0 < a < 2 min|Re λ(A)|
    because its eigenvalues are λi + λj + a.
    """

    state_matrix: FloatArray
    input_outer: FloatArray
    operator: FloatArray
    upper_rows: NDArray[np.intp]
    upper_columns: NDArray[np.intp]

    @classmethod
    def of(cls, A: ArrayLike, B: ArrayLike) -> _EllipsoidFamily:
        """Build L and vech(BBᵀ) for the pair (A, B)."""
        A = np.asarray(A, dtype=float)
        B = np.asarray(B, dtype=float).reshape(-1, 1)
        size = A.shape[0]
        rows, columns = np.triu_indices(size)
        basis = np.zeros((rows.size, size, size))
        basis[np.arange(rows.size), rows, columns] = 1.0
        basis[np.arange(rows.size), columns, rows] = 1.0
        images = A @ basis + basis @ A.T
        operator = images[:, rows, columns].T
        return cls(A, B @ B.T, operator, rows, columns)

    def shapes(self, decays: ArrayLike) -> FloatArray:
        """Return X(a) for each decay rate, shape (len(decays), n, n)."""
        decays = np.atleast_1d(np.asarray(decays, dtype=float))
        unknowns = self.operator.shape[0]
        systems = self.operator + decays[:, None, None] * np.eye(unknowns)
        right = -self.input_outer[self.upper_rows, self.upper_columns] / decays[:, None]
        with np.errstate(all="ignore"):
            upper = np.linalg.solve(systems, right[..., None])[..., 0]
        size = self.state_matrix.shape[0]
        shapes = np.empty((decays.size, size, size))
        shapes[:, self.upper_rows, self.upper_columns] = upper
        shapes[:, self.upper_columns, self.upper_rows] = upper
        return shapes

    def residual(self, shape: FloatArray, decay: float) -> float:
        """‖(A + a/2)X + X(A + a/2)ᵀ + BBᵀ/a‖_F/‖BBᵀ/a‖_F at one decay rate."""
        shifted = self.state_matrix + 0.5 * decay * np.eye(self.state_matrix.shape[0])
        right = self.input_outer / decay
        return float(
            np.linalg.norm(shifted @ shape + shape @ shifted.T + right) / np.linalg.norm(right)
        )


def ellipsoid_shape(A: ArrayLike, B: ArrayLike, decay: float) -> tuple[FloatArray, float]:
    """Solve (A + a/2 I)X + X(A + a/2 I)ᵀ + BBᵀ/a = 0 for X; return X and its residual.

    The n(n+1)/2 entries of the symmetric X solve one linear system (3 for two states).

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
    family = _EllipsoidFamily.of(A, B)
    X = family.shapes(decay)[0]
    return X, family.residual(X, float(decay))


def _bound_squared(shapes: FloatArray, row: FloatArray | None) -> FloatArray:
    """c X cᵀ (or λmax X) per shape; ∞ where it is not a finite positive number."""
    if row is None:
        values = np.linalg.eigvalsh(shapes)[..., -1]
    else:
        values = np.einsum("i,kij,j->k", row, shapes, row)
    return np.where(np.isfinite(values) & (values > 0.0), values, np.inf)


def invariant_ellipsoid(
    A: ArrayLike, B: ArrayLike, output: ArrayLike | None = None, *, grid: int = 48
) -> InvariantEllipsoid:
    """Return the invariant ellipsoid whose bound on ``output`` is smallest.

    Minimises √(c X(a) cᵀ) (or √λmax X(a) when ``output`` is None) over
    0 < a < 2 min|Re λ(A)|: X(a) is computed on a coarse grid of a in one batched solve,
    which brackets the minimum, and Brent's bounded minimisation
    (:func:`~pidob_design.lti.scalar_search.minimize_bounded`) refines it. The residual of
    the Lyapunov equation at the chosen a is returned.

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

    Examples
    --------
    >>> A = [[-10.0, 1.0], [-100.0, 0.0]]  # (η, e) dynamics for k1 = 10, k2 = 100 (eq. 4)
    >>> round(invariant_ellipsoid(A, [0.0, 1.0], [0.0, 1.0]).gain, 6)  # docs/theory.md §7
    0.182929
    """
    A = np.asarray(A, dtype=float)
    margin = _hurwitz_margin(A)
    if margin <= 0.0:
        return InvariantEllipsoid(np.nan, np.full_like(A, np.nan), np.inf, np.nan)
    row = None if output is None else np.asarray(output, dtype=float).reshape(-1)
    family = _EllipsoidFamily.of(A, B)

    def objective(decay: float) -> float:
        return float(_bound_squared(family.shapes(decay), row)[0])

    upper = 2.0 * margin
    candidates = upper * (np.arange(1, grid) / grid)
    values = _bound_squared(family.shapes(candidates), row)
    best = int(np.argmin(values))
    low = candidates[best - 1] if best > 0 else upper * 1e-9
    high = candidates[best + 1] if best + 1 < candidates.size else upper * (1.0 - 1e-9)
    refined = minimize_bounded(objective, low, high, absolute_tolerance=1e-10 * upper)
    decay = refined.location if refined.value <= values[best] else float(candidates[best])
    X = family.shapes(decay)[0]
    value = float(_bound_squared(X[None], row)[0])
    return InvariantEllipsoid(
        decay=decay, shape=X, gain=float(np.sqrt(value)), residual=family.residual(X, decay)
    )
