"""Result objects of the closed-loop bound check (:mod:`pidob_design.sim.bound_check`).

:class:`BoundValidation` holds one :class:`ScenarioBoundCheck` per simulated scenario, each
with three :class:`AxisBoundCheck` (roll, pitch, yaw) made of :class:`BoundComparison` items:
a simulated peak, the bound it is set against, the kind of bound (``guaranteed``,
``estimate``, ``empirical`` or ``assumption``), pass/fail and margin.
"""

from __future__ import annotations

import html
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from pidob_design.design.schema import AXES
from pidob_design.lti.bounds import BoundsReport, Verdict
from pidob_design.serialisation import finite_or_none
from pidob_design.sim.results import SimulationResult

__all__ = [
    "ABSOLUTE_TOLERANCE",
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


@dataclass(frozen=True)
class BoundComparison:
    """One simulated peak set against one bound: a pass/fail item with its margin.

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
        envelope); ``estimate``: bζ sampled from an expression; ``empirical``: built from
        quantities measured in this simulation, not a guarantee; ``assumption``: the
        simulated state against the envelope an a-priori bζ rests on.
    passed : bool
        simulated ≤ bound (with :data:`RELATIVE_TOLERANCE`, :data:`ABSOLUTE_TOLERANCE`).
    unit : str
    detail : str
        How the bound was formed.
    """

    name: str
    axis: str
    simulated: float
    bound: float
    kind: str
    passed: bool
    unit: str
    detail: str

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

    def verdict(self) -> Verdict:
        """Return this comparison as a :class:`~pidob_design.lti.bounds.Verdict`."""
        return Verdict(
            f"{self.name} ({self.kind})",
            finite_or_none(self.simulated),
            finite_or_none(self.bound),
            self.passed,
            finite_or_none(self.margin),
            self.unit,
            self.detail,
        )

    def to_dict(self) -> dict[str, Any]:
        """Return plain JSON-ready data (non-finite values become None)."""
        return {
            "name": self.name,
            "axis": self.axis,
            "simulated": finite_or_none(self.simulated),
            "bound": finite_or_none(self.bound),
            "kind": self.kind,
            "passed": self.passed,
            "margin": finite_or_none(self.margin),
            "ratio": finite_or_none(self.ratio),
            "unit": self.unit,
            "detail": self.detail,
        }


def compare_to_bound(
    name: str, axis: str, simulated: float, bound: float, kind: str, unit: str, detail: str
) -> BoundComparison:
    """Return the comparison simulated ≤ bound; it fails when either is not finite.

    The tolerance is :data:`RELATIVE_TOLERANCE` and :data:`ABSOLUTE_TOLERANCE`.
    """
    finite = bool(np.isfinite(simulated) and np.isfinite(bound))
    allowed = bound * (1.0 + RELATIVE_TOLERANCE) + ABSOLUTE_TOLERANCE
    passed = finite and simulated <= allowed
    return BoundComparison(
        name, axis, float(simulated), float(bound), kind, bool(passed), unit, detail
    )


@dataclass(frozen=True)
class AxisBoundCheck:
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
        Peak over t ≥ the window start of the free response of e and z1 (NaN: no linear
        cascade, e.g. the switching law).
    exact_error_bound, ellipsoid_error_bound, lyapunov_error_bound : float
        Guaranteed ultimate bounds on |e| (NaN when none applies).
    attitude_bound : float
        Guaranteed ultimate attitude bound of the bounds layer (NaN when none applies).
    empirical_error_bound, empirical_attitude_bound : float
        The exact |e| bound and the cascade from ``empirical_rate`` and ``model_error``
        (empirical, transient tail not included).
    late_time_attitude_bound : float
        (‖h‖₁·empirical_late_rate + late_model_error)·‖e → z1‖₁ + attitude_tail (empirical).
    observed_error_attitude_bound : float
        simulated_late_true_error·‖e → z1‖₁: the cascade of the simulated error itself, the
        reading of BRIEF §3.6's "b_e/15" (empirical, not a bound).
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
    exact_error_bound: float
    ellipsoid_error_bound: float
    lyapunov_error_bound: float
    attitude_bound: float
    empirical_error_bound: float
    empirical_attitude_bound: float
    late_time_attitude_bound: float
    observed_error_attitude_bound: float
    comparisons: tuple[BoundComparison, ...]

    @property
    def ratio(self) -> float:
        """late_time_attitude_bound / simulated_late_attitude_error (NaN if undefined)."""
        return _ratio(self.late_time_attitude_bound, self.simulated_late_attitude_error)

    @property
    def observed_error_ratio(self) -> float:
        """observed_error_attitude_bound / simulated_late_attitude_error."""
        return _ratio(self.observed_error_attitude_bound, self.simulated_late_attitude_error)

    @property
    def passed(self) -> bool:
        """True when every comparison of the axis passes."""
        return all(item.passed for item in self.comparisons)

    def to_dict(self) -> dict[str, Any]:
        """Return the per-axis block of ``pidob bounds --empirical --json``."""
        names = [name for name in self.__dataclass_fields__ if name not in ("axis", "comparisons")]
        data: dict[str, Any] = {name: finite_or_none(getattr(self, name)) for name in names}
        data["axis"] = self.axis
        data["empirical_rate_label"] = EMPIRICAL_LABEL
        data["ratio"] = finite_or_none(self.ratio)
        data["observed_error_ratio"] = finite_or_none(self.observed_error_ratio)
        data["passed"] = self.passed
        data["comparisons"] = [item.to_dict() for item in self.comparisons]
        return data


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

    def axis(self, name: str) -> AxisBoundCheck:
        """Return the check of axis ``name``."""
        return self.axes[AXES.index(name)]

    @property
    def comparisons(self) -> tuple[BoundComparison, ...]:
        """Every pass/fail item of the scenario."""
        return (*self.envelope, *(item for axis in self.axes for item in axis.comparisons))

    @property
    def passed(self) -> bool:
        """True when every comparison passes and the run did not diverge."""
        return not self.diverged and all(item.passed for item in self.comparisons)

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
            "passed": self.passed,
            "axes": {item.axis: item.to_dict() for item in self.axes},
            "envelope": [item.to_dict() for item in self.envelope],
            "notes": list(self.notes),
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
        """Every pass/fail item, scenario by scenario."""
        return tuple(item for scenario in self.scenarios for item in scenario.comparisons)

    @property
    def verdicts(self) -> tuple[Verdict, ...]:
        """The comparisons as Verdicts, names prefixed by the scenario, for report summaries."""
        result = []
        for scenario in self.scenarios:
            for item in scenario.comparisons:
                verdict = item.verdict()
                name = f"closed loop, {scenario.scenario}: {verdict.name}"
                result.append(replace(verdict, name=name))
        return tuple(result)

    @property
    def passed(self) -> bool:
        """True when every scenario passes."""
        return all(item.passed for item in self.scenarios)

    def to_dict(self, include_bounds: bool = True) -> dict[str, Any]:
        """Return plain JSON-ready data (no NaN or infinity)."""
        return {
            "design": self.design_name,
            "label": "closed-loop check: simulated peaks against guaranteed and empirical bounds",
            "passed": self.passed,
            "scenarios": {item.scenario: item.to_dict(include_bounds) for item in self.scenarios},
            "notes": list(self.notes),
        }

    def _repr_html_(self) -> str:
        parts = [
            f"<div><p><b>Closed-loop bound check, design {html.escape(self.design_name)}</b>"
            f" — {'PASS' if self.passed else 'FAIL'}</p>"
        ]
        header = "".join(f"<th>{axis}</th>" for axis in AXES)
        for scenario in self.scenarios:
            rows = []
            for label, unit, getter in SUMMARY_ROWS:
                cells = "".join(f"<td>{html.escape(getter(item))}</td>" for item in scenario.axes)
                rows.append(f"<tr><td>{html.escape(label)}</td><td>{unit}</td>{cells}</tr>")
            items = "".join(
                f"<li>{'PASS' if item.passed else 'FAIL'} ({html.escape(item.kind)}): "
                f"{html.escape(item.name)}: {_format(item.simulated)} ≤ {_format(item.bound)} "
                f"{html.escape(item.unit)}</li>"
                for item in scenario.comparisons
            )
            notes = "".join(f"<li>{html.escape(note)}</li>" for note in scenario.notes)
            parts.append(
                f"<table><caption>{html.escape(scenario.scenario)} (ε = "
                f"{html.escape(str(list(scenario.epsilon)))}; "
                f"{html.escape(scenario.a_priori_statement)})</caption><tr><th>quantity</th>"
                f"<th>unit</th>{header}</tr>{''.join(rows)}</table><ul>{items}</ul>"
                f"<ul>{notes}</ul>"
            )
        parts.append("".join(f"<p>{html.escape(note)}</p>" for note in self.notes) + "</div>")
        return "".join(parts)


def _format(value: float | None, digits: int = 4) -> str:
    value = finite_or_none(value)
    return "–" if value is None else f"{value:.{digits}g}"


SUMMARY_ROWS = (
    ("|e| window starts (t_e)", "s", lambda a: _format(a.estimation_start)),
    ("late |e| simulated", "rad/s²", lambda a: _format(a.simulated_late_error)),
    ("|e| exact bound (a priori)", "rad/s²", lambda a: _format(a.exact_error_bound)),
    ("late |z1| simulated", "rad", lambda a: _format(a.simulated_late_attitude_error)),
    ("attitude bound (a priori)", "rad", lambda a: _format(a.attitude_bound)),
    ("max |ζ| simulated (empirical)", "rad/s³", lambda a: _format(a.empirical_rate)),
    ("late max |ζ| (empirical)", "rad/s³", lambda a: _format(a.empirical_late_rate)),
    ("late-time attitude bound (empirical)", "rad", lambda a: _format(a.late_time_attitude_bound)),
    ("late-time bound / simulated", "–", lambda a: _format(a.ratio, 3)),
    ("cascade of simulated |d − d̂|", "rad", lambda a: _format(a.observed_error_attitude_bound)),
    ("axis checks", "", lambda a: "pass" if a.passed else "FAIL"),
)
"""Rows of the human-readable table: label, unit, formatter of an AxisBoundCheck."""
