"""When a simulated run has diverged, physically: the rule and the per-step monitor.

A run has diverged at the first time one of these holds (checked in this order of causes):

- **non-finite state** / **state limit**: a state turns NaN or infinite, or exceeds the
  numerical backstop ``state_limit`` (1e10) in magnitude;
- **gimbal lock**: with ``full`` kinematics, |θ| reaches 89.5° (ZYX Euler rates singular);
- **attitude envelope**: |φ| or |θ| exceeds ``simulation.divergence.attitude_limit`` (π/2,
  90°, by default): the vehicle is upside down or on its side, outside every model the
  design is analysed with (yaw is free and not limited);
- **torque limit**: the torque applied to the body exceeds, on some axis, what the vehicle can
  deliver: ``simulation.divergence.torque_limit``; or else the largest torque the rotors can
  make within their speed limits (:func:`deliverable_torque`); or else, without an actuator
  model, ``vehicle.max_torque``. The simulator clips the command to ``vehicle.max_torque`` and
  the mixer clips the thrusts, so the applied torque stays within these; the check bites when
  no such limit is in the loop (a ``torque_limit`` of its own). With a mixer,
  ``vehicle.max_torque`` is not the criterion: per-rotor clipping has no axis priority and can
  move torque from one axis to another, within the rotors' reach but not within it;
- **exponential growth**: after the transient, the run is cut into ``growth_windows`` (5)
  equal windows of length W; the run has diverged when the peak |x1ᵈ − x1| of an axis grows
  by at least ``growth_factor`` (1.2) from each window to the next over ``growth_run`` (4)
  consecutive windows, that is over the whole late part of the run, from a non-zero start, and
  ends above the settling band (2 % of the manoeuvre, so that noise cannot qualify). An error
  e(t) ∝ exp(σt) does so when σ ≥ ln(growth_factor) / W (0.18 /s for a 5 s late window): an
  unstable loop that has not yet left the envelope. A decaying or settled error does not, nor
  does a first-order rise to a new level (its ratios fall towards 1) unless its time constant
  is several times the late window. A polynomial rise t^p from t = 0 qualifies only for
  p ≥ ln(growth_factor) / ln(t_end / (t_end − W)) (1.7 for t_end = 10 s, W = 1 s): unbounded
  too. The detection time is the end of the last growing window (the end of the run for the
  defaults).

Divergence stops a sample: its state is frozen, its signals after the detection time are NaN
and its metrics are NaN; Monte Carlo statistics are over the samples that did not diverge.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pidob_design.design.schema import AXES, Design, Vehicle
from pidob_design.sim.actuators import RotorMixer, build_mixer, rotor_constants

__all__ = [
    "CAUSES",
    "DEFAULT_STATE_LIMIT",
    "DivergenceMonitor",
    "DivergenceRule",
    "deliverable_torque",
    "describe_divergence",
]

Array = NDArray[np.float64]

DEFAULT_STATE_LIMIT = 1e10
"""A state magnitude above this (rad, rad/s, rad/s², N·m) counts as divergence."""

CAUSES: tuple[str, ...] = (
    "non-finite state",
    "state limit",
    "gimbal lock",
    "attitude envelope",
    "torque limit",
    "exponential growth",
)
"""Why a run diverged; ``DivergenceMonitor.cause`` holds an index into this tuple (−1: none)."""

_NON_FINITE, _STATE_LIMIT, _GIMBAL, _ENVELOPE, _TORQUE, _GROWTH = range(len(CAUSES))

_TORQUE_TOLERANCE = 1e-9
"""Relative room above the torque limit: a mixer driven to the corner of its thrust box
delivers the limit itself, up to rounding, and that is not divergence."""


def deliverable_torque(vehicle: Vehicle) -> Array | None:
    """The largest |τ| per axis the rotors can produce within their speed limits, N·m.

    Each rotor's thrust lies in [k_T Ω_min², k_T Ω_max²] (:mod:`pidob_design.sim.actuators`),
    and a torque row b of the mixing matrix sums to zero, so the largest |b·T| is
    ½ Σ|b_i| (T_max − T_min). The collective thrust is not constrained here, so this bounds
    from above what the vehicle can deliver at any collective.

    Returns
    -------
    ndarray, shape (3,), or None
        None without rotor data, an arm length or a rotor-speed limit.
    """
    rotor = vehicle.rotor
    if rotor is None or rotor.speed_max is None or vehicle.arm_length is None:
        return None
    thrust_constant, torque_constant = rotor_constants(
        rotor.thrust_coefficient, rotor.torque_coefficient, rotor.radius, rotor.air_density
    )
    # the mixing matrix does not depend on the collective thrust
    geometry = RotorMixer(
        configuration=vehicle.configuration,
        arm_length=vehicle.arm_length,
        thrust_constant=thrust_constant,
        torque_constant=torque_constant,
        hover_thrust=0.0,
    )
    span = thrust_constant * (rotor.speed_max**2 - rotor.speed_min**2)
    return 0.5 * np.abs(geometry.mixing_matrix[1:]).sum(axis=1) * span


@dataclass(frozen=True)
class DivergenceRule:
    """The divergence rule of a design (see the module docstring).

    Attributes
    ----------
    attitude_limit : float
        Largest |φ|, |θ| in rad.
    torque_limit : ndarray, shape (3,), or None
        Largest deliverable |τ| per axis in N·m; None leaves torque unchecked.
    torque_limit_source : str or None
        Where the torque limit comes from, in words.
    state_limit : float
        Numerical backstop on every state component.
    growth_windows : int
        Windows the late part of the run (t ≥ transient) is cut into.
    growth_factor : float
        Growth of the window peak from one window to the next that counts.
    growth_run : int
        Consecutive growing windows that make a divergence.
    """

    attitude_limit: float = math.pi / 2
    torque_limit: Array | None = None
    torque_limit_source: str | None = None
    state_limit: float = DEFAULT_STATE_LIMIT
    growth_windows: int = 5
    growth_factor: float = 1.2
    growth_run: int = 4

    @classmethod
    def from_design(
        cls, design: Design, state_limit: float = DEFAULT_STATE_LIMIT
    ) -> DivergenceRule:
        """The rule of ``design.simulation.divergence`` and the vehicle's torque limits."""
        settings = design.simulation.divergence
        torque, source = None, None
        if settings.torque_limit is not None:
            torque = np.asarray(settings.torque_limit, dtype=float)
            source = "simulation.divergence.torque_limit"
        else:
            torque = deliverable_torque(design.vehicle)
            if torque is not None:
                source = "rotor-speed limits"
            elif design.vehicle.max_torque is not None and build_mixer(design.vehicle)[0] is None:
                torque = np.asarray(design.vehicle.max_torque, dtype=float)
                source = "vehicle.max_torque"
        return cls(
            attitude_limit=float(settings.attitude_limit),
            torque_limit=torque,
            torque_limit_source=source,
            state_limit=float(state_limit),
        )

    def to_dict(self) -> dict[str, object]:
        """JSON-ready form."""
        return {
            "attitude_limit": self.attitude_limit,
            "torque_limit": None if self.torque_limit is None else self.torque_limit.tolist(),
            "torque_limit_source": self.torque_limit_source,
            "state_limit": self.state_limit,
            "growth_windows": self.growth_windows,
            "growth_factor": self.growth_factor,
            "growth_run": self.growth_run,
        }


class DivergenceMonitor:
    """Flags the samples of a batch that diverge, with when, why, on which axis and value.

    Fed once per integration step by the engine: :meth:`observe` with the state and the
    applied torque at time t (envelope, torque and growth checks), :meth:`check_state` with
    the state after a step (numerical checks, envelope, gimbal lock). A sample is reported
    once, at its first divergence.

    Parameters
    ----------
    samples : int
        Batch size.
    column_axes : sequence of int
        For each state column, the axis (0 roll, 1 pitch, 2 yaw, −1 none) it belongs to.
    rule : DivergenceRule
        The rule.
    target : array_like, shape (3,)
        Desired attitude in rad (the growth check watches x1ᵈ − x1).
    band : array_like, shape (samples,)
        Settling band per sample in rad: a growing error must end above it.
    transient, duration : float
        Start of the late window and end of the run, s.

    Attributes
    ----------
    diverged : ndarray of bool, shape (samples,)
    time : ndarray, shape (samples,)
        First time a sample diverged, NaN if never.
    cause : ndarray of int, shape (samples,)
        Index into :data:`CAUSES`, −1 if never.
    axis : ndarray of int, shape (samples,)
        Axis of the offending quantity (−1 if none or a rotor).
    column : ndarray of int, shape (samples,)
        Offending state column for the state checks (−1 otherwise).
    value : ndarray, shape (samples,)
        The offending value at detection (may be NaN or inf).
    """

    def __init__(
        self,
        samples: int,
        column_axes: list[int],
        rule: DivergenceRule,
        target: ArrayLike = (0.0, 0.0, 0.0),
        band: ArrayLike = 0.0,
        transient: float = 0.0,
        duration: float = math.inf,
    ) -> None:
        self.rule = rule
        self.limit = rule.state_limit
        self.block_axes = np.asarray(column_axes, dtype=int)
        self.diverged = np.zeros(samples, dtype=bool)
        self.time = np.full(samples, np.nan)
        self.cause = np.full(samples, -1, dtype=int)
        self.axis = np.full(samples, -1, dtype=int)
        self.column = np.full(samples, -1, dtype=int)
        self.value = np.full(samples, np.nan)
        self.target = np.asarray(target, dtype=float)
        self.band = np.broadcast_to(np.asarray(band, dtype=float), (samples,)).copy()
        self.transient = float(transient)
        late = float(duration) - self.transient
        self.window = late / rule.growth_windows if math.isfinite(late) and late > 0 else 0.0
        self.window_index = -1
        self.peak = np.zeros((samples, 3))
        self.history = np.zeros((rule.growth_run + 1, samples, 3))
        self.closed = 0

    def _record(
        self, rows: NDArray, t: float, cause: int, axes: NDArray, values: NDArray, column: NDArray
    ) -> None:
        self.diverged[rows] = True
        self.time[rows] = t
        self.cause[rows] = cause
        self.axis[rows] = axes
        self.value[rows] = values
        self.column[rows] = column

    def check_state(
        self, t: float, state: Array, gimbal: NDArray[np.bool_] | None = None
    ) -> NDArray[np.bool_]:
        """Record samples whose ``state`` at ``t`` is non-finite, too large, outside the
        attitude envelope or (``gimbal``, per column) at gimbal lock; return them (new ones)."""
        with np.errstate(invalid="ignore"):
            envelope_angles = np.abs(state[:, 0:2])
            inside = (
                np.abs(state).max(initial=0.0) <= self.limit
                and envelope_angles.max(initial=0.0) <= self.rule.attitude_limit
            )
            if inside and (gimbal is None or not gimbal.any()):
                return np.zeros(self.diverged.shape, dtype=bool)
            non_finite = ~np.isfinite(state)
            too_large = np.abs(state) > self.limit
            outside = np.zeros(state.shape, dtype=bool)
            outside[:, 0:2] = envelope_angles > self.rule.attitude_limit
        flags = [(_NON_FINITE, non_finite), (_STATE_LIMIT, too_large)]
        if gimbal is not None:
            flags.append((_GIMBAL, gimbal))
        flags.append((_ENVELOPE, outside))
        new = np.zeros(self.diverged.shape, dtype=bool)
        for cause, mask in flags:
            rows = np.flatnonzero(mask.any(axis=1) & ~self.diverged & ~new)
            if rows.size == 0:
                continue
            columns = mask[rows].argmax(axis=1)
            self._record(rows, t, cause, self.block_axes[columns], state[rows, columns], columns)
            new[rows] = True
        return new

    def observe(self, t: float, state: Array, torque: Array) -> NDArray[np.bool_]:
        """Torque and growth checks at time ``t`` (state and applied torque at ``t``); return
        the samples newly diverged."""
        new = np.zeros(self.diverged.shape, dtype=bool)
        limit = self.rule.torque_limit
        if limit is not None:
            with np.errstate(invalid="ignore"):
                over = np.abs(torque) > limit * (1.0 + _TORQUE_TOLERANCE)
            if over.any():
                rows = np.flatnonzero(over.any(axis=1) & ~self.diverged)
                if rows.size:
                    axes = over[rows].argmax(axis=1)
                    self._record(rows, t, _TORQUE, axes, torque[rows, axes], np.full(rows.size, -1))
                    new[rows] = True
        if self.window > 0 and t >= self.transient:
            new |= self._grow(t, state)
        return new

    def _grow(self, t: float, state: Array) -> NDArray[np.bool_]:
        rule = self.rule
        index = min(int((t - self.transient) / self.window), rule.growth_windows - 1)
        new = np.zeros(self.diverged.shape, dtype=bool)
        if index != self.window_index:
            if self.window_index >= 0:
                new = self._close_window(t)
            self.window_index = index
            self.peak[:] = 0.0
        with np.errstate(invalid="ignore"):
            np.fmax(self.peak, np.abs(self.target - state[:, 0:3]), out=self.peak)
        return new

    def _close_window(self, t: float) -> NDArray[np.bool_]:
        rule = self.rule
        self.history = np.roll(self.history, -1, axis=0)
        self.history[-1] = self.peak
        self.closed += 1
        new = np.zeros(self.diverged.shape, dtype=bool)
        if self.closed <= rule.growth_run:
            return new
        peaks = self.history
        with np.errstate(invalid="ignore"):
            growing = peaks[0] > 0.0
            for step in range(1, rule.growth_run + 1):
                growing &= peaks[step] >= rule.growth_factor * peaks[step - 1]
            growing &= peaks[-1] > self.band[:, None]
        rows = np.flatnonzero(growing.any(axis=1) & ~self.diverged)
        if rows.size:
            axes = growing[rows].argmax(axis=1)
            self._record(rows, t, _GROWTH, axes, peaks[-1][rows, axes], np.full(rows.size, -1))
            new[rows] = True
        return new

    def finish(self, t: float) -> NDArray[np.bool_]:
        """Close the last growth window at the end of the run (time ``t``); return new ones."""
        if self.window_index < 0:
            return np.zeros(self.diverged.shape, dtype=bool)
        self.window_index = -1
        return self._close_window(t)

    def cause_names(self) -> tuple[str | None, ...]:
        """The cause of each sample, one of :data:`CAUSES` (None where it did not diverge)."""
        return tuple(CAUSES[code] if code >= 0 else None for code in self.cause)

    def reasons(self, state_names: list[str]) -> tuple[str | None, ...]:
        """Why each sample diverged, one sentence each (None where it did not)."""
        sentences: list[str | None] = []
        for row, cause in enumerate(self.cause_names()):
            if cause is None:
                sentences.append(None)
                continue
            column = int(self.column[row])
            sentences.append(
                describe_divergence(
                    cause,
                    int(self.axis[row]),
                    float(self.value[row]),
                    self.rule,
                    state_name=state_names[column] if column >= 0 else None,
                    window=self.window,
                    transient=self.transient,
                )
            )
        return tuple(sentences)


def describe_divergence(
    cause: str,
    axis: int,
    value: float,
    rule: DivergenceRule,
    *,
    state_name: str | None = None,
    window: float | None = None,
    transient: float | None = None,
) -> str:
    """One sentence on why a run diverged, for reports and the command line.

    Parameters
    ----------
    cause : str
        One of :data:`CAUSES`.
    axis : int
        Axis index (−1 for none or a rotor).
    value : float
        The offending value (rad, N·m, or the state's unit).
    rule : DivergenceRule
        The rule that flagged it.
    state_name : str, optional
        Name of the offending state column (numerical causes).
    window, transient : float, optional
        Growth-window length and start of the late part of the run, s (growth cause).
    """
    name = AXES[axis] if 0 <= axis < 3 else "rotor"
    symbol = {"roll": "φ", "pitch": "θ", "yaw": "ψ"}.get(name, name)
    if cause == "non-finite state":
        return f"{state_name or name} became non-finite"
    if cause == "state limit":
        return f"|{state_name or name}| exceeded {rule.state_limit:g}"
    if cause == "gimbal lock":
        return "gimbal lock: |θ| reached 89.5° (ZYX Euler kinematics singular at 90°)"
    if cause == "attitude envelope":
        return (
            f"|{symbol}| = {abs(value):.3g} rad left the attitude envelope |φ|, |θ| ≤ "
            f"{rule.attitude_limit:.4g} rad ({math.degrees(rule.attitude_limit):.4g}°)"
        )
    if cause == "torque limit":
        limit = rule.torque_limit[axis] if rule.torque_limit is not None else math.nan
        return (
            f"|τ {name}| = {abs(value):.3g} N·m exceeded the deliverable {limit:.3g} N·m "
            f"({rule.torque_limit_source})"
        )
    if cause == "exponential growth":
        windows = f"{rule.growth_run} consecutive"
        if window is not None and window > 0:
            windows += f" {window:.3g} s"
        start = "" if transient is None else f" after t = {transient:g} s"
        return (
            f"exponential growth: the {name} error peak grew ×{rule.growth_factor:g} or more "
            f"in each of {windows} windows{start}, to {abs(value):.3g} rad"
        )
    raise ValueError(f"cause: expected one of {', '.join(CAUSES)}, got {cause!r}")
