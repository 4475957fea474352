"""The time-domain scenario of a design: ``[simulation]`` with its sensor noise and divergence
rule, and the ``[montecarlo]`` campaign size (paper section IV.C).

Times in s, rates in Hz, angles in rad, body rates in rad/s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any, Literal

from pidob_design.design.limits import (
    LARGEST_AUTO_STEP,
    MAX_SAMPLES,
    MAX_SEED,
    check_run_size,
)
from pidob_design.design.validation import FieldChecker, check_number, describe_value
from pidob_design.design.vehicle import Vector3
from pidob_design.errors import DesignError

__all__ = [
    "AUTO_STEP",
    "DEFAULT_TOLERANCE",
    "GYRO_DENSITY_TOLERANCE",
    "KINEMATICS",
    "Divergence",
    "MonteCarlo",
    "Noise",
    "Simulation",
    "check_step",
    "gyro_density_conflict",
    "gyro_std_from_density",
    "noise_period",
]

KINEMATICS: tuple[str, ...] = ("paper", "full")

AUTO_STEP = "auto"
"""``simulation.step = "auto"``: the largest step that meets ``simulation.tolerance``
(:func:`pidob_design.sim.step_selection.resolve_step`, docs/theory.md section 14)."""

DEFAULT_TOLERANCE = 1e-6
"""Default ``simulation.tolerance``: largest estimated attitude error of an automatic step, rad."""


def check_step(value: Any, key: str = "simulation.step") -> float | str:
    """Return ``value`` if it is a positive number of seconds or ``"auto"``, else refuse it.

    Raises
    ------
    DesignError
        Under ``key``, in one line.
    """
    if value == AUTO_STEP and isinstance(value, str):
        return AUTO_STEP
    if isinstance(value, str | bool) or not isinstance(value, int | float):
        raise DesignError(
            key, f'expected a positive number of seconds or "auto", got {describe_value(value)}'
        )
    return check_number(value, key, positive=True)


@dataclass(frozen=True)
class Noise:
    """Seeded white sensor noise, standard deviation per sample.

    The gyro noise may be given as a density D instead (``gyro_density``): the one-sided power
    spectral density of a white sampled sequence of standard deviation σ drawn every h seconds
    is S₁ = 2σ²h (rad/s)²/Hz, flat up to the Nyquist frequency 1/(2h), so D = √S₁ and
    σ = D √(f_s/2) with f_s = 1/h (:func:`gyro_std_from_density`). h is the period at which the
    simulator draws the noise: 1/``simulation.sample_rate``, else ``simulation.step``.

    Attributes
    ----------
    gyro : float
        Rate-gyro noise per sample in rad/s (derived from ``gyro_density`` when only that is
        given).
    attitude : float
        Attitude-measurement noise in rad.
    gyro_density : float or None
        Rate-gyro noise density D in rad/s/√Hz (one-sided), if given.
    """

    gyro: float = 0.0
    attitude: float = 0.0
    gyro_density: float | None = None

    def __post_init__(self) -> None:
        check = FieldChecker(self, "simulation.noise")
        check.number("gyro", nonnegative=True)
        check.number("attitude", nonnegative=True)
        check.number("gyro_density", nonnegative=True, optional=True)


GYRO_DENSITY_TOLERANCE = 1e-3
"""Relative disagreement allowed between ``simulation.noise.gyro`` and ``gyro_density``."""


def noise_period(sample_rate: float | None, step: float | str) -> float | None:
    """h in s: the period at which sensor noise is drawn (a tick, else an integration step);
    None in continuous time with ``step = "auto"``, where no step is known before the run."""
    if sample_rate:
        return 1.0 / sample_rate
    return None if step == AUTO_STEP else float(step)


def gyro_std_from_density(density: float, period: float) -> float:
    """σ = D √(f_s/2) = D/√(2h), in rad/s, for a one-sided density D in rad/s/√Hz.

    Parameters
    ----------
    density : float
        D, rad/s/√Hz: the one-sided power spectral density is D² (rad/s)²/Hz.
    period : float
        h, the sample period of the noise in s (f_s = 1/h).

    Examples
    --------
    >>> round(gyro_std_from_density(8.7e-5, 1 / 250.0), 8)
    0.00097269
    """
    return float(density) / math.sqrt(2.0 * float(period))


def gyro_density_conflict(noise: Noise, period: float) -> str | None:
    """Why ``noise.gyro`` and ``noise.gyro_density`` disagree at noise period h, or None."""
    if noise.gyro_density is None:
        return None
    expected = gyro_std_from_density(noise.gyro_density, period)
    if math.isclose(noise.gyro, expected, rel_tol=GYRO_DENSITY_TOLERANCE, abs_tol=0.0):
        return None
    return (
        f"{noise.gyro:g} rad/s disagrees with simulation.noise.gyro_density = "
        f"{noise.gyro_density:g} rad/s/√Hz, which gives σ = D·√(f_s/2) = "
        f"{expected:.6g} rad/s at f_s = {1.0 / period:g} Hz; give one of them"
    )


@dataclass(frozen=True)
class Divergence:
    """When a simulated run counts as diverged (``[simulation.divergence]``).

    Attributes
    ----------
    attitude_limit : float
        Largest |φ| and |θ| of the physical envelope in rad (default π/2, 90°); a run whose
        roll or pitch leaves it has diverged.
    torque_limit : Vector3 or None
        Largest |τ| per axis the vehicle can deliver, in N·m; ``None`` takes it from the rotor
        limits when ``vehicle.rotor.speed_max`` and ``vehicle.arm_length`` are given, and
        otherwise leaves torque unchecked.
    """

    attitude_limit: float = math.pi / 2
    torque_limit: Vector3 | None = None

    def __post_init__(self) -> None:
        check = FieldChecker(self, "simulation.divergence")
        check.number("attitude_limit", positive=True)
        check.vector("torque_limit", positive=True, optional=True)


@dataclass(frozen=True)
class Simulation:
    """The time-domain scenario (paper section IV.C).

    Attributes
    ----------
    duration : float
        Simulated time in s.
    step : float or "auto"
        Integrator step in s, or ``"auto"`` (the default): the largest step whose estimated
        attitude error is at most ``tolerance`` (docs/theory.md section 14). In continuous time
        sensor noise is drawn once per step, so noise there needs an explicit step.
    tolerance : float
        Largest estimated attitude error of an automatic step, rad (default 1e-6); unused
        with an explicit step.
    kinematics : {"paper", "full"}
        ``paper``: Euler rates equal body rates (eq. 6); ``full``: ZYX Euler kinematics.
    initial_attitude, initial_rates : Vector3
        (φ, θ, ψ) in rad and their rates in rad/s at t = 0.
    initial_rate_estimate : Vector3
        ω̂(0) in rad/s.
    initial_disturbance_estimate : Vector3
        d̂(0) in rad/s².
    target : Vector3
        Desired attitude (x1ᵈ, x3ᵈ, x5ᵈ) in rad.
    sample_rate : float or None
        Controller and observer rate in Hz with a zero-order hold on τ; ``None`` runs them in
        continuous time.
    noise : Noise
        Sensor noise.
    transient : float
        Time in s after which "late" errors are measured.
    seed : int
        Seed of the noise and of a drawn ε.
    divergence : Divergence
        When a run counts as diverged.
    """

    duration: float = 10.0
    step: float | Literal["auto"] = AUTO_STEP
    tolerance: float = DEFAULT_TOLERANCE
    kinematics: str = "paper"
    initial_attitude: Vector3 = (0.0, 0.0, 0.0)
    initial_rates: Vector3 = (0.0, 0.0, 0.0)
    initial_rate_estimate: Vector3 = (0.0, 0.0, 0.0)
    initial_disturbance_estimate: Vector3 = (0.0, 0.0, 0.0)
    target: Vector3 = (0.0, 0.0, 0.0)
    sample_rate: float | None = None
    noise: Noise = field(default_factory=Noise)
    transient: float = 5.0
    seed: int = 0
    divergence: Divergence = field(default_factory=Divergence)

    def __post_init__(self) -> None:
        check = FieldChecker(self, "simulation")
        check.number("duration", positive=True)
        check_step(self.step, check.key("step"))
        check.number("tolerance", positive=True)
        check.choice("kinematics", KINEMATICS)
        for name in (
            "initial_attitude",
            "initial_rates",
            "initial_rate_estimate",
            "initial_disturbance_estimate",
            "target",
        ):
            check.vector(name)
        check.number("sample_rate", positive=True, optional=True)
        check.instance_of("noise", Noise)
        period = noise_period(self.sample_rate, self.step)
        if period is None:
            self._refuse_noise_without_step()
        else:
            conflict = gyro_density_conflict(self.noise, period)
            if conflict is not None:
                raise DesignError("simulation.noise.gyro", conflict)
        check.number("transient", nonnegative=True)
        check.integer("seed", maximum=MAX_SEED)
        check.instance_of("divergence", Divergence)
        step = self.explicit_step
        if step is not None and step > self.duration:
            check.fail("step", f"{step:g} s exceeds the duration")
        check_run_size(self.duration, self.largest_step, self.sample_rate, automatic=step is None)
        if self.transient >= self.duration:
            check.fail("transient", f"{self.transient:g} s is not before the end")

    @property
    def explicit_step(self) -> float | None:
        """The step given in the design, s; None for ``step = "auto"``."""
        return None if self.step == AUTO_STEP else float(self.step)

    @property
    def largest_step(self) -> float:
        """The largest step a run can take, s: the explicit step, else the largest candidate of
        the automatic search (one sample period, or :data:`LARGEST_AUTO_STEP`)."""
        if self.explicit_step is not None:
            return self.explicit_step
        if self.sample_rate:
            return 1.0 / self.sample_rate
        return min(LARGEST_AUTO_STEP, self.duration)

    def _refuse_noise_without_step(self) -> None:
        """Continuous-time noise is drawn once per integration step: its σ, and its bandwidth
        1/(2h), would follow a step chosen for accuracy alone, so it needs an explicit step."""
        noise = self.noise
        given = [
            name
            for name, value in (
                ("gyro_density", noise.gyro_density),
                ("gyro", noise.gyro),
                ("attitude", noise.attitude),
            )
            if value
        ]
        if given:
            raise DesignError(
                f"simulation.noise.{given[0]}",
                'continuous-time noise is drawn every integration step, which step = "auto" '
                "leaves to simulation.tolerance; set simulation.step or simulation.sample_rate",
            )

    def with_sample_rate(self, sample_rate: float | None) -> Simulation:
        """A copy at ``sample_rate`` (Hz, None: continuous); a gyro noise given as a density
        keeps its density, so its per-sample σ = D √(f_s/2) follows the new rate."""
        noise = self.noise
        period = noise_period(sample_rate, self.step)
        if noise.gyro_density is not None and period is not None:
            noise = replace(noise, gyro=gyro_std_from_density(noise.gyro_density, period))
        return replace(self, sample_rate=sample_rate, noise=noise)


@dataclass(frozen=True)
class MonteCarlo:
    """Monte Carlo campaign size and seed.

    Attributes
    ----------
    samples : int
        Number of runs.
    seed : int
        Root seed; the same seed gives identical numbers.
    disturbance_scale : tuple of two floats
        Range of the per-axis factor applied to the disturbance model, dimensionless,
        sampled uniformly (default [1, 1]: no dispersion).
    disturbance_bias : tuple of two floats
        Range of a per-axis constant added to the disturbance, rad/s², sampled uniformly
        (default [0, 0]).
    """

    samples: int = 200
    seed: int = 1
    disturbance_scale: tuple[float, float] = (1.0, 1.0)
    disturbance_bias: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self) -> None:
        check = FieldChecker(self, "montecarlo")
        check.integer("samples", minimum=1, maximum=MAX_SAMPLES)
        check.integer("seed", maximum=MAX_SEED)
        check.interval("disturbance_scale")
        check.interval("disturbance_bias")
