"""The data a design's explorer page embeds: gains, limits and the engine's precomputed grids.

The page recomputes every readout live in JavaScript from the closed forms of docs/theory.md §3–8
(``static/explorer_math.js``, tested against ``pidob analyze --json``). What it cannot
recompute per click comes from the vectorised engine of :mod:`pidob_design.lti.sweep` and is
embedded here: the k1–k2 design-space map (the metrics behind each requirement, on a grid) and
the ρ-locus of the design's own base gains under each scaling law. The controller's bandwidth
and the cascade gain ‖e → z1‖₁ come from :mod:`pidob_design.lti` as well.
"""

from __future__ import annotations

import base64
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from pidob_design.design.requirements import REQUIREMENTS
from pidob_design.design.schema import AXES, SCALING_LAWS, Design
from pidob_design.lti.design_map import gain_grid
from pidob_design.lti.observer_analysis import controller_bandwidth
from pidob_design.lti.peak_gain import backstepping_l1_norm
from pidob_design.lti.rate_bound import disturbance_rate_bound
from pidob_design.lti.sweep import design_base_gains, rho_sweep
from pidob_design.serialisation import finite_or_none

__all__ = [
    "LIVE_METRICS",
    "MAP_POINTS",
    "LiveMetric",
    "explorer_payload",
    "map_ranges",
]

MAP_POINTS: int = 101
"""Grid points per axis of the design-space map (log-spaced in k1 and in k2)."""

LOCUS_POINTS: int = 121
"""Points of each embedded design ρ-locus, log-spaced over two decades either side of ρ."""

ENGINE_NAME: str = "pidob_design.lti (design_map.gain_grid, sweep.rho_sweep)"

_PALETTE: tuple[str, ...] = (
    "#7c3aed",
    "#0891b2",
    "#ea580c",
    "#be123c",
    "#4f46e5",
    "#0d9488",
    "#a16207",
    "#9333ea",
)


@dataclass(frozen=True)
class LiveMetric:
    """How the page computes one metric of the requirements catalogue from the gains.

    Attributes
    ----------
    quantity : str
        Key of the page's live readout (``explorer_math.js``) that equals the metric.
    grid_metric : str
        :class:`~pidob_design.lti.observer_metrics.GainMetrics` field the map thresholds.
    scaling : str
        How the page turns ``grid_metric`` into the metric on an axis: ``none``,
        ``per_controller_bandwidth`` (divide by the loop bandwidth), ``times_b_zeta``
        or ``times_b_zeta_attitude`` (multiply by bζ, and by ‖e → z1‖₁).
    """

    quantity: str
    grid_metric: str
    scaling: str = "none"


LIVE_METRICS: dict[str, LiveMetric] = {
    "bandwidth": LiveMetric("bandwidth", "bandwidth"),
    "ramp_error": LiveMetric("ramp_error", "ramp_error"),
    "noise_peak_gain": LiveMetric("noise_peak_gain", "noise_peak_gain"),
    "damping_ratio": LiveMetric("zeta", "damping_ratio"),
    "settling_time": LiveMetric("settling_time", "settling_time"),
    "separation_ratio": LiveMetric("separation_ratio", "bandwidth", "per_controller_bandwidth"),
    "estimation_error_bound": LiveMetric("error_bound", "peak_gain_zeta_to_e", "times_b_zeta"),
    "attitude_error_bound": LiveMetric(
        "attitude_bound", "peak_gain_zeta_to_e", "times_b_zeta_attitude"
    ),
}
"""Metrics of the requirements catalogue (:data:`~pidob_design.design.requirements.
REQUIREMENTS`) the page recomputes per click, by metric name; a requirement on any other
metric (simulation, loop, Monte Carlo) is shown as checked elsewhere."""

_LIVE_BASES: tuple[str, ...] = ("analysis", "bound")
"""Bases whose metrics depend on the gains alone (and on bζ and the loop gains)."""


def _decade_range(values: tuple[float, ...], below: float, above: float) -> tuple[float, float]:
    """log10 range from ``below`` decades under the smallest positive value to ``above`` over."""
    positive = [value for value in values if value > 0.0 and math.isfinite(value)]
    if not positive:
        positive = [1.0]
    return (math.log10(min(positive)) - below, math.log10(max(positive)) + above)


def map_ranges(design: Design) -> tuple[tuple[float, float], tuple[float, float]]:
    """log10 extents of the k1 and k2 axes of the design-space map.

    k1 spans 1.5 decades either side of the design's gains and k2 three decades, so lines of
    constant ζ (k2 = k1²/4ζ²) run at 45° on the square map.
    """
    return (
        _decade_range(design.observer.k1, 1.5, 1.5),
        _decade_range(design.observer.k2, 3.0, 3.0),
    )


def _encode_float32(values: np.ndarray) -> str:
    """Base64 of little-endian float32 values (NaN and ±inf are kept as such)."""
    return base64.b64encode(np.ascontiguousarray(values, dtype="<f4").tobytes()).decode("ascii")


def _requirement_views(
    design: Design, loop_bandwidths: list[float | None], attitude_gains: list[float | None] | None
) -> list[dict[str, Any]]:
    """The design's active requirements as the page reads them: the catalogue entry (label,
    unit, direction, basis), the limit, and how the page computes the metric live."""
    views = []
    for index, (key, limit) in enumerate(design.requirements.active().items()):
        requirement = REQUIREMENTS[key]
        live = LIVE_METRICS.get(requirement.metric) if requirement.basis in _LIVE_BASES else None
        evaluable = live is not None
        if evaluable and live.scaling == "per_controller_bandwidth":
            evaluable = all(b is not None for b in loop_bandwidths)
        if evaluable and live.scaling == "times_b_zeta_attitude":
            evaluable = attitude_gains is not None
        views.append(
            {
                **requirement.to_dict(),
                "limit": [float(v) for v in limit] if isinstance(limit, tuple) else float(limit),
                "limit_text": requirement.limit_text(limit),
                "evaluable": evaluable,
                "quantity": live.quantity if evaluable and live else None,
                "grid_metric": live.grid_metric if evaluable and live else None,
                "scaling": live.scaling if live else "none",
                "color": _PALETTE[index % len(_PALETTE)],
            }
        )
    return views


def _map_grid(design: Design, requirements: list[dict[str, Any]]) -> dict[str, Any]:
    """The design-space map: the engine's metrics on a log grid, k2-major for the page."""
    (k1_low, k1_high), (k2_low, k2_high) = map_ranges(design)
    k1_values = np.logspace(k1_low, k1_high, MAP_POINTS)
    k2_values = np.logspace(k2_low, k2_high, MAP_POINTS)
    grid = gain_grid(k1_values, k2_values, design.requirements)
    names = sorted({item["grid_metric"] for item in requirements if item["grid_metric"]})
    # GainGrid entry [i, j] is (k1_i, k2_j); the page indexes j * n1 + i.
    metrics = {name: _encode_float32(getattr(grid.metrics, name).T.reshape(-1)) for name in names}
    return {
        "k1_log10": [k1_low, k1_high],
        "k2_log10": [k2_low, k2_high],
        "n1": MAP_POINTS,
        "n2": MAP_POINTS,
        "metrics": metrics,
    }


def _rounded(values: np.ndarray, digits: int = 12) -> list[float]:
    """Values to ``digits`` significant digits: the embedded loci are for drawing and checking."""
    return [float(f"{value:.{digits}g}") for value in values]


def _locus_rho(law: str, rho: float, k1_base: float, k2_base: float) -> np.ndarray:
    """ρ values of a design locus: log-spaced, plus the linear law's double-pole ρ = 4k2⁰/k1⁰²."""
    values = np.geomspace(rho / 100.0, rho * 100.0, LOCUS_POINTS)
    if law == "linear":
        breakaway = 4.0 * k2_base / (k1_base * k1_base)
        if values[0] < breakaway < values[-1]:
            values = np.sort(np.append(values, breakaway))
    return values


def _design_loci(design: Design, rho: float) -> dict[str, dict[str, dict[str, Any]]]:
    """ρ-locus of each axis's base gains under every law, from :func:`rho_sweep`.

    Returns ``{law: {axis: {"rho": [...], "poles": [[[re, im], [re, im]], ...]}}}``; an axis
    with the same base gains as an earlier one is ``{"same_as": "roll"}``, and an axis whose
    base gains the law cannot scale (non-positive) is left out.
    """
    k1_base, k2_base = design_base_gains(design)
    loci: dict[str, dict[str, dict[str, Any]]] = {}
    for law in SCALING_LAWS:
        per_axis: dict[str, dict[str, Any]] = {}
        for index, axis in enumerate(AXES):
            k1, k2 = k1_base[index], k2_base[index]
            if not (k2 > 0.0 and (law == "bandwidth" or k1 > 0.0)):
                continue
            earlier = [
                AXES[other]
                for other in range(index)
                if (k1_base[other], k2_base[other]) == (k1, k2) and AXES[other] in per_axis
            ]
            if earlier:
                per_axis[axis] = {"same_as": earlier[0]}
                continue
            values = _locus_rho(law, rho, k1, k2)
            poles = rho_sweep(law, values, k1, k2).metrics.poles
            per_axis[axis] = {
                "rho": _rounded(values, 17),
                "poles": [
                    [[re, im] for re, im in zip(_rounded(p.real), _rounded(p.imag), strict=True)]
                    for p in poles
                ],
            }
        loci[law] = per_axis
    return loci


def _rate_bounds(design: Design) -> dict[str, list[Any]]:
    """Starting bζ per axis from :func:`disturbance_rate_bound`, 1 rad/s³ where none exists.

    ``source`` per axis is the rate-bound layer's (``given``, ``model``, ``estimate``) or
    ``unit`` where it found no a-priori bound.
    """
    values: list[float] = []
    sources: list[str] = []
    for axis in disturbance_rate_bound(design).axes:
        if axis.value is None or not math.isfinite(axis.value):
            values.append(1.0)
            sources.append("unit")
        else:
            values.append(float(axis.value))
            sources.append(axis.source)
    return {"values": values, "source": sources}


def explorer_payload(design: Design) -> dict[str, Any]:
    """Everything the explorer page of ``design`` embeds, as JSON-ready data.

    Parameters
    ----------
    design : Design
        The design whose gains start the page and whose requirements shade the map.

    Returns
    -------
    dict
        Keys ``axes``, ``design``, ``gains``, ``linked``, ``b_zeta``, ``ts``, ``controller``,
        ``requirements``, ``damping_limit``, ``frequency_range``, ``map``, ``loci``, ``engine``.
    """
    observer = design.observer
    k1_base, k2_base = design_base_gains(design)
    scaling = observer.scaling
    law = scaling.law if scaling is not None else "linear"
    rho = scaling.rho if scaling is not None else 1.0
    if law == "bandwidth":  # k1⁰ is unused by this law; show the resolved k1 on its slider
        k1_base = tuple(observer.k1)
    loops = [controller_bandwidth(*design.controller.axis_gains(index)) for index in range(3)]
    attitude: list[float | None] | None = None
    if design.controller.law == "constant":
        norms = [
            finite_or_none(backstepping_l1_norm(*design.controller.axis_gains(index)))
            for index in range(3)
        ]
        attitude = norms if all(value is not None for value in norms) else None
    requirements = _requirement_views(design, loops, attitude)

    b_zeta = _rate_bounds(design)
    sample_rate = design.simulation.sample_rate
    if sample_rate:
        ts = {"value": 1.0 / sample_rate, "source": "sample_rate"}
    else:
        from pidob_design.sim.step_selection import resolve_step  # runs the step search

        ts = {"value": resolve_step(design).step, "source": "step"}

    wn = [math.sqrt(value) for value in observer.k2 if value > 0.0] or [1.0]
    damping = design.requirements.min_damping_ratio
    linked = len(set(k1_base)) == 1 and len(set(k2_base)) == 1
    return {
        "axes": list(AXES),
        "design": {
            "name": design.name,
            "description": design.description,
            "origin": design.source.origin if design.source is not None else "",
        },
        "gains": {
            "k1": list(observer.k1),
            "k2": list(observer.k2),
            "k1_base": list(k1_base),
            "k2_base": list(k2_base),
            "law": law,
            "rho": rho,
        },
        "linked": linked,
        "b_zeta": b_zeta,
        "ts": ts,
        "controller": {
            "law": design.controller.law,
            "bandwidth": [finite_or_none(value) for value in loops],
            "attitude_gain": attitude,
        },
        "requirements": requirements,
        "damping_limit": float(damping) if damping is not None and damping < 1.0 else None,
        "frequency_range": [min(wn) / 300.0, max(wn) * 300.0],
        "map": _map_grid(design, requirements),
        "loci": _design_loci(design, rho),
        "engine": ENGINE_NAME,
    }
