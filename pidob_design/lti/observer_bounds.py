"""Guaranteed bounds on the observer estimation error for |ζ| ≤ bζ (docs/theory.md §7, paper eq. 4).

Per axis the error x = (η, e), η = ω − ω̂ and e = d − d̂, obeys ẋ = A x + B ζ with
A = [[−k1, 1], [−k2, 0]] and B = [0; 1] (derived symbolically; taken from the bridge). Three
guaranteed ultimate bounds on |e|, |η| and ‖x‖₂ are given, each with its method:

- ``exact``: bζ‖h‖₁ with h the impulse response (closed form), attained by the input
  ζ(t) = bζ sign(h(T − t)); the Euclidean one is max over unit c of ‖cᵀ e^{At} B‖₁;
- ``ellipsoid``: the optimised invariant ellipsoid (:mod:`.lyapunov_bounds`);
- ``lyapunov``: the textbook quadratic bound with AᵀP + PA = −Q (Q = I unless given).

Conservativeness is each bound over the exact one. The time t_e after which |e| stays within
(1 + tolerance) times the ellipsoid bound follows from the ellipsoid's decay,
V(t) ≤ bζ² + (V(0) − bζ²) e^{−a t}.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pidob_design.display import format_number, html_block, html_table
from pidob_design.lti.lyapunov_bounds import (
    InvariantEllipsoid,
    QuadraticLyapunovBound,
    invariant_ellipsoid,
    quadratic_lyapunov_bound,
)
from pidob_design.lti.peak_gain import (
    euclidean_peak_gain_2d,
    free_response_peak,
    zeta_to_error_l1_norm,
    zeta_to_rate_error_l1_norm,
)
from pidob_design.lti.rate_bound import AxisRateBound, RateComponent
from pidob_design.serialisation import Serialisable, finite_or_none
from pidob_design.symbolic.bridge import observer_error_matrices

__all__ = ["MethodBound", "ObserverBounds", "observer_error_bounds"]

FloatArray = NDArray[np.float64]
ERROR_ROW = np.array([0.0, 1.0])
RATE_ROW = np.array([1.0, 0.0])


@dataclass(frozen=True)
class MethodBound(Serialisable):
    """One method's guaranteed ultimate bounds per unit input bound, and scaled.

    Attributes
    ----------
    method : {"exact", "ellipsoid", "lyapunov"}
        How it was obtained.
    error_gain : float
        Bound on |e| per unit bζ, in s (rad/s² per rad/s³).
    rate_error_gain : float
        Bound on |η| per unit bζ, in s² (rad/s per rad/s³).
    state_gain : float
        Bound on ‖(η, e)‖₂ per unit bζ (mixed units, as in the paper's argument).
    rate_bound : float
        bζ in rad/s³ (NaN when no bound is available).
    description : str
        The method and its assumptions.
    """

    method: str
    error_gain: float
    rate_error_gain: float
    state_gain: float
    rate_bound: float
    description: str

    json_keys: ClassVar[dict[str, str]] = {
        "error_gain": "error_per_unit_rate",
        "rate_error_gain": "rate_error_per_unit_rate",
        "state_gain": "state_norm_per_unit_rate",
    }
    json_omitted = frozenset({"rate_bound"})
    json_properties = ("error", "rate_error", "state_norm")

    @property
    def error(self) -> float:
        """Bound on |e| in rad/s² (NaN without bζ, ∞ if unstable)."""
        return _scaled(self.error_gain, self.rate_bound)

    @property
    def rate_error(self) -> float:
        """Bound on |η| in rad/s."""
        return _scaled(self.rate_error_gain, self.rate_bound)

    @property
    def state_norm(self) -> float:
        """Bound on ‖(η, e)‖₂."""
        return _scaled(self.state_gain, self.rate_bound)


def _scaled(gain: float, rate_bound: float) -> float:
    if not np.isfinite(rate_bound):
        return float("nan")
    if rate_bound == 0.0:
        return 0.0 if np.isfinite(gain) else float("inf")
    return float(gain * rate_bound)


@dataclass(frozen=True)
class ObserverBounds:
    """Guaranteed bounds on the observer errors of one axis.

    Attributes
    ----------
    axis : str
        ``"roll"``, ``"pitch"`` or ``"yaw"``.
    k1, k2 : float
        Gains in 1/s and 1/s².
    rate : AxisRateBound
        bζ and where it comes from.
    exact, ellipsoid, lyapunov : MethodBound
        The three bounds.
    ellipsoid_decay : float
        The rate a (1/s) of the ellipsoid that minimises the |e| bound.
    ellipsoid_residual : float
        Relative residual of its Lyapunov equation.
    lyapunov_weight : ndarray
        The Q used by the textbook bound.
    lyapunov_residual : float
        Relative residual of AᵀP + PA = −Q.
    initial_error : tuple of float
        (η(0), e(0)) in rad/s and rad/s².
    settling_tolerance : float
        t_e is the time after which |e| ≤ (1 + tolerance)·ellipsoid bound.
    settling_time : float
        t_e in s (NaN when bζ is 0 or unknown: no finite time exists or can be given).
    peak_error : float
        Bound on |e(t)| for all t ≥ 0 from (η(0), e(0)) and bζ, by superposition:
        max_t |Cₑ e^{At} x(0)| + bζ‖h‖₁ (the free-response maximum found numerically).
    stable : bool
        k1 > 0 and k2 > 0 (observer error dynamics Hurwitz).
    notes : tuple of str
        Caveats.
    broken_assumptions : tuple of str
        Assumptions of the bounds that the design or run breaks (names from
        :mod:`.assumptions`); the figures are then estimates, not guarantees.
    """

    axis: str
    k1: float
    k2: float
    rate: AxisRateBound
    exact: MethodBound
    ellipsoid: MethodBound
    lyapunov: MethodBound
    ellipsoid_decay: float
    ellipsoid_residual: float
    lyapunov_weight: FloatArray = field(repr=False, compare=False)
    lyapunov_residual: float
    initial_error: tuple[float, float]
    settling_tolerance: float
    settling_time: float
    peak_error: float
    stable: bool
    notes: tuple[str, ...] = ()
    broken_assumptions: tuple[str, ...] = ()

    @property
    def guaranteed(self) -> bool:
        """Whether the |e| bounds are guarantees: finite, from an a-priori bζ, nothing broken."""
        return bool(
            self.stable
            and not self.broken_assumptions
            and self.rate.source in ("given", "model")
            and np.isfinite(self.exact.error)
        )

    @property
    def conservativeness(self) -> dict[str, float]:
        """Bound over exact bound on |e|, per method (independent of bζ)."""
        exact = self.exact.error_gain
        return {
            method.method: (method.error_gain / exact if exact > 0 else float("nan"))
            for method in (self.ellipsoid, self.lyapunov)
        }

    @property
    def settling_method(self) -> str:
        """How t_e was obtained."""
        return (
            "invariant-ellipsoid decay: V(t) ≤ bζ² + (V(0) − bζ²)e^{−a t} with "
            f"a = {self.ellipsoid_decay:.6g} 1/s, V = xᵀX⁻¹x; t_e is when "
            f"|e| ≤ (1 + {self.settling_tolerance:g})·ellipsoid bound from then on"
        )

    def to_dict(self) -> dict[str, Any]:
        """Return plain JSON-ready data (non-finite values become None)."""
        return {
            "axis": self.axis,
            "k1": self.k1,
            "k2": self.k2,
            "stable": self.stable,
            "guaranteed": self.guaranteed,
            "broken_assumptions": list(self.broken_assumptions),
            "rate_bound": self.rate.to_dict(),
            "exact": self.exact.to_dict(),
            "ellipsoid": {
                **self.ellipsoid.to_dict(),
                "decay": finite_or_none(self.ellipsoid_decay),
                "residual": finite_or_none(self.ellipsoid_residual),
            },
            "lyapunov": {
                **self.lyapunov.to_dict(),
                "Q": self.lyapunov_weight.tolist(),
                "residual": finite_or_none(self.lyapunov_residual),
            },
            "conservativeness": {
                key: finite_or_none(value) for key, value in self.conservativeness.items()
            },
            "initial_error": list(self.initial_error),
            "t_e": finite_or_none(self.settling_time),
            "t_e_tolerance": self.settling_tolerance,
            "t_e_method": self.settling_method,
            "peak_error": finite_or_none(self.peak_error),
            "notes": list(self.notes),
        }

    def _repr_html_(self) -> str:
        rows = [
            [
                item.method,
                item.error,
                item.rate_error,
                item.state_norm,
                _ratio(item.error_gain, self.exact.error_gain),
            ]
            for item in (self.exact, self.ellipsoid, self.lyapunov)
        ]
        caption = (
            f"Observer error bounds, {self.axis} (k1 = {format_number(self.k1)}, "
            f"k2 = {format_number(self.k2)}, bζ = {format_number(self.rate.value)} rad/s³, "
            f"{self.rate.source})"
        )
        columns = ("method", "|e| rad/s²", "|η| rad/s", "‖(η, e)‖", "ratio to exact")
        table = html_table(columns, rows, caption=caption)
        settling = f"t_e = {format_number(self.settling_time)} s; {self.settling_method}"
        return html_block("", table, notes=[settling])


def _ratio(value: float, reference: float) -> float | None:
    return value / reference if reference else None


def _as_rate(rate: AxisRateBound | float | None, axis: str) -> AxisRateBound:
    if isinstance(rate, AxisRateBound):
        return rate
    if rate is None:
        component = RateComponent("none", None, "unavailable", "no bound on ζ supplied")
        return AxisRateBound(axis, None, "unavailable", (component,))
    value = float(rate)
    return AxisRateBound(
        axis, value, "given", (RateComponent("argument", value, "given", "given"),)
    )


def _settling_time(
    ellipsoid: InvariantEllipsoid, rate_bound: float, initial: FloatArray, tolerance: float
) -> float:
    if not (np.isfinite(rate_bound) and rate_bound > 0.0 and np.isfinite(ellipsoid.gain)):
        return float("nan")
    level = ellipsoid.level(initial) / rate_bound**2
    target = (1.0 + tolerance) ** 2
    if level <= target:
        return 0.0
    return float(np.log((level - 1.0) / (target - 1.0)) / ellipsoid.decay)


def observer_error_bounds(
    k1: float,
    k2: float,
    rate: AxisRateBound | float | None,
    *,
    axis: str = "roll",
    initial_error: ArrayLike = (0.0, 0.0),
    lyapunov_weight: ArrayLike | None = None,
    settling_tolerance: float = 0.05,
    broken_assumptions: Sequence[str] = (),
) -> ObserverBounds:
    """Return the exact, ellipsoid and textbook bounds on (η, e) for one axis.

    Parameters
    ----------
    k1, k2 : float
        Observer gains in 1/s and 1/s².
    rate : AxisRateBound, float or None
        bζ in rad/s³ (with provenance), a plain number, or None when unknown (then only the
        per-unit gains are finite).
    axis : str
        Axis name for the result.
    initial_error : array_like, shape (2,)
        (η(0), e(0)) in rad/s and rad/s², for t_e and the transient peak.
    lyapunov_weight : array_like, shape (2, 2), optional
        Q of the textbook bound (identity by default).
    settling_tolerance : float
        Relative tolerance defining t_e.
    broken_assumptions : sequence of str
        Assumptions of eq. 4 that the system bounded breaks (:mod:`.assumptions`); the result
        is then not ``guaranteed``.

    Returns
    -------
    ObserverBounds

    Examples
    --------
    >>> bounds = observer_error_bounds(10.0, 100.0, 1.0)
    >>> round(bounds.exact.error, 4), round(bounds.ellipsoid.error, 4)
    (0.1713, 0.1829)
    """
    rate_bound = _as_rate(rate, axis)
    scale = float("nan") if rate_bound.value is None else float(rate_bound.value)
    A, B = observer_error_matrices(float(k1), float(k2))
    B = B.reshape(-1)
    stable = bool(k1 > 0.0 and k2 > 0.0)
    exact = MethodBound(
        "exact",
        float(zeta_to_error_l1_norm(k1, k2)),
        float(zeta_to_rate_error_l1_norm(k1, k2)),
        euclidean_peak_gain_2d(A, B) if stable else float("inf"),
        scale,
        "exact worst case bζ‖h‖₁ (closed form), attained by ζ(t) = bζ sign(h(T − t)); "
        "‖(η, e)‖₂: max over unit c of ‖cᵀe^{At}B‖₁",
    )
    error_ellipsoid = invariant_ellipsoid(A, B, ERROR_ROW)
    rate_ellipsoid = invariant_ellipsoid(A, B, RATE_ROW)
    state_ellipsoid = invariant_ellipsoid(A, B, None)
    ellipsoid = MethodBound(
        "ellipsoid",
        error_ellipsoid.gain,
        rate_ellipsoid.gain,
        state_ellipsoid.gain,
        scale,
        "invariant ellipsoid (A + a/2 I)X + X(A + a/2 I)ᵀ + BBᵀ/a = 0, bound bζ√(c X cᵀ) "
        "minimised over 0 < a < 2 min|Re λ| separately for e, η and ‖x‖₂ (√λmax X)",
    )
    textbook: QuadraticLyapunovBound = quadratic_lyapunov_bound(A, B, lyapunov_weight)
    weight_text = "I" if lyapunov_weight is None else np.array2string(textbook.Q, precision=4)
    lyapunov = MethodBound(
        "lyapunov",
        textbook.state_gain,
        textbook.state_gain,
        textbook.state_gain,
        scale,
        f"textbook quadratic Lyapunov bound, AᵀP + PA = −Q with Q = {weight_text}: "
        "‖x‖ ≤ 2‖PB‖bζ/λmin(Q)·√cond(P); bounds |e| and |η| by ‖x‖",
    )
    initial = np.asarray(initial_error, dtype=float).reshape(2)
    settling_time = _settling_time(error_ellipsoid, scale, initial, settling_tolerance)
    if not stable:
        peak = float("inf")
    elif np.isfinite(scale):
        peak = free_response_peak(A, initial, ERROR_ROW) + float(exact.error)
    else:
        peak = float("nan")
    notes = []
    if not stable:
        notes.append("observer error dynamics not asymptotically stable (k1 ≤ 0 or k2 ≤ 0)")
    if rate_bound.value is None:
        notes.append("no bound on ζ: only the per-unit gains are available")
    elif scale == 0.0:
        notes.append("bζ = 0: e → 0 exponentially; t_e is not finite for a relative tolerance")
    return ObserverBounds(
        axis=axis,
        k1=float(k1),
        k2=float(k2),
        rate=rate_bound,
        exact=exact,
        ellipsoid=ellipsoid,
        lyapunov=lyapunov,
        ellipsoid_decay=error_ellipsoid.decay,
        ellipsoid_residual=error_ellipsoid.residual,
        lyapunov_weight=textbook.Q,
        lyapunov_residual=textbook.residual,
        initial_error=(float(initial[0]), float(initial[1])),
        settling_tolerance=float(settling_tolerance),
        settling_time=settling_time,
        peak_error=peak,
        stable=stable,
        notes=tuple(notes),
        broken_assumptions=tuple(broken_assumptions),
    )
