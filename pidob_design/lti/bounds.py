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
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from pidob_design.design.requirements import (
    REQUIREMENTS,
    Judgement,
    Verdict,
    combine_verdicts,
    judge,
    not_evaluated,
)
from pidob_design.design.schema import AXES, Design
from pidob_design.display import format_plain, html_block, html_list, html_table
from pidob_design.lti.assumptions import BrokenAssumptions, design_broken_assumptions
from pidob_design.lti.controller_bounds import ControllerBounds, controller_error_bounds
from pidob_design.lti.observer_bounds import ObserverBounds, observer_error_bounds
from pidob_design.lti.rate_bound import (
    DisturbanceRateBound,
    body_rates,
    disturbance_rate_bound,
    empirical_rate_bound,
    initial_disturbance,
)
from pidob_design.lti.switching import SwitchingAnalysis, switching_analysis
from pidob_design.serialisation import Serialisable, finite_or_none

__all__ = ["SUMMARY_ROWS", "AxisBounds", "BoundCheck", "BoundsReport", "compute_bounds"]


@dataclass(frozen=True)
class BoundCheck(Serialisable):
    """One check of the bounds chain for the report's summary, with its verdict.

    Attributes
    ----------
    name : str
        What is checked, e.g. ``"roll: switching gain β > b_e"``.
    value : float or None
        The computed quantity.
    limit : float or None
        The limit it is compared with.
    verdict : Verdict
        Pass, fail, not evaluated (nothing to compare) or not applicable (a law not in use).
    margin : float or None
        Signed distance to the limit in the passing direction (positive passes).
    unit : str
        Unit of value, limit and margin.
    detail : str
        How the numbers were obtained.
    reason : str
        Why this verdict, in words (the comparison, or why none was made).
    """

    name: str
    value: float | None
    limit: float | None
    verdict: Verdict
    margin: float | None
    unit: str
    detail: str
    reason: str = ""

    json_properties = ("passed",)

    @property
    def passed(self) -> bool | None:
        """True for a pass, False for a failure, None when not evaluated or not applicable."""
        return self.verdict.passed

    @classmethod
    def from_judgement(cls, name: str, judgement: Judgement, unit: str, detail: str) -> BoundCheck:
        """The check ``name`` as ``judgement`` decided it."""
        value, limit = judgement.value, judgement.limit
        return cls(
            name,
            finite_or_none(value) if not isinstance(value, tuple) else None,
            finite_or_none(limit) if not isinstance(limit, tuple) else None,
            judgement.verdict,
            judgement.slack,
            unit,
            detail,
            judgement.reason,
        )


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


def _limit_check(
    name: str,
    value: float,
    limit: float,
    unit: str,
    detail: str,
    *,
    direction: str = "max",
    strict: bool = False,
    missing: str = "",
) -> BoundCheck:
    """``name`` judged by the one rule of :func:`pidob_design.design.requirements.judge`."""
    judgement = judge(
        value, limit, direction, unit=unit, strict=strict, reason=missing or "no finite value"
    )
    return BoundCheck.from_judgement(name, judgement, unit, detail)


def _guarantee_check(check: BoundCheck, broken: tuple[str, ...]) -> BoundCheck:
    """A requirement on a guaranteed bound: with broken assumptions the figure is an estimate,
    so the requirement is not evaluated; what the estimate would give stays in the reason."""
    if not broken or check.verdict is Verdict.NOT_EVALUATED:
        return check
    reason = (
        f"no guarantee (broken assumptions: {', '.join(broken)}); "
        f"the estimate would {check.verdict.value}: {check.reason}"
    )
    return replace(check, verdict=Verdict.NOT_EVALUATED, reason=reason)


def _not_in_use(check: BoundCheck, context: str) -> BoundCheck:
    """``check`` of a law the design does not use: informational, its outcome kept as text."""
    outcome = f"would {check.verdict.value}: {check.reason}" if check.reason else ""
    reason = context + (f"; for reference it {outcome}" if outcome else "")
    return BoundCheck(
        check.name,
        check.value,
        check.limit,
        Verdict.NOT_APPLICABLE,
        check.margin,
        check.unit,
        check.detail,
        reason,
    )


def _verdicts(design: Design, axes: tuple[AxisBounds, ...]) -> list[BoundCheck]:
    requirements = design.requirements
    verdicts: list[BoundCheck] = []
    for item in axes:
        observer, name = item.observer, item.axis
        no_rate = ""
        if observer.rate.value is None:
            methods = "; ".join(c.method for c in observer.rate.components)
            no_rate = f"no a-priori bound on ζ = ḋ ({methods})"
            verdicts.append(
                BoundCheck.from_judgement(
                    f"{name}: a-priori bound on ζ = ḋ",
                    not_evaluated(f"{no_rate}: the guaranteed bounds cannot be formed"),
                    "rad/s³",
                    methods,
                )
            )
        if not observer.stable:
            verdicts.append(
                BoundCheck(
                    f"{name}: guaranteed |e| bound exists (observer error dynamics stable)",
                    None,
                    None,
                    Verdict.FAIL,
                    None,
                    "",
                    f"k1 = {observer.k1:g}, k2 = {observer.k2:g}: need k1 > 0 and k2 > 0",
                    "the observer error dynamics are unstable: no bound exists",
                )
            )
        exact, ellipsoid, textbook = (
            observer.exact.error_gain,
            observer.ellipsoid.error_gain,
            observer.lyapunov.error_gain,
        )
        ordered = bool(textbook >= ellipsoid >= exact * (1 - 1e-9) and np.isfinite(textbook))
        verdicts.append(
            BoundCheck(
                f"{name}: bounds ordered Lyapunov ≥ ellipsoid ≥ exact",
                finite_or_none(ellipsoid / exact) if exact > 0 else None,
                1.0,
                Verdict.PASS if ordered else Verdict.FAIL,
                finite_or_none(ellipsoid / exact - 1.0) if exact > 0 else None,
                "ratio",
                f"per unit bζ: exact {exact:.6g} s, ellipsoid {ellipsoid:.6g} s, "
                f"Lyapunov {textbook:.6g} s",
                "ordered" if ordered else "not ordered",
            )
        )
        if requirements.max_estimation_error_bound is not None:
            verdicts.append(
                _guarantee_check(
                    _limit_check(
                        f"{name}: |e| bound ≤ max_estimation_error_bound",
                        observer.exact.error,
                        requirements.max_estimation_error_bound,
                        REQUIREMENTS["max_estimation_error_bound"].unit,
                        f"exact worst case bζ‖h‖₁, bζ {observer.rate.source}",
                        missing=no_rate or "no finite bound on |e|",
                    ),
                    observer.broken_assumptions,
                )
            )
        alpha_odd, alpha_even = item.controller.alpha_odd, item.controller.alpha_even
        verdicts.append(
            _limit_check(
                f"{name}: backstepping error dynamics stable (α1 > 0, α2 > α1)",
                min(alpha_odd, alpha_even - alpha_odd),
                0.0,
                "1/s",
                f"slowest pole rate min(α1, α2 − α1); poles −α1 = {-alpha_odd:g}, "
                f"−(α2 − α1) = {alpha_odd - alpha_even:g}",
                direction="min",
                strict=True,
            )
        )
        if requirements.max_attitude_error_bound is not None:
            verdicts.append(
                _guarantee_check(
                    _limit_check(
                        f"{name}: attitude bound ≤ max_attitude_error_bound",
                        item.attitude_bound,
                        requirements.max_attitude_error_bound,
                        REQUIREMENTS["max_attitude_error_bound"].unit,
                        item.attitude_bound_method,
                        missing=no_rate
                        or f"no guaranteed attitude bound ({item.attitude_bound_method})",
                    ),
                    tuple(dict.fromkeys((*observer.broken_assumptions, *item.broken_assumptions))),
                )
            )
        verdicts.extend(_switching_checks(item, no_rate))
    return verdicts


def _switching_checks(item: AxisBounds, no_rate: str) -> list[BoundCheck]:
    """The switching law's gain and region-of-attraction checks; not applicable when the
    design uses the constant law."""
    switching, name = item.switching, item.axis
    if switching.active:
        context, prefix = "the design's law", f"{name}: switching law"
    else:
        context = "the paper's proof law α2 = β/|z2|; the design uses the constant law"
        prefix = f"{name}: proof's switching law (not in use)"
    missing = no_rate or "no finite bound b_e"
    gain = _limit_check(
        f"{prefix}: gain β > b_e",
        switching.beta,
        switching.error_bound,
        "rad/s²",
        f"{context}; margin β − b_e",
        direction="min",
        strict=True,
        missing=missing,
    )
    region_name = f"{prefix}: z2(0) inside region of attraction"
    if np.isfinite(switching.roa_z2):
        region = _limit_check(
            region_name,
            abs(switching.z2_initial),
            switching.roa_z2,
            "rad/s",
            f"{context}; |z2(0)| < (β − b_e)/α1"
            + ("; diverges for every admissible e" if switching.diverges else ""),
            missing=missing,
        )
    elif gain.verdict is Verdict.NOT_EVALUATED:
        region = BoundCheck.from_judgement(region_name, not_evaluated(missing), "rad/s", context)
    else:
        region = BoundCheck(
            region_name,
            abs(switching.z2_initial),
            None,
            Verdict.FAIL,
            None,
            "rad/s",
            f"{context}; no region of attraction (β ≤ b_e)",
            "no region of attraction: β ≤ b_e",
        )
    checks = [gain, region]
    if not switching.active:
        reason = "not in use: the design uses the constant law"
        checks = [_not_in_use(check, reason) for check in checks]
    return checks


def _observer_axes(
    design: Design,
    rate: DisturbanceRateBound,
    tolerance: float,
    weight: ArrayLike | None,
    broken: BrokenAssumptions,
) -> tuple[AxisBounds, AxisBounds, AxisBounds]:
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
    axes = _observer_axes(design, rate, settling_tolerance, lyapunov_weight, broken)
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
        empirical = _observer_axes(design, measured, settling_tolerance, lyapunov_weight, broken)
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
        verdicts=tuple(_verdicts(design, axes)),
        notes=tuple(notes),
        empirical=empirical,
        broken_assumptions=broken,
    )
