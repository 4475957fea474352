"""k1–k2 design-space maps: observer metrics on a gain grid and where each requirement holds.

The map runs on the vectorised engine :func:`pidob_design.lti.observer_metrics.evaluate_gains`
(the same one as the ρ sweeps), so grids of 10⁵ points or more cost milliseconds. Only the
requirements that depend on the observer gains alone (plus the backstepping bandwidth for the
separation ratio) are mapped; the others are listed as unevaluated.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pidob_design.design.requirements import REQUIREMENTS, Requirement, passes
from pidob_design.design.schema import AXES, Design, Requirements
from pidob_design.display import format_number, html_block, html_table
from pidob_design.errors import UsageError
from pidob_design.lti.observer_analysis import controller_bandwidth
from pidob_design.lti.observer_metrics import GainMetrics, evaluate_gains
from pidob_design.serialisation import Serialisable, data_frame

__all__ = ["GainGrid", "design_space_map", "gain_grid"]


def _readonly(array: ArrayLike) -> NDArray:
    result = np.array(array, copy=True)
    result.setflags(write=False)
    return result


@dataclass(frozen=True)
class GainGrid(Serialisable):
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

    json_optional = frozenset({"separation_ratio"})

    def _repr_html_(self) -> str:
        rows = [
            (name, f"{format_number(100.0 * float(np.mean(mask)), 3)} %")
            for name, mask in (
                *self.regions.items(),
                ("all evaluated requirements", self.meets_all),
            )
        ]
        k1, k2 = self.k1_values, self.k2_values
        caption = (
            f"k1–k2 map, {k1.size} × {k2.size} gains (k1 {format_number(k1.min())}–"
            f"{format_number(k1.max())} 1/s, k2 {format_number(k2.min())}–"
            f"{format_number(k2.max())} 1/s²)"
        )
        table = html_table(("requirement", "share of the grid met"), rows, caption=caption)
        skipped = ", ".join(self.unevaluated) or "none"
        return html_block("", table, notes=[f"Not evaluated here: {skipped}"])

    def to_pandas(self) -> Any:
        """The map as a ``pandas.DataFrame``, one row per (k1, k2) point.

        Columns: those of :meth:`GainMetrics.columns`, ``separation_ratio`` when computed, one
        boolean column per mapped requirement and ``meets_all``.
        """
        columns = self.metrics.columns()
        if self.separation_ratio is not None:
            columns.append(("separation_ratio", self.separation_ratio.reshape(-1)))
        columns += [(name, mask.reshape(-1)) for name, mask in self.regions.items()]
        columns.append(("meets_all", self.meets_all.reshape(-1)))
        return data_frame(columns)


def _grid_values(
    requirement: Requirement, metrics: GainMetrics, separation: NDArray | None
) -> NDArray | None:
    """The grid of ``requirement``'s metric, or None when a k1–k2 map cannot decide it (it
    depends on more than the gains, or needs a controller bandwidth that was not given)."""
    if requirement.basis != "analysis":
        return None
    if requirement.metric == "separation_ratio":
        return separation
    return getattr(metrics, requirement.metric, None)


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
        values = _grid_values(REQUIREMENTS[name], metrics, separation)
        if values is None:
            unevaluated.append(name)
            continue
        with np.errstate(invalid="ignore"):
            met = passes(values, limit, REQUIREMENTS[name].direction)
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
