"""Stability warnings for a design: gains that are valid input but make a loop unstable.

``pidob validate`` accepts such a design (exit 0) and prints these warnings, so that a user
learns before a long report that the observer error dynamics (paper eq. 4: s² + k1 s + k2,
stable iff k1 > 0 and k2 > 0), the backstepping error dynamics (eqs. 11–13: poles −α1 and
−(α2 − α1), stable iff α1 > 0 and α2 > α1) or the linearised closed loop with the design's
motor lag and sample rate (:class:`~pidob_design.lti.loop_model.AxisLoop`) are unstable.
"""

from __future__ import annotations

from pidob_design.design.schema import AXES, Design
from pidob_design.lti.loop_model import AxisLoop

__all__ = ["stability_warnings"]


def _loop(design: Design, axis: int) -> AxisLoop:
    rotor = design.vehicle.rotor
    rate = design.simulation.sample_rate
    alpha_odd, alpha_even = design.controller.axis_gains(axis)
    return AxisLoop(
        inertia=float(design.vehicle.inertia[axis]),
        alpha_odd=float(alpha_odd),
        alpha_even=float(alpha_even),
        k1=float(design.observer.k1[axis]),
        k2=float(design.observer.k2[axis]),
        motor_time_constant=0.0 if rotor is None else float(rotor.motor_time_constant),
        sample_period=None if rate is None else 1.0 / float(rate),
    )


def stability_warnings(design: Design) -> tuple[str, ...]:
    """Return one sentence per unstable part of ``design``, naming the keys to change.

    Parameters
    ----------
    design : Design

    Returns
    -------
    tuple of str
        Empty when the observer, the backstepping loop and the linearised closed loop
        (constant law) are stable on every axis.

    Examples
    --------
    >>> from pidob_design.design import load_design
    >>> stability_warnings(load_design("paper"))
    ()
    >>> stability_warnings(load_design("paper", ["observer.k2=[100, -1, 100]"]))[0][:40]
    'observer.k2: pitch observer error dynami'
    """
    warnings = []
    for index, axis in enumerate(AXES):
        k1, k2 = design.observer.k1[index], design.observer.k2[index]
        if not (k1 > 0.0 and k2 > 0.0):
            key = "observer.k1" if not k1 > 0.0 else "observer.k2"
            warnings.append(
                f"{key}: {axis} observer error dynamics unstable: s² + k1 s + k2 needs "
                f"k1 > 0 and k2 > 0 (k1 = {k1:g}, k2 = {k2:g})"
            )
        alpha_odd, alpha_even = design.controller.axis_gains(index)
        if not (alpha_odd > 0.0 and alpha_even > alpha_odd):
            warnings.append(
                f"controller.alpha: {axis} backstepping error dynamics unstable: poles "
                f"−α1 = {-alpha_odd:g} and −(α2 − α1) = {alpha_odd - alpha_even:g} 1/s need "
                "α1 > 0 and α2 > α1"
            )
    if warnings or design.controller.law != "constant":
        return tuple(warnings)
    for index, axis in enumerate(AXES):
        loop = _loop(design, index)
        if loop.is_stable():
            continue
        parts = []
        if loop.motor_time_constant > 0.0:
            parts.append(f"motor lag {loop.motor_time_constant:g} s")
        if loop.sample_period is not None:
            parts.append(f"sampled at {1.0 / loop.sample_period:g} Hz")
        with_what = f" with {' and '.join(parts)}" if parts else ""
        warnings.append(
            f"observer, controller: {axis} closed loop unstable{with_what} (linearised about "
            f"the set-point, k1 = {loop.k1:g}, k2 = {loop.k2:g}, α = {loop.alpha_odd:g}, "
            f"{loop.alpha_even:g}); expect the simulation to diverge"
        )
    return tuple(warnings)
