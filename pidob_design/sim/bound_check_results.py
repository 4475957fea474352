"""Result objects of the closed-loop bound check (:mod:`pidob_design.sim.bound_check`).

:class:`BoundValidation` holds one :class:`ScenarioBoundCheck` per simulated scenario, each
with three :class:`AxisBoundCheck` (roll, pitch, yaw) made of :class:`BoundComparison` items:
a simulated peak, the bound it is set against, the kind of bound (``guaranteed``,
``estimate``, ``empirical`` or ``assumption``), its verdict and margin. A comparison with no
finite bound is *not evaluated*; a scenario with nothing to compare does not pass. A
comparison with an estimate or an empirical figure is informational: such a figure can be
exceeded, so its verdict is *not applicable* and :attr:`BoundComparison.within` records what
the comparison found.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from pidob_design.design.requirements import (
    Judgement,
    Verdict,
    combine_verdicts,
    judge,
    not_evaluated,
)
from pidob_design.design.schema import AXES
from pidob_design.display import format_plain, html_block, html_list, html_table
from pidob_design.lti.bounds import BoundCheck, BoundsReport
from pidob_design.serialisation import Serialisable, finite_or_none
from pidob_design.sim.results import SimulationResult

__all__ = [
    "ABSOLUTE_TOLERANCE",
    "INFORMATIONAL_KINDS",
    "RELATIVE_TOLERANCE",
    "SUMMARY_ROWS",
    "AxisBoundCheck",
    "BoundComparison",
    "BoundValidation",
    "ScenarioBoundCheck",
    "compare_to_bound",
]

RELATIVE_TOLERANCE = 1e-6
"""A comparison passes when simulated ≤ bound·(1 + RELATIVE_TOLERANCE) + ABSOLUTE_TOLERANCE:
room for the RK4 integration error at the design's step (an equality case, e.g. a yaw axis
whose late error is the transient tail alone, must not fail on rounding)."""
ABSOLUTE_TOLERANCE = 1e-12
"""Absolute part of the comparison tolerance, in the unit of the quantity."""

EMPIRICAL_LABEL = "empirical: measured on one simulated trajectory, not an a-priori guarantee"

INFORMATIONAL_KINDS = ("estimate", "empirical")
"""Kinds of bound a simulated peak may exceed without anything being wrong: comparisons with
them are *not applicable* (informational), never a pass or a failure."""


@dataclass(frozen=True)
class BoundComparison(Serialisable):
    """One simulated peak set against one bound: a verdict with its margin.

    Attributes
    ----------
    name : str
        What is compared, e.g. ``"roll: late |e| ≤ exact bound"``.
    axis : str
        ``"roll"``, ``"pitch"``, ``"yaw"`` or ``"all"``.
    simulated : float
        The simulated peak (NaN if the run gave none).
    bound : float
        The bound it is compared with, transient tail included.
    kind : {"guaranteed", "estimate", "empirical", "assumption"}
        ``guaranteed``: an a-priori bound (bζ given or bounded from the model over the
        envelope, its assumptions holding); ``estimate``: an a-priori figure whose
        assumptions the design breaks (or whose bζ was sampled); ``empirical``: built from
        quantities measured in this simulation; ``assumption``: the simulated state against
        the envelope an a-priori bζ rests on. Estimates and empirical figures are
        :data:`INFORMATIONAL_KINDS`.
    verdict : Verdict
        For ``guaranteed`` and ``assumption``: pass when simulated ≤ bound (with
        :data:`RELATIVE_TOLERANCE`, :data:`ABSOLUTE_TOLERANCE`), not evaluated when there is
        no finite bound, fail otherwise (a simulated value that is not finite fails). For an
        informational kind: not applicable.
    unit : str
    detail : str
        How the bound was formed.
    reason : str
        The comparison made, or why none was.
    within : bool or None
        What the comparison found, whatever the verdict: True when simulated ≤ bound (with
        the tolerance), False when not, None when there was nothing to compare.
    """

    name: str
    axis: str
    simulated: float
    bound: float
    kind: str
    verdict: Verdict
    unit: str
    detail: str
    reason: str = ""
    within: bool | None = None

    json_properties = ("passed", "margin", "ratio")

    @property
    def passed(self) -> bool | None:
        """True for a pass, False for a failure, None when not evaluated."""
        return self.verdict.passed

    @property
    def margin(self) -> float:
        """bound − simulated (positive passes), in ``unit``."""
        return float(self.bound - self.simulated)

    @property
    def ratio(self) -> float:
        """bound / simulated (NaN when simulated is 0 or not finite)."""
        if not (np.isfinite(self.simulated) and self.simulated > 0.0):
            return float("nan")
        return float(self.bound / self.simulated)

    def as_check(self) -> BoundCheck:
        """Return this comparison as a :class:`~pidob_design.lti.bounds.BoundCheck`."""
        return BoundCheck(
            f"{self.name} ({self.kind})",
            finite_or_none(self.simulated),
            finite_or_none(self.bound),
            self.verdict,
            finite_or_none(self.margin),
            self.unit,
            self.detail,
            self.reason,
        )


def compare_to_bound(
    name: str, axis: str, simulated: float, bound: float, kind: str, unit: str, detail: str
) -> BoundComparison:
    """Return the comparison simulated ≤ bound, judged by the one rule of
    :func:`pidob_design.design.requirements.judge`.

    The tolerance is :data:`RELATIVE_TOLERANCE` and :data:`ABSOLUTE_TOLERANCE`. With no
    finite bound there is nothing to compare: *not evaluated*. A simulated value that is not
    finite fails. A ``kind`` in :data:`INFORMATIONAL_KINDS` makes the verdict *not
    applicable* (an estimate or an empirical figure decides nothing); what the comparison
    found stays in ``within`` and in the reason.
    """
    judgement: Judgement
    if not np.isfinite(bound):
        judgement = not_evaluated("no finite bound to compare with")
    elif not np.isfinite(simulated):
        judgement = Judgement(Verdict.FAIL, "the simulated value is not finite")
    else:
        judgement = judge(
            float(simulated),
            float(bound),
            "max",
            unit=unit,
            relative_tolerance=RELATIVE_TOLERANCE,
            absolute_tolerance=ABSOLUTE_TOLERANCE,
        )
    verdict, reason, within = judgement.verdict, judgement.reason, judgement.passed
    if kind in INFORMATIONAL_KINDS:
        found = {True: "within", False: "exceeds"}.get(within, "nothing compared")
        reason = f"informational ({kind} figure, decides nothing; {found}): {reason}"
        verdict = Verdict.NOT_APPLICABLE
    return BoundComparison(
        name, axis, float(simulated), float(bound), kind, verdict, unit, detail, reason, within
    )


@dataclass(frozen=True)
class AxisBoundCheck(Serialisable):
    """Simulated peaks and bounds of one axis in one scenario.

    Errors: e = lumped − d̂ is the observer's error (the state of its error dynamics, rad/s²);
    d − d̂ drives the attitude. Without mismatch both are d − d̂. Bounds include the
    transient tail; rates are in rad/s³, attitude errors in rad.

    Attributes
    ----------
    axis : str
    estimation_start : float
        Start in s of the late window for |e|: t_e of the bounds layer when finite and
        inside the run, else the transient.
    simulated_late_error : float
        max |e| for t ≥ ``estimation_start``.
    simulated_late_true_error : float
        max |d − d̂| for t ≥ ``attitude_start``.
    simulated_late_attitude_error : float
        max |z1| = max |x1ᵈ − x1| for t ≥ ``attitude_start`` (the transient).
    a_priori_rate : float
        bζ of the bounds layer (NaN when none applies, e.g. with mismatch).
    empirical_rate, empirical_late_rate : float
        max |ζ| over the run and over t ≥ transient, by finite differences (empirical).
    model_error, late_model_error : float
        max |lumped − d| over the run and over t ≥ transient (0 without mismatch).
    error_tail, attitude_tail : float
        Peak over t ≥ the window start of the free response of e and z1 from the initial
        state (NaN: no linear cascade, e.g. the switching law).
    late_window_tail : float
        Peak over t ≥ transient of the free response of z1 from the *simulated* state
        (η, e, z1, z2) at the transient: what the cascade remembers of t < transient (NaN:
        no linear cascade).
    exact_error_bound, ellipsoid_error_bound, lyapunov_error_bound : float
        Guaranteed ultimate bounds on |e| (NaN when none applies).
    attitude_bound : float
        Guaranteed ultimate attitude bound of the bounds layer (NaN when none applies).
    empirical_error_bound, empirical_attitude_bound : float
        The exact |e| bound and the cascade from ``empirical_rate`` and ``model_error``
        (empirical, transient tail not included).
    late_time_attitude_bound : float
        (‖h‖₁·empirical_late_rate + late_model_error)·‖e → z1‖₁ + late_window_tail
        (empirical).
    observed_error_attitude_bound : float
        simulated_late_true_error·‖e → z1‖₁: the cascade of the simulated error itself, the
        cascade bound b_e/15 of docs/theory.md (8.6) read with that b_e (empirical, not a bound).
    comparisons : tuple of BoundComparison
    """

    axis: str
    estimation_start: float
    simulated_late_error: float
    simulated_late_true_error: float
    simulated_late_attitude_error: float
    a_priori_rate: float
    empirical_rate: float
    empirical_late_rate: float
    model_error: float
    late_model_error: float
    error_tail: float
    attitude_tail: float
    late_window_tail: float
    exact_error_bound: float
    ellipsoid_error_bound: float
    lyapunov_error_bound: float
    attitude_bound: float
    empirical_error_bound: float
    empirical_attitude_bound: float
    late_time_attitude_bound: float
    observed_error_attitude_bound: float
    comparisons: tuple[BoundComparison, ...]

    json_properties = ("ratio", "observed_error_ratio", "verdict", "passed")

    @property
    def ratio(self) -> float:
        """late_time_attitude_bound / simulated_late_attitude_error (NaN if undefined)."""
        return _ratio(self.late_time_attitude_bound, self.simulated_late_attitude_error)

    @property
    def observed_error_ratio(self) -> float:
        """observed_error_attitude_bound / simulated_late_attitude_error."""
        return _ratio(self.observed_error_attitude_bound, self.simulated_late_attitude_error)

    @property
    def verdict(self) -> Verdict:
        """The comparisons of the axis together (:func:`~pidob_design.design.requirements.
        combine_verdicts`): none compared is *not evaluated*, never a pass; informational
        ones alone are *not applicable*."""
        return combine_verdicts(item.verdict for item in self.comparisons)

    @property
    def passed(self) -> bool | None:
        """True for a pass, False for a failure, None when nothing was decided."""
        return self.verdict.passed

    def to_dict(self) -> dict[str, Any]:
        """Return the per-axis block of ``pidob bounds --empirical --json``."""
        return {**super().to_dict(), "empirical_rate_label": EMPIRICAL_LABEL}


def _ratio(value: float, reference: float) -> float:
    if not (np.isfinite(value) and np.isfinite(reference) and reference > 0.0):
        return float("nan")
    return float(value / reference)


@dataclass(frozen=True)
class ScenarioBoundCheck:
    """The check of one simulated scenario ("nominal" Ĵ = J, or "mismatch").

    Attributes
    ----------
    scenario : {"nominal", "mismatch"}
    epsilon : tuple of three floats
        ε of Ĵ = J(I + diag ε).
    a_priori_bound : bool
        Whether guaranteed (or estimated) a-priori bounds apply to this run.
    a_priori_statement : str
        Why, in words.
    attitude_start : float
        Start in s of the late window for |z1| and the late-time rate (the transient).
    rate_method : str
        How the empirical rate was measured.
    bounds : BoundsReport
        :func:`compute_bounds` with the empirical rate of this run (its ``empirical`` set).
    axes : tuple of three AxisBoundCheck
    envelope : tuple of BoundComparison
        The simulated state against the envelope the a-priori bζ assumes (may be empty).
    diverged : bool
    notes : tuple of str
    simulation : SimulationResult
        The simulated run itself (traces for figures); not part of ``to_dict``.
    observed_assumptions : tuple of str
        Assumptions of the bounds the run was seen to break (saturation, the state leaving
        the bζ envelope); they are part of ``bounds`` (its figures become estimates).
    """

    scenario: str
    epsilon: tuple[float, float, float]
    a_priori_bound: bool
    a_priori_statement: str
    attitude_start: float
    rate_method: str
    bounds: BoundsReport
    axes: tuple[AxisBoundCheck, AxisBoundCheck, AxisBoundCheck]
    envelope: tuple[BoundComparison, ...]
    diverged: bool
    notes: tuple[str, ...]
    simulation: SimulationResult = field(repr=False, compare=False)
    observed_assumptions: tuple[str, ...] = ()

    def axis(self, name: str) -> AxisBoundCheck:
        """Return the check of axis ``name``."""
        return self.axes[AXES.index(name)]

    @property
    def comparisons(self) -> tuple[BoundComparison, ...]:
        """Every comparison of the scenario, pass/fail and informational."""
        return (*self.envelope, *(item for axis in self.axes for item in axis.comparisons))

    @property
    def verdict(self) -> Verdict:
        """Fail when the run diverged, else the comparisons together (none compared: not
        evaluated)."""
        if self.diverged:
            return Verdict.FAIL
        return combine_verdicts(item.verdict for item in self.comparisons)

    @property
    def passed(self) -> bool | None:
        """True for a pass, False for a failure (or a diverged run), None when nothing was
        decided (nothing compared, or informational comparisons only)."""
        return self.verdict.passed

    def to_dict(self, include_bounds: bool = True) -> dict[str, Any]:
        """Return plain JSON-ready data; ``include_bounds`` adds the full BoundsReport."""
        data: dict[str, Any] = {
            "scenario": self.scenario,
            "epsilon": list(self.epsilon),
            "a_priori_bound": self.a_priori_bound,
            "a_priori_statement": self.a_priori_statement,
            "attitude_start": self.attitude_start,
            "rate_method": self.rate_method,
            "diverged": self.diverged,
            "verdict": self.verdict.value,
            "passed": self.passed,
            "axes": {item.axis: item.to_dict() for item in self.axes},
            "envelope": [item.to_dict() for item in self.envelope],
            "notes": list(self.notes),
            "observed_assumptions": list(self.observed_assumptions),
        }
        if include_bounds:
            data["bounds"] = self.bounds.to_dict()
        return data


@dataclass(frozen=True)
class BoundValidation:
    """Simulated peaks set against the guaranteed and empirical bounds of a design.

    Attributes
    ----------
    design_name : str
    scenarios : tuple of ScenarioBoundCheck
        ``nominal`` first, then ``mismatch`` when asked for.
    notes : tuple of str
    """

    design_name: str
    scenarios: tuple[ScenarioBoundCheck, ...]
    notes: tuple[str, ...]

    def scenario(self, name: str) -> ScenarioBoundCheck:
        """Return the scenario ``"nominal"`` or ``"mismatch"``."""
        for item in self.scenarios:
            if item.scenario == name:
                return item
        raise KeyError(name)

    @property
    def comparisons(self) -> tuple[BoundComparison, ...]:
        """Every comparison, scenario by scenario."""
        return tuple(item for scenario in self.scenarios for item in scenario.comparisons)

    @property
    def verdicts(self) -> tuple[BoundCheck, ...]:
        """The comparisons as BoundChecks, names prefixed by the scenario, for summaries."""
        result = []
        for scenario in self.scenarios:
            for item in scenario.comparisons:
                check = item.as_check()
                name = f"closed loop, {scenario.scenario}: {check.name}"
                result.append(replace(check, name=name))
        return tuple(result)

    @property
    def verdict(self) -> Verdict:
        """The scenarios together."""
        return combine_verdicts(item.verdict for item in self.scenarios)

    @property
    def passed(self) -> bool | None:
        """True for a pass, False for a failure, None when nothing was decided."""
        return self.verdict.passed

    def to_dict(self, include_bounds: bool = True) -> dict[str, Any]:
        """Return plain JSON-ready data (no NaN or infinity)."""
        return {
            "design": self.design_name,
            "label": "closed-loop check: simulated peaks against the a-priori bounds (pass/fail) "
            "and the estimates and empirical figures (informational)",
            "verdict": self.verdict.value,
            "passed": self.passed,
            "scenarios": {item.scenario: item.to_dict(include_bounds) for item in self.scenarios},
            "notes": list(self.notes),
        }

    def _repr_html_(self) -> str:
        parts = []
        for scenario in self.scenarios:
            rows = [
                [label, unit, *(getter(item) for item in scenario.axes)]
                for label, unit, getter in SUMMARY_ROWS
            ]
            caption = (
                f"{scenario.scenario} (ε = {list(scenario.epsilon)}; {scenario.a_priori_statement})"
            )
            checks = [
                f"{item.verdict.value} ({item.kind}): {item.name}: {item.reason}"
                for item in scenario.comparisons
            ]
            parts += [
                html_table(("quantity", "unit", *AXES), rows, caption=caption),
                html_list(checks),
                html_list(scenario.notes),
            ]
        title = f"Closed-loop bound check, design {self.design_name} — {self.verdict.value}"
        return html_block(title, *parts, notes=self.notes)


SUMMARY_ROWS = (
    ("|e| window starts (t_e)", "s", lambda a: format_plain(a.estimation_start)),
    ("late |e| simulated", "rad/s²", lambda a: format_plain(a.simulated_late_error)),
    ("|e| exact bound (a priori)", "rad/s²", lambda a: format_plain(a.exact_error_bound)),
    ("late |z1| simulated", "rad", lambda a: format_plain(a.simulated_late_attitude_error)),
    ("attitude bound (a priori)", "rad", lambda a: format_plain(a.attitude_bound)),
    ("max |ζ| simulated (empirical)", "rad/s³", lambda a: format_plain(a.empirical_rate)),
    ("late max |ζ| (empirical)", "rad/s³", lambda a: format_plain(a.empirical_late_rate)),
    (
        "late-time attitude bound (empirical)",
        "rad",
        lambda a: format_plain(a.late_time_attitude_bound),
    ),
    ("late-time bound / simulated", "–", lambda a: format_plain(a.ratio, 3)),
    (
        "cascade of simulated |d − d̂|",
        "rad",
        lambda a: format_plain(a.observed_error_attitude_bound),
    ),
    ("axis checks", "", lambda a: a.verdict.value),
)
"""Rows of the human-readable table: label, unit, formatter of an AxisBoundCheck."""
