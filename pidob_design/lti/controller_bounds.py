"""Ultimate bounds on the backstepping errors for |e| ≤ b_e (constant law, paper eqs. 11–13).

With z1 = x1ᵈ − x1 (the attitude error), x2ᵈ = α1 z1 + ẋ1ᵈ and z2 = x2ᵈ − x2, the law (8)
gives ż1 = −α1 z1 + z2 and ż2 = −(α2 − α1) z2 − e (docs/theory.md §8; matrices from the symbolic
bridge). It is stable only if α1 > 0 and α2 > α1. For an estimation error |e| ≤ b_e:

- ``exact``: |z1| ≤ b_e/(α1(α2 − α1)) and |z2| ≤ b_e/(α2 − α1), the ‖·‖₁ norms of
  e → z1 = −1/((s + α1)(s + α2 − α1)) and e → z2 = −1/(s + α2 − α1);
- ``ellipsoid``: the optimised invariant ellipsoid of (A_z, B_z);
- ``lyapunov``: the textbook quadratic bound with Q = I.

Chained with the observer, b_e = bζ‖h‖₁ gives the attitude error bound per axis.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from numpy.typing import ArrayLike

from pidob_design.display import format_number, html_table
from pidob_design.lti.lyapunov_bounds import invariant_ellipsoid, quadratic_lyapunov_bound
from pidob_design.lti.peak_gain import (
    backstepping_l1_norm,
    backstepping_z2_l1_norm,
    euclidean_peak_gain_2d,
)
from pidob_design.serialisation import Serialisable
from pidob_design.symbolic.bridge import backstepping_error_matrices

__all__ = ["CascadeBound", "ControllerBounds", "controller_error_bounds"]

Z1_ROW = np.array([1.0, 0.0])
Z2_ROW = np.array([0.0, 1.0])


@dataclass(frozen=True)
class CascadeBound(Serialisable):
    """One method's ultimate bounds on z1, z2 and ‖z‖₂ per unit b_e, and scaled.

    Attributes
    ----------
    method : {"exact", "ellipsoid", "lyapunov"}
        How it was obtained.
    attitude_gain : float
        Bound on |z1| per unit b_e, in s² (rad per rad/s²).
    z2_gain : float
        Bound on |z2| per unit b_e, in s.
    state_gain : float
        Bound on ‖(z1, z2)‖₂ per unit b_e.
    error_bound : float
        b_e in rad/s².
    description : str
        The method and its assumptions.
    """

    method: str
    attitude_gain: float
    z2_gain: float
    state_gain: float
    error_bound: float
    description: str

    json_keys: ClassVar[dict[str, str]] = {
        "attitude": "z1",
        "attitude_gain": "z1_per_unit_error",
        "z2_gain": "z2_per_unit_error",
        "state_gain": "state_norm_per_unit_error",
    }
    json_omitted = frozenset({"error_bound"})
    json_properties = ("attitude", "z2", "state_norm")

    @property
    def attitude(self) -> float:
        """Bound on |z1| (attitude error) in rad."""
        return _scaled(self.attitude_gain, self.error_bound)

    @property
    def z2(self) -> float:
        """Bound on |z2| in rad/s."""
        return _scaled(self.z2_gain, self.error_bound)

    @property
    def state_norm(self) -> float:
        """Bound on ‖(z1, z2)‖₂."""
        return _scaled(self.state_gain, self.error_bound)


def _scaled(gain: float, bound: float) -> float:
    if not np.isfinite(bound):
        return float("nan")
    if bound == 0.0:
        return 0.0 if np.isfinite(gain) else float("inf")
    return float(gain * bound)


@dataclass(frozen=True)
class ControllerBounds(Serialisable):
    """Ultimate bounds on the backstepping errors of one axis (constant law).

    Attributes
    ----------
    axis : str
        ``"roll"``, ``"pitch"`` or ``"yaw"``.
    alpha_odd, alpha_even : float
        (α1, α2), (α3, α4) or (α5, α6) in 1/s.
    error_bound : float
        b_e in rad/s² driving the bounds.
    error_bound_source : str
        Where b_e comes from (e.g. the exact observer bound).
    exact, ellipsoid, lyapunov : CascadeBound
        The three bounds.
    stable : bool
        α1 > 0 and α2 > α1.
    notes : tuple of str
        Caveats.
    broken_assumptions : tuple of str
        Assumptions of the cascade (and of the b_e driving it) that the design or run breaks
        (names from :mod:`.assumptions`); the figures are then estimates.
    """

    axis: str
    alpha_odd: float
    alpha_even: float
    error_bound: float
    error_bound_source: str
    exact: CascadeBound
    ellipsoid: CascadeBound
    lyapunov: CascadeBound
    stable: bool
    notes: tuple[str, ...] = ()
    broken_assumptions: tuple[str, ...] = ()

    json_properties = ("guaranteed", "attitude_bound")

    @property
    def attitude_bound(self) -> float:
        """The tightest ultimate attitude error bound, rad (the exact one)."""
        return self.exact.attitude

    @property
    def guaranteed(self) -> bool:
        """Whether the bounds are guarantees: stable, finite b_e, no assumption broken."""
        return bool(
            self.stable and not self.broken_assumptions and np.isfinite(self.attitude_bound)
        )

    def _repr_html_(self) -> str:
        rows = [
            [item.method, item.attitude, item.z2, item.state_norm]
            for item in (self.exact, self.ellipsoid, self.lyapunov)
        ]
        caption = (
            f"Backstepping error bounds, {self.axis} (α = {format_number(self.alpha_odd)}, "
            f"{format_number(self.alpha_even)}; b_e = {format_number(self.error_bound)} rad/s²)"
        )
        return html_table(("method", "|z1| rad", "|z2| rad/s", "‖z‖"), rows, caption=caption)


def controller_error_bounds(
    alpha_odd: float,
    alpha_even: float,
    error_bound: float | None,
    *,
    axis: str = "roll",
    error_bound_source: str = "given",
    lyapunov_weight: ArrayLike | None = None,
    broken_assumptions: Sequence[str] = (),
) -> ControllerBounds:
    """Return the exact, ellipsoid and textbook ultimate bounds on (z1, z2) for |e| ≤ b_e.

    Parameters
    ----------
    alpha_odd, alpha_even : float
        α1 and α2 of the axis in 1/s.
    error_bound : float or None
        b_e in rad/s²; None when unknown (only the per-unit gains are finite).
    axis : str
        Axis name for the result.
    error_bound_source : str
        Provenance of b_e, reported verbatim.
    lyapunov_weight : array_like, shape (2, 2), optional
        Q of the textbook bound (identity by default).
    broken_assumptions : sequence of str
        Assumptions of the cascade that the system bounded breaks (:mod:`.assumptions`).

    Returns
    -------
    ControllerBounds
        Unstable gains (α2 ≤ α1 or α1 ≤ 0) give ``stable`` False and infinite bounds.

    Examples
    --------
    >>> bounds = controller_error_bounds(5.0, 8.0, 1.0)
    >>> round(bounds.exact.attitude, 6)  # 1/15, docs/theory.md §8
    0.066667
    """
    scale = float("nan") if error_bound is None else float(error_bound)
    A, B = backstepping_error_matrices(float(alpha_odd), float(alpha_even))
    B = B.reshape(-1)
    stable = bool(alpha_odd > 0.0 and alpha_even > alpha_odd)
    exact = CascadeBound(
        "exact",
        float(backstepping_l1_norm(alpha_odd, alpha_even)),
        float(backstepping_z2_l1_norm(alpha_odd, alpha_even)),
        euclidean_peak_gain_2d(A, B) if stable else float("inf"),
        scale,
        "exact worst case: |z1| ≤ b_e/(α1(α2 − α1)), |z2| ≤ b_e/(α2 − α1) (the ‖·‖₁ norms "
        "of e → z1 and e → z2, whose impulse responses keep one sign)",
    )
    ellipsoid = CascadeBound(
        "ellipsoid",
        invariant_ellipsoid(A, B, Z1_ROW).gain,
        invariant_ellipsoid(A, B, Z2_ROW).gain,
        invariant_ellipsoid(A, B, None).gain,
        scale,
        "invariant ellipsoid of (A_z, B_z), decay rate optimised per output",
    )
    textbook = quadratic_lyapunov_bound(A, B, lyapunov_weight)
    weight_text = "I" if lyapunov_weight is None else np.array2string(textbook.Q, precision=4)
    lyapunov = CascadeBound(
        "lyapunov",
        textbook.state_gain,
        textbook.state_gain,
        textbook.state_gain,
        scale,
        f"textbook quadratic Lyapunov bound, Q = {weight_text}: ‖z‖ ≤ 2‖PB‖b_e/λmin(Q)·√cond(P)",
    )
    notes = []
    if not stable:
        notes.append(
            f"backstepping error dynamics unstable: need α1 > 0 and α2 > α1 "
            f"(α1 = {alpha_odd:g}, α2 = {alpha_even:g}); no bound exists"
        )
    return ControllerBounds(
        axis=axis,
        alpha_odd=float(alpha_odd),
        alpha_even=float(alpha_even),
        error_bound=scale,
        error_bound_source=error_bound_source,
        exact=exact,
        ellipsoid=ellipsoid,
        lyapunov=lyapunov,
        stable=stable,
        notes=tuple(notes),
        broken_assumptions=tuple(broken_assumptions),
    )
