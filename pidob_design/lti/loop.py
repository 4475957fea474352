"""Loop analysis of a design: margins, poles, disturbance rejection and robustness per axis.

:func:`analyze_loop` linearises the simulator's closed loop about the set-point, axis by axis
(:mod:`pidob_design.lti.loop_model`: the law with the true J, the observer with
Ĵ = J(1 + ε) told the commanded torque, the first-order motor lag, the ZOH and tick structure
of the sampled simulator, an optional computation delay), and returns a :class:`LoopAnalysis`:

- margins with the loop broken at the torque input (:mod:`pidob_design.lti.loop_margins`);
- closed-loop poles (s-plane, or z-plane for a sampled design);
- the frequency response of the disturbance d (rad/s²) to the attitude error (rad);
- the intervals of inertia-model error ε, motor time constant and sample period with a stable
  loop (:mod:`pidob_design.lti.loop_robustness`), and the *limiting factor*: the one of them
  with the least headroom (the smallest factor by which it may change before instability).

Without lag, delay or sampling and with ε = 0 the poles are the closed forms of
docs/theory.md §3 and §8: −α1, −(α2 − α1) and the roots of s² + k1 s + k2.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pidob_design.design.schema import AXES, Design
from pidob_design.display import format_plain, html_block, html_table
from pidob_design.errors import UsageError
from pidob_design.lti.loop_margins import (
    LoopMargins,
    frequency_grid,
    frequency_values,
    loop_margins,
    peak_magnitude,
)
from pidob_design.lti.loop_model import AxisLoop
from pidob_design.lti.loop_robustness import (
    StabilityInterval,
    epsilon_interval,
    motor_lag_interval,
    sample_period_interval,
)
from pidob_design.lti.torque_demand import TorqueDemand, torque_demand
from pidob_design.serialisation import to_jsonable

__all__ = ["FACTORS", "AxisLoopAnalysis", "LoopAnalysis", "analyze_loop", "axis_loops"]

FACTORS: dict[str, str] = {
    "epsilon": "inertia model",
    "motor_time_constant": "motor lag",
    "sample_period": "sample period",
}
"""Robustness factors by interval parameter, with the words the report uses."""

_RESPONSE_POINTS = 200


@dataclass(frozen=True)
class AxisLoopAnalysis:
    """The loop analysis of one axis.

    Attributes
    ----------
    axis : str
        ``"roll"``, ``"pitch"`` or ``"yaw"``.
    loop : AxisLoop
        The linearised loop's parameters.
    margins : LoopMargins
        Gain, phase and delay margins, crossovers, Ms and Mt.
    poles : tuple of complex
        Closed-loop poles, rad/s (continuous) or dimensionless z (sampled).
    stable : bool
        Every pole strictly inside the stability region.
    response_frequencies : ndarray
        Frequencies of the disturbance response, rad/s.
    disturbance_response : ndarray
        |x/d| at those frequencies, rad per rad/s² (s²).
    disturbance_peak_gain, disturbance_peak_frequency : float
        max |x/d| in s² and where, in rad/s.
    intervals : dict of str to StabilityInterval
        ``"epsilon"``, ``"motor_time_constant"``, ``"sample_period"``.
    limiting_factor : str or None
        Key of :data:`FACTORS` with the least headroom among the factors the design has
        (ε always; lag and period when present); ``None`` when the loop is unstable.
    """

    axis: str
    loop: AxisLoop
    margins: LoopMargins
    poles: tuple[complex, ...]
    stable: bool
    response_frequencies: NDArray[np.float64]
    disturbance_response: NDArray[np.float64]
    disturbance_peak_gain: float
    disturbance_peak_frequency: float
    intervals: dict[str, StabilityInterval]
    limiting_factor: str | None

    @property
    def pole_plane(self) -> str:
        """``"z"`` for a sampled loop, else ``"s"``."""
        return "z" if self.loop.sampled else "s"

    @property
    def epsilon_stable(self) -> tuple[float, float]:
        """(low, high) of ε with a stable loop; −1 or inf at the edge of the domain."""
        interval = self.intervals["epsilon"]
        return interval.low, interval.high

    def headroom(self) -> dict[str, float]:
        """Headroom of each factor the design has (:attr:`StabilityInterval.headroom`)."""
        return {
            key: interval.headroom
            for key, interval in self.intervals.items()
            if key == "epsilon" or interval.nominal > 0.0
        }

    def to_dict(self) -> dict[str, Any]:
        """Plain data: the numbers under ``axes.<axis>`` (null for an unbounded end)."""
        margins, intervals = self.margins, self.intervals
        margin_keys = (
            "gain_margin",
            "phase_margin",
            "phase_crossover_frequency",
            "crossover_frequency",
            "delay_margin",
            "sensitivity_peak",
            "sensitivity_peak_frequency",
            "complementary_peak",
            "complementary_peak_frequency",
        )
        return to_jsonable(
            {
                **{key: getattr(margins, key) for key in margin_keys},
                "stable": self.stable,
                "pole_plane": self.pole_plane,
                "poles": [complex(pole) for pole in self.poles],
                "disturbance_peak_gain": self.disturbance_peak_gain,
                "disturbance_peak_frequency": self.disturbance_peak_frequency,
                "disturbance_response": {
                    "frequency": self.response_frequencies,
                    "magnitude": self.disturbance_response,
                },
                **{
                    f"{key}_stable": (intervals[key].low, intervals[key].high)
                    for key in ("epsilon", "motor_time_constant", "sample_period")
                },
                "headroom": self.headroom(),
                "limiting_factor": self.limiting_factor,
                "parameters": {
                    "inertia": self.loop.inertia,
                    "alpha": [self.loop.alpha_odd, self.loop.alpha_even],
                    "k1": self.loop.k1,
                    "k2": self.loop.k2,
                    "epsilon": self.loop.epsilon,
                    "motor_time_constant": self.loop.motor_time_constant,
                    "sample_period": self.loop.sample_period,
                    "computation_delay": self.loop.computation_delay,
                },
            }
        )


def describe_interval(interval: StabilityInterval) -> str:
    """``(−0.282, ∞)``: the open interval (its ends put a pole on the stability boundary)."""
    if math.isnan(interval.low):
        return "none (unstable at the design value)"
    return f"({format_plain(interval.low)}, {format_plain(interval.high)})"


@dataclass(frozen=True)
class LoopAnalysis:
    """Loop analysis of a design, per axis.

    Attributes
    ----------
    design_name : str
    axes : tuple of AxisLoopAnalysis
        Roll, pitch, yaw.
    sample_period : float or None
        T in s (None: continuous time).
    computation_delay : float
        D in s.
    notes : tuple of str
        How the design was linearised (switching law slope, kinematics, saturation).
    torque_demand : TorqueDemand or None
        Holding torque and t = 0 command against ``vehicle.max_torque``
        (:mod:`pidob_design.lti.torque_demand`).
    """

    design_name: str
    axes: tuple[AxisLoopAnalysis, ...]
    sample_period: float | None
    computation_delay: float
    notes: tuple[str, ...] = ()
    torque_demand: TorqueDemand | None = None

    def axis(self, name: str) -> AxisLoopAnalysis:
        """The analysis of one axis by name."""
        for item in self.axes:
            if item.axis == name:
                return item
        raise KeyError(name)

    @property
    def stable(self) -> bool:
        """Every axis's loop is stable."""
        return all(item.stable for item in self.axes)

    @property
    def limiting(self) -> tuple[str, str] | None:
        """(axis, factor key) with the least headroom over all axes; None if any is unstable."""
        if not self.stable:
            return None
        best: tuple[float, str, str] | None = None
        for item in self.axes:
            factor = item.limiting_factor
            if factor is None:
                continue
            value = item.headroom()[factor]
            if best is None or value < best[0]:
                best = (value, item.axis, factor)
        return None if best is None else (best[1], best[2])

    def limiting_text(self) -> str:
        """One sentence naming the limiting factor, its axis and its headroom."""
        limiting = self.limiting
        if limiting is None:
            unstable = [item.axis for item in self.axes if not item.stable]
            return "the loop is unstable on " + ", ".join(unstable) + " at the design values"
        axis, factor = limiting
        item = self.axis(axis)
        interval = item.intervals[factor]
        headroom = interval.headroom
        if factor == "epsilon":
            if 1.0 / (1.0 + interval.low) <= 1.0 + interval.high:
                side = (
                    f"an observer inertia Ĵ below {1 + interval.low:.3g} J (ε < {interval.low:.3g})"
                )
            else:
                side = f"Ĵ above {1 + interval.high:.3g} J (ε > {interval.high:.3g})"
            return (
                f"inertia model on {axis}: unstable with {side}, a factor {headroom:.3g} from Ĵ = J"
            )
        return (
            f"{FACTORS[factor]} on {axis}: stable up to {interval.high:.4g} s, "
            f"{headroom:.3g}× the design's {interval.nominal:.4g} s"
        )

    def to_dict(self) -> dict[str, Any]:
        """Plain data: settings, ``axes.<axis>`` numbers, limiting factor and notes."""
        limiting = self.limiting
        return to_jsonable(
            {
                "design": self.design_name,
                "sample_period": self.sample_period,
                "computation_delay": self.computation_delay,
                "stable": self.stable,
                "axes": {item.axis: item.to_dict() for item in self.axes},
                "limiting_factor": None
                if limiting is None
                else {"axis": limiting[0], "factor": limiting[1], "name": FACTORS[limiting[1]]},
                "limiting_text": self.limiting_text(),
                "torque_demand": self.torque_demand,
                "notes": self.notes,
            }
        )

    def table_rows(self) -> list[tuple[str, str, list[str]]]:
        """(label, unit, one cell per axis) rows for text and HTML tables."""
        number = format_plain
        rows = [
            ("gain margin", "", [number(item.margins.gain_margin) for item in self.axes]),
            ("phase margin", "deg", [number(item.margins.phase_margin) for item in self.axes]),
            ("crossover frequency", "rad/s",
             [number(item.margins.crossover_frequency) for item in self.axes]),
            ("delay margin", "s", [number(item.margins.delay_margin) for item in self.axes]),
            ("sensitivity peak Ms", "",
             [number(item.margins.sensitivity_peak) for item in self.axes]),
            ("complementary peak Mt", "",
             [number(item.margins.complementary_peak) for item in self.axes]),
            ("peak |x/d|", "s²", [number(item.disturbance_peak_gain) for item in self.axes]),
            ("ε stable", "", [describe_interval(item.intervals["epsilon"]) for item in self.axes]),
            ("motor lag stable", "s",
             [describe_interval(item.intervals["motor_time_constant"]) for item in self.axes]),
            ("sample period stable", "s",
             [describe_interval(item.intervals["sample_period"]) for item in self.axes]),
            ("limiting factor", "",
             [FACTORS.get(item.limiting_factor, "—") for item in self.axes]),
        ]  # fmt: skip
        return rows

    def _repr_html_(self) -> str:
        timing = (
            "continuous time"
            if self.sample_period is None
            else f"sampled at T = {self.sample_period:g} s"
        )
        caption = (
            f"Loop analysis of {self.design_name} ({timing}); "
            f"limiting factor: {self.limiting_text()}"
        )
        rows = [[label, unit, *cells] for label, unit, cells in self.table_rows()]
        table = html_table(
            ("quantity", "unit", *(item.axis for item in self.axes)), rows, caption=caption
        )
        return html_block("", table, notes=self.notes)


def _per_axis(value: ArrayLike | None, default: tuple[float, ...], name: str) -> list[float]:
    if value is None:
        return [float(item) for item in default]
    array = np.broadcast_to(np.asarray(value, dtype=float), (3,))
    if not np.all(np.isfinite(array)):
        raise UsageError(f"{name}: expected finite numbers, got {np.asarray(value).tolist()}")
    return [float(item) for item in array]


def axis_loops(
    design: Design,
    *,
    k1: ArrayLike | None = None,
    k2: ArrayLike | None = None,
    epsilon: ArrayLike | None = None,
    computation_delay: float = 0.0,
) -> tuple[tuple[AxisLoop, ...], tuple[str, ...]]:
    """The linearised loop of each axis of ``design`` and the notes on how it was made.

    Raises
    ------
    UsageError
        For a pure-sign switching law (no linearisation), ε ≤ −1, a negative delay, or a delay
        on a continuous-time design.
    """
    notes: list[str] = []
    controller = design.controller
    gains1 = _per_axis(k1, design.observer.k1, "k1")
    gains2 = _per_axis(k2, design.observer.k2, "k2")
    errors = _per_axis(epsilon, (0.0, 0.0, 0.0), "epsilon")
    if min(errors) <= -1.0:
        raise UsageError(f"epsilon: each ε must be > −1, got {errors}")
    if not (math.isfinite(computation_delay) and computation_delay >= 0.0):
        raise UsageError(f"computation_delay: must be ≥ 0 s, got {computation_delay!r}")
    rate = design.simulation.sample_rate
    period = None if rate is None else 1.0 / rate
    if computation_delay > 0.0 and period is None:
        raise UsageError(
            "computation_delay: needs simulation.sample_rate; the continuous loop's tolerance "
            "to a delay is its delay margin"
        )
    if controller.law == "switching":
        if controller.switching == "sign":
            raise UsageError(
                'controller.switching: the "sign" switching law has no linearisation at z2 = 0; '
                'use law = "constant" or a boundary layer for the loop analysis'
            )
        notes.append(f"{controller.switching} switching law linearised at z2 = 0: α_even = β/width")
    rotor = design.vehicle.rotor
    lag = rotor.motor_time_constant if rotor is not None else 0.0
    if design.simulation.kinematics == "full" and any(design.simulation.target[:2]):
        notes.append(
            "full kinematics about a target with non-zero roll or pitch: the axes couple "
            "through W(Θ*), which this per-axis linearisation takes as the identity"
        )
    saturation = torque_demand(design).note()
    notes.append(
        saturation
        if saturation is not None
        else "linearised about the set-point: torque and rotor-speed saturation are taken as "
        "inactive there (no vehicle.max_torque to check against)"
    )
    loops = []
    for index in range(3):
        alpha_odd, alpha_even = controller.axis_gains(index)
        if controller.law == "switching":
            alpha_even = controller.beta[index] / controller.boundary_layer
        loops.append(
            AxisLoop(
                inertia=float(design.vehicle.inertia[index]),
                alpha_odd=float(alpha_odd),
                alpha_even=float(alpha_even),
                k1=gains1[index],
                k2=gains2[index],
                epsilon=errors[index],
                motor_time_constant=float(lag),
                sample_period=period,
                computation_delay=float(computation_delay),
            )
        )
    return tuple(loops), tuple(notes)


def _limiting_factor(intervals: dict[str, StabilityInterval]) -> str | None:
    candidates = {
        key: interval.headroom
        for key, interval in intervals.items()
        if key == "epsilon" or interval.nominal > 0.0
    }
    if any(math.isnan(value) for value in candidates.values()):
        return None
    return min(candidates, key=lambda key: candidates[key])


def analyze_axis(axis: str, loop: AxisLoop) -> AxisLoopAnalysis:
    """Analyse one axis's linearised loop."""
    transfer = loop.loop_transfer()
    margins = loop_margins(transfer)
    poles = tuple(complex(pole) for pole in loop.closed_loop_poles())
    rejection = loop.disturbance_to_attitude()
    frequencies = frequency_grid(rejection, _RESPONSE_POINTS)
    response = np.abs(frequency_values(rejection, frequencies))
    peak_gain, peak_frequency = peak_magnitude(rejection)
    stable = loop.is_stable()
    intervals = {
        "epsilon": epsilon_interval(loop),
        "motor_time_constant": motor_lag_interval(loop),
        "sample_period": sample_period_interval(loop),
    }
    frequencies.flags.writeable = False
    response.flags.writeable = False
    return AxisLoopAnalysis(
        axis=axis,
        loop=loop,
        margins=margins,
        poles=poles,
        stable=stable,
        response_frequencies=frequencies,
        disturbance_response=response,
        disturbance_peak_gain=peak_gain,
        disturbance_peak_frequency=peak_frequency,
        intervals=intervals,
        limiting_factor=_limiting_factor(intervals) if stable else None,
    )


def analyze_loop(
    design: Design,
    *,
    k1: ArrayLike | None = None,
    k2: ArrayLike | None = None,
    epsilon: ArrayLike | None = None,
    computation_delay: float = 0.0,
) -> LoopAnalysis:
    """Analyse the closed loop of ``design`` per axis (margins, poles, robustness).

    Parameters
    ----------
    design : Design
        The design: inertia, controller and observer gains, motor lag
        (``vehicle.rotor.motor_time_constant``) and sample rate (``simulation.sample_rate``).
    k1, k2 : float or array_like of 3, optional
        Observer gains replacing the design's, in 1/s and 1/s².
    epsilon : float or array_like of 3, optional
        Observer inertia error at which to analyse, Ĵ = J(1 + ε) (paper eq. 16); default 0.
        The ε stability interval is always about ε = 0.
    computation_delay : float
        Delay in s from a tick to its torque reaching the actuator (sampled designs only).

    Returns
    -------
    LoopAnalysis

    Examples
    --------
    >>> from pidob_design.design import load_design
    >>> analysis = analyze_loop(load_design("paper"))
    >>> round(analysis.axis("roll").margins.phase_margin, 1)
    44.8
    """
    loops, notes = axis_loops(
        design, k1=k1, k2=k2, epsilon=epsilon, computation_delay=computation_delay
    )
    analysed: dict[AxisLoop, AxisLoopAnalysis] = {}
    axes = []
    for axis, loop in zip(AXES, loops, strict=True):
        if loop not in analysed:
            analysed[loop] = analyze_axis(axis, loop)
        axes.append(replace(analysed[loop], axis=axis))
    return LoopAnalysis(
        design_name=design.name,
        axes=tuple(axes),
        sample_period=loops[0].sample_period,
        computation_delay=float(computation_delay),
        notes=notes,
        torque_demand=torque_demand(design),
    )
