"""The paper's switching law α2 = β/|z2| (section IV.B): local stability only (docs/theory.md §9).

With α2 = β/|z2| the z2 dynamics become ż2 = α1 z2 − β sign(z2) − e, so for |e| ≤ b_e

    d|z2|/dt ≤ α1|z2| − β + b_e < 0   for |z2| < (β − b_e)/α1,
    d|z2|/dt ≥ α1|z2| − β − b_e > 0   for |z2| > (β + b_e)/α1.

The law needs β > b_e, converges only from |z2(0)| < (β − b_e)/α1 and diverges for any
admissible e from |z2(0)| > (β + b_e)/α1.

Replacing sign(z2) by a layer function g(z2/w) of width w (``saturation``: sat, or
``boundary-layer``: tanh) gives d|z2|/dt ≤ −f(|z2|) + b_e with the concave
f(r) = β g(r/w) − α1 r. |z2| decreases wherever f(r) > b_e, an interval (r_lo, r_hi):
r_hi is the region of attraction and r_lo the ultimate bound on |z2|; z1 then obeys
ż1 = −α1 z1 + z2, so |z1| ≤ r_lo/α1. For saturation inside the layer the law is linear with
gain β/w, and r_lo = b_e w/(β − α1 w), r_hi = (β − b_e)/α1, provided b_e < β − α1 w (so
w < (β − b_e)/α1); otherwise no region is guaranteed.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pidob_design.display import html_table
from pidob_design.serialisation import Serialisable, to_jsonable
from pidob_design.symbolic.bridge import switching_attraction_radius

__all__ = ["SwitchingAnalysis", "boundary_layer_bounds", "switching_analysis"]

FloatArray = NDArray[np.float64]
_BISECTIONS = 200
LAYER_FRACTIONS: tuple[float, ...] = (0.01, 0.02, 0.05, 0.1, 0.2, 0.3, 0.5, 0.7, 0.9)


def _layer_function(variant: str, ratio: FloatArray) -> FloatArray:
    if variant == "saturation":
        return np.clip(ratio, -1.0, 1.0)
    return np.tanh(ratio)


def _bisect(function, low: FloatArray, high: FloatArray) -> FloatArray:
    """Vectorised bisection for a root of function on [low, high] (sign change assumed)."""
    f_low = function(low)
    for _ in range(_BISECTIONS):
        middle = 0.5 * (low + high)
        f_middle = function(middle)
        same = np.sign(f_middle) == np.sign(f_low)
        low = np.where(same, middle, low)
        f_low = np.where(same, f_middle, f_low)
        high = np.where(same, high, middle)
    return 0.5 * (low + high)


def boundary_layer_bounds(
    alpha_odd: ArrayLike,
    beta: ArrayLike,
    error_bound: ArrayLike,
    width: ArrayLike,
    variant: str = "saturation",
) -> tuple[FloatArray, FloatArray]:
    """Return the ultimate bound on |z2| and the region of attraction, vectorised over inputs.

    Parameters
    ----------
    alpha_odd : array_like
        α1 in 1/s.
    beta : array_like
        Switching gain β in rad/s².
    error_bound : array_like
        b_e in rad/s².
    width : array_like
        Layer width w in rad/s; 0 is the pure sign law (ultimate bound 0: ideal sliding).
    variant : {"saturation", "boundary-layer"}
        sat(z2/w) or tanh(z2/w).

    Returns
    -------
    ultimate : ndarray
        r_lo in rad/s, the guaranteed ultimate bound on |z2| (NaN where none exists); the
        attitude bound is r_lo/α1.
    attraction : ndarray
        r_hi in rad/s, the guaranteed region of attraction |z2(0)| < r_hi (NaN where none).
    """
    if variant not in ("saturation", "boundary-layer"):
        raise ValueError(f"unknown layer variant {variant!r} (saturation, boundary-layer)")
    alpha, beta, bound, width = np.broadcast_arrays(
        *(np.asarray(value, dtype=float) for value in (alpha_odd, beta, error_bound, width))
    )
    sign_law = width <= 0.0
    safe_width = np.where(sign_law, 1.0, width)
    with np.errstate(all="ignore"):
        if variant == "saturation":
            peak_radius = safe_width
        else:
            # f'(r) = (β/w) sech²(r/w) − α1 = 0
            argument = np.sqrt(np.maximum(beta / (alpha * safe_width), 1.0))
            peak_radius = safe_width * np.arccosh(argument)

        def margin(radius: FloatArray) -> FloatArray:
            return beta * _layer_function(variant, radius / safe_width) - alpha * radius - bound

        exists = (margin(peak_radius) > 0.0) & (alpha > 0.0) & (bound >= 0.0)
        if variant == "saturation":
            ultimate = bound * safe_width / (beta - alpha * safe_width)
            attraction = (beta - bound) / alpha
        else:
            ultimate = _bisect(margin, np.zeros_like(peak_radius), peak_radius)
            attraction = _bisect(margin, peak_radius, np.maximum(beta / alpha, peak_radius) * 2.0)
            ultimate = np.where(bound == 0.0, 0.0, ultimate)
    sign_exists = (beta > bound) & (alpha > 0.0)
    ultimate = np.where(sign_law, np.where(sign_exists, 0.0, np.nan), ultimate)
    attraction = np.where(
        sign_law, np.where(sign_exists, (beta - bound) / alpha, np.nan), attraction
    )
    exists = np.where(sign_law, sign_exists, exists)
    return (
        np.asarray(np.where(exists, ultimate, np.nan), dtype=float),
        np.asarray(np.where(exists, attraction, np.nan), dtype=float),
    )


@dataclass(frozen=True)
class SwitchingAnalysis(Serialisable):
    """Stability of the switching law on one axis (docs/theory.md §9).

    Attributes
    ----------
    axis : str
        Axis name.
    active : bool
        Whether the design uses this law (``controller.law == "switching"``).
    variant : {"sign", "boundary-layer", "saturation"}
        The design's switching function.
    width : float
        Its layer width in rad/s (0 for sign).
    alpha_odd : float
        α1 in 1/s.
    beta : float
        β in rad/s².
    error_bound : float
        Ultimate bound b_e on |e| in rad/s².
    peak_error_bound : float
        Bound on |e(t)| for all t ≥ 0 from the initial observer error (transient included).
    roa_z2 : float
        Guaranteed region of attraction |z2| < roa_z2 in rad/s for b_e (for sign and
        saturation (β − b_e)/α1); NaN when none exists (β ≤ b_e).
    roa_z2_transient : float
        The same with the transient bound peak_error_bound in place of b_e.
    divergence_radius : float
        (β + peak_error_bound)/α1: beyond it |z2| grows for every admissible e.
    z2_initial : float
        z2(0) = α1 z1(0) + ẋ1ᵈ − x2(0) in rad/s, z1 = x1ᵈ − x1.
    ultimate_z2, ultimate_z1 : float
        Ultimate bounds on |z2| (rad/s) and |z1| (rad) inside the region (0 for the ideal
        sign law: finite-time sliding; chattering in practice), NaN when none exists.
    layer_widths : tuple of float
        Widths w tabulated for the layer study, fractions of (β − b_e)/α1.
    layer_attitude_saturation, layer_attitude_tanh : tuple of float
        Ultimate |z1| bound r_lo/α1 at those widths for sat and tanh.
    broken_assumptions : tuple of str
        Assumptions of the analysis (and of b_e) that the design or run breaks (names from
        :mod:`.assumptions`); the region and the bounds are then estimates.
    """

    axis: str
    active: bool
    variant: str
    width: float
    alpha_odd: float
    beta: float
    error_bound: float
    peak_error_bound: float
    roa_z2: float
    roa_z2_transient: float
    divergence_radius: float
    z2_initial: float
    ultimate_z2: float
    ultimate_z1: float
    layer_widths: tuple[float, ...]
    layer_attitude_saturation: tuple[float, ...]
    layer_attitude_tanh: tuple[float, ...]
    broken_assumptions: tuple[str, ...] = ()

    json_omitted = frozenset({"layer_widths", "layer_attitude_saturation", "layer_attitude_tanh"})
    json_properties = (
        "guaranteed",
        "beta_margin",
        "initial_state_inside",
        "initial_state_inside_transient",
        "diverges",
    )

    @property
    def guaranteed(self) -> bool:
        """Whether the region of attraction is a guarantee: it exists, nothing is broken."""
        return bool(np.isfinite(self.roa_z2) and not self.broken_assumptions)

    @property
    def beta_margin(self) -> float:
        """β − b_e in rad/s² (positive needed)."""
        return self.beta - self.error_bound

    @property
    def initial_state_inside(self) -> bool:
        """|z2(0)| < roa_z2 (with the ultimate bound b_e)."""
        return bool(np.isfinite(self.roa_z2) and abs(self.z2_initial) < self.roa_z2)

    @property
    def initial_state_inside_transient(self) -> bool:
        """|z2(0)| < roa_z2_transient: guaranteed including the observer's transient."""
        return bool(
            np.isfinite(self.roa_z2_transient) and abs(self.z2_initial) < self.roa_z2_transient
        )

    @property
    def diverges(self) -> bool:
        """|z2(0)| > divergence_radius: |z2| grows without bound for every admissible e."""
        return bool(abs(self.z2_initial) > self.divergence_radius)

    def to_dict(self) -> dict[str, Any]:
        """Return plain JSON-ready data, the layer study grouped under ``layer_study``."""
        layer_study = {
            "widths": self.layer_widths,
            "attitude_saturation": self.layer_attitude_saturation,
            "attitude_tanh": self.layer_attitude_tanh,
        }
        return {**super().to_dict(), "layer_study": to_jsonable(layer_study)}

    def _repr_html_(self) -> str:
        rows = [
            ("β − b_e", self.beta_margin, "rad/s²"),
            ("region of attraction |z2| <", self.roa_z2, "rad/s"),
            ("z2(0)", self.z2_initial, "rad/s"),
            ("initial state inside", self.initial_state_inside, ""),
            ("diverges for every admissible e", self.diverges, ""),
        ]
        caption = (
            f"Switching law α2 = β/|z2|, {self.axis} "
            f"({'active' if self.active else 'not the design law'})"
        )
        return html_table(("quantity", "value", "unit"), rows, caption=caption)


def _radius(alpha_odd: float, beta: float, bound: float, variant: str, width: float) -> FloatArray:
    if variant == "sign" or width <= 0.0:
        radius = float(switching_attraction_radius(alpha_odd, beta, bound))
        return np.asarray(radius if radius > 0.0 and alpha_odd > 0.0 else np.nan)
    return boundary_layer_bounds(alpha_odd, beta, bound, width, variant)[1]


def switching_analysis(
    alpha_odd: float,
    beta: float,
    error_bound: float,
    *,
    z2_initial: float,
    peak_error_bound: float | None = None,
    variant: str = "sign",
    width: float = 0.0,
    axis: str = "roll",
    active: bool = True,
    broken_assumptions: Sequence[str] = (),
) -> SwitchingAnalysis:
    """Analyse the switching law of one axis for |e| ≤ b_e.

    Parameters
    ----------
    alpha_odd : float
        α1 in 1/s.
    beta : float
        β in rad/s².
    error_bound : float
        b_e in rad/s² (the exact observer bound).
    z2_initial : float
        z2(0) in rad/s.
    peak_error_bound : float, optional
        Bound on |e(t)| for all t ≥ 0 (defaults to ``error_bound``).
    variant : {"sign", "boundary-layer", "saturation"}
        The switching function.
    width : float
        Layer width in rad/s.
    axis : str
        Axis name.
    active : bool
        Whether the design uses the switching law.
    broken_assumptions : sequence of str
        Assumptions the system analysed breaks (:mod:`.assumptions`).

    Returns
    -------
    SwitchingAnalysis
    """
    peak = float(error_bound if peak_error_bound is None else peak_error_bound)
    bound = float(error_bound)
    layer = variant in ("saturation", "boundary-layer") and width > 0.0
    if layer:
        ultimate, _ = boundary_layer_bounds(alpha_odd, beta, bound, width, variant)
        ultimate_z2 = float(ultimate)
    else:
        ultimate_z2 = 0.0 if beta > bound and alpha_odd > 0.0 else float("nan")
    reference = (beta - bound) / alpha_odd if alpha_odd > 0.0 and beta > bound else np.nan
    widths = np.asarray(LAYER_FRACTIONS) * reference
    study_saturation = boundary_layer_bounds(alpha_odd, beta, bound, widths, "saturation")[0]
    study_tanh = boundary_layer_bounds(alpha_odd, beta, bound, widths, "boundary-layer")[0]
    return SwitchingAnalysis(
        axis=axis,
        active=bool(active),
        variant=variant,
        width=float(width),
        alpha_odd=float(alpha_odd),
        beta=float(beta),
        error_bound=bound,
        peak_error_bound=peak,
        roa_z2=float(_radius(alpha_odd, beta, bound, variant, width)),
        roa_z2_transient=float(_radius(alpha_odd, beta, peak, variant, width)),
        divergence_radius=float((beta + peak) / alpha_odd) if alpha_odd > 0.0 else float("nan"),
        z2_initial=float(z2_initial),
        ultimate_z2=ultimate_z2,
        ultimate_z1=ultimate_z2 / alpha_odd if alpha_odd > 0.0 else float("nan"),
        layer_widths=tuple(float(item) for item in widths),
        layer_attitude_saturation=tuple(float(item) for item in study_saturation / alpha_odd),
        layer_attitude_tanh=tuple(float(item) for item in study_tanh / alpha_odd),
        broken_assumptions=tuple(broken_assumptions),
    )
