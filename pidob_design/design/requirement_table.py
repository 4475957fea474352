"""The ``[requirements]`` table of a design: the limits the report judges it against.

What each key means, its unit and how it is judged is the catalogue of
:mod:`pidob_design.design.requirements`; this is the frozen value a design file gives.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

from pidob_design.design.validation import EPSILON_FLOOR_MESSAGE, FieldChecker

__all__ = ["Requirements"]


@dataclass(frozen=True)
class Requirements:
    """Pass/fail limits checked by the report; ``None`` means not required.

    Attributes
    ----------
    min_observer_bandwidth : float or None
        Lower limit on the −3 dB bandwidth of d → d̂, rad/s.
    max_ramp_error : float or None
        Upper limit on the steady error per unit ramp slope, k1/k2, in s.
    max_noise_peak_gain : float or None
        Upper limit on the peak gain of rate noise n → d̂, k2/k1, in 1/s.
    min_damping_ratio : float or None
        Lower limit on the observer damping ratio, dimensionless.
    max_observer_settling_time : float or None
        Upper limit on the 2 % settling time of the observer error, s.
    min_separation_ratio : float or None
        Lower limit on observer bandwidth over backstepping bandwidth, dimensionless.
    max_estimation_error_bound : float or None
        Upper limit on the guaranteed bound on |e| = |d − d̂|, rad/s².
    max_attitude_error_bound : float or None
        Upper limit on the guaranteed ultimate bound on the attitude error, rad.
    max_attitude_error : float or None
        Upper limit on the simulated attitude error after the transient, rad.
    max_settling_time : float or None
        Upper limit on the simulated 2 % attitude settling time, s.
    max_peak_torque : float or None
        Upper limit on the simulated peak torque per axis, N·m.
    min_phase_margin : float or None
        Lower limit on the loop's phase margin per axis (broken at the torque input), deg.
    min_gain_margin : float or None
        Lower limit on the loop's gain margin per axis, as python-control's
        ``stability_margins`` gives it (dimensionless; a value below 1 is a gain-reduction
        margin, and the limit then applies to its inverse).
    min_delay_margin : float or None
        Lower limit on the loop's delay margin per axis, s.
    max_sensitivity_peak : float or None
        Upper limit on the sensitivity peak Ms = max |1/(1 + L)| per axis, dimensionless.
    epsilon_interval_stable : tuple of two floats or None
        (low, high) of inertia-model error ε (Ĵ = J(1 + ε), paper eq. 16) that the loop must
        tolerate: the stable ε interval of every axis must cover it.
    """

    min_observer_bandwidth: float | None = None
    max_ramp_error: float | None = None
    max_noise_peak_gain: float | None = None
    min_damping_ratio: float | None = None
    max_observer_settling_time: float | None = None
    min_separation_ratio: float | None = None
    max_estimation_error_bound: float | None = None
    max_attitude_error_bound: float | None = None
    max_attitude_error: float | None = None
    max_settling_time: float | None = None
    max_peak_torque: float | None = None
    min_phase_margin: float | None = None
    min_gain_margin: float | None = None
    min_delay_margin: float | None = None
    max_sensitivity_peak: float | None = None
    epsilon_interval_stable: tuple[float, float] | None = None

    INTERVALS = ("epsilon_interval_stable",)
    """The requirements given as an ε interval (low, high); every other one is a positive
    number."""

    def __post_init__(self) -> None:
        check = FieldChecker(self, "requirements")
        for item in fields(self):
            if item.name in self.INTERVALS:
                check.interval(item.name, optional=True)
                check.above(item.name, -1.0, EPSILON_FLOOR_MESSAGE)
            else:
                check.number(item.name, positive=True, optional=True)

    def active(self) -> dict[str, float | tuple[float, float]]:
        """Return the requirements that are set, by name."""
        return {
            item.name: getattr(self, item.name)
            for item in fields(self)
            if getattr(self, item.name) is not None
        }
