"""The torque a design asks of its actuators, against ``vehicle.max_torque``.

The loop analysis and the bounds are linear about the set-point; the simulator clips the
commanded torque to ±``vehicle.max_torque`` (:mod:`pidob_design.sim.actuators`). Two numbers
per axis tell whether that clipping is active:

- the **holding torque** |J_i d_i| that keeps the vehicle at rest at the set-point Θ* against
  the disturbance at t = 0 (paper eq. 1 with ω = 0: the law must supply τ = −J d). Above
  ``max_torque`` the set-point cannot be held and the linearisation is not about an
  equilibrium of the clipped loop;
- the **initial command** |τ_i(0)| of the law (eq. 11) at the initial state, with
  z1 = x1ᵈ − x1, z2 = α_odd z1 − x2 and d̂(0):
  τ = (J_k − J_j) ω_j ω_k + J_i (α_even z2 − α_odd² z1 − d̂_i), α_even z2 replaced by
  β σ(z2) for a switching law. Above ``max_torque`` the first transient saturates, a large
  deviation that the linear results do not describe.

The initial command uses the paper kinematics (eq. 6); with ``full`` kinematics it is not
computed (the law then maps through W(Θ), which this module does not model).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from pidob_design.design.schema import AXES, Design
from pidob_design.lti.rate_bound import initial_disturbance

__all__ = ["TorqueDemand", "torque_demand"]


def _switching(z2: float, variant: str, width: float) -> float:
    if variant == "sign":
        return float(np.sign(z2))
    if variant == "boundary-layer":
        return float(np.tanh(z2 / width))
    return float(np.clip(z2 / width, -1.0, 1.0))


@dataclass(frozen=True)
class TorqueDemand:
    """Holding torque and initial command per axis, against ``vehicle.max_torque``.

    Attributes
    ----------
    max_torque : tuple of three floats or None
        ``vehicle.max_torque`` in N·m (None: no limit given).
    holding_torque : tuple of three floats
        |J_i d_i| at the set-point, ω = 0, t = 0, in N·m.
    initial_command : tuple of three floats or None
        |τ_i(0)| of the law at the initial state in N·m (None with ``full`` kinematics).
    """

    max_torque: tuple[float, float, float] | None
    holding_torque: tuple[float, float, float]
    initial_command: tuple[float, float, float] | None

    def _over(self, values: tuple[float, ...] | None) -> tuple[str, ...]:
        if self.max_torque is None or values is None:
            return ()
        return tuple(
            axis
            for axis, value, limit in zip(AXES, values, self.max_torque, strict=True)
            if value > limit
        )

    @property
    def saturated_at_set_point(self) -> tuple[str, ...]:
        """Axes whose holding torque exceeds ``max_torque``."""
        return self._over(self.holding_torque)

    @property
    def saturated_initially(self) -> tuple[str, ...]:
        """Axes whose t = 0 command exceeds ``max_torque``."""
        return self._over(self.initial_command)

    @property
    def saturates(self) -> bool:
        """The clipping is active at the set-point or in the first transient."""
        return bool(self.saturated_at_set_point or self.saturated_initially)

    def note(self) -> str | None:
        """One sentence on the saturation for the loop analysis, or None without a limit."""
        if self.max_torque is None:
            return None
        at_rest = self.saturated_at_set_point
        if at_rest:
            details = ", ".join(
                f"{axis} |J d| = {self.holding_torque[AXES.index(axis)]:.3g} > "
                f"{self.max_torque[AXES.index(axis)]:.3g} N·m"
                for axis in at_rest
            )
            return (
                f"Saturation is active at the set-point ({details}, vehicle.max_torque): the "
                "clipped loop cannot hold it, and this linear analysis does not describe it."
            )
        initially = self.saturated_initially
        if initially:
            details = ", ".join(
                f"{axis} {self.initial_command[AXES.index(axis)]:.3g} > "
                f"{self.max_torque[AXES.index(axis)]:.3g} N·m"
                for axis in initially
            )
            return (
                f"The t = 0 command saturates ({details}, vehicle.max_torque): the first "
                "transient is a large deviation outside this linear analysis, which holds "
                "near the set-point (holding torque within the limit on every axis)."
            )
        return (
            "The torque stays within vehicle.max_torque at the set-point and at t = 0, so "
            "saturation is inactive about the operating point."
        )

    def to_dict(self) -> dict[str, Any]:
        """Plain data, with the saturated axes."""
        return {
            "max_torque": None if self.max_torque is None else list(self.max_torque),
            "holding_torque": list(self.holding_torque),
            "initial_command": None if self.initial_command is None else list(self.initial_command),
            "saturated_at_set_point": list(self.saturated_at_set_point),
            "saturated_initially": list(self.saturated_initially),
        }


def torque_demand(design: Design) -> TorqueDemand:
    """Return the holding torque and initial command of ``design`` (see the module docstring).

    Examples
    --------
    >>> from pidob_design.design import load_design
    >>> demand = torque_demand(load_design("paper", ["vehicle.max_torque=0.6"]))
    >>> demand.saturated_initially, demand.saturated_at_set_point
    (('roll', 'pitch'), ())
    """
    simulation = design.simulation
    inertia = np.asarray(design.vehicle.inertia, dtype=float)
    at_rest = replace(
        design,
        simulation=replace(
            simulation, initial_attitude=simulation.target, initial_rates=(0.0, 0.0, 0.0)
        ),
    )
    holding = np.abs(inertia * initial_disturbance(at_rest))
    command = None
    if simulation.kinematics == "paper":
        controller = design.controller
        rates = np.asarray(simulation.initial_rates, dtype=float)
        p, q, r = rates
        ixx, iyy, izz = inertia
        gyroscopic = np.array([(izz - iyy) * q * r, (ixx - izz) * p * r, (iyy - ixx) * p * q])
        values = []
        for index in range(3):
            alpha_odd, alpha_even = controller.axis_gains(index)
            z1 = simulation.target[index] - simulation.initial_attitude[index]
            z2 = alpha_odd * z1 - rates[index]
            if controller.law == "switching":
                feedback = controller.beta[index] * _switching(
                    z2, controller.switching, controller.boundary_layer
                )
            else:
                feedback = alpha_even * z2
            wanted = feedback - alpha_odd**2 * z1 - simulation.initial_disturbance_estimate[index]
            values.append(abs(gyroscopic[index] + inertia[index] * wanted))
        command = tuple(float(value) for value in values)
    limit = design.vehicle.max_torque
    return TorqueDemand(
        max_torque=None if limit is None else tuple(float(value) for value in limit),  # type: ignore[arg-type]
        holding_torque=tuple(float(value) for value in holding),  # type: ignore[arg-type]
        initial_command=command,  # type: ignore[arg-type]
    )
