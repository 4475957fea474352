"""k1–k2 design-space maps: observer metrics on a gain grid and where each requirement holds.

The map runs on the vectorised engine :func:`pidob_design.lti.observer_metrics.evaluate_gains`
(the same one as the ρ sweeps), so grids of 10⁵ points or more cost milliseconds. Only the
requirements that depend on the observer gains alone (plus the backstepping bandwidth for the
separation ratio) are mapped; the others are listed as unevaluated.
"""

from __future__ import annotations

import html
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pidob_design.design.schema import AXES, Design, Requirements
from pidob_design.errors import UsageError
from pidob_design.lti.observer_analysis import controller_bandwidth
from pidob_design.lti.observer_metrics import GainMetrics, evaluate_gains

__all__ = ["GainGrid", "design_space_map", "gain_grid"]


def _readonly(array: ArrayLike) -> NDArray:
    result = np.array(array, copy=True)
    result.setflags(write=False)
    return result


# Observer-gain requirements a k1–k2 map can decide, with the metric and the comparison.
_GRID_REQUIREMENTS: dict[str, tuple[str, str]] = {
    "min_observer_bandwidth": ("bandwidth", "min"),
    "max_ramp_error": ("ramp_error", "max"),
    "max_noise_peak_gain": ("noise_peak_gain", "max"),
    "min_damping_ratio": ("damping_ratio", "min"),
    "max_observer_settling_time": ("settling_time", "max"),
    "min_separation_ratio": ("separation_ratio", "min"),
}


@dataclass(frozen=True)
class GainGrid:
    """A k1–k2 design-space map: metrics on a grid and the regions meeting each requirement.

    Attributes
    ----------
    k1_values, k2_values : ndarray
        Grid axes in 1/s and 1/s²; entry [i, j] of every map is (k1_values[i], k2_values[j]).
    metrics : GainMetrics
        Metrics of shape (len(k1_values), len(k2_values)).
    separation_ratio : ndarray or None
        Bandwidth over the controller bandwidth, if a controller bandwidth was given.
    regions : Mapping of str to ndarray of bool
        Per requirement name (as in :class:`~pidob_design.design.schema.Requirements`), where
        it is met; unstable points never meet one.
    meets_all : ndarray of bool
        Where every evaluated requirement is met (and the observer is stable).
    unevaluated : tuple of str
        Active requirements this map cannot decide (they depend on more than k1, k2, or need
        a controller bandwidth that was not given).
    """

    k1_values: NDArray[np.float64]
    k2_values: NDArray[np.float64]
    metrics: GainMetrics
    separation_ratio: NDArray[np.float64] | None
    regions: Mapping[str, NDArray[np.bool_]]
    meets_all: NDArray[np.bool_]
    unevaluated: tuple[str, ...]

    def to_dict(self) -> dict[str, Any]:
        """Plain nested lists (NaN as ``None``)."""
        data: dict[str, Any] = {
            "k1_values": self.k1_values.tolist(),
            "k2_values": self.k2_values.tolist(),
            "metrics": self.metrics.to_dict(),
            "regions": {name: mask.tolist() for name, mask in self.regions.items()},
            "meets_all": self.meets_all.tolist(),
            "unevaluated": list(self.unevaluated),
        }
        if self.separation_ratio is not None:
            ratio = self.separation_ratio
            data["separation_ratio"] = np.where(np.isfinite(ratio), ratio, None).tolist()
        return data

    def _repr_html_(self) -> str:
        rows = [(name, mask) for name, mask in self.regions.items()]
        rows.append(("all evaluated requirements", self.meets_all))
        body = "".join(
            f"<tr><td>{html.escape(name)}</td><td>{100.0 * float(np.mean(mask)):.1f} %</td></tr>"
            for name, mask in rows
        )
        skipped = ", ".join(self.unevaluated) or "none"
        return (
            f"<table><caption>k1–k2 map, {self.k1_values.size} × {self.k2_values.size} gains "
            f"(k1 {self.k1_values.min():.4g}–{self.k1_values.max():.4g} 1/s, "
            f"k2 {self.k2_values.min():.4g}–{self.k2_values.max():.4g} 1/s²)</caption>"
            f"<tr><th>requirement</th><th>share of the grid met</th></tr>{body}</table>"
            f"<p>Not evaluated here: {html.escape(skipped)}</p>"
        )


def gain_grid(
    k1_values: ArrayLike,
    k2_values: ArrayLike,
    requirements: Requirements | None = None,
    *,
    controller_bandwidth: float | None = None,
) -> GainGrid:
    """Evaluate the observer on the grid k1_values × k2_values and mark the requirement regions.

    Parameters
    ----------
    k1_values, k2_values : array_like, 1-D
        Grid axes in 1/s and 1/s² (any reals; unstable points meet no requirement).
    requirements : Requirements, optional
        Limits to map; the observer-gain ones are evaluated (bandwidth, ramp error, noise
        peak, damping, settling time, and separation ratio when ``controller_bandwidth`` is
        given), the rest are listed in ``unevaluated``.
    controller_bandwidth : float, optional
        −3 dB bandwidth of the backstepping loop in rad/s, for the separation ratio.

    Returns
    -------
    GainGrid
    """
    k1_values = np.asarray(k1_values, dtype=float)
    k2_values = np.asarray(k2_values, dtype=float)
    if k1_values.ndim != 1 or k2_values.ndim != 1 or not k1_values.size or not k2_values.size:
        raise UsageError("k1_values: the grid axes must be non-empty 1-D arrays")
    k1, k2 = np.meshgrid(k1_values, k2_values, indexing="ij")
    metrics = evaluate_gains(k1, k2)
    separation = None
    if controller_bandwidth is not None:
        separation = _readonly(metrics.bandwidth / controller_bandwidth)
    regions: dict[str, NDArray[np.bool_]] = {}
    unevaluated = []
    active = requirements.active() if requirements is not None else {}
    for name, limit in active.items():
        if name not in _GRID_REQUIREMENTS or (
            name == "min_separation_ratio" and separation is None
        ):
            unevaluated.append(name)
            continue
        metric, kind = _GRID_REQUIREMENTS[name]
        values = separation if metric == "separation_ratio" else getattr(metrics, metric)
        with np.errstate(invalid="ignore"):
            met = values >= limit if kind == "min" else values <= limit
        regions[name] = _readonly(met & metrics.stable)
    meets_all = metrics.stable.copy()
    for mask in regions.values():
        meets_all &= mask
    return GainGrid(
        k1_values=_readonly(k1_values),
        k2_values=_readonly(k2_values),
        metrics=metrics,
        separation_ratio=separation,
        regions=MappingProxyType(regions),
        meets_all=_readonly(meets_all),
        unevaluated=tuple(unevaluated),
    )


def design_space_map(
    design: Design, k1_values: ArrayLike, k2_values: ArrayLike, *, axis: str = "roll"
) -> GainGrid:
    """:func:`gain_grid` with a design's requirements and the controller bandwidth of ``axis``."""
    if axis not in AXES:
        raise UsageError(f"axis: expected one of {', '.join(AXES)}, got {axis!r}")
    loop = controller_bandwidth(*design.controller.axis_gains(AXES.index(axis)))
    return gain_grid(k1_values, k2_values, design.requirements, controller_bandwidth=loop)
