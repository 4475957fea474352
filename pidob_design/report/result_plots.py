"""Interactive plots of results: what the results' ``plot()`` methods draw.

The time-domain and sweep results of the lower layers (:class:`~pidob_design.sim.results.
SimulationResult`, :class:`~pidob_design.sim.montecarlo.MonteCarloResult`,
:class:`~pidob_design.lti.sweep.RhoSweep`, :class:`~pidob_design.lti.sweep.DesignSweep`)
offer ``plot()`` as python-control's response objects do. matplotlib belongs to the
presentation layers, so each ``plot()`` imports this module lazily, inside the method: the
one import that points up the layers (``tests/test_layering.py`` allows exactly it).

Every function draws into ``axes`` when given (a sequence of matplotlib axes, one per panel),
otherwise into a new pyplot figure (shown inline in a notebook), and returns the axes as a
numpy array. Colours are the report's: one per body axis.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from matplotlib.axes import Axes

from pidob_design.report.figures import AXIS_COLOURS, AXIS_NAMES, style_axes

if TYPE_CHECKING:
    from pidob_design.lti.sweep import DesignSweep, RhoSweep
    from pidob_design.sim.montecarlo import MonteCarloResult
    from pidob_design.sim.results import SimulationResult

__all__ = ["plot_design_sweep", "plot_montecarlo", "plot_rho_sweep", "plot_simulation"]

SWEEP_PANELS: tuple[tuple[str, str, str], ...] = (
    ("bandwidth", "d→d̂ bandwidth", "rad/s"),
    ("noise_peak_gain", "noise peak gain", "1/s"),
    ("ramp_error", "ramp error", "s"),
    ("settling_time", "2 % settling time", "s"),
)
"""Panels of a sweep plot: GainMetrics attribute, title, unit."""


def _panels(axes: Sequence[Axes] | Axes | None, count: int, *, sharex: bool) -> np.ndarray:
    if axes is None:
        from matplotlib import pyplot

        _, created = pyplot.subplots(
            count, 1, sharex=sharex, squeeze=False, figsize=(7.0, 2.2 * count), layout="constrained"
        )
        panels = created[:, 0]
    else:
        panels = np.asarray(axes if isinstance(axes, Sequence | np.ndarray) else [axes]).ravel()
        if panels.size != count:
            raise ValueError(f"axes: expected {count} axes, got {panels.size}")
    for panel in panels:
        style_axes(panel)
    return panels


def plot_simulation(result: SimulationResult, axes: Sequence[Axes] | None = None) -> np.ndarray:
    """Attitude error z1 (rad) and estimation error e = d − d̂ (rad/s²) per axis over time.

    Returns
    -------
    ndarray of two Axes
        Three lines each (roll, pitch, yaw); a divergence is marked by a vertical line.
    """
    panels = _panels(axes, 2, sharex=True)
    series = (
        (result.attitude_error, "attitude error z1", "rad"),
        (result.estimation_error, "estimation error d − d̂", "rad/s²"),
    )
    for panel, (values, title, unit) in zip(panels, series, strict=True):
        for index, name in enumerate(AXIS_NAMES):
            panel.plot(result.time, values[:, index], color=AXIS_COLOURS[name], label=name)
        panel.set_title(title)
        panel.set_ylabel(unit)
        if result.diverged and result.diverged_at is not None:
            panel.axvline(result.diverged_at, color="#4a4f57", linestyle=":", linewidth=0.8)
    panels[0].legend(loc="upper right", ncols=3)
    panels[-1].set_xlabel("time (s)")
    return panels


def plot_montecarlo(result: MonteCarloResult, axes: Sequence[Axes] | None = None) -> np.ndarray:
    """The attitude error envelope over the surviving samples, one panel per axis.

    Each panel shows the median as a line and the band between the lowest and highest
    percentile of :attr:`MonteCarloResult.percentiles` (rad).

    Returns
    -------
    ndarray of three Axes
        One median line and one band each.
    """
    panels = _panels(axes, 3, sharex=True)
    percentiles = np.asarray(result.percentiles, dtype=float)
    middle = int(np.argmin(np.abs(percentiles - 50.0)))
    low, high = int(np.argmin(percentiles)), int(np.argmax(percentiles))
    envelope = np.asarray(result.attitude_envelope, dtype=float)
    for index, (panel, name) in enumerate(zip(panels, AXIS_NAMES, strict=True)):
        colour = AXIS_COLOURS[name]
        panel.fill_between(
            result.time,
            envelope[low, :, index],
            envelope[high, :, index],
            color=colour,
            alpha=0.25,
            linewidth=0,
            label=f"p{percentiles[low]:g}–p{percentiles[high]:g}",
        )
        panel.plot(
            result.time, envelope[middle, :, index], color=colour, label=f"p{percentiles[middle]:g}"
        )
        panel.set_title(f"{name} attitude error, {result.survivor_count} surviving samples")
        panel.set_ylabel("rad")
        panel.legend(loc="upper right")
    panels[-1].set_xlabel("time (s)")
    return panels


def _plot_sweep_metric(panel: Axes, rho: np.ndarray, values: np.ndarray, **style: Any) -> None:
    panel.plot(rho, np.where(np.isfinite(values), values, np.nan), **style)
    panel.set_xscale("log" if np.all(rho > 0) and rho.max() / rho.min() > 20 else "linear")


def plot_rho_sweep(sweep: RhoSweep, axes: Sequence[Axes] | None = None) -> np.ndarray:
    """Bandwidth, noise peak gain, ramp error and settling time against ρ, with limits.

    A finite ρ → ∞ limit of :attr:`RhoSweep.asymptotes` is drawn as a dashed line.

    Returns
    -------
    ndarray of four Axes
        One metric line each (plus the dashed limit where finite).
    """
    panels = _panels(axes, len(SWEEP_PANELS), sharex=True)
    colour = AXIS_COLOURS.get(sweep.axis or "", "#0b5fa5")
    for panel, (name, title, unit) in zip(panels, SWEEP_PANELS, strict=True):
        values = np.asarray(getattr(sweep.metrics, name), dtype=float)
        _plot_sweep_metric(panel, sweep.rho, values, color=colour, label=sweep.axis or sweep.law)
        limit = float(getattr(sweep.asymptotes, name))
        if np.isfinite(limit):
            panel.axhline(limit, color=colour, linestyle="--", linewidth=0.8, label="ρ → ∞")
        panel.set_title(f"{title} ({sweep.law} law)")
        panel.set_ylabel(unit)
    panels[0].legend(loc="best")
    panels[-1].set_xlabel("ρ")
    return panels


def plot_design_sweep(sweep: DesignSweep, axes: Sequence[Axes] | None = None) -> np.ndarray:
    """:func:`plot_rho_sweep` of every swept axis of a design, overlaid (one line per axis).

    Returns
    -------
    ndarray of four Axes
        One line per swept axis in each.
    """
    panels = _panels(axes, len(SWEEP_PANELS), sharex=True)
    for panel, (name, title, unit) in zip(panels, SWEEP_PANELS, strict=True):
        for axis_sweep in sweep.axes:
            values = np.asarray(getattr(axis_sweep.metrics, name), dtype=float)
            colour = AXIS_COLOURS.get(axis_sweep.axis or "", "#0b5fa5")
            _plot_sweep_metric(panel, sweep.rho, values, color=colour, label=axis_sweep.axis)
        panel.set_title(f"{title}, {sweep.design_name} ({sweep.law} law)")
        panel.set_ylabel(unit)
    panels[0].legend(loc="best")
    panels[-1].set_xlabel("ρ")
    return panels
