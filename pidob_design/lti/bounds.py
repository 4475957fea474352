"""The bounds chain of a design: bζ → b_e → attitude error bound, with pass/fail verdicts.

:func:`compute_bounds` answers the design review's questions (docs/theory.md §7–9):
how large can the estimation error become (three guaranteed bounds and the exact worst
case), how large then the attitude error (constant law, paper eqs. 11–13), and is the
switching gain large enough (region of attraction of α2 = β/|z2|). Each check becomes a
:class:`BoundCheck` with one of the four verdicts of
:class:`pidob_design.design.requirements.Verdict`: checks of the switching law the design does
not use are *not applicable*, and checks with no bound to compare are *not evaluated*.

The bounds assume Ĵ = J. With observer model mismatch the lumped disturbance has no a-priori
rate bound; a rate measured in simulation can be passed as ``empirical_rate`` and yields a
second, clearly labelled ``empirical`` set of bounds. The closed-loop check of the cascade
bound against the nonlinear simulation belongs to the simulation layer.

The per-axis bounds live in :mod:`.axis_bounds`, the checks in :mod:`.bound_checks`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from pidob_design.design.requirements import Verdict, combine_verdicts
from pidob_design.design.schema import AXES, Design
from pidob_design.display import format_plain, html_block, html_list, html_table
from pidob_design.lti.assumptions import BrokenAssumptions, design_broken_assumptions
from pidob_design.lti.axis_bounds import AxisBounds, axis_bounds
from pidob_design.lti.bound_checks import BoundCheck, bound_checks
from pidob_design.lti.rate_bound import (
    DisturbanceRateBound,
    disturbance_rate_bound,
    empirical_rate_bound,
)

__all__ = ["SUMMARY_ROWS", "AxisBounds", "BoundCheck", "BoundsReport", "compute_bounds"]


@dataclass(frozen=True)
class BoundsReport:
    """The bounds of a design, per axis, with verdicts and the assumptions they rest on.

    Attributes
    ----------
    design_name : str
        The design's name.
    law : str
        ``controller.law`` ("constant" or "switching").
    rate : DisturbanceRateBound
        bζ per axis with provenance.
    axes : tuple of three AxisBounds
        Roll, pitch, yaw.
    verdicts : tuple of BoundCheck
        The checks, each with its verdict.
    notes : tuple of str
        Assumptions and caveats.
    empirical : tuple of three AxisBounds or None
        Bounds from an empirical (simulated) rate, if one was supplied; labelled empirical.
    broken_assumptions : BrokenAssumptions
        The assumptions broken, for the observer bounds and for the cascade.
    """

    design_name: str
    law: str
    rate: DisturbanceRateBound
    axes: tuple[AxisBounds, AxisBounds, AxisBounds]
    verdicts: tuple[BoundCheck, ...]
    notes: tuple[str, ...]
    empirical: tuple[AxisBounds, AxisBounds, AxisBounds] | None = None
    broken_assumptions: BrokenAssumptions = field(default_factory=BrokenAssumptions)

    def axis(self, name: str) -> AxisBounds:
        """Return the bounds of axis ``name`` ("roll", "pitch" or "yaw")."""
        return self.axes[AXES.index(name)]

    @property
    def error_bounds(self) -> tuple[float, float, float]:
        """b_e per axis in rad/s² (NaN where none exists): see :attr:`AxisBounds.error_bound`."""
        roll, pitch, yaw = (item.error_bound for item in self.axes)
        return roll, pitch, yaw

    @property
    def guaranteed(self) -> bool:
        """True when every bound of every axis is a guarantee."""
        return all(
            item.guaranteed and item.observer.guaranteed and item.switching.guaranteed
            for item in self.axes
        )

    @property
    def verdict(self) -> Verdict:
        """The verdict of all checks together (:func:`~pidob_design.design.requirements.
        combine_verdicts`): a failure fails, a check not evaluated leaves it not evaluated."""
        return combine_verdicts(item.verdict for item in self.verdicts)

    @property
    def passed(self) -> bool:
        """True when the checks together pass: none fails and none is left unevaluated."""
        return self.verdict is Verdict.PASS

    def to_dict(self) -> dict[str, Any]:
        """Return the JSON document of ``pidob bounds --json`` (no NaN or infinity)."""
        data: dict[str, Any] = {
            "design": self.design_name,
            "law": self.law,
            "rate_bound": self.rate.to_dict(),
            "axes": {item.axis: item.to_dict() for item in self.axes},
            "verdicts": [item.to_dict() for item in self.verdicts],
            "verdict": self.verdict.value,
            "passed": self.passed,
            "guaranteed": self.guaranteed,
            "broken_assumptions": self.broken_assumptions.to_dict(),
            "notes": list(self.notes),
        }
        data["empirical"] = (
            None
            if self.empirical is None
            else {
                "label": "empirical: rate measured in simulation, not an a-priori guarantee",
                "axes": {item.axis: item.to_dict() for item in self.empirical},
            }
        )
        return data

    def _repr_html_(self) -> str:
        rows = [
            [label, unit, *(getter(item) for item in self.axes)]
            for label, unit, getter in SUMMARY_ROWS
        ]
        checks = [
            f"{item.verdict.value}: {item.name}" + (f" — {item.reason}" if item.reason else "")
            for item in self.verdicts
        ]
        caption = f"Bounds, design {self.design_name} ({self.law} law)"
        table = html_table(("quantity", "unit", *AXES), rows, caption=caption)
        return html_block("", table, html_list(checks), notes=self.notes)


def _status(guaranteed: bool, source: str) -> str:
    if guaranteed:
        return "guaranteed"
    return "empirical" if source == "empirical" else "estimate"


SUMMARY_ROWS = (
    ("bζ", "rad/s³", lambda a: f"{format_plain(a.observer.rate.value)} ({a.observer.rate.source})"),
    ("|e| exact bζ‖h‖₁", "rad/s²", lambda a: format_plain(a.observer.exact.error)),
    ("|e| invariant ellipsoid", "rad/s²", lambda a: format_plain(a.observer.ellipsoid.error)),
    ("|e| Lyapunov (Q = I)", "rad/s²", lambda a: format_plain(a.observer.lyapunov.error)),
    (
        "ellipsoid / exact",
        "–",
        lambda a: format_plain(a.observer.conservativeness["ellipsoid"]),
    ),
    (
        "Lyapunov / exact",
        "–",
        lambda a: format_plain(a.observer.conservativeness["lyapunov"]),
    ),
    ("t_e", "s", lambda a: format_plain(a.observer.settling_time)),
    ("|e| bounds are", "", lambda a: _status(a.observer.guaranteed, a.observer.rate.source)),
    ("attitude bound", "rad", lambda a: format_plain(a.attitude_bound)),
    ("attitude bound is", "", lambda a: _status(a.guaranteed, a.observer.rate.source)),
    ("switching β − b_e", "rad/s²", lambda a: format_plain(a.switching.beta_margin)),
    ("switching ROA |z2| <", "rad/s", lambda a: format_plain(a.switching.roa_z2)),
    ("z2(0)", "rad/s", lambda a: format_plain(a.switching.z2_initial)),
    ("z2(0) inside ROA", "", lambda a: "yes" if a.switching.initial_state_inside else "no"),
)
"""Rows of the human-readable table: label, unit, formatter of an AxisBounds."""


def compute_bounds(
    design: Design,
    *,
    empirical_rate: ArrayLike | None = None,
    empirical_method: str = "",
    settling_tolerance: float = 0.05,
    lyapunov_weight: ArrayLike | None = None,
    epsilon: ArrayLike | None = None,
    observed: Sequence[str] = (),
) -> BoundsReport:
    """Compute the bounds chain bζ → b_e → attitude error of ``design``, with verdicts.

    Parameters
    ----------
    design : Design
        Uses observer gains, controller (alpha, law, beta, switching, boundary_layer),
        disturbance (rate_bound, model, terms, expression, envelope), simulation (initial
        state, target, kinematics) and requirements (max_estimation_error_bound,
        max_attitude_error_bound).
    empirical_rate : array_like, shape (3,), optional
        max |ḋ| of the lumped disturbance measured in simulation (rad/s³), e.g. with
        mismatch; yields the ``empirical`` set, labelled as such. Never estimated here.
    empirical_method : str
        How the empirical rate was measured, reported verbatim.
    settling_tolerance : float
        Relative tolerance of t_e.
    lyapunov_weight : array_like, shape (2, 2), optional
        Q of the textbook bounds (identity by default).
    epsilon : array_like, shape (3,), optional
        Relative inertia errors ε of the observer of the run these bounds are for (paper
        eq. 16); None is the nominal run, Ĵ = J. A nonzero ε breaks ``inertia mismatch``.
    observed : sequence of str
        Assumptions a simulated run was seen to break (from
        :func:`~pidob_design.lti.assumptions.run_broken_assumptions`).

    Returns
    -------
    BoundsReport
        Every bound carries ``guaranteed`` and ``broken_assumptions``: a design that breaks an
        assumption of the bounds (unmodelled actuator lag, sampling, inertia mismatch, sensor
        noise, saturation, state leaving the envelope …) gets the same numbers as estimates.

    Examples
    --------
    >>> from pidob_design.design import load_design
    >>> report = compute_bounds(load_design("paper"))
    >>> round(report.axis("roll").observer.exact.error_gain, 4)
    0.1713
    """
    rate = disturbance_rate_bound(design)
    broken = design_broken_assumptions(
        design,
        rate_sources=[item.source for item in rate.axes],
        epsilon=None if epsilon is None else np.asarray(epsilon, dtype=float).reshape(3),
    ).merged(observed)
    axes = axis_bounds(design, rate, settling_tolerance, lyapunov_weight, broken)
    notes = [
        *rate.assumptions,
        "all bounds are ultimate bounds (t → ∞) for every |ζ| ≤ bζ; the exact bound is "
        "attained by ζ(t) = bζ sign(h(T − t)); t_e and the transient peak use the initial errors",
        "‖(η, e)‖₂ mixes rad/s and rad/s², as the paper's Lyapunov argument does",
        "the cascade bound on the attitude error is checked against the nonlinear closed loop "
        "by pidob_design.sim.bound_check (pidob bounds --empirical)",
    ]
    for item in rate.axes:
        notes.extend(f"{item.axis}: {note}" for note in item.notes)
    if broken.cascade:
        notes.append(
            "estimates, not guarantees: the design breaks assumptions of the bounds ("
            + ", ".join(broken.cascade)
            + "); the figures are those of the continuous-time loop with Ĵ = J"
        )
    epsilon = design.mismatch.epsilon
    if epsilon is not None and any(value != 0.0 for value in epsilon):
        notes.append(
            f"design.mismatch.epsilon = {tuple(epsilon)}: with Ĵ ≠ J the lumped disturbance "
            "has no a-priori bound; the bounds above hold for Ĵ = J only"
        )
    empirical = None
    if empirical_rate is not None:
        measured = empirical_rate_bound(empirical_rate, empirical_method or "simulation")
        empirical = axis_bounds(design, measured, settling_tolerance, lyapunov_weight, broken)
        notes.append("empirical bounds use a rate measured in simulation: not a guarantee")
        notes.append(
            "under mismatch the empirical attitude figure covers the observer's lumped-error "
            "term only; the attitude is driven by d − d̂, which adds the inertia-model error "
            "(pidob_design.sim.bound_check adds it)"
        )
    return BoundsReport(
        design_name=design.name,
        law=design.controller.law,
        rate=rate,
        axes=axes,
        verdicts=tuple(bound_checks(design, axes)),
        notes=tuple(notes),
        empirical=empirical,
        broken_assumptions=broken,
    )
