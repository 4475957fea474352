"""The checks of the bounds chain, each with one of the four verdicts.

Each check of :func:`pidob_design.lti.bounds.compute_bounds` becomes a :class:`BoundCheck`
judged by the one rule of :func:`pidob_design.design.requirements.judge`: checks of the
switching law the design does not use are *not applicable*, checks with no bound to compare
are *not evaluated*, and a requirement on a bound whose assumptions the design breaks is not
evaluated either (the figure is then an estimate, docs/theory.md §7).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from pidob_design.design.requirements import (
    REQUIREMENTS,
    Judgement,
    Verdict,
    judge,
    not_evaluated,
)
from pidob_design.design.schema import Design
from pidob_design.lti.axis_bounds import AxisBounds
from pidob_design.serialisation import Serialisable, finite_or_none

__all__ = ["BoundCheck", "bound_checks"]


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


def bound_checks(design: Design, axes: tuple[AxisBounds, ...]) -> list[BoundCheck]:
    """Return the checks of the bounds chain of ``design`` on ``axes``, in report order.

    Per axis: the a-priori rate bound exists, the observer error dynamics are stable, the
    three |e| bounds are ordered, the design's requirements on the |e| and attitude bounds
    hold, the backstepping error dynamics are stable, and the switching law's gain and
    region of attraction (not applicable under the constant law).
    """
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
