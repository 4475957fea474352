"""The requirements catalogue: every key of a design file's ``[requirements]`` and its metric.

Each key a design file may set under ``[requirements]`` has one :class:`Requirement` in
:data:`REQUIREMENTS`: its label, unit, direction (an upper limit, a lower limit, or an
interval), the basis that decides it (closed-form analysis, a bound of paper eqs. 11–13, the
simulated runs, the loop analysis, the Monte Carlo campaign) and the metric it compares, by
the name the computing layer gives that quantity. :data:`METRIC_UNITS` is the one table of units of
those metrics.

Requirements are judged by the one pass/fail rule of :mod:`pidob_design.design.verdicts`
(four :class:`Verdict` values; :func:`judge`, :func:`judge_worst`, :func:`combine_verdicts`
…), whose names this module re-exports: ``from pidob_design.design.requirements import
judge`` is the public path.

To add a requirement: add its field to :class:`pidob_design.design.schema.Requirements`, its
:class:`Requirement` to :data:`REQUIREMENTS` (its metric's unit to :data:`METRIC_UNITS`), and
have the section or command of its basis compute the metric per axis and call
:func:`judge_worst` (the report's ``report.checks.requirement_checks`` does so for a section).

Examples
--------
>>> requirement = REQUIREMENTS["max_attitude_error"]
>>> requirement.direction, requirement.unit, requirement.basis
('max', 'rad', 'simulation')
>>> judge(5.077e-3, 5e-3, "max", unit="rad").verdict
<Verdict.FAIL: 'fail'>
>>> judge(None, 5e-3, "max", reason="no run").describe()
'not evaluated: no run'
>>> judge_worst({"nominal": 2.155e-3, "mismatch": 5.077e-3}, 5e-3, "max").worst
'mismatch'
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Literal

from pidob_design.design.verdicts import (
    DIRECTIONS,
    Direction,
    Judgement,
    JudgeOptions,
    Verdict,
    combine_verdicts,
    judge,
    judge_condition,
    judge_worst,
    limit_text,
    not_applicable,
    not_evaluated,
    passes,
)
from pidob_design.serialisation import Serialisable

__all__ = [
    "BASES",
    "DIRECTIONS",
    "METRIC_UNITS",
    "REQUIREMENTS",
    "Basis",
    "Direction",
    "JudgeOptions",
    "Judgement",
    "Requirement",
    "Verdict",
    "combine_verdicts",
    "judge",
    "judge_condition",
    "judge_worst",
    "limit_text",
    "not_applicable",
    "not_evaluated",
    "passes",
    "requirements_of_basis",
]

Basis = Literal["analysis", "bound", "simulation", "loop", "monte carlo"]
"""What decides a requirement: closed-form observer analysis, a bound (a guarantee or an
estimate, by the design), the simulated runs the design defines, the loop analysis, or the
Monte Carlo campaign."""
BASES: tuple[str, ...] = ("analysis", "bound", "simulation", "loop", "monte carlo")


METRIC_UNITS: Mapping[str, str] = MappingProxyType(
    {
        # observer gains and poles (paper eq. 3)
        "k1": "1/s",
        "k2": "1/s²",
        "poles": "rad/s",
        # observer metrics (closed forms of docs/theory.md)
        "natural_frequency": "rad/s",
        "damping_ratio": "",
        "bandwidth": "rad/s",
        "rejection_bandwidth": "rad/s",
        "ramp_error": "s",
        "noise_peak_gain": "1/s",
        "noise_peak_frequency": "rad/s",
        "noise_variance": "1/s³",
        "estimate_noise_rms": "rad/s²",
        "peak_gain_zeta_to_e": "s",
        "settling_time": "s",
        "dhat_peaking": "1/s",
        "dhat_peaking_time": "s",
        "euler_stability_limit": "s",
        "euler_spectral_radius": "",
        "controller_bandwidth": "rad/s",
        "separation_ratio": "",
        # bounds (paper eqs. 11–13), guarantees where their assumptions hold
        "estimation_error_bound": "rad/s²",
        "attitude_error_bound": "rad",
        # simulated behaviour, per axis (pidob_design.sim.metrics)
        "max_error_after_transient": "rad",
        "rms_error": "rad",
        "rms_error_after_transient": "rad",
        "peak_torque": "N·m",
        "max_estimation_error_after_te": "rad/s²",
        "chattering_rate": "1/s",
        "improvement": "×",
        # loop analysis, per axis (loop broken at the torque input)
        "loop_stable": "",
        "phase_margin": "deg",
        "gain_margin": "",
        "crossover_frequency": "rad/s",
        "delay_margin": "s",
        "sensitivity_peak": "",
        "complementary_peak": "",
        "disturbance_peak_gain": "s²",
        "epsilon_stable": "",
    }
)
"""Unit of every metric a requirement, a readout or a table names (SI; "" for a pure number,
"×" for a factor over the uncompensated baseline)."""


@dataclass(frozen=True)
class Requirement(Serialisable):
    """One key of a design file's ``[requirements]`` table and how it is judged.

    Attributes
    ----------
    key : str
        The design-file key, e.g. ``"max_attitude_error"``.
    label : str
        What the requirement limits, as the report and the explorer name it. A requirement
        on a bound does not say whether the bound is a guarantee: that depends on the design
        (:meth:`label_for`).
    short_label : str
        A few words for legends.
    direction : {"max", "min", "interval"}
        Upper limit, lower limit, or an interval (low, high) the value must lie in (a scalar)
        or cover (a measured interval).
    basis : {"analysis", "bound", "simulation", "loop", "monte carlo"}
        What decides it.
    metric : str
        The name of the compared quantity in the results of its basis (an attribute of
        ``ObserverAxisAnalysis`` for "analysis", a per-axis key of ``SimulationResult.to_dict``
        for "simulation", ...).
    unit : str
        Unit of the metric and the limit, from :data:`METRIC_UNITS`.
    """

    key: str
    label: str
    short_label: str
    direction: Direction
    basis: Basis
    metric: str

    json_properties = ("unit",)

    def __post_init__(self) -> None:
        if self.direction not in DIRECTIONS:
            raise ValueError(f"{self.key}: direction {self.direction!r} not in {DIRECTIONS}")
        if self.basis not in BASES:
            raise ValueError(f"{self.key}: basis {self.basis!r} not in {BASES}")
        if self.metric not in METRIC_UNITS:
            raise ValueError(f"{self.key}: metric {self.metric!r} has no unit in METRIC_UNITS")

    @property
    def unit(self) -> str:
        """Unit of the metric and the limit."""
        return METRIC_UNITS[self.metric]

    def limit_text(self, limit: float | tuple[float, float]) -> str:
        """The limit as the user reads it, e.g. ``"≤ 0.005 rad"``."""
        return limit_text(limit, self.direction, self.unit)

    def label_for(self, guaranteed: bool | None) -> str:
        """The label as a design shows it: a requirement on a bound is on a *guaranteed*
        bound only where the bound's ``guaranteed`` flag says so, else on an estimate.

        Parameters
        ----------
        guaranteed : bool or None
            Whether the bound the requirement limits is a guarantee on this design (every
            axis); None, or a requirement of another basis: the catalogue label.

        Examples
        --------
        >>> requirement = REQUIREMENTS["max_attitude_error_bound"]
        >>> requirement.label_for(True), requirement.label_for(False)
        ('Guaranteed attitude-error bound', 'Attitude-error bound (an estimate on this design)')
        """
        if self.basis != "bound" or guaranteed is None:
            return self.label
        if guaranteed:
            return f"Guaranteed {self.label[:1].lower()}{self.label[1:]}"
        return f"{self.label} (an estimate on this design)"


def _catalogue(*items: Requirement) -> Mapping[str, Requirement]:
    return MappingProxyType({item.key: item for item in items})


REQUIREMENTS: Mapping[str, Requirement] = _catalogue(
    Requirement(
        "min_observer_bandwidth",
        "Observer bandwidth, d → d̂ (−3 dB)",
        "bandwidth",
        "min",
        "analysis",
        "bandwidth",
    ),
    Requirement(
        "max_ramp_error", "Ramp error per unit slope", "ramp error", "max", "analysis", "ramp_error"
    ),
    Requirement(
        "max_noise_peak_gain",
        "Peak rate-noise gain, n → d̂",
        "noise gain",
        "max",
        "analysis",
        "noise_peak_gain",
    ),
    Requirement(
        "min_damping_ratio",
        "Observer damping ratio ζ",
        "damping",
        "min",
        "analysis",
        "damping_ratio",
    ),
    Requirement(
        "max_observer_settling_time",
        "Observer 2 % settling time of e",
        "settling",
        "max",
        "analysis",
        "settling_time",
    ),
    Requirement(
        "min_separation_ratio",
        "Observer / loop bandwidth ratio",
        "separation",
        "min",
        "analysis",
        "separation_ratio",
    ),
    Requirement(
        "max_estimation_error_bound",
        "Bound on |e| = |d − d̂|, bζ‖h‖₁",
        "error bound",
        "max",
        "bound",
        "estimation_error_bound",
    ),
    Requirement(
        "max_attitude_error_bound",
        "Attitude-error bound",
        "attitude bound",
        "max",
        "bound",
        "attitude_error_bound",
    ),
    Requirement(
        "max_attitude_error",
        "Simulated attitude error after the transient",
        "attitude error",
        "max",
        "simulation",
        "max_error_after_transient",
    ),
    Requirement(
        "max_settling_time",
        "Simulated 2 % attitude settling time",
        "attitude settling",
        "max",
        "simulation",
        "settling_time",
    ),
    Requirement(
        "max_peak_torque", "Simulated peak torque", "torque", "max", "simulation", "peak_torque"
    ),
    Requirement(
        "min_phase_margin", "Loop phase margin", "phase margin", "min", "loop", "phase_margin"
    ),
    Requirement(
        "min_gain_margin",
        "Loop gain margin (distance of the gain from instability)",
        "gain margin",
        "min",
        "loop",
        "gain_margin",
    ),
    Requirement(
        "min_delay_margin", "Loop delay margin", "delay margin", "min", "loop", "delay_margin"
    ),
    Requirement(
        "max_sensitivity_peak",
        "Sensitivity peak Ms",
        "Ms",
        "max",
        "loop",
        "sensitivity_peak",
    ),
    Requirement(
        "epsilon_interval_stable",
        "Inertia-model error ε tolerated by the loop",
        "ε interval",
        "interval",
        "loop",
        "epsilon_stable",
    ),
)
"""Every requirement a design file may state, by key (the fields of ``schema.Requirements``)."""


def requirements_of_basis(basis: str) -> tuple[Requirement, ...]:
    """The requirements one basis decides, in catalogue order."""
    return tuple(item for item in REQUIREMENTS.values() if item.basis == basis)
