"""The bounds chain of a design: bζ → b_e → attitude error bound, with pass/fail verdicts.

:func:`compute_bounds` answers the design review's questions (BRIEF §3.5–3.7, issue 5):
how large can the estimation error become (three guaranteed bounds and the exact worst
case), how large then the attitude error (constant law, paper eqs. 11–13), and is the
switching gain large enough (region of attraction of α2 = β/|z2|). Each check becomes a
:class:`Verdict` for the report's summary.

The bounds assume Ĵ = J. With observer model mismatch the lumped disturbance has no a-priori
rate bound; a rate measured in simulation can be passed as ``empirical_rate`` and yields a
second, clearly labelled ``empirical`` set of bounds. The closed-loop check of the cascade
bound against the nonlinear simulation belongs to the simulation layer.
"""

from __future__ import annotations

import html
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from pidob_design.design.schema import AXES, Design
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
from pidob_design.serialisation import finite_or_none

__all__ = ["SUMMARY_ROWS", "AxisBounds", "BoundsReport", "Verdict", "compute_bounds"]


@dataclass(frozen=True)
class Verdict:
    """One pass/fail check for the report's summary.

    Attributes
    ----------
    name : str
        What is checked, e.g. ``"roll: switching gain β > b_e"``.
    value : float or None
        The computed quantity.
    limit : float or None
        The limit it is compared with.
    passed : bool
        Whether the check passes.
    margin : float or None
        Signed distance to the limit in the passing direction (positive passes).
    unit : str
        Unit of value, limit and margin.
    detail : str
        How the numbers were obtained.
    """

    name: str
    value: float | None
    limit: float | None
    passed: bool
    margin: float | None
    unit: str
    detail: str

    def to_dict(self) -> dict[str, Any]:
        """Return plain JSON-ready data (non-finite values become None)."""
        return {
            "name": self.name,
            "value": finite_or_none(self.value),
            "limit": finite_or_none(self.limit),
            "passed": self.passed,
            "margin": finite_or_none(self.margin),
            "unit": self.unit,
            "detail": self.detail,
        }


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
        Guaranteed ultimate attitude error bound of the design's law, rad (NaN if none).
    attitude_bound_method : str
        How it was obtained.
    """

    axis: str
    observer: ObserverBounds
    controller: ControllerBounds
    switching: SwitchingAnalysis
    attitude_bound: float
    attitude_bound_method: str

    def to_dict(self) -> dict[str, Any]:
        """Return the per-axis JSON block of ``pidob bounds --json``."""
        observer = self.observer
        return {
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
    verdicts : tuple of Verdict
        The pass/fail checks.
    notes : tuple of str
        Assumptions and caveats.
    empirical : tuple of three AxisBounds or None
        Bounds from an empirical (simulated) rate, if one was supplied; labelled empirical.
    """

    design_name: str
    law: str
    rate: DisturbanceRateBound
    axes: tuple[AxisBounds, AxisBounds, AxisBounds]
    verdicts: tuple[Verdict, ...]
    notes: tuple[str, ...]
    empirical: tuple[AxisBounds, AxisBounds, AxisBounds] | None = None

    def axis(self, name: str) -> AxisBounds:
        """Return the bounds of axis ``name`` ("roll", "pitch" or "yaw")."""
        return self.axes[AXES.index(name)]

    @property
    def passed(self) -> bool:
        """True when every verdict passes."""
        return all(item.passed for item in self.verdicts)

    def to_dict(self) -> dict[str, Any]:
        """Return the JSON document of ``pidob bounds --json`` (no NaN or infinity)."""
        data: dict[str, Any] = {
            "design": self.design_name,
            "law": self.law,
            "rate_bound": self.rate.to_dict(),
            "axes": {item.axis: item.to_dict() for item in self.axes},
            "verdicts": [item.to_dict() for item in self.verdicts],
            "passed": self.passed,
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
        header = "".join(f"<th>{name}</th>" for name in AXES)
        rows = []
        for label, unit, getter in SUMMARY_ROWS:
            cells = "".join(f"<td>{html.escape(getter(item))}</td>" for item in self.axes)
            rows.append(f"<tr><td>{html.escape(label)}</td><td>{unit}</td>{cells}</tr>")
        verdicts = "".join(
            f"<li>{'PASS' if item.passed else 'FAIL'}: {html.escape(item.name)}</li>"
            for item in self.verdicts
        )
        notes = "".join(f"<li>{html.escape(item)}</li>" for item in self.notes)
        return (
            f"<table><caption>Bounds, design {html.escape(self.design_name)} "
            f"({html.escape(self.law)} law)</caption><tr><th>quantity</th><th>unit</th>"
            f"{header}</tr>{''.join(rows)}</table><ul>{verdicts}</ul><ul>{notes}</ul>"
        )


def _format(value: float | None, digits: int = 4) -> str:
    value = finite_or_none(value)
    return "–" if value is None else f"{value:.{digits}g}"


SUMMARY_ROWS = (
    ("bζ", "rad/s³", lambda a: f"{_format(a.observer.rate.value)} ({a.observer.rate.source})"),
    ("|e| exact bζ‖h‖₁", "rad/s²", lambda a: _format(a.observer.exact.error)),
    ("|e| invariant ellipsoid", "rad/s²", lambda a: _format(a.observer.ellipsoid.error)),
    ("|e| Lyapunov (Q = I)", "rad/s²", lambda a: _format(a.observer.lyapunov.error)),
    (
        "ellipsoid / exact",
        "–",
        lambda a: _format(a.observer.conservativeness["ellipsoid"]),
    ),
    (
        "Lyapunov / exact",
        "–",
        lambda a: _format(a.observer.conservativeness["lyapunov"]),
    ),
    ("t_e", "s", lambda a: _format(a.observer.settling_time)),
    ("attitude bound", "rad", lambda a: _format(a.attitude_bound)),
    ("switching β − b_e", "rad/s²", lambda a: _format(a.switching.beta_margin)),
    ("switching ROA |z2| <", "rad/s", lambda a: _format(a.switching.roa_z2)),
    ("z2(0)", "rad/s", lambda a: _format(a.switching.z2_initial)),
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
    return AxisBounds(name, observer, controller_bounds, switching, float(attitude), method)


def _limit_verdict(
    name: str, value: float, limit: float, unit: str, detail: str, upper: bool = True
) -> Verdict:
    finite = bool(np.isfinite(value) and np.isfinite(limit))
    margin = (limit - value) if upper else (value - limit)
    # an upper limit may be met with equality; a lower limit (a strict inequality) may not
    passed = finite and (margin >= 0.0 if upper else margin > 0.0)
    return Verdict(
        name,
        finite_or_none(value),
        finite_or_none(limit),
        bool(passed),
        float(margin) if finite else None,
        unit,
        detail,
    )


def _verdicts(design: Design, axes: tuple[AxisBounds, ...]) -> list[Verdict]:
    requirements = design.requirements
    verdicts: list[Verdict] = []
    for item in axes:
        observer, name = item.observer, item.axis
        if observer.rate.value is None:
            verdicts.append(
                Verdict(
                    f"{name}: a-priori bound on ζ = ḋ",
                    None,
                    None,
                    False,
                    None,
                    "rad/s³",
                    "; ".join(c.method for c in observer.rate.components),
                )
            )
        if not observer.stable:
            verdicts.append(
                Verdict(
                    f"{name}: guaranteed |e| bound exists (observer error dynamics stable)",
                    None,
                    None,
                    False,
                    None,
                    "",
                    f"k1 = {observer.k1:g}, k2 = {observer.k2:g}: need k1 > 0 and k2 > 0",
                )
            )
        exact, ellipsoid, textbook = (
            observer.exact.error_gain,
            observer.ellipsoid.error_gain,
            observer.lyapunov.error_gain,
        )
        ordered = bool(textbook >= ellipsoid >= exact * (1 - 1e-9) and np.isfinite(textbook))
        verdicts.append(
            Verdict(
                f"{name}: bounds ordered Lyapunov ≥ ellipsoid ≥ exact",
                finite_or_none(ellipsoid / exact) if exact > 0 else None,
                1.0,
                ordered,
                finite_or_none(ellipsoid / exact - 1.0) if exact > 0 else None,
                "ratio",
                f"per unit bζ: exact {exact:.6g} s, ellipsoid {ellipsoid:.6g} s, "
                f"Lyapunov {textbook:.6g} s",
            )
        )
        if requirements.max_estimation_error_bound is not None:
            verdicts.append(
                _limit_verdict(
                    f"{name}: |e| bound ≤ max_estimation_error_bound",
                    observer.exact.error,
                    requirements.max_estimation_error_bound,
                    "rad/s²",
                    f"exact worst case bζ‖h‖₁, bζ {observer.rate.source}",
                )
            )
        alpha_odd, alpha_even = item.controller.alpha_odd, item.controller.alpha_even
        verdicts.append(
            _limit_verdict(
                f"{name}: backstepping error dynamics stable (α1 > 0, α2 > α1)",
                min(alpha_odd, alpha_even - alpha_odd),
                0.0,
                "1/s",
                f"slowest pole rate min(α1, α2 − α1); poles −α1 = {-alpha_odd:g}, "
                f"−(α2 − α1) = {alpha_odd - alpha_even:g}",
                upper=False,
            )
        )
        if requirements.max_attitude_error_bound is not None:
            verdicts.append(
                _limit_verdict(
                    f"{name}: attitude bound ≤ max_attitude_error_bound",
                    item.attitude_bound,
                    requirements.max_attitude_error_bound,
                    "rad",
                    item.attitude_bound_method,
                )
            )
        switching = item.switching
        if switching.active:
            context, prefix = "the design's law", f"{name}: switching law"
        else:
            context = "the paper's proof law α2 = β/|z2|; the design uses the constant law"
            prefix = f"{name}: proof's switching law (not in use)"
        verdicts.append(
            _limit_verdict(
                f"{prefix}: gain β > b_e",
                switching.beta,
                switching.error_bound,
                "rad/s²",
                f"{context}; margin β − b_e",
                upper=False,
            )
        )
        verdicts.append(
            _limit_verdict(
                f"{prefix}: z2(0) inside region of attraction",
                abs(switching.z2_initial),
                switching.roa_z2,
                "rad/s",
                f"{context}; |z2(0)| < (β − b_e)/α1"
                + ("; diverges for every admissible e" if switching.diverges else ""),
            )
            if np.isfinite(switching.roa_z2)
            else Verdict(
                f"{prefix}: z2(0) inside region of attraction",
                abs(switching.z2_initial),
                None,
                False,
                None,
                "rad/s",
                f"{context}; no region of attraction (β ≤ b_e)",
            )
        )
    return verdicts


def _observer_axes(
    design: Design, rate: DisturbanceRateBound, tolerance: float, weight: ArrayLike | None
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
        )
        result.append(_axis_bounds(design, axis, observer))
    return tuple(result)  # type: ignore[return-value]


def compute_bounds(
    design: Design,
    *,
    empirical_rate: ArrayLike | None = None,
    empirical_method: str = "",
    settling_tolerance: float = 0.05,
    lyapunov_weight: ArrayLike | None = None,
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

    Returns
    -------
    BoundsReport

    Examples
    --------
    >>> from pidob_design.design import load_design
    >>> report = compute_bounds(load_design("paper"))
    >>> round(report.axis("roll").observer.exact.error_gain, 4)
    0.1713
    """
    rate = disturbance_rate_bound(design)
    axes = _observer_axes(design, rate, settling_tolerance, lyapunov_weight)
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
    epsilon = design.mismatch.epsilon
    if epsilon is not None and any(value != 0.0 for value in epsilon):
        notes.append(
            f"design.mismatch.epsilon = {tuple(epsilon)}: with Ĵ ≠ J the lumped disturbance "
            "has no a-priori bound; the bounds above hold for Ĵ = J only"
        )
    empirical = None
    if empirical_rate is not None:
        measured = empirical_rate_bound(empirical_rate, empirical_method or "simulation")
        empirical = _observer_axes(design, measured, settling_tolerance, lyapunov_weight)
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
    )
