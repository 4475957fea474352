"""Per-axis bounds of a design: observer error bounds, the cascade and the switching law.

One :class:`AxisBounds` per axis gathers what :func:`pidob_design.lti.bounds.compute_bounds`
reports on that axis (docs/theory.md §7–9): the bounds on the estimation error (η, e), the
attitude bound of the constant law driven by the exact b_e (paper eqs. 11–13), and the region
of attraction of the switching law α2 = β/|z2|.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from pidob_design.design.schema import AXES, Design
from pidob_design.lti.assumptions import BrokenAssumptions
from pidob_design.lti.controller_bounds import ControllerBounds, controller_error_bounds
from pidob_design.lti.observer_bounds import ObserverBounds, observer_error_bounds
from pidob_design.lti.rate_bound import DisturbanceRateBound, body_rates, initial_disturbance
from pidob_design.lti.switching import SwitchingAnalysis, switching_analysis
from pidob_design.serialisation import finite_or_none

__all__ = ["AxisBounds", "axis_bounds"]


@dataclass(frozen=True)
class AxisBounds:
    """Everything bounded on one axis.

    Attributes
    ----------
    axis : str
        ``"roll"``, ``"pitch"`` or ``"yaw"``.
    observer : ObserverBounds
        Bounds on (η, e).
    controller : ControllerBounds
        Bounds on (z1, z2) for the constant law, driven by the exact b_e.
    switching : SwitchingAnalysis
        The switching law α2 = β/|z2| with the design's β and variant.
    attitude_bound : float
        Ultimate attitude error bound of the design's law, rad (NaN if none); a guarantee
        only when ``guaranteed``.
    attitude_bound_method : str
        How it was obtained.
    broken_assumptions : tuple of str
        Assumptions of the attitude bound that the design or run breaks
        (:mod:`.assumptions`); the figure is then an estimate.
    """

    axis: str
    observer: ObserverBounds
    controller: ControllerBounds
    switching: SwitchingAnalysis
    attitude_bound: float
    attitude_bound_method: str
    broken_assumptions: tuple[str, ...] = ()

    @property
    def guaranteed(self) -> bool:
        """Whether the attitude bound is a guarantee: finite, a-priori b_e, nothing broken."""
        return bool(
            self.observer.guaranteed
            and not self.broken_assumptions
            and np.isfinite(self.attitude_bound)
        )

    @property
    def error_bound(self) -> float:
        """b_e in rad/s²: the exact ultimate bound on |e| (NaN when none exists).

        The one source of b_e for the cascade, the switching-law region and the audit.
        """
        value = finite_or_none(self.observer.exact.error)
        return float("nan") if value is None else value

    def to_dict(self) -> dict[str, Any]:
        """Return the per-axis JSON block of ``pidob bounds --json``."""
        observer = self.observer
        return {
            "guaranteed": {
                "estimation": observer.guaranteed,
                "attitude": self.guaranteed,
                "switching": self.switching.guaranteed,
            },
            "broken_assumptions": {
                "estimation": list(observer.broken_assumptions),
                "attitude": list(self.broken_assumptions),
            },
            "rate_bound": finite_or_none(observer.rate.value),
            "rate_bound_source": observer.rate.source,
            "exact": finite_or_none(observer.exact.error),
            "ellipsoid": finite_or_none(observer.ellipsoid.error),
            "lyapunov": finite_or_none(observer.lyapunov.error),
            "conservativeness": {
                key: finite_or_none(value) for key, value in observer.conservativeness.items()
            },
            "t_e": finite_or_none(observer.settling_time),
            "attitude_bound": finite_or_none(self.attitude_bound),
            "attitude_bound_method": self.attitude_bound_method,
            "switching": self.switching.to_dict(),
            "observer": observer.to_dict(),
            "controller": self.controller.to_dict(),
        }


def _initial_errors(design: Design) -> np.ndarray:
    """Return (η(0), e(0)) per axis, shape (3, 2): η = ω − ω̂, e = d − d̂."""
    simulation = design.simulation
    rates = body_rates(simulation.kinematics, simulation.initial_attitude, simulation.initial_rates)
    eta = rates - np.asarray(simulation.initial_rate_estimate, dtype=float)
    error = initial_disturbance(design) - np.asarray(
        simulation.initial_disturbance_estimate, dtype=float
    )
    return np.stack([eta, error], axis=-1)


def _axis_bounds(
    design: Design,
    axis: int,
    observer: ObserverBounds,
    broken: BrokenAssumptions,
) -> AxisBounds:
    name = AXES[axis]
    controller = design.controller
    alpha_odd, alpha_even = controller.axis_gains(axis)
    error_bound = finite_or_none(observer.exact.error)
    controller_bounds = controller_error_bounds(
        alpha_odd,
        alpha_even,
        error_bound,
        axis=name,
        error_bound_source="exact observer bound bζ‖h‖₁",
        broken_assumptions=broken.cascade,
    )
    simulation = design.simulation
    z1_initial = simulation.target[axis] - simulation.initial_attitude[axis]
    # constant target: ẋ1ᵈ = 0; x2 is the Euler-angle rate
    z2_initial = alpha_odd * z1_initial - simulation.initial_rates[axis]
    active = controller.law == "switching"
    switching = switching_analysis(
        alpha_odd,
        controller.beta[axis],
        np.nan if error_bound is None else error_bound,
        z2_initial=z2_initial,
        peak_error_bound=observer.peak_error,
        variant=controller.switching,
        width=controller.boundary_layer,
        axis=name,
        active=active,
        broken_assumptions=broken.cascade,
    )
    if not active:
        attitude = controller_bounds.attitude_bound
        method = "constant law: b_e/(α1(α2 − α1)) with b_e = bζ‖h‖₁ (exact cascade)"
    elif switching.initial_state_inside_transient:
        attitude = switching.ultimate_z1
        method = (
            "switching law inside its region of attraction: ultimate |z2| ≤ r_lo, |z1| ≤ r_lo/α1"
            + (" (0: ideal sliding, chattering in practice)" if switching.width <= 0 else "")
        )
    else:
        attitude = float("nan")
        method = "switching law: initial state not guaranteed inside the region of attraction"
    return AxisBounds(
        name, observer, controller_bounds, switching, float(attitude), method, broken.cascade
    )


def axis_bounds(
    design: Design,
    rate: DisturbanceRateBound,
    tolerance: float,
    weight: ArrayLike | None,
    broken: BrokenAssumptions,
) -> tuple[AxisBounds, AxisBounds, AxisBounds]:
    """Return the bounds of the three axes of ``design`` for the rate bound ``rate``.

    Parameters
    ----------
    design : Design
        Observer and controller gains, switching law and initial state.
    rate : DisturbanceRateBound
        bζ per axis, rad/s³ (a-priori or empirical).
    tolerance : float
        Relative settling tolerance of t_e.
    weight : array_like, shape (2, 2), optional
        Q of the textbook Lyapunov bound (identity by default).
    broken : BrokenAssumptions
        Assumptions the design or run breaks, for the observer and the cascade.

    Returns
    -------
    tuple of three AxisBounds
        Roll, pitch, yaw.
    """
    initial = _initial_errors(design)
    result = []
    for axis, name in enumerate(AXES):
        observer = observer_error_bounds(
            design.observer.k1[axis],
            design.observer.k2[axis],
            rate.axes[axis],
            axis=name,
            initial_error=initial[axis],
            lyapunov_weight=weight,
            settling_tolerance=tolerance,
            broken_assumptions=broken.observer,
        )
        result.append(_axis_bounds(design, axis, observer, broken))
    return tuple(result)  # type: ignore[return-value]
