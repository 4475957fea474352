"""ρ sweeps under the three scaling laws and the bandwidth–noise frontier.

Both run on the vectorised engine :func:`pidob_design.lti.observer_metrics.evaluate_gains`,
so 10⁵ points or more cost milliseconds. docs/theory.md §6 is the point of the ρ sweep: under the
paper's linear law L = ρ(k1⁰, k2⁰) (eq. 5) one pole tends to −k2⁰/k1⁰, so the bandwidth
saturates and the ramp error k1/k2 stays at k1⁰/k2⁰; under the high-gain law
(ρk1⁰, ρ²k2⁰) and the bandwidth law (2ω_o, ω_o²), everything scales with ρ.
:func:`scaling_asymptotes` gives these ρ → ∞ limits in closed form.
"""

from __future__ import annotations

import csv
import io
import math
import os
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pidob_design.atomic import atomic_write_text
from pidob_design.design.schema import AXES, SCALING_LAWS, Design
from pidob_design.display import MISSING, format_number, html_block, html_table
from pidob_design.errors import UsageError
from pidob_design.lti.observer_metrics import (
    BANDWIDTH_LEVEL,
    SETTLING_THRESHOLD,
    GainMetrics,
    evaluate_gains,
)
from pidob_design.serialisation import Serialisable, data_frame
from pidob_design.symbolic import bridge

__all__ = [
    "FRONTIER_DAMPING_RATIO",
    "FRONTIER_NOISE_RATIO",
    "BandwidthNoiseFrontier",
    "DesignSweep",
    "RhoSweep",
    "ScalingAsymptotes",
    "bandwidth_noise_frontier",
    "design_base_gains",
    "rho_sweep",
    "rho_values",
    "scaling_asymptotes",
    "sweep_design",
]

FRONTIER_NOISE_RATIO: float = math.sqrt(BANDWIDTH_LEVEL)
"""Least noise peak gain per unit bandwidth, 10^(−3/20) ≈ 0.70795 (see the frontier)."""

FRONTIER_DAMPING_RATIO: float = 0.5 / math.sqrt(BANDWIDTH_LEVEL)
"""Damping ratio of the least-noise observer, 10^(3/20)/2 ≈ 0.70627."""

_BANDWIDTH_EXCESS = 1.0 / BANDWIDTH_LEVEL - 1.0  # β = 10^0.3 − 1


def _readonly(array: ArrayLike) -> NDArray:
    result = np.array(array, copy=True)
    result.setflags(write=False)
    return result


def _csv_column(values: NDArray) -> list[str]:
    """Cell texts of one column: exact floats (``repr``), empty where undefined, true/false."""
    array = np.asarray(values)
    if array.dtype == bool:
        return np.where(array, "true", "false").tolist()
    if array.dtype.kind in "US":
        return array.astype(str).tolist()
    return [repr(value) if math.isfinite(value) else "" for value in array.astype(float).tolist()]


def _write_csv(header: list[str], columns: list[list[str]], path: str | os.PathLike | None) -> str:
    stream = io.StringIO()
    writer = csv.writer(stream, lineterminator="\n")
    writer.writerow(header)
    writer.writerows(zip(*columns, strict=True))
    text = stream.getvalue()
    if path is not None:
        atomic_write_text(path, text)
    return text


@dataclass(frozen=True)
class ScalingAsymptotes(Serialisable):
    """Limits as ρ → ∞ of one scaling law from given base gains (``inf`` = unbounded).

    Attributes
    ----------
    slow_pole : float
        Limit of the slower pole in rad/s (−∞ when both poles scale with ρ).
    bandwidth : float
        Limit of the d → d̂ bandwidth in rad/s.
    ramp_error : float
        Limit of k1/k2 in s.
    noise_peak_gain : float
        Limit of k2/k1 in 1/s.
    peak_gain_zeta_to_e : float
        Limit of ‖h‖₁ of ζ → e in s.
    settling_time : float
        Limit of the 2 % settling time in s.
    """

    slow_pole: float
    bandwidth: float
    ramp_error: float
    noise_peak_gain: float
    peak_gain_zeta_to_e: float
    settling_time: float


def scaling_asymptotes(law: str, k1_base: float, k2_base: float) -> ScalingAsymptotes:
    """ρ → ∞ limits of the observer metrics under a scaling law (docs/theory.md §6).

    Linear law, k = ρ(k1⁰, k2⁰): the poles are ρ-times those of s² + k1⁰s + k2⁰/ρ, so one
    tends to −∞ and the other to −k2⁰/k1⁰; d → d̂ tends to the first-order
    k2⁰/(k1⁰ s + k2⁰), whose −3 dB bandwidth is √(10^0.3 − 1)·k2⁰/k1⁰, and whose 2 % settling
    time is ln 50·k1⁰/k2⁰. k1/k2 = k1⁰/k2⁰ and k2/k1 = k2⁰/k1⁰ do not change, and once
    ζ ≥ 1, ‖h‖₁ = k1/k2 = k1⁰/k2⁰ too. High-gain and bandwidth laws scale both poles by ρ:
    bandwidth and noise gain grow like ρ, ramp error, ‖h‖₁ and settling time fall like 1/ρ.

    Parameters
    ----------
    law : {"linear", "high-gain", "bandwidth"}
    k1_base, k2_base : float
        Base gains k1⁰ (1/s) and k2⁰ (1/s²), both positive (k1⁰ unused by ``bandwidth``).

    Returns
    -------
    ScalingAsymptotes
    """
    if law not in SCALING_LAWS:
        raise UsageError(f"law: expected one of {', '.join(SCALING_LAWS)}, got {law!r}")
    if law == "linear":
        if not (k1_base > 0.0 and k2_base > 0.0):
            raise UsageError("k1_base: the linear law needs positive base gains")
        corner = k2_base / k1_base
        return ScalingAsymptotes(
            slow_pole=-corner,
            bandwidth=math.sqrt(_BANDWIDTH_EXCESS) * corner,
            ramp_error=1.0 / corner,
            noise_peak_gain=corner,
            peak_gain_zeta_to_e=1.0 / corner,
            settling_time=math.log(1.0 / SETTLING_THRESHOLD) / corner,
        )
    return ScalingAsymptotes(
        slow_pole=-math.inf,
        bandwidth=math.inf,
        ramp_error=0.0,
        noise_peak_gain=math.inf,
        peak_gain_zeta_to_e=0.0,
        settling_time=0.0,
    )


@dataclass(frozen=True)
class BandwidthNoiseFrontier(Serialisable):
    """The least noise peak gain achievable at each d → d̂ bandwidth, and the gains achieving it.

    With y = ω_b²/ωn² the bandwidth equation reads 4ζ²y = 10^0.3 − 1 + 2y − y², and the
    noise peak over the bandwidth is (k2/k1)/ω_b = 1/(2ζ√y). Its square 1/(4ζ²y) is least
    where 10^0.3 − 1 + 2y − y² is largest, at y = 1: ωn = ω_b, ζ* = 10^(3/20)/2 ≈ 0.7063
    and noise peak ≥ 10^(−3/20) ω_b ≈ 0.708 ω_b for every stable (k1, k2).

    Attributes
    ----------
    bandwidth : ndarray
        ω_b in rad/s.
    noise_peak_gain : ndarray
        The least k2/k1 in 1/s.
    k1, k2 : ndarray
        Gains of the frontier design, 2ζ*ω_b in 1/s and ω_b² in 1/s².
    damping_ratio : float
        ζ* for every point.
    """

    bandwidth: NDArray[np.float64]
    noise_peak_gain: NDArray[np.float64]
    k1: NDArray[np.float64]
    k2: NDArray[np.float64]
    damping_ratio: float

    def to_pandas(self) -> Any:
        """The frontier as a ``pandas.DataFrame``, one row per bandwidth."""
        return data_frame(
            (name, getattr(self, name)) for name in ("bandwidth", "noise_peak_gain", "k1", "k2")
        )


def bandwidth_noise_frontier(bandwidth: ArrayLike) -> BandwidthNoiseFrontier:
    """The bandwidth–noise frontier at the given bandwidths (rad/s, positive)."""
    bandwidth = np.asarray(bandwidth, dtype=float)
    if not np.all(np.isfinite(bandwidth) & (bandwidth > 0.0)):
        raise UsageError("bandwidth: must be finite and positive")
    return BandwidthNoiseFrontier(
        bandwidth=_readonly(bandwidth),
        noise_peak_gain=_readonly(FRONTIER_NOISE_RATIO * bandwidth),
        k1=_readonly(2.0 * FRONTIER_DAMPING_RATIO * bandwidth),
        k2=_readonly(bandwidth * bandwidth),
        damping_ratio=FRONTIER_DAMPING_RATIO,
    )


def rho_values(
    minimum: float, maximum: float, points: int, *, spacing: str = "log"
) -> NDArray[np.float64]:
    """Scaling factors from ``minimum`` to ``maximum`` inclusive, ``log`` or ``linear`` spaced.

    Raises
    ------
    UsageError
        Naming ``rho`` or ``points`` if the range is empty, not positive or not finite.
    """
    if isinstance(points, bool) or not isinstance(points, int | np.integer) or points < 2:
        raise UsageError(f"points: expected an integer of at least 2, got {points!r}")
    if not (math.isfinite(minimum) and math.isfinite(maximum)):
        raise UsageError(f"rho: the range must be finite, got {minimum}:{maximum}")
    if not 0.0 < minimum < maximum:
        raise UsageError(f"rho: expected 0 < MIN < MAX, got {minimum:g}:{maximum:g}")
    if spacing == "log":
        return np.geomspace(minimum, maximum, points)
    if spacing == "linear":
        return np.linspace(minimum, maximum, points)
    raise UsageError(f"spacing: expected 'log' or 'linear', got {spacing!r}")


@dataclass(frozen=True)
class RhoSweep:
    """Observer metrics of one axis along ρ under one scaling law.

    Attributes
    ----------
    law : str
        ``"linear"``, ``"high-gain"`` or ``"bandwidth"``.
    rho : ndarray
        Scaling factors, dimensionless.
    k1_base, k2_base : float
        Base gains k1⁰ (1/s) and k2⁰ (1/s²).
    metrics : GainMetrics
        Every metric at every ρ; ``metrics.poles`` is the parameter root locus.
    asymptotes : ScalingAsymptotes
        The ρ → ∞ limits.
    axis : str or None
        Axis name when the sweep comes from a design.
    """

    law: str
    rho: NDArray[np.float64]
    k1_base: float
    k2_base: float
    metrics: GainMetrics
    asymptotes: ScalingAsymptotes
    axis: str | None = None

    @property
    def noise_excess(self) -> NDArray[np.float64]:
        """Noise peak gain over the frontier's least value at the same bandwidth (≥ 1)."""
        return self.metrics.noise_peak_gain / (FRONTIER_NOISE_RATIO * self.metrics.bandwidth)

    def frontier(self) -> BandwidthNoiseFrontier:
        """The bandwidth–noise frontier evaluated at this sweep's (stable) bandwidths."""
        bandwidth = self.metrics.bandwidth
        return bandwidth_noise_frontier(bandwidth[np.isfinite(bandwidth)])

    def columns(self) -> list[tuple[str, NDArray]]:
        """Flat (name, values) columns: rho, gains, pole parts, every metric, noise_excess."""
        return [
            ("rho", self.rho),
            *self.metrics.columns(),
            ("noise_excess", self.noise_excess),
        ]

    def to_dict(self) -> dict[str, Any]:
        """Plain data: base gains, asymptotes and one list per metric (poles as [re, im])."""
        data = {
            "law": self.law,
            "k1_base": self.k1_base,
            "k2_base": self.k2_base,
            "rho": self.rho.tolist(),
            "asymptotes": self.asymptotes.to_dict(),
        }
        data.update(self.metrics.to_dict())
        excess = self.noise_excess
        data["noise_excess"] = np.where(np.isfinite(excess), excess, None).tolist()
        return data

    def _repr_html_(self) -> str:
        metrics, limits = self.metrics, self.asymptotes

        def span(values: NDArray) -> str:
            finite = values[np.isfinite(values)]
            if not finite.size:
                return MISSING
            return f"{format_number(finite.min())} – {format_number(finite.max())}"

        def limit(value: float) -> float | str:
            return value if math.isfinite(value) else "unbounded"

        rows = [
            ("ρ", "", span(self.rho), MISSING),
            ("bandwidth d→d̂", "rad/s", span(metrics.bandwidth), limit(limits.bandwidth)),
            ("ramp error", "s", span(metrics.ramp_error), limit(limits.ramp_error)),
            (
                "noise peak gain",
                "1/s",
                span(metrics.noise_peak_gain),
                limit(limits.noise_peak_gain),
            ),
            (
                "‖h‖₁ ζ→e",
                "s",
                span(metrics.peak_gain_zeta_to_e),
                limit(limits.peak_gain_zeta_to_e),
            ),
            ("settling time", "s", span(metrics.settling_time), limit(limits.settling_time)),
        ]
        axis = f" ({self.axis})" if self.axis else ""
        caption = (
            f"ρ sweep{axis}, {self.law} law, k1⁰ = {format_number(self.k1_base, 6)} 1/s, "
            f"k2⁰ = {format_number(self.k2_base, 6)} 1/s², {self.rho.size} points"
        )
        columns = ("quantity", "unit", "range over the sweep", "limit as ρ → ∞")
        return html_table(columns, rows, caption=caption, digits=6)

    def to_pandas(self) -> Any:
        """The sweep as a ``pandas.DataFrame``, one row per ρ, the columns of :meth:`to_csv`."""
        return data_frame(self.columns())

    def plot(self, axes: Any = None) -> Any:
        """Plot the metrics against ρ with their limits; returns the matplotlib axes.

        See :func:`pidob_design.report.result_plots.plot_rho_sweep` (needs matplotlib).
        """
        from pidob_design.report.result_plots import plot_rho_sweep

        return plot_rho_sweep(self, axes)

    def to_csv(self, path: str | os.PathLike | None = None) -> str:
        """CSV text, one row per ρ (empty cells where undefined); written atomically to ``path``."""
        columns = self.columns()
        texts = [_csv_column(values) for _, values in columns]
        return _write_csv([name for name, _ in columns], texts, path)


def rho_sweep(
    law: str, rho: ArrayLike, k1_base: float, k2_base: float, *, axis: str | None = None
) -> RhoSweep:
    """Sweep ρ under ``law`` from base gains (k1⁰, k2⁰) with the bridge's scaling laws.

    Parameters
    ----------
    law : {"linear", "high-gain", "bandwidth"}
        Scaling law (docs/theory.md §6).
    rho : array_like, 1-D
        Positive scaling factors.
    k1_base, k2_base : float
        Base gains in 1/s and 1/s².
    axis : str, optional
        Label stored with the result.

    Returns
    -------
    RhoSweep

    Examples
    --------
    >>> sweep = rho_sweep("linear", [1.0, 1e6], 10.0, 100.0)
    >>> round(float(sweep.metrics.bandwidth[-1]), 3), round(sweep.asymptotes.bandwidth, 3)
    (9.976, 9.976)
    """
    if law not in SCALING_LAWS:
        raise UsageError(f"law: expected one of {', '.join(SCALING_LAWS)}, got {law!r}")
    rho = np.asarray(rho, dtype=float)
    if rho.ndim != 1 or not np.all(np.isfinite(rho) & (rho > 0.0)):
        raise UsageError("rho: expected a 1-D array of finite positive values")
    k1, k2 = bridge.scaled_gains(law, rho, k1_base, k2_base)
    return RhoSweep(
        law=law,
        rho=_readonly(rho),
        k1_base=float(k1_base),
        k2_base=float(k2_base),
        metrics=evaluate_gains(k1, k2),
        asymptotes=scaling_asymptotes(law, float(k1_base), float(k2_base)),
        axis=axis,
    )


def design_base_gains(design: Design) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """Base gains of a design: its scaling law's (k1⁰, k2⁰), else its resolved gains (ρ = 1)."""
    scaling = design.observer.scaling
    if scaling is not None:
        return tuple(scaling.k1_base), tuple(scaling.k2_base)
    return tuple(design.observer.k1), tuple(design.observer.k2)


@dataclass(frozen=True)
class DesignSweep:
    """A ρ sweep of every axis of a design under one law.

    Attributes
    ----------
    design_name : str
    law : str
    axes : tuple of RhoSweep
        One per swept axis, in roll, pitch, yaw order.
    """

    design_name: str
    law: str
    axes: tuple[RhoSweep, ...]

    @property
    def rho(self) -> NDArray[np.float64]:
        """The common scaling factors."""
        return self.axes[0].rho

    def to_dict(self) -> dict[str, Any]:
        """``{"design", "law", "rho", "axes": {"roll": RhoSweep.to_dict() without rho, ...}}``."""
        axes = {}
        for sweep in self.axes:
            data = sweep.to_dict()
            del data["rho"], data["law"]
            axes[sweep.axis] = data
        return {"design": self.design_name, "law": self.law, "rho": self.rho.tolist(), "axes": axes}

    def _repr_html_(self) -> str:
        title = f"{self.design_name}: {self.law} law"
        return html_block(title, *(sweep._repr_html_() for sweep in self.axes))

    def to_pandas(self) -> Any:
        """Long format ``pandas.DataFrame``: an ``axis`` column, then those of each axis."""
        names = [name for name, _ in self.axes[0].columns()]
        stacked = [
            np.concatenate([dict(item.columns())[name] for item in self.axes]) for name in names
        ]
        axis = np.concatenate([np.full(item.rho.size, str(item.axis)) for item in self.axes])
        return data_frame([("axis", axis), *zip(names, stacked, strict=True)])

    def plot(self, axes: Any = None) -> Any:
        """Plot every axis's metrics against ρ; returns the matplotlib axes.

        See :func:`pidob_design.report.result_plots.plot_design_sweep` (needs matplotlib).
        """
        from pidob_design.report.result_plots import plot_design_sweep

        return plot_design_sweep(self, axes)

    def to_csv(self, path: str | os.PathLike | None = None) -> str:
        """Long-format CSV: an ``axis`` column, then those of :meth:`RhoSweep.to_csv`."""
        header = ["axis", *(name for name, _ in self.axes[0].columns())]
        texts: list[list[str]] = [[] for _ in header]
        for sweep in self.axes:
            texts[0].extend([str(sweep.axis)] * sweep.rho.size)
            for target, (_, values) in zip(texts[1:], sweep.columns(), strict=True):
                target.extend(_csv_column(values))
        return _write_csv(header, texts, path)


def sweep_design(
    design: Design, law: str, rho: ArrayLike, *, axes: tuple[str, ...] = AXES
) -> DesignSweep:
    """Sweep ρ for each axis of ``design`` from its base gains (:func:`design_base_gains`)."""
    k1_base, k2_base = design_base_gains(design)
    sweeps = []
    for name in axes:
        if name not in AXES:
            raise UsageError(f"axis: expected one of {', '.join(AXES)}, got {name!r}")
        index = AXES.index(name)
        sweeps.append(rho_sweep(law, rho, k1_base[index], k2_base[index], axis=name))
    return DesignSweep(design_name=design.name, law=law, axes=tuple(sweeps))
