"""Backstepping attitude laws (paper eqs. 8–13 and section IV.B) and embeddable controllers.

Derivation (paper kinematics, roll axis; pitch and yaw alike). With z1 = x1ᵈ − x1,
x2ᵈ = α1 z1 + ẋ1ᵈ and z2 = x2ᵈ − x2 one has ż1 = −α1 z1 + z2 and
ż2 = α1 ż1 + ẍ1ᵈ − ṗ, where eq. 1 gives ṗ = ((Iyy − Izz)/Ixx) q r + τx/Ixx + dx. The printed
law (8)/(11),

    u1 = (Izz − Iyy) x4 x6 + Ixx (α2 z2 − α1² z1 − d̂x),

cancels the gyroscopic term exactly ((Izz − Iyy) q r + (Iyy − Izz) q r = 0) and leaves
ż2 = −(α2 − α1) z2 − e with e = dx − d̂x, the z-dynamics of docs/theory.md §8, for a set-point
(ẍ1ᵈ = 0). The printed signs are therefore consistent; note that the z2 pole sits at
−(α2 − α1), not −α2, so the loop needs α2 > α1. In vector form the law is

    τ = ω × J_c ω + J_c (a − d̂),  a = M(Θ) v + Ṁ Θ̇,  v_i = α_even z2 − α_odd² z1,

with J_c the controller's inertia (the true J, as in the paper) and the measured ω in the
gyroscopic term. With ``paper`` kinematics M = I and a = v, which is eq. 8 term for term.

With ``full`` ZYX kinematics the controller works on Euler rates Θ̇ = W(Θ) ω computed from the
measured body rates and maps the wanted Euler acceleration v to the body acceleration through
the bounded inverse kinematics (:func:`~pidob_design.sim.plant.body_acceleration_from_euler`).
The Euler-angle errors then obey ż1 = −α1 z1 + z2, ż2 = −(α2 − α1) z2 − (W e)_i: the same
loop, driven by the estimation error seen through W, which grows without bound at θ → ±90°.

Switching law (section IV.B): α2 = β/|z2| turns α2 z2 into β sign(z2), so
ż2 = α1 z2 − β sign(z2) − e: locally stable only, for |z2| < (β − b_e)/α1 (docs/theory.md §9).
``boundary-layer`` replaces sign(z2) by tanh(z2/w), ``saturation`` by sat(z2/w).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pidob_design.design.schema import Design
from pidob_design.sim.observer import PIDisturbanceObserver
from pidob_design.sim.plant import (
    body_acceleration_from_euler,
    euler_rates,
    gyroscopic_coefficients,
    rate_products,
)

__all__ = [
    "COMPENSATIONS",
    "BacksteppingController",
    "BacksteppingLaw",
    "CompositeController",
    "switching_function",
]

Array = NDArray[np.float64]

COMPENSATIONS: tuple[str, ...] = ("composite", "none", "ideal")
"""``composite``: d̂ from the observer (eqs. 11–13); ``none``: d̂ ignored (baseline);
``ideal``: the true d (eqs. 8–10, the unrealisable reference)."""


def switching_function(rate_error: ArrayLike, variant: str, width: float) -> Array:
    """Return σ(z2): sign(z2), tanh(z2/w) or sat(z2/w) = clip(z2/w, −1, 1)."""
    z2 = np.asarray(rate_error, dtype=float)
    if variant == "sign":
        return np.sign(z2)
    if variant == "boundary-layer":
        return np.tanh(z2 / width)
    if variant == "saturation":
        return np.clip(z2 / width, -1.0, 1.0)
    raise ValueError(f"unknown switching variant {variant!r}")


@dataclass(frozen=True)
class BacksteppingLaw:
    """The backstepping attitude law of eqs. 8–13 with its gains (one per axis).

    Attributes
    ----------
    alpha_odd, alpha_even : tuple of three floats
        (α1, α3, α5) and (α2, α4, α6) in 1/s.
    inertia : tuple of three floats
        Controller inertia J_c in kg·m² (the paper uses the true J).
    kinematics : {"paper", "full"}
        How Euler rates follow from body rates.
    target : tuple of three floats
        Constant desired attitude (x1ᵈ, x3ᵈ, x5ᵈ) in rad.
    law : {"constant", "switching"}
        Constant α_even, or α_even = β/|z2|.
    beta : tuple of three floats
        Switching gains in rad/s².
    switching : {"sign", "boundary-layer", "saturation"}
        Shape of the switching function.
    boundary_layer : float
        Width w in rad/s of the smoothed variants.
    """

    alpha_odd: tuple[float, float, float]
    alpha_even: tuple[float, float, float]
    inertia: tuple[float, float, float]
    kinematics: str = "paper"
    target: tuple[float, float, float] = (0.0, 0.0, 0.0)
    law: str = "constant"
    beta: tuple[float, float, float] = (1.0, 1.0, 1.0)
    switching: str = "sign"
    boundary_layer: float = 0.0

    @classmethod
    def from_design(cls, design: Design) -> BacksteppingLaw:
        """Build the law of ``design.controller`` with J_c = the vehicle's J."""
        controller = design.controller
        gains = [controller.axis_gains(axis) for axis in range(3)]
        return cls(
            alpha_odd=tuple(float(gain[0]) for gain in gains),
            alpha_even=tuple(float(gain[1]) for gain in gains),
            inertia=tuple(float(value) for value in design.vehicle.inertia),
            kinematics=design.simulation.kinematics,
            target=tuple(float(value) for value in design.simulation.target),
            law=controller.law,
            beta=tuple(float(value) for value in controller.beta),
            switching=controller.switching,
            boundary_layer=float(controller.boundary_layer),
        )

    def tracking_errors(self, attitude: ArrayLike, rates: ArrayLike) -> tuple[Array, Array]:
        """Return (z1, z2) in rad and rad/s for measured attitude and body rates.

        z1 = x1ᵈ − x1 and z2 = α1 z1 − ẋ1 (x2ᵈ = α1 z1 for a set-point), per axis.
        """
        attitude = np.asarray(attitude, dtype=float)
        attitude_rates = euler_rates(attitude, rates, self.kinematics)
        attitude_error = np.asarray(self.target) - attitude
        return attitude_error, np.asarray(self.alpha_odd) * attitude_error - attitude_rates

    def torque(
        self,
        attitude: ArrayLike,
        rates: ArrayLike,
        disturbance_estimate: ArrayLike,
        products: Array | None = None,
    ) -> Array:
        """Return the control torque τ in N·m (eqs. 11–13 in vector form).

        Parameters
        ----------
        attitude : array_like, shape (..., 3)
            Measured (φ, θ, ψ) in rad.
        rates : array_like, shape (..., 3)
            Measured body rates (p, q, r) in rad/s.
        disturbance_estimate : array_like, shape (..., 3)
            The disturbance to compensate, in rad/s²: d̂, zero, or the true d.
        products : ndarray, optional
            (q r, p r, p q) of ``rates`` if already computed
            (:func:`~pidob_design.sim.plant.rate_products`).
        """
        attitude = np.asarray(attitude, dtype=float)
        rates = np.asarray(rates, dtype=float)
        if self.kinematics == "paper":
            attitude_rates = rates
        else:
            attitude_rates = euler_rates(attitude, rates, self.kinematics)
        gains = self._gains
        attitude_error = gains["target"] - attitude
        rate_error = gains["alpha_odd"] * attitude_error - attitude_rates
        if self.law == "switching":
            feedback = gains["beta"] * switching_function(
                rate_error, self.switching, self.boundary_layer
            )
        else:
            feedback = gains["alpha_even"] * rate_error
        wanted = feedback - gains["alpha_odd_squared"] * attitude_error
        if self.kinematics == "paper":
            acceleration = wanted
        else:
            acceleration = body_acceleration_from_euler(
                attitude, attitude_rates, wanted, self.kinematics
            )
        if products is None:
            products = rate_products(rates)
        gyroscopic = gains["gyroscopic"] * products
        return gains["inertia"] * (acceleration - gyroscopic - disturbance_estimate)

    @cached_property
    def _gains(self) -> dict[str, Array]:
        alpha_odd = np.asarray(self.alpha_odd, dtype=float)
        return {
            "target": np.asarray(self.target, dtype=float),
            "alpha_odd": alpha_odd,
            "alpha_odd_squared": alpha_odd**2,
            "alpha_even": np.asarray(self.alpha_even, dtype=float),
            "beta": np.asarray(self.beta, dtype=float),
            "inertia": np.asarray(self.inertia, dtype=float),
            "gyroscopic": gyroscopic_coefficients(self.inertia),
        }


class BacksteppingController:
    """A stateless backstepping controller with the embedding interface.

    Parameters
    ----------
    law : BacksteppingLaw
        Gains, inertia, kinematics and target.
    """

    def __init__(self, law: BacksteppingLaw) -> None:
        self.law = law

    def reset(self) -> None:
        """Nothing to reset: the law has no memory (kept for a uniform interface)."""

    def update(
        self,
        measured_rates: ArrayLike,
        measured_attitude: ArrayLike,
        disturbance_estimate: ArrayLike = (0.0, 0.0, 0.0),
    ) -> Array:
        """Return τ in N·m for the measurements and the disturbance to compensate."""
        return self.law.torque(measured_attitude, measured_rates, disturbance_estimate)


class CompositeController:
    """Observer + backstepping law, one call per control tick (paper section IV.B).

    Each :meth:`update` computes the torque from the current estimate d̂ₖ, tells the observer
    the torque that will be applied (after ``allocate``, if given), and advances the observer
    over the tick so that d̂ₖ₊₁ is ready for the next call.

    Parameters
    ----------
    law : BacksteppingLaw
        The attitude law.
    observer : PIDisturbanceObserver
        Runs in every mode, so the estimate is available even when it is not used.
    compensation : {"composite", "none", "ideal"}
        What the law subtracts: d̂, nothing, or the true d passed to :meth:`update`.
    allocate : callable, optional
        Maps a torque command to the torque the actuators deliver (saturation); the observer
        is fed its output.

    Examples
    --------
    >>> from pidob_design.design import load_design
    >>> design = load_design("paper")
    >>> law = BacksteppingLaw.from_design(design)
    >>> observer = PIDisturbanceObserver(design.observer.k1, design.observer.k2, law.inertia)
    >>> controller = CompositeController(law, observer)
    >>> torque = controller.update([0.5, 0.5, 0.0], [0.5, 0.5, 0.0], 0.005)
    >>> torque.shape
    (3,)
    """

    def __init__(
        self,
        law: BacksteppingLaw,
        observer: PIDisturbanceObserver,
        compensation: str = "composite",
        allocate: Callable[[Array], Array] | None = None,
    ) -> None:
        if compensation not in COMPENSATIONS:
            raise ValueError(f"compensation must be one of {COMPENSATIONS}, got {compensation!r}")
        self.law = law
        self.observer = observer
        self.compensation = compensation
        self.allocate = allocate
        self.reset()

    def reset(self) -> None:
        """Reset the observer and forget the last torque."""
        self.observer.reset()
        self.torque_command: Array | None = None
        self.torque_applied: Array | None = None

    def update(
        self,
        measured_rates: ArrayLike,
        measured_attitude: ArrayLike,
        dt: float,
        true_disturbance: ArrayLike | None = None,
    ) -> Array:
        """Return the torque command τₖ in N·m and advance the observer by ``dt``.

        Parameters
        ----------
        measured_rates : array_like, shape (3,) or (samples, 3)
            Body rates in rad/s.
        measured_attitude : array_like, shape (3,) or (samples, 3)
            (φ, θ, ψ) in rad.
        dt : float
            Tick length in s (the torque is held over it).
        true_disturbance : array_like, optional
            The true d in rad/s², required for ``compensation="ideal"``.
        """
        if self.compensation == "composite":
            compensated = self.observer.disturbance_estimate
        elif self.compensation == "none":
            compensated = np.zeros(3)
        else:
            if true_disturbance is None:
                raise ValueError('compensation="ideal" needs the true disturbance')
            compensated = np.asarray(true_disturbance, dtype=float)
        command = self.law.torque(measured_attitude, measured_rates, compensated)
        applied = command if self.allocate is None else self.allocate(command)
        self.observer.update(measured_rates, applied, dt)
        self.torque_command, self.torque_applied = command, applied
        return command
