"""Where bζ comes from: bounds on the disturbance rate ζ = ḋ per axis (paper assumption 1).

In order of preference:

1. ``design.disturbance.rate_bound`` when given (source ``"given"``);
2. from the disturbance model over the stated state envelope |φ|, |θ|, |ψ| ≤
   ``envelope_attitude`` and |p|, |q|, |r| ≤ ``envelope_rate`` (source ``"model"``): the
   paper's eq. 15 and the additive terms are bounded analytically;
3. for expressions, by sampling the envelope and differentiating by central finite
   differences through the chain rule (source ``"estimate"``, labelled as such).

A step has an unbounded rate (its ḋ is a Dirac impulse): it is reported, not bounded. With
observer model mismatch (Ĵ ≠ J) the observer estimates a lumped disturbance whose rate
contains τ̇; it has no a-priori bound, and only an empirical rate measured in simulation can
be supplied (source ``"empirical"``); this module never invents one.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pidob_design.design.schema import AXES, Design, DisturbanceTerm
from pidob_design.serialisation import Serialisable

__all__ = [
    "AxisRateBound",
    "DisturbanceRateBound",
    "RateComponent",
    "body_rates",
    "disturbance_rate_bound",
    "empirical_rate_bound",
    "initial_disturbance",
    "paper_disturbance",
]

FloatArray = NDArray[np.float64]
_GRID_TIME = 401
_GRID_ANGLE = 15
_DIFFERENCE_STEP = 1e-6


@dataclass(frozen=True)
class RateComponent(Serialisable):
    """One contribution to the bound on |ḋ_i|.

    Attributes
    ----------
    label : str
        What it bounds, e.g. ``"paper eq. 15"`` or ``"term 2 (ramp)"``.
    value : float or None
        Its bound in rad/s³; None when no finite bound exists.
    kind : {"given", "exact", "bound", "estimate", "unbounded", "unavailable", "empirical"}
        ``exact``: the supremum over the envelope; ``bound``: a guaranteed upper bound;
        ``estimate``: sampled, may be below the true supremum.
    method : str
        How it was obtained.
    """

    label: str
    value: float | None
    kind: str
    method: str


@dataclass(frozen=True)
class AxisRateBound(Serialisable):
    """The bound bζ on |ḋ| of one axis.

    Attributes
    ----------
    axis : str
        ``"roll"``, ``"pitch"`` or ``"yaw"``.
    value : float or None
        bζ in rad/s³ (the sum of the components, by the triangle inequality); None when no
        a-priori bound exists.
    source : {"given", "model", "estimate", "empirical", "unavailable"}
        ``model`` when every component is exact or a guaranteed bound, ``estimate`` when one
        is sampled.
    components : tuple of RateComponent
        The contributions.
    notes : tuple of str
        Caveats (steps, envelope, singularities).
    """

    axis: str
    value: float | None
    source: str
    components: tuple[RateComponent, ...]
    notes: tuple[str, ...] = ()


@dataclass(frozen=True)
class DisturbanceRateBound(Serialisable):
    """bζ for the three axes, with the envelope and assumptions it rests on.

    Attributes
    ----------
    axes : tuple of three AxisRateBound
        Roll, pitch, yaw.
    envelope_attitude : float
        Largest |φ|, |θ|, |ψ| in rad assumed.
    envelope_rate : float
        Largest |p|, |q|, |r| in rad/s assumed.
    kinematics : str
        ``"paper"`` (Euler rates = body rates) or ``"full"`` (ZYX Euler kinematics).
    assumptions : tuple of str
        Statements the bound depends on.
    """

    axes: tuple[AxisRateBound, AxisRateBound, AxisRateBound]
    envelope_attitude: float
    envelope_rate: float
    kinematics: str
    assumptions: tuple[str, ...]

    json_keyed: ClassVar[dict[str, str]] = {"axes": "axis"}

    @property
    def values(self) -> tuple[float | None, float | None, float | None]:
        """bζ per axis in rad/s³ (None where unavailable)."""
        return tuple(item.value for item in self.axes)  # type: ignore[return-value]


def paper_disturbance(t: ArrayLike, phi: ArrayLike, theta: ArrayLike) -> FloatArray:
    """The paper's disturbance model, eq. 15, in rad/s², stacked on a last axis of size 3.

    d = (0.5 + sin(φ + θ) + 0.2 sin t, 0.5 + sin((φ + θ)/2) + 0.2 sin 2t, 0.25).
    """
    t, phi, theta = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (t, phi, theta)))
    total = phi + theta
    return np.stack(
        [
            0.5 + np.sin(total) + 0.2 * np.sin(t),
            0.5 + np.sin(0.5 * total) + 0.2 * np.sin(2.0 * t),
            np.full_like(t, 0.25),
        ],
        axis=-1,
    )


def body_rates(kinematics: str, attitude: ArrayLike, euler_rates: ArrayLike) -> FloatArray:
    """Return (p, q, r) in rad/s from the Euler angles and their rates.

    ``paper`` kinematics (eq. 6) identify them; ``full`` uses ZYX Euler angles:
    p = φ̇ − ψ̇ sin θ, q = θ̇ cos φ + ψ̇ cos θ sin φ, r = −θ̇ sin φ + ψ̇ cos θ cos φ.
    """
    phi, theta, _ = np.asarray(attitude, dtype=float)
    dphi, dtheta, dpsi = np.asarray(euler_rates, dtype=float)
    if kinematics != "full":
        return np.array([dphi, dtheta, dpsi])
    return np.array(
        [
            dphi - dpsi * np.sin(theta),
            dtheta * np.cos(phi) + dpsi * np.cos(theta) * np.sin(phi),
            -dtheta * np.sin(phi) + dpsi * np.cos(theta) * np.cos(phi),
        ]
    )


def _term_value(term: DisturbanceTerm, axis: int, t: float) -> float:
    value = term.value[axis]
    if term.kind == "constant":
        return value
    if term.kind == "step":
        return value if t >= term.start else 0.0
    if term.kind == "ramp":
        return value * (t - term.start) if t >= term.start else 0.0
    return value * float(np.sin(term.frequency[axis] * t + term.phase[axis]))


def initial_disturbance(design: Design) -> FloatArray:
    """Return d(0) in rad/s² at the design's initial state (model + terms + expressions)."""
    simulation = design.simulation
    phi, theta, psi = simulation.initial_attitude
    total = np.zeros(3)
    if design.disturbance.model == "paper":
        total += paper_disturbance(0.0, phi, theta)
    for term in design.disturbance.terms:
        total += [_term_value(term, axis, 0.0) for axis in range(3)]
    if design.disturbance.expression is not None:
        p, q, r = body_rates(
            simulation.kinematics, simulation.initial_attitude, simulation.initial_rates
        )
        values = {"t": 0.0, "phi": phi, "theta": theta, "psi": psi, "p": p, "q": q, "r": r}
        for axis, expression in enumerate(design.disturbance.expression):
            total[axis] += float(
                expression(**{name: values[name] for name in expression.variables})
            )
    return total


def _euler_rate_limits(kinematics: str, attitude: float, rate: float) -> FloatArray:
    """Guaranteed sup of |φ̇|, |θ̇|, |ψ̇| over the envelope (∞ at or beyond θ = ±π/2)."""
    if kinematics != "full":
        return np.full(3, rate)
    if attitude >= 0.5 * np.pi:
        return np.full(3, np.inf)
    root2 = np.sqrt(2.0)
    return rate * np.array([1.0 + root2 * np.tan(attitude), root2, root2 / np.cos(attitude)])


def _paper_components(kinematics: str, attitude: float, rate: float) -> list[RateComponent]:
    """Rate bounds of eq. 15 over the envelope, per axis."""
    if kinematics == "full" and attitude >= 0.5 * np.pi:
        method = (
            f"envelope |θ| ≤ {attitude:g} rad reaches ±π/2, where the ZYX Euler rates are unbounded"
        )
        unavailable = RateComponent("paper eq. 15", None, "unavailable", method)
        return [unavailable, unavailable, RateComponent("paper eq. 15", 0.0, "exact", "ḋ = 0")]
    if kinematics == "full":
        # φ̇ + θ̇ = p + q(sin φ tan θ + cos φ) + r(cos φ tan θ − sin φ); the (q, r)
        # coefficient vector has norm 1/|cos θ|, so |φ̇ + θ̇| ≤ ε_r (1 + √2/cos ε_θ).
        total_rate = rate * (1.0 + np.sqrt(2.0) / np.cos(attitude))
        kind, how = "bound", "guaranteed bound with full ZYX kinematics, |cos| ≤ 1"
    else:
        total_rate = 2.0 * rate
        kind, how = "exact", "supremum over the envelope (attained at φ + θ = 0, t = 0)"
    return [
        RateComponent(
            "paper eq. 15",
            total_rate + 0.2,
            kind,
            f"|cos(φ+θ)(φ̇+θ̇) + 0.2 cos t| ≤ sup|φ̇+θ̇| + 0.2; {how}",
        ),
        RateComponent(
            "paper eq. 15",
            0.5 * total_rate + 0.4,
            kind,
            f"|0.5 cos((φ+θ)/2)(φ̇+θ̇) + 0.4 cos 2t| ≤ 0.5 sup|φ̇+θ̇| + 0.4; {how}",
        ),
        RateComponent("paper eq. 15", 0.0, "exact", "constant 0.25: ḋ = 0"),
    ]


def _term_component(index: int, term: DisturbanceTerm, axis: int) -> RateComponent:
    label = f"term {index + 1} ({term.kind})"
    value = term.value[axis]
    if term.kind == "constant":
        return RateComponent(label, 0.0, "exact", "constant: ḋ = 0")
    if term.kind == "ramp":
        return RateComponent(label, abs(value), "exact", "ramp: |ḋ| = |slope| after the onset")
    if term.kind == "sinusoid":
        rate = abs(value * term.frequency[axis])
        return RateComponent(label, rate, "exact", "sinusoid: |ḋ| ≤ |amplitude · frequency|")
    if value == 0.0:
        return RateComponent(label, 0.0, "exact", "step of size 0")
    return RateComponent(
        label,
        None,
        "unbounded",
        f"step of {value:g} rad/s² at t = {term.start:g} s: ḋ is a Dirac impulse (unbounded "
        "rate). Not included in bζ: it is a jump of that size in e, which then decays as an "
        "initial error does.",
    )


def _expression_component(design: Design, axis: int) -> RateComponent:
    """Sampled estimate of sup|ḋ| for the axis expression over the envelope."""
    expression = design.disturbance.expression[axis]  # type: ignore[index]
    label = "expression"
    used = set(expression.variables)
    rate_variables = sorted(used & {"p", "q", "r"})
    if rate_variables:
        return RateComponent(
            label,
            None,
            "unavailable",
            f"{expression.text!r} depends on {', '.join(rate_variables)}: its rate needs the "
            "angular acceleration, which the envelope does not bound",
        )
    if not used:
        return RateComponent(label, 0.0, "exact", f"{expression.text!r} is constant: ḋ = 0")
    disturbance = design.disturbance
    limits = _euler_rate_limits(
        design.simulation.kinematics, disturbance.envelope_attitude, disturbance.envelope_rate
    )
    axes_of = {"phi": 0, "theta": 1, "psi": 2}
    duration = design.simulation.duration
    grids: dict[str, FloatArray] = {}
    ordered = [name for name in ("t", "phi", "theta", "psi") if name in used]
    for shape_index, name in enumerate(ordered):
        if name == "t":
            values = np.linspace(0.0, duration, _GRID_TIME)
        else:
            values = np.linspace(
                -disturbance.envelope_attitude, disturbance.envelope_attitude, _GRID_ANGLE
            )
        shape = [1] * len(ordered)
        shape[shape_index] = values.size
        grids[name] = values.reshape(shape)
    total = np.zeros(())
    for name in ordered:
        step = _DIFFERENCE_STEP * (max(1.0, duration) if name == "t" else 1.0)
        plus = {**grids, name: grids[name] + step}
        minus = {**grids, name: grids[name] - step}
        derivative = (expression(**plus) - expression(**minus)) / (2.0 * step)
        weight = 1.0 if name == "t" else limits[axes_of[name]]
        total = total + np.abs(derivative) * weight
    estimate = float(np.max(total))
    points = int(np.prod([grid.size for grid in grids.values()]))
    if not np.isfinite(estimate):
        return RateComponent(
            label,
            None,
            "unavailable",
            f"{expression.text!r}: non-finite derivative on the envelope",
        )
    return RateComponent(
        label,
        estimate,
        "estimate",
        f"estimate: max over a {points}-point grid of the envelope (t in [0, {duration:g}] s) "
        "of |∂d/∂t| + Σ|∂d/∂angle|·sup|angle rate|, central finite differences (step "
        f"{_DIFFERENCE_STEP:g}); may be below the true supremum",
    )


def disturbance_rate_bound(design: Design) -> DisturbanceRateBound:
    """Return bζ per axis for ``design``, with provenance.

    Parameters
    ----------
    design : Design
        Uses ``design.disturbance`` (rate_bound, model, terms, expression, envelope) and
        ``design.simulation`` (kinematics; duration for time-dependent expressions).

    Returns
    -------
    DisturbanceRateBound
    """
    disturbance = design.disturbance
    kinematics = design.simulation.kinematics
    assumptions = [
        "Ĵ = J: the observer estimates d itself; with Ĵ ≠ J the lumped disturbance "
        "has no a-priori rate bound (its rate contains τ̇), only an empirical one from "
        "simulation",
    ]
    axes = []
    if disturbance.rate_bound is not None:
        for axis, name in enumerate(AXES):
            value = float(disturbance.rate_bound[axis])
            component = RateComponent(
                "design.disturbance.rate_bound", value, "given", "given in the design file"
            )
            axes.append(AxisRateBound(name, value, "given", (component,)))
        assumptions.append("bζ as given in design.disturbance.rate_bound")
        return DisturbanceRateBound(
            tuple(axes),  # type: ignore[arg-type]
            disturbance.envelope_attitude,
            disturbance.envelope_rate,
            kinematics,
            tuple(assumptions),
        )
    assumptions.append(
        f"the state stays in the envelope |φ|, |θ|, |ψ| ≤ {disturbance.envelope_attitude:g} rad, "
        f"|p|, |q|, |r| ≤ {disturbance.envelope_rate:g} rad/s ({kinematics} kinematics)"
    )
    paper = (
        _paper_components(kinematics, disturbance.envelope_attitude, disturbance.envelope_rate)
        if disturbance.model == "paper"
        else None
    )
    for axis, name in enumerate(AXES):
        components: list[RateComponent] = []
        if paper is not None:
            components.append(paper[axis])
        components.extend(
            _term_component(index, term, axis) for index, term in enumerate(disturbance.terms)
        )
        if disturbance.expression is not None:
            components.append(_expression_component(design, axis))
        notes = [item.method for item in components if item.kind == "unbounded"]
        if any(item.kind == "unavailable" for item in components):
            value, source = None, "unavailable"
        else:
            value = float(sum(item.value or 0.0 for item in components))
            source = "estimate" if any(item.kind == "estimate" for item in components) else "model"
        if not components:
            components.append(RateComponent("no disturbance", 0.0, "exact", "d = 0"))
            value, source = 0.0, "model"
        axes.append(AxisRateBound(name, value, source, tuple(components), tuple(notes)))
    return DisturbanceRateBound(
        tuple(axes),  # type: ignore[arg-type]
        disturbance.envelope_attitude,
        disturbance.envelope_rate,
        kinematics,
        tuple(assumptions),
    )


def empirical_rate_bound(
    values: ArrayLike,
    method: str,
    *,
    envelope_attitude: float = np.nan,
    envelope_rate: float = np.nan,
) -> DisturbanceRateBound:
    """Wrap a rate measured in simulation as a bound labelled ``empirical``.

    Parameters
    ----------
    values : array_like, shape (3,)
        max |ḋ_lumped| per axis in rad/s³, measured (for example with model mismatch).
    method : str
        How it was measured (scenario, samples, differentiation); reported verbatim.

    Returns
    -------
    DisturbanceRateBound
        Source ``empirical`` on every axis: not a guarantee.
    """
    values = np.asarray(values, dtype=float).reshape(3)
    axes = tuple(
        AxisRateBound(
            name,
            float(value),
            "empirical",
            (RateComponent("simulation", float(value), "empirical", method),),
            ("empirical: measured in simulation, not an a-priori guarantee",),
        )
        for name, value in zip(AXES, values, strict=True)
    )
    return DisturbanceRateBound(
        axes,  # type: ignore[arg-type]
        envelope_attitude,
        envelope_rate,
        "simulation",
        ("empirical rate of the lumped disturbance, measured in simulation",),
    )
