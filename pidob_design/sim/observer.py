"""The PI disturbance observer of paper eq. 3, as a derivative and as an embeddable object.

.. math::

    \\dot{\\hat ω} = -\\hat J^{-1}(ω × \\hat J ω) + \\hat J^{-1} τ + L_1 η + \\hat d,
    \\qquad \\dot{\\hat d} = L_2 η, \\qquad η = ω - \\hat ω,

with L1 = diag(k1), L2 = diag(k2) and the observer's own inertia model Ĵ (eq. 16:
Ĵ = J(I + diag ε)). ω is the *measured* body rate: sensor noise enters through η.

:class:`PIDisturbanceObserver` is the discrete-time form for a sampled loop. With the
measurement ω and the torque τ held over a period T (zero-order hold), each axis is the linear
system ẋ = A x + b with x = (ω̂, d̂), A = [[−k1, 1], [−k2, 0]] and b = (f + k1 ω, k2 ω),
f = −Ĵ⁻¹(ω × Ĵω) + Ĵ⁻¹τ; it is advanced exactly by x ← Φ x + Γ b with Φ = e^{AT} and
Γ = ∫₀ᵀ e^{As} ds (the ZOH discretisation), stable for every T.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.linalg import expm

from pidob_design.sim.plant import gyroscopic_acceleration

__all__ = ["PIDisturbanceObserver", "observer_derivative", "zoh_observer_matrices"]

Array = NDArray[np.float64]


def observer_derivative(
    rate_estimate: ArrayLike,
    disturbance_estimate: ArrayLike,
    measured_rates: ArrayLike,
    torque: ArrayLike,
    k1: ArrayLike,
    k2: ArrayLike,
    inertia_model: ArrayLike,
) -> tuple[Array, Array]:
    """Return (dω̂/dt, dd̂/dt) of paper eq. 3.

    Parameters
    ----------
    rate_estimate, disturbance_estimate : array_like, shape (..., 3)
        ω̂ in rad/s and d̂ in rad/s².
    measured_rates : array_like, shape (..., 3)
        Measured body rates ω in rad/s.
    torque : array_like, shape (..., 3)
        The torque the observer is told was applied, in N·m.
    k1, k2 : array_like, shape (3,)
        Per-axis gains in 1/s and 1/s².
    inertia_model : array_like, shape (..., 3)
        Diagonal of Ĵ in kg·m².

    Returns
    -------
    tuple of two ndarrays
        dω̂/dt in rad/s² and dd̂/dt in rad/s³.
    """
    innovation = np.asarray(measured_rates) - np.asarray(rate_estimate)
    model = gyroscopic_acceleration(measured_rates, inertia_model)
    model = model + np.asarray(torque) / np.asarray(inertia_model)
    return (
        model + np.asarray(k1) * innovation + np.asarray(disturbance_estimate),
        np.asarray(k2) * innovation,
    )


def zoh_observer_matrices(k1: ArrayLike, k2: ArrayLike, period: float) -> tuple[Array, Array]:
    """Return the exact ZOH discretisation (Φ, Γ) of the per-axis observer, shape (3, 2, 2).

    Parameters
    ----------
    k1, k2 : array_like, shape (3,)
        Per-axis gains in 1/s and 1/s².
    period : float
        Sample period T in s.

    Returns
    -------
    tuple of two ndarrays
        Φ = e^{AT} and Γ = ∫₀ᵀ e^{As} ds per axis, with A = [[−k1, 1], [−k2, 0]].
    """
    transition = np.empty((3, 2, 2))
    integral = np.empty((3, 2, 2))
    for axis, (gain1, gain2) in enumerate(zip(np.asarray(k1), np.asarray(k2), strict=True)):
        augmented = np.zeros((4, 4))
        augmented[:2, :2] = [[-gain1, 1.0], [-gain2, 0.0]]
        augmented[:2, 2:] = np.eye(2)
        exponential = expm(augmented * period)
        transition[axis] = exponential[:2, :2]
        integral[axis] = exponential[:2, 2:]
    return transition, integral


class PIDisturbanceObserver:
    """A sampled PI disturbance observer (paper eq. 3) for any simulator or flight loop.

    Parameters
    ----------
    k1, k2 : array_like, shape (3,)
        Per-axis gains in 1/s and 1/s².
    inertia_model : array_like, shape (3,) or (samples, 3)
        Diagonal of the observer's inertia Ĵ in kg·m²; a 2-D array runs a batch of observers.
    initial_rate_estimate, initial_disturbance_estimate : array_like, shape (3,)
        ω̂(0) in rad/s and d̂(0) in rad/s², restored by :meth:`reset`.

    Examples
    --------
    >>> observer = PIDisturbanceObserver([10.0] * 3, [100.0] * 3, [0.177, 0.177, 0.334])
    >>> for _ in range(3):
    ...     estimate = observer.update([0.0, 0.0, 0.0], [0.0, 0.0, 0.0], 0.01)
    >>> estimate
    array([0., 0., 0.])
    """

    def __init__(
        self,
        k1: ArrayLike,
        k2: ArrayLike,
        inertia_model: ArrayLike,
        initial_rate_estimate: ArrayLike = (0.0, 0.0, 0.0),
        initial_disturbance_estimate: ArrayLike = (0.0, 0.0, 0.0),
    ) -> None:
        self.k1 = np.asarray(k1, dtype=float).reshape(3)
        self.k2 = np.asarray(k2, dtype=float).reshape(3)
        self.inertia_model = np.asarray(inertia_model, dtype=float)
        if self.inertia_model.shape[-1] != 3 or np.any(self.inertia_model <= 0):
            raise ValueError("inertia_model must hold three positive values per observer")
        self._initial = (
            np.asarray(initial_rate_estimate, dtype=float),
            np.asarray(initial_disturbance_estimate, dtype=float),
        )
        self._matrices: dict[float, tuple[Array, Array]] = {}
        self.reset()

    def reset(self) -> None:
        """Restore ω̂ and d̂ to their initial values."""
        shape = np.broadcast_shapes(self.inertia_model.shape, self._initial[0].shape)
        self.rate_estimate = np.broadcast_to(self._initial[0], shape).astype(float)
        self.disturbance_estimate = np.broadcast_to(self._initial[1], shape).astype(float)

    def update(self, measured_rates: ArrayLike, torque: ArrayLike, dt: float) -> Array:
        """Advance by ``dt`` with ω and τ held over the step; return the new d̂ in rad/s².

        Parameters
        ----------
        measured_rates : array_like, shape (3,) or (samples, 3)
            Measured body rates in rad/s at the start of the step.
        torque : array_like, shape (3,) or (samples, 3)
            Torque applied over the step in N·m (after actuator saturation, if known).
        dt : float
            Step length in s.
        """
        if dt not in self._matrices:
            self._matrices[dt] = zoh_observer_matrices(self.k1, self.k2, dt)
        transition, integral = self._matrices[dt]
        rates = np.asarray(measured_rates, dtype=float)
        model = gyroscopic_acceleration(rates, self.inertia_model)
        model = model + np.asarray(torque) / self.inertia_model
        forcing_rate = model + self.k1 * rates
        forcing_disturbance = self.k2 * rates
        rate, disturbance = self.rate_estimate, self.disturbance_estimate
        self.rate_estimate = (
            transition[:, 0, 0] * rate
            + transition[:, 0, 1] * disturbance
            + integral[:, 0, 0] * forcing_rate
            + integral[:, 0, 1] * forcing_disturbance
        )
        self.disturbance_estimate = (
            transition[:, 1, 0] * rate
            + transition[:, 1, 1] * disturbance
            + integral[:, 1, 0] * forcing_rate
            + integral[:, 1, 1] * forcing_disturbance
        )
        return self.disturbance_estimate.copy()
