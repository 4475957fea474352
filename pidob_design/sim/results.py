"""Result objects of the simulation engine: one run, and a batch of runs."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from pidob_design.atomic import atomic_write_text
from pidob_design.design.schema import AXES
from pidob_design.display import format_number, html_block, html_table
from pidob_design.serialisation import csv_text, data_frame, finite_or_none
from pidob_design.sim.metrics import Metrics
from pidob_design.sim.step_choice import StepChoice

__all__ = ["BatchResult", "SimulationResult", "read_only"]

Array = NDArray[np.float64]

TRACE_FIELDS: tuple[str, ...] = (
    "attitude",
    "rates",
    "rate_estimate",
    "disturbance",
    "disturbance_estimate",
    "estimation_error",
    "lumped_disturbance",
    "torque_command",
    "torque",
    "rate_tracking_error",
    "rotor_speed",
    "rotor_saturated",
)


def read_only(array: Any, *, copy: bool = True) -> Any:
    """Return a read-only array of ``array`` (None stays None).

    A copy by default; ``copy=False`` marks an array the caller owns and will not write
    again (a view of it stays a view).
    """
    if array is None:
        return None
    result = np.array(array, copy=copy or None)
    result.setflags(write=False)
    return result


def _column_names(name: str, width: int) -> list[str]:
    if width == 3:
        return [f"{name}_{axis}" for axis in AXES]
    return [f"{name}_{index + 1}" for index in range(width)]


@dataclass(frozen=True)
class SimulationResult:
    """One closed-loop run: traces (read-only arrays), metrics and divergence report.

    Attributes
    ----------
    design_name, controller, kinematics : str
        Design, compensation ("composite", "none", "ideal") and kinematics.
    epsilon : ndarray, shape (3,)
        Observer mismatch ε of Ĵ = J (I + diag ε).
    noise_seed : int
        Seed of the sensor noise.
    step : float
        Integration step in s.
    sample_rate : float or None
        Controller rate in Hz (None: continuous time).
    target : ndarray, shape (3,)
        Desired attitude in rad.
    time : ndarray, shape (points,)
        Time in s.
    attitude, rates, rate_estimate : ndarray, shape (points, 3)
        Θ in rad, ω and ω̂ in rad/s.
    disturbance, disturbance_estimate, estimation_error : ndarray, shape (points, 3)
        True d, observer d̂ and e = d − d̂, rad/s².
    lumped_disturbance : ndarray, shape (points, 3)
        The lumped disturbance the observer actually sees (d plus the
        observer's model error), rad/s².
    torque_command, torque : ndarray, shape (points, 3)
        Commanded and delivered torque in N·m.
    rate_tracking_error : ndarray, shape (points, 3)
        z2 = α_odd z1 − Θ̇ in rad/s (true state).
    rotor_speed, rotor_saturated : ndarray, shape (points, 4), or None
        Rotor speeds in rad/s and saturation flags (1.0 saturated), with an actuator model.
    metrics : Metrics
        Per-axis metrics (see :mod:`pidob_design.sim.metrics`).
    diverged : bool
    diverged_at : float or None
        Time of divergence in s; the traces stop there.
    diverged_axis : str or None
        "roll", "pitch", "yaw" or "rotor".
    divergence_reason : str or None
        Why, in one sentence.
    divergence_cause : str or None
        The cause, one of :data:`pidob_design.sim.divergence.CAUSES`.
    diverged_value : float or None
        The offending state value at detection.
    max_abs_pitch : float
        Largest |θ| in rad (gimbal-lock margin with full kinematics).
    gimbal_warning_at : float or None
        First time |θ| passed 80° (``full`` kinematics).
    notes : tuple of str
        What was skipped or adjusted, in words.
    step_choice : StepChoice or None
        How the step was found: explicit or chosen by accuracy, and what limited it.
    """

    design_name: str
    controller: str
    kinematics: str
    epsilon: Array
    noise_seed: int
    step: float
    sample_rate: float | None
    target: Array
    time: Array
    attitude: Array
    rates: Array
    rate_estimate: Array
    disturbance: Array
    disturbance_estimate: Array
    estimation_error: Array
    lumped_disturbance: Array
    torque_command: Array
    torque: Array
    rate_tracking_error: Array
    metrics: Metrics
    rotor_speed: Array | None = None
    rotor_saturated: Array | None = None
    diverged: bool = False
    diverged_at: float | None = None
    diverged_axis: str | None = None
    divergence_reason: str | None = None
    divergence_cause: str | None = None
    diverged_value: float | None = None
    max_abs_pitch: float = 0.0
    gimbal_warning_at: float | None = None
    notes: tuple[str, ...] = field(default=())
    step_choice: StepChoice | None = None

    @property
    def attitude_error(self) -> Array:
        """x1ᵈ − x1 per axis in rad, shape (points, 3)."""
        return self.target - self.attitude

    def to_dict(self) -> dict[str, Any]:
        """Metrics and run description, JSON-ready (the ``pidob simulate --json`` layout)."""
        metrics = self.metrics.to_dict()
        data: dict[str, Any] = {
            "design": self.design_name,
            "controller": self.controller,
            "kinematics": self.kinematics,
            "epsilon": [float(value) for value in self.epsilon],
            "noise_seed": int(self.noise_seed),
            "step": float(self.step),
            "sample_rate": finite_or_none(self.sample_rate),
            "duration": float(self.time[-1]),
            "diverged": bool(self.diverged),
            "diverged_at": finite_or_none(self.diverged_at),
            "diverged_axis": self.diverged_axis,
            "divergence_reason": self.divergence_reason,
            "divergence_cause": self.divergence_cause,
            "diverged_value": finite_or_none(self.diverged_value),
            "attitude_at_end": [finite_or_none(value) for value in self.attitude[-1]],
            "max_abs_pitch": float(self.max_abs_pitch),
            "gimbal_warning_at": finite_or_none(self.gimbal_warning_at),
        }
        data.update(metrics)
        data["notes"] = list(self.notes)
        data["step_choice"] = None if self.step_choice is None else self.step_choice.to_dict()
        return data

    def trace_table(self) -> tuple[list[str], Array]:
        """Return (column names, values) of every trace, time first."""
        names, columns = ["time"], [self.time[:, None]]
        for name in TRACE_FIELDS:
            values = getattr(self, name)
            if values is None:
                continue
            names += _column_names(name, values.shape[1])
            columns.append(values)
        return names, np.hstack(columns)

    def to_csv(self, directory: str | Path) -> Path:
        """Write ``traces.csv`` and ``metrics.json`` into ``directory`` (each atomically)."""
        folder = Path(directory)
        atomic_write_text(folder / "traces.csv", csv_text(*self.trace_table()))
        text = json.dumps(self.to_dict(), indent=2, allow_nan=False, ensure_ascii=False)
        atomic_write_text(folder / "metrics.json", text + "\n")
        return folder

    def _repr_html_(self) -> str:
        rows = self.metrics.summary_rows()
        status = (
            f"diverged at t = {format_number(self.diverged_at)} s ({self.diverged_axis})"
            if self.diverged
            else "no divergence"
        )
        title = f"{self.design_name}, controller {self.controller}, {status}"
        return html_block(title, html_table(("", *AXES), rows))

    def to_pandas(self) -> Any:
        """Every trace as a ``pandas.DataFrame`` indexed by time (s), the columns of
        :meth:`to_csv` (``attitude_roll``, ..., ``rotor_speed_1``, ...)."""
        names, table = self.trace_table()
        return data_frame(zip(names, table.T, strict=True), index="time")

    def plot(self, axes: Any = None) -> Any:
        """Plot the attitude and estimation errors per axis; returns the matplotlib axes.

        See :func:`pidob_design.report.result_plots.plot_simulation` (needs matplotlib).
        """
        from pidob_design.report.result_plots import plot_simulation

        return plot_simulation(self, axes)


@dataclass(frozen=True)
class BatchResult:
    """Many closed-loop runs integrated together (one batched RK4).

    Attributes
    ----------
    design_name, controller, kinematics : str
    epsilon : ndarray, shape (samples, 3)
    noise_seeds : ndarray of int, shape (samples,)
    disturbance_scale, disturbance_bias : ndarray, shape (samples, 3)
    step : float
    sample_rate : float or None
    metrics : Metrics
        Arrays of shape (samples, 3) (rotor arrays (samples, 4)).
    diverged : ndarray of bool, shape (samples,)
    diverged_at : ndarray, shape (samples,)
        NaN where a sample did not diverge.
    diverged_axis : ndarray of int, shape (samples,)
        0 roll, 1 pitch, 2 yaw, −1 none or rotor.
    divergence_cause : tuple of (str or None)
        Per sample, the cause (one of :data:`pidob_design.sim.divergence.CAUSES`) or None.
    divergence_reason : tuple of (str or None)
        Per sample, why in one sentence, or None.
    diverged_value : ndarray, shape (samples,)
        The offending value at detection, NaN where a sample did not diverge.
    max_abs_pitch : ndarray, shape (samples,)
    time : ndarray, shape (points,)
        Times of the recorded traces (decimated by ``record_every``).
    traces : dict of str to ndarray (samples, points, width)
        The recorded channels (read-only); NaN after a sample diverged.
    notes : tuple of str
    step_choice : StepChoice or None
        How the step was found: explicit or chosen by accuracy, and what limited it.
    """

    design_name: str
    controller: str
    kinematics: str
    epsilon: Array
    noise_seeds: NDArray[np.int64]
    disturbance_scale: Array
    disturbance_bias: Array
    step: float
    sample_rate: float | None
    metrics: Metrics
    diverged: NDArray[np.bool_]
    diverged_at: Array
    diverged_axis: NDArray[np.int64]
    max_abs_pitch: Array
    time: Array
    traces: dict[str, Array]
    notes: tuple[str, ...] = ()
    divergence_cause: tuple[str | None, ...] = ()
    divergence_reason: tuple[str | None, ...] = ()
    diverged_value: Array | None = None
    step_choice: StepChoice | None = None

    @property
    def samples(self) -> int:
        """Number of runs."""
        return int(self.epsilon.shape[0])

    def to_dict(self) -> dict[str, Any]:
        """Per-sample inputs, metrics and divergence, JSON-ready."""
        axis_names = [AXES[index] if index >= 0 else None for index in self.diverged_axis]
        return {
            "design": self.design_name,
            "controller": self.controller,
            "kinematics": self.kinematics,
            "samples": self.samples,
            "step": float(self.step),
            "sample_rate": finite_or_none(self.sample_rate),
            "epsilon": self.epsilon.tolist(),
            "noise_seeds": [int(value) for value in self.noise_seeds],
            "disturbance_scale": self.disturbance_scale.tolist(),
            "disturbance_bias": self.disturbance_bias.tolist(),
            "diverged": [bool(value) for value in self.diverged],
            "diverged_at": [finite_or_none(value) for value in self.diverged_at],
            "diverged_axis": [
                name if flag else None for name, flag in zip(axis_names, self.diverged, strict=True)
            ],
            "divergence_cause": list(self.divergence_cause),
            "divergence_reason": list(self.divergence_reason),
            "metrics": self.metrics.to_dict(),
            "notes": list(self.notes),
            "step_choice": None if self.step_choice is None else self.step_choice.to_dict(),
        }
