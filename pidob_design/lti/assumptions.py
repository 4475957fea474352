"""The assumptions a bound rests on, and which of them a design (or a run) breaks.

The bounds of :mod:`.observer_bounds`, :mod:`.controller_bounds` and :mod:`.switching` are
guarantees of the continuous-time model of paper eqs. 1, 3 and 4 with Ĵ = J: the torque the
law commands is applied at once and without limit, the observer sees exact rates, and the state
stays inside the envelope over which bζ was derived. A design that breaks one of them still
gets the numbers, but as *estimates*: each bound carries the list of assumptions broken, and it
is ``guaranteed`` only when that list is empty.

Broken a priori (read from the design file):

- ``unmodelled actuator lag``: ``vehicle.rotor.motor_time_constant > 0``; the observer is fed
  the commanded torque, so its lumped disturbance holds the lag's torque error, whose rate has
  no a-priori bound;
- ``sampling``: ``simulation.sample_rate`` set; the law and the observer run at discrete ticks
  with a zero-order hold;
- ``inertia mismatch``: bounds asked for a run with Ĵ ≠ J (the design's mismatch run, a Monte
  Carlo sample): the lumped disturbance holds (J⁻¹ − Ĵ⁻¹)τ and its rate τ̇. The design's
  nominal run has Ĵ = J whatever ``mismatch.epsilon`` says (that is the mismatch run's ε);
- ``sensor noise``: ``simulation.noise`` set; noise drives the observer error too;
- ``sampled rate bound``: bζ was estimated by sampling the envelope, not bounded;
- ``state leaving the envelope``: the initial state is already outside the bζ envelope;
- ``full Euler kinematics`` (attitude and switching bounds only): e reaches the Euler-angle
  error through the kinematic matrix, and the linear cascade of eqs. 11–13 no longer holds;
- ``saturation`` (attitude and switching bounds only): the torque needed to hold the
  set-point, or the law's command at t = 0, exceeds ``vehicle.max_torque`` on some axis
  (:func:`~pidob_design.lti.torque_demand.torque_demand`), so the law's torque is clipped.

Broken in a run (read from a simulation, :func:`run_broken_assumptions`):

- ``saturation`` (attitude and switching bounds only): a rotor reached its speed limit, so
  the law's torque was not delivered (the observer is fed the delivered torque);
- ``state leaving the envelope``: the attitude or the rates left the bζ envelope.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

import numpy as np

from pidob_design.design.schema import Design
from pidob_design.lti.torque_demand import torque_demand

__all__ = [
    "ACTUATOR_LAG",
    "ENVELOPE",
    "FULL_KINEMATICS",
    "INERTIA_MISMATCH",
    "SAMPLED_RATE_BOUND",
    "SAMPLING",
    "SATURATION",
    "SENSOR_NOISE",
    "BrokenAssumptions",
    "design_broken_assumptions",
    "guarantee_label",
    "run_broken_assumptions",
]

ACTUATOR_LAG = "unmodelled actuator lag"
SAMPLING = "sampling"
INERTIA_MISMATCH = "inertia mismatch"
SATURATION = "saturation"
ENVELOPE = "state leaving the envelope"
SENSOR_NOISE = "sensor noise"
SAMPLED_RATE_BOUND = "sampled rate bound"
FULL_KINEMATICS = "full Euler kinematics"

_ORDER = (
    ACTUATOR_LAG,
    SAMPLING,
    INERTIA_MISMATCH,
    SATURATION,
    ENVELOPE,
    SENSOR_NOISE,
    SAMPLED_RATE_BOUND,
    FULL_KINEMATICS,
)
_CASCADE_ONLY = frozenset({SATURATION, FULL_KINEMATICS})


def _ordered(names: Iterable[str]) -> tuple[str, ...]:
    unique = set(names)
    known = [name for name in _ORDER if name in unique]
    return tuple(known + sorted(unique.difference(_ORDER)))


@dataclass(frozen=True)
class BrokenAssumptions:
    """The assumptions broken for the observer bounds and for the attitude (cascade) bounds.

    Attributes
    ----------
    observer : tuple of str
        Broken for the bounds on (η, e) of paper eq. 4.
    cascade : tuple of str
        Broken for the attitude-error bound and the switching-law results (a superset of
        ``observer``: the cascade is driven by the observer's error).
    """

    observer: tuple[str, ...] = ()
    cascade: tuple[str, ...] = ()

    def merged(self, names: Iterable[str]) -> BrokenAssumptions:
        """Return a copy with ``names`` added (cascade-only ones to the cascade alone)."""
        names = tuple(names)
        observer = [name for name in names if name not in _CASCADE_ONLY]
        return BrokenAssumptions(
            _ordered((*self.observer, *observer)), _ordered((*self.cascade, *names))
        )

    def to_dict(self) -> dict[str, Any]:
        """Return plain JSON-ready data."""
        return {"observer": list(self.observer), "cascade": list(self.cascade)}


def design_broken_assumptions(
    design: Design,
    *,
    rate_sources: Iterable[str] = (),
    epsilon: Iterable[float] | None = None,
) -> BrokenAssumptions:
    """Return the bound assumptions that ``design`` breaks before any simulation.

    Parameters
    ----------
    design : Design
        Uses vehicle.rotor.motor_time_constant, vehicle.max_torque, simulation (sample_rate,
        noise, kinematics, initial state) and the bζ envelope of the disturbance.
    rate_sources : iterable of str
        Sources of bζ per axis (``"given"``, ``"model"``, ``"estimate"`` …); ``"estimate"``
        adds ``sampled rate bound``, ``"model"`` or ``"estimate"`` makes the envelope matter.
    epsilon : iterable of float, optional
        Relative inertia errors ε of the observer of the run the bounds are for; None (the
        nominal run) is Ĵ = J.

    Returns
    -------
    BrokenAssumptions

    Examples
    --------
    >>> from pidob_design.design import load_design
    >>> design_broken_assumptions(load_design("paper")).cascade
    ()
    """
    broken: list[str] = []
    rotor = design.vehicle.rotor
    if rotor is not None and rotor.motor_time_constant > 0.0:
        broken.append(ACTUATOR_LAG)
    simulation = design.simulation
    if simulation.sample_rate is not None:
        broken.append(SAMPLING)
    if epsilon is not None and any(float(value) != 0.0 for value in epsilon):
        broken.append(INERTIA_MISMATCH)
    if simulation.noise.gyro > 0.0 or simulation.noise.attitude > 0.0:
        broken.append(SENSOR_NOISE)
    sources = set(rate_sources)
    if "estimate" in sources:
        broken.append(SAMPLED_RATE_BOUND)
    if sources & {"model", "estimate"}:
        disturbance = design.disturbance
        attitude = float(np.max(np.abs(simulation.initial_attitude)))
        rates = float(np.max(np.abs(simulation.initial_rates)))
        if attitude > disturbance.envelope_attitude or rates > disturbance.envelope_rate:
            broken.append(ENVELOPE)
    if simulation.kinematics == "full":
        broken.append(FULL_KINEMATICS)
    if design.vehicle.max_torque is not None and torque_demand(design).saturates:
        broken.append(SATURATION)
    return BrokenAssumptions().merged(broken)


def run_broken_assumptions(
    *,
    max_abs_attitude: float,
    max_abs_rate: float,
    envelope_attitude: float,
    envelope_rate: float,
    envelope_matters: bool,
    time_saturated: Iterable[float | None] = (),
) -> tuple[str, ...]:
    """Return the assumptions a simulated run broke (saturation, leaving the envelope).

    Parameters
    ----------
    max_abs_attitude, max_abs_rate : float
        Largest |φ|, |θ|, |ψ| (rad) and |p|, |q|, |r| (rad/s) along the run.
    envelope_attitude, envelope_rate : float
        The bζ envelope in rad and rad/s.
    envelope_matters : bool
        Whether bζ was derived over the envelope (source ``model`` or ``estimate``); a given
        bζ does not depend on it.
    time_saturated : iterable of float or None
        Time in s each rotor spent at a speed limit (None or empty without an actuator model).

    Returns
    -------
    tuple of str
        Names from this module (``saturation``, ``state leaving the envelope``).

    Examples
    --------
    >>> run_broken_assumptions(max_abs_attitude=0.7, max_abs_rate=0.5, envelope_attitude=0.6,
    ...                        envelope_rate=1.0, envelope_matters=True)
    ('state leaving the envelope',)
    """
    broken = []
    if any(value is not None and value > 0.0 for value in time_saturated):
        broken.append(SATURATION)
    outside = not (max_abs_attitude <= envelope_attitude and max_abs_rate <= envelope_rate)
    if envelope_matters and outside:
        broken.append(ENVELOPE)
    return _ordered(broken)


def guarantee_label(guaranteed: bool, broken: Iterable[str]) -> str:
    """``"guaranteed"``, or ``"estimate (not guaranteed: …)"`` naming the broken assumptions."""
    broken = tuple(broken)
    if guaranteed:
        return "guaranteed"
    if not broken:
        return "estimate (no a-priori bound)"
    return f"estimate (not guaranteed: {', '.join(broken)})"
