"""Discrete-time checks of the observer error dynamics at a sample period Ts.

A digital observer updated every Ts seconds has error dynamics x_{k+1} = Φ x_k. Two
discretisations are checked:

- **forward Euler**, Φ = I + Ts A, the usual hand-coded update ``x += Ts * f(x)``. Its
  eigenvalues are 1 + Ts λ. It is stable iff |1 + Ts λ| < 1 for both poles λ, i.e.
  Ts < 2(−Re λ)/|λ|² for each; with the per-axis poles of s² + k1 s + k2 this is
  Ts < k1/k2 for complex poles and Ts < 2/|λ_fast| for real ones.
- **zero-order hold** (exact discretisation), Φ = exp(A Ts), eigenvalues exp(λ Ts). Since
  |exp(λ Ts)| = exp(Re λ · Ts), the ZOH discretisation of a stable continuous observer is
  stable for every Ts > 0; there is no largest stable Ts.

The stability margin is 1 − ρ(Φ), with ρ the spectral radius: positive when stable.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pidob_design.display import format_number, html_table
from pidob_design.errors import UsageError
from pidob_design.serialisation import to_jsonable

__all__ = [
    "DiscreteCheck",
    "check_discretisation",
    "euler_eigenvalues",
    "euler_stability_limit",
    "zoh_eigenvalues",
]


def euler_eigenvalues(poles: ArrayLike, sample_period: float) -> NDArray[np.complex128]:
    """Eigenvalues 1 + Ts λ of the forward-Euler discretisation I + Ts A.

    Parameters
    ----------
    poles : array_like of complex
        Continuous-time poles λ in rad/s.
    sample_period : float
        Ts in s.

    Returns
    -------
    ndarray of complex
        Same shape as ``poles``, dimensionless.
    """
    return 1.0 + sample_period * np.asarray(poles, dtype=complex)


def zoh_eigenvalues(poles: ArrayLike, sample_period: float) -> NDArray[np.complex128]:
    """Eigenvalues exp(λ Ts) of the zero-order-hold discretisation exp(A Ts).

    Parameters
    ----------
    poles : array_like of complex
        Continuous-time poles λ in rad/s.
    sample_period : float
        Ts in s.

    Returns
    -------
    ndarray of complex
        Same shape as ``poles``, dimensionless.
    """
    return np.exp(sample_period * np.asarray(poles, dtype=complex))


def euler_stability_limit(poles: ArrayLike) -> NDArray[np.float64]:
    """Largest sample period for which forward Euler is stable: min over λ of 2(−Re λ)/|λ|².

    |1 + Ts λ|² < 1 ⇔ Ts (Ts |λ|² + 2 Re λ) < 0 ⇔ 0 < Ts < 2(−Re λ)/|λ|². For the observer
    poles this is k1/k2 when they are complex and 2/|λ_fast| when they are real.

    Parameters
    ----------
    poles : array_like of complex, shape (..., n)
        Continuous-time poles in rad/s; the last axis runs over the poles of one system.

    Returns
    -------
    ndarray
        Shape ``poles.shape[:-1]``, in s; 0 where some pole has Re λ ≥ 0 (no Ts > 0 is
        stable).
    """
    poles = np.asarray(poles, dtype=complex)
    decay = -poles.real
    with np.errstate(divide="ignore", invalid="ignore"):
        per_pole = np.where(decay > 0.0, 2.0 * decay / np.abs(poles) ** 2, 0.0)
    return np.min(per_pole, axis=-1)


def _spectral_radius(eigenvalues: NDArray[np.complex128]) -> float:
    return float(np.max(np.abs(eigenvalues)))


@dataclass(frozen=True)
class DiscreteCheck:
    """Stability of one axis's observer error dynamics sampled at period Ts.

    Attributes
    ----------
    sample_period : float
        Ts in s.
    euler_eigenvalues, zoh_eigenvalues : tuple of complex
        Eigenvalues 1 + Ts λ and exp(λ Ts), dimensionless.
    euler_spectral_radius, zoh_spectral_radius : float
        Largest eigenvalue modulus.
    euler_stability_margin, zoh_stability_margin : float
        1 − spectral radius; positive when stable.
    euler_largest_stable_period : float
        Supremum of the stable Ts for forward Euler in s (0 if none is stable).
    zoh_largest_stable_period : float or None
        ``None`` when every Ts > 0 is stable (a stable continuous observer); 0 when none is.
    """

    sample_period: float
    euler_eigenvalues: tuple[complex, ...]
    zoh_eigenvalues: tuple[complex, ...]
    euler_spectral_radius: float
    zoh_spectral_radius: float
    euler_stability_margin: float
    zoh_stability_margin: float
    euler_largest_stable_period: float
    zoh_largest_stable_period: float | None

    @property
    def euler_stable(self) -> bool:
        """Whether the forward-Euler update is asymptotically stable at this Ts."""
        return self.euler_spectral_radius < 1.0

    @property
    def zoh_stable(self) -> bool:
        """Whether the ZOH (exact) discretisation is asymptotically stable at this Ts."""
        return self.zoh_spectral_radius < 1.0

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready, one block per method; ``zoh.largest_stable_ts`` is null when unbounded."""
        blocks = {
            method: {
                "eigenvalues": getattr(self, f"{method}_eigenvalues"),
                "spectral_radius": getattr(self, f"{method}_spectral_radius"),
                "stability_margin": getattr(self, f"{method}_stability_margin"),
                "stable": getattr(self, f"{method}_stable"),
                "largest_stable_ts": getattr(self, f"{method}_largest_stable_period"),
            }
            for method in ("euler", "zoh")
        }
        return to_jsonable({"ts": self.sample_period, **blocks})

    def _repr_html_(self) -> str:
        limit = self.zoh_largest_stable_period
        rows = [
            ("forward Euler", self.euler_spectral_radius, self.euler_stable,
             f"{format_number(self.euler_largest_stable_period, 6)} s"),
            ("ZOH", self.zoh_spectral_radius, self.zoh_stable,
             "unbounded" if limit is None else f"{format_number(limit, 6)} s"),
        ]  # fmt: skip
        caption = f"Discrete check at Ts = {format_number(self.sample_period, 6)} s"
        columns = ("method", "spectral radius", "stable", "largest stable Ts")
        return html_table(columns, rows, caption=caption, digits=6)


def check_discretisation(poles: ArrayLike, sample_period: float) -> DiscreteCheck:
    """Check one axis's error dynamics, with continuous poles ``poles``, sampled at Ts.

    Parameters
    ----------
    poles : array_like of complex, shape (n,)
        Continuous-time poles λ in rad/s (from ``pidob_design.symbolic.bridge``).
    sample_period : float
        Ts > 0 in s.

    Returns
    -------
    DiscreteCheck

    Raises
    ------
    UsageError
        If ``sample_period`` is not a finite positive number.
    """
    if not (isinstance(sample_period, int | float) and math.isfinite(sample_period)) or (
        sample_period <= 0.0
    ):
        raise UsageError(f"sample_period: must be a finite positive number, got {sample_period!r}")
    poles = np.asarray(poles, dtype=complex).reshape(-1)
    euler = euler_eigenvalues(poles, sample_period)
    zoh = zoh_eigenvalues(poles, sample_period)
    continuous_stable = bool(np.all(poles.real < 0.0))
    euler_radius = _spectral_radius(euler)
    # |exp(λ Ts)| = exp(Re λ · Ts) exactly; |exp(·)| of a rounded complex exponential can dip
    # below 1 for a pole on the imaginary axis.
    zoh_radius = float(np.exp(sample_period * np.max(poles.real)))
    return DiscreteCheck(
        sample_period=float(sample_period),
        euler_eigenvalues=tuple(complex(value) for value in euler),
        zoh_eigenvalues=tuple(complex(value) for value in zoh),
        euler_spectral_radius=euler_radius,
        zoh_spectral_radius=zoh_radius,
        euler_stability_margin=1.0 - euler_radius,
        zoh_stability_margin=1.0 - zoh_radius,
        euler_largest_stable_period=float(euler_stability_limit(poles)),
        zoh_largest_stable_period=None if continuous_stable else 0.0,
    )
