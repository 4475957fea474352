"""The continuous-time closed loop as a python-control ``NonlinearIOSystem``.

The system wraps the engine's own right-hand side (:class:`~pidob_design.sim.closedloop.
ClosedLoopModel`, one sample), so ``control.input_output_response`` integrates exactly the
model the engine integrates, with scipy's adaptive solvers instead of the fixed-step RK4.

- States: the engine's state columns (Θ, ω, ω̂, d̂, and the lag states if any).
- Inputs ``d_ext_x, d_ext_y, d_ext_z``: an external angular acceleration in rad/s², added to
  the design's disturbance (zero reproduces the engine run).
- Outputs: ``phi, theta, psi`` (rad), ``tau_x, tau_y, tau_z`` (delivered torque, N·m) and
  ``dhat_x, dhat_y, dhat_z`` (rad/s²).

Sampling and sensor noise are not part of this model: a design that asks for either is refused
unless ``strict=False``, in which case they are ignored.
"""

from __future__ import annotations

from typing import Any

import control
import numpy as np
from numpy.typing import ArrayLike, NDArray

from pidob_design.design.schema import Design
from pidob_design.errors import UsageError
from pidob_design.sim.closedloop import ClosedLoopModel, HeldInputs
from pidob_design.sim.controllers import COMPENSATIONS

__all__ = ["closed_loop_initial_state", "closed_loop_iosys"]

Array = NDArray[np.float64]

_STATE_LABELS = (
    "phi",
    "theta",
    "psi",
    "p",
    "q",
    "r",
    "p_hat",
    "q_hat",
    "r_hat",
    "dhat_x",
    "dhat_y",
    "dhat_z",
)


def _model(design: Design, controller: str, epsilon: ArrayLike | None, strict: bool):
    if controller not in COMPENSATIONS:
        raise UsageError(
            f"controller: expected one of {', '.join(COMPENSATIONS)}, got {controller!r}"
        )
    simulation = design.simulation
    if strict and simulation.sample_rate is not None:
        raise UsageError(
            "simulation.sample_rate: the python-control system is the continuous-time loop; "
            "pass strict=False to ignore the sample rate"
        )
    if strict and (simulation.noise.gyro > 0 or simulation.noise.attitude > 0):
        raise UsageError(
            "simulation.noise: the python-control system is deterministic; "
            "pass strict=False to ignore the noise"
        )
    value = np.zeros(3) if epsilon is None else np.broadcast_to(np.asarray(epsilon, float), (3,))
    return ClosedLoopModel(design, controller, value[None, :], sampled=False)


def closed_loop_initial_state(
    design: Design, controller: str = "composite", epsilon: ArrayLike | None = None
) -> Array:
    """Return the initial state of :func:`closed_loop_iosys`, shape (nstates,)."""
    return _model(design, controller, epsilon, strict=False).initial_state()[0].copy()


def closed_loop_iosys(
    design: Design,
    controller: str = "composite",
    epsilon: ArrayLike | None = None,
    *,
    strict: bool = True,
    name: str | None = None,
) -> control.NonlinearIOSystem:
    """Return the closed loop of ``design`` as a ``control.NonlinearIOSystem``.

    Parameters
    ----------
    design : Design
        The design.
    controller : {"composite", "none", "ideal"}
        Compensation, as in :func:`~pidob_design.sim.engine.simulate`.
    epsilon : array_like of 3, optional
        Observer mismatch ε (Ĵ = J (I + diag ε)); default nominal.
    strict : bool
        Refuse designs with a sample rate or sensor noise (they are not modelled).
    name : str, optional
        System name; default ``"<design>-<controller>"``.

    Examples
    --------
    >>> import control
    >>> from pidob_design.design import load_design
    >>> design = load_design("paper", ["simulation.duration=1.0", "simulation.transient=0.5"])
    >>> system = closed_loop_iosys(design)
    >>> response = control.input_output_response(
    ...     system, [0.0, 0.5, 1.0], 0.0, closed_loop_initial_state(design))
    >>> response.outputs.shape
    (9, 3)
    """
    model = _model(design, controller, epsilon, strict)
    labels = list(_STATE_LABELS)
    if model.lag_mode == "rotor":
        labels += [f"rotor_speed_{index}" for index in range(1, 5)]
    elif model.lag_mode == "torque":
        labels += ["tau_state_x", "tau_state_y", "tau_state_z"]

    def held_for(u: ArrayLike) -> HeldInputs:
        offset = np.asarray(u, dtype=float).reshape(1, 3)
        return HeldInputs(disturbance_offset=offset if offset.any() else None)

    def update(t: float, x: Array, u: Array, params: dict[str, Any] | None = None) -> Array:
        state = np.asarray(x, dtype=float).reshape(1, -1)
        return model.evaluate(float(t), state, held_for(u))[0][0]

    def output(t: float, x: Array, u: Array, params: dict[str, Any] | None = None) -> Array:
        state = np.asarray(x, dtype=float).reshape(1, -1)
        signals = model.evaluate(float(t), state, held_for(u), signals=True)[1]
        return np.concatenate(
            (signals["attitude"][0], signals["torque"][0], signals["disturbance_estimate"][0])
        )

    return control.nlsys(
        update,
        output,
        inputs=["d_ext_x", "d_ext_y", "d_ext_z"],
        outputs=["phi", "theta", "psi", "tau_x", "tau_y", "tau_z", "dhat_x", "dhat_y", "dhat_z"],
        states=labels,
        name=name or f"{design.slug}-{controller}",
    )
