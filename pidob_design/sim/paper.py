"""The data behind the paper's Fig. 3 and Fig. 4 (section IV.C), recomputed.

Fig. 3 shows the disturbance, its estimate and the estimation error per axis with the observer
inertia mismatched (eq. 16); Fig. 4 the attitude under the composite controller. This module
provides both, and the comparisons the paper omits: the nominal observer (Ĵ = J), the
no-compensation baseline and the ideal controller that knows d.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pidob_design.design import load_design
from pidob_design.design.schema import AXES, Design
from pidob_design.sim.engine import mismatch_epsilon, simulate_batch
from pidob_design.sim.results import read_only

__all__ = ["PaperFigureData", "paper_figures"]

Array = NDArray[np.float64]

_CHANNELS = ("attitude", "disturbance", "disturbance_estimate", "estimation_error")


@dataclass(frozen=True)
class PaperFigureData:
    """Traces for Fig. 3 and Fig. 4, arrays (points, 3) per axis (roll, pitch, yaw).

    Attributes
    ----------
    time : ndarray, shape (points,)
        Time in s.
    epsilon : ndarray, shape (3,)
        The mismatch of the "with mismatch" runs.
    disturbance_mismatch, disturbance_estimate_mismatch, estimation_error_mismatch : ndarray
        Fig. 3: d, d̂ and d − d̂ in rad/s², composite controller, observer with mismatch.
    disturbance_nominal, disturbance_estimate_nominal, estimation_error_nominal : ndarray
        The same with Ĵ = J.
    attitude_mismatch, attitude_nominal : ndarray
        Fig. 4: attitude in rad under the composite controller, with and without mismatch.
    attitude_no_compensation : ndarray
        Attitude in rad with d̂ ignored (baseline).
    attitude_ideal : ndarray
        Attitude in rad when the controller knows d.
    late_error : dict of str to ndarray
        Max |attitude error| after the transient per run ("mismatch", "nominal",
        "no_compensation", "ideal"), rad, shape (3,).
    transient : float
        The transient time in s.
    """

    time: Array
    epsilon: Array
    disturbance_mismatch: Array
    disturbance_estimate_mismatch: Array
    estimation_error_mismatch: Array
    disturbance_nominal: Array
    disturbance_estimate_nominal: Array
    estimation_error_nominal: Array
    attitude_mismatch: Array
    attitude_nominal: Array
    attitude_no_compensation: Array
    attitude_ideal: Array
    late_error: dict[str, Array]
    transient: float

    def to_dict(self) -> dict[str, Any]:
        """The late errors per run and axis, JSON-ready (traces stay in the arrays)."""
        return {
            "epsilon": self.epsilon.tolist(),
            "transient": self.transient,
            "late_error": {
                run: dict(zip(AXES, (float(value) for value in values), strict=True))
                for run, values in self.late_error.items()
            },
        }


def _padded(trace: Array, points: int) -> Array:
    """``trace`` (points_run, 3) extended with NaN to ``points`` rows: a run stopped early by
    divergence has no values after it stopped."""
    if trace.shape[0] >= points:
        return trace
    filled = np.full((points, *trace.shape[1:]), np.nan)
    filled[: trace.shape[0]] = trace
    return read_only(filled)


def paper_figures(
    design: Design | None = None, epsilon: ArrayLike | None = None, record_every: int = 1
) -> PaperFigureData:
    """Simulate the runs behind Fig. 3 and Fig. 4.

    Parameters
    ----------
    design : Design, optional
        Default the bundled ``paper`` design.
    epsilon : array_like of 3, optional
        Mismatch of the "with mismatch" runs; default :func:`mismatch_epsilon`.
    record_every : int
        Keep every n-th integration point.
    """
    design = load_design("paper") if design is None else design
    value = mismatch_epsilon(design) if epsilon is None else np.asarray(epsilon, dtype=float)
    composite = simulate_batch(
        design, np.vstack((np.zeros(3), value)), record=_CHANNELS, record_every=record_every
    )
    baseline = simulate_batch(
        design,
        np.zeros((1, 3)),
        controller="none",
        record=("attitude",),
        record_every=record_every,
    )
    ideal = simulate_batch(
        design,
        np.zeros((1, 3)),
        controller="ideal",
        record=("attitude",),
        record_every=record_every,
    )
    points = max(composite.time.size, baseline.time.size, ideal.time.size)
    traces = {
        name: [_padded(run, points) for run in trace] for name, trace in composite.traces.items()
    }
    late = {
        "mismatch": composite.metrics.max_error_after_transient[1],
        "nominal": composite.metrics.max_error_after_transient[0],
        "no_compensation": baseline.metrics.max_error_after_transient[0],
        "ideal": ideal.metrics.max_error_after_transient[0],
    }
    return PaperFigureData(
        time=max((composite.time, baseline.time, ideal.time), key=len),
        epsilon=read_only(value),
        disturbance_mismatch=traces["disturbance"][1],
        disturbance_estimate_mismatch=traces["disturbance_estimate"][1],
        estimation_error_mismatch=traces["estimation_error"][1],
        disturbance_nominal=traces["disturbance"][0],
        disturbance_estimate_nominal=traces["disturbance_estimate"][0],
        estimation_error_nominal=traces["estimation_error"][0],
        attitude_mismatch=traces["attitude"][1],
        attitude_nominal=traces["attitude"][0],
        attitude_no_compensation=_padded(baseline.traces["attitude"][0], points),
        attitude_ideal=_padded(ideal.traces["attitude"][0], points),
        late_error={key: read_only(item) for key, item in late.items()},
        transient=design.simulation.transient,
    )
