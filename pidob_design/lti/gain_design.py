"""Observer gains k1, k2 from a pair of specifications, with a reason when none exist.

Every pair reduces to (ωn, ζ) and then k1 = 2ζωn, k2 = ωn². With y(ζ) the positive root of
y² + (4ζ² − 2)y − (10^0.3 − 1) = 0, the d → d̂ bandwidth is ω_b = ωn√y(ζ) (the bridge's
closed form, written per unit ωn). The supported pairs are:

======================================  ======================================================
specification pair                       gains
======================================  ======================================================
natural_frequency ωn, damping_ratio ζ    k1 = 2ζωn, k2 = ωn²
bandwidth ω_b, damping_ratio ζ           ωn = ω_b/√y(ζ)
rejection_bandwidth ω_r, damping_ratio ζ ωn = ω_r/√y_r(ζ), y_r(ζ) the positive root of
                                         (1 − c)y² + (4ζ²(1 − c) + 2c)y − c = 0, c = 10^(−0.3)
                                         (|e/d| = |s(s + k1)/(s² + k1 s + k2)| at −3 dB)
bandwidth ω_b, noise_ceiling N           least-noise design ζ* = 10^(3/20)/2, ωn = ω_b, if
                                         N ≥ 10^(−3/20) ω_b (the bandwidth–noise frontier)
ramp_error_ceiling R, damping_ratio ζ    ωn = 2ζ/R (k1/k2 = R, the least gains that meet it)
separation_ratio r, damping_ratio ζ      ω_b = r × backstepping bandwidth, per axis
======================================  ======================================================

With a design given, the gains also come out with the discrete check of their observer poles
(:func:`~pidob_design.lti.discrete.check_discretisation`, at ``sample_period`` or the design's
own) and the loop analysis of the design with them
(:func:`~pidob_design.lti.loop.analyze_loop`; sampled at ``sample_period`` when given).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from pidob_design.design.schema import AXES, Controller, Design
from pidob_design.display import html_block
from pidob_design.errors import UsageError
from pidob_design.lti.loop import LoopAnalysis, analyze_loop
from pidob_design.lti.observer_analysis import (
    ObserverAnalysis,
    analyze_observer,
    controller_bandwidth,
    design_noise_intensity,
)
from pidob_design.lti.observer_metrics import (
    BANDWIDTH_LEVEL,
    lowpass_bandwidth,
    rejection_bandwidth,
)
from pidob_design.lti.sweep import FRONTIER_DAMPING_RATIO, FRONTIER_NOISE_RATIO

__all__ = ["SPECIFICATION_PAIRS", "GainDesign", "SpecificationError", "design_gains"]

SPECIFICATION_PAIRS: tuple[frozenset[str], ...] = (
    frozenset({"natural_frequency", "damping_ratio"}),
    frozenset({"bandwidth", "damping_ratio"}),
    frozenset({"rejection_bandwidth", "damping_ratio"}),
    frozenset({"bandwidth", "noise_ceiling"}),
    frozenset({"ramp_error_ceiling", "damping_ratio"}),
    frozenset({"separation_ratio", "damping_ratio"}),
)
"""The consistent pairs of specifications :func:`design_gains` accepts."""

_UNITS = {
    "natural_frequency": "rad/s",
    "damping_ratio": "",
    "bandwidth": "rad/s",
    "rejection_bandwidth": "rad/s",
    "noise_ceiling": "1/s",
    "ramp_error_ceiling": "s",
    "separation_ratio": "",
}


class SpecificationError(UsageError):
    """A specification that cannot be met or combined; ``argument`` names the offending one."""

    def __init__(self, argument: str, message: str) -> None:
        self.argument = argument
        self.message = message
        super().__init__(f"{argument}: {message}")


def _bandwidth_per_natural_frequency(damping_ratio: float) -> float:
    """√y(ζ) = ω_b/ωn, from the bridge's bandwidth of 1/(s² + 2ζ s + 1)."""
    return float(lowpass_bandwidth(2.0 * damping_ratio, 1.0))


def _rejection_per_natural_frequency(damping_ratio: float) -> float:
    """√y_r(ζ) = ω_r/ωn, the −3 dB crossing of |e/d| for k1 = 2ζ, k2 = 1."""
    return float(rejection_bandwidth(2.0 * damping_ratio, 1.0))


def _pair_text(pair: frozenset[str]) -> str:
    return " + ".join(sorted(pair))


@dataclass(frozen=True)
class GainDesign:
    """Observer gains designed from specifications, with what they achieve.

    Attributes
    ----------
    specification : tuple of (str, float)
        The two specifications as given, e.g. (("bandwidth", 12.0), ("damping_ratio", 0.7)).
    k1, k2 : tuple of three floats
        Gains per axis (roll, pitch, yaw) in 1/s and 1/s².
    achieved : ObserverAnalysis
        Full analysis of the designed gains (with the controller, when one was used), with
        the discrete check of their poles when a sample period applies.
    notes : tuple of str
        How the pair was resolved (which of several solutions, what else would also do).
    loop : LoopAnalysis or None
        The loop analysis of the design given with these gains (None without a design).
    """

    specification: tuple[tuple[str, float], ...]
    k1: tuple[float, float, float]
    k2: tuple[float, float, float]
    achieved: ObserverAnalysis
    notes: tuple[str, ...] = ()
    loop: LoopAnalysis | None = None

    def to_toml(self) -> str:
        """The ``[observer]`` block to paste into a design file (exact, round-trip floats)."""

        def value(gains: tuple[float, float, float]) -> str:
            if gains[0] == gains[1] == gains[2]:
                return repr(gains[0])
            return "[" + ", ".join(repr(gain) for gain in gains) + "]"

        given = ", ".join(f"{name} = {number:g}" for name, number in self.specification)
        return (
            f"# designed from {given}\n"
            "[observer]\n"
            f"k1 = {value(self.k1)}  # 1/s\n"
            f"k2 = {value(self.k2)}  # 1/s²\n"
        )

    def to_dict(self) -> dict[str, Any]:
        """Plain data: specification, observer (k1, k2), achieved (per axis), sample period,
        loop (``pidob loop --json`` of the design with these gains, or None), notes, toml."""
        achieved = self.achieved.to_dict()["axes"]
        return {
            "specification": dict(self.specification),
            "observer": {"k1": list(self.k1), "k2": list(self.k2)},
            "achieved": achieved,
            "sample_period": self.achieved.sample_period,
            "loop": None if self.loop is None else self.loop.to_dict(),
            "notes": list(self.notes),
            "toml": self.to_toml(),
        }

    def _repr_html_(self) -> str:
        body = self.achieved._repr_html_()
        if self.loop is not None:
            body += self.loop._repr_html_()
        return html_block("", body, notes=self.notes, preformatted=self.to_toml())


def _check_positive(name: str, value: float) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float | np.floating):
        raise SpecificationError(name, f"expected a number, got {value!r}")
    number = float(value)
    if not math.isfinite(number) or number <= 0.0:
        hint = " (ζ ≤ 0 makes the observer unstable)" if name == "damping_ratio" else ""
        raise SpecificationError(name, f"must be a finite positive number, got {value!r}{hint}")
    return number


def design_gains(
    *,
    natural_frequency: float | None = None,
    damping_ratio: float | None = None,
    bandwidth: float | None = None,
    noise_ceiling: float | None = None,
    ramp_error_ceiling: float | None = None,
    separation_ratio: float | None = None,
    rejection_bandwidth: float | None = None,
    controller: Controller | Design | None = None,
    noise_intensity: float | None = None,
    sample_period: float | None = None,
) -> GainDesign:
    """Design k1, k2 from exactly one of the pairs in :data:`SPECIFICATION_PAIRS`.

    Parameters
    ----------
    natural_frequency : float, optional
        ωn in rad/s.
    damping_ratio : float, optional
        ζ, positive.
    bandwidth : float, optional
        −3 dB bandwidth of d → d̂ in rad/s.
    noise_ceiling : float, optional
        Upper limit on the noise peak gain k2/k1 of n → d̂, in 1/s.
    ramp_error_ceiling : float, optional
        Upper limit on the steady error per unit ramp slope, k1/k2, in s.
    separation_ratio : float, optional
        Observer bandwidth over the backstepping loop's bandwidth, per axis.
    rejection_bandwidth : float, optional
        Frequency in rad/s where the estimation error e/d = s(s + k1)/(s² + k1 s + k2)
        rises through −3 dB (:func:`~pidob_design.lti.observer_metrics.rejection_bandwidth`):
        disturbances below it are rejected.
    controller : Controller or Design, optional
        Backstepping gains; required with ``separation_ratio``, and used for the achieved
        separation ratio otherwise. A Design also gets the loop analysis with the gains.
    noise_intensity : float, optional
        White rate-noise intensity W in (rad/s)²·s for the achieved d̂ noise variance. By
        default that of the design given as ``controller`` (its gyro noise σ²·h, as
        :func:`~pidob_design.lti.observer_analysis.analyze_observer` uses), else 1.
    sample_period : float, optional
        Ts in s of the discrete check of the designed observer poles, and of the loop analysis
        (the design's ``simulation.sample_rate`` replaced by 1/Ts). By default the design's
        own period, if it has one; without a design and without Ts, no discrete check.

    Returns
    -------
    GainDesign

    Raises
    ------
    SpecificationError
        (a :class:`~pidob_design.errors.UsageError`) naming the specification that is
        missing, not positive, combined inconsistently, or infeasible, with the reason.

    Examples
    --------
    >>> design = design_gains(natural_frequency=10.0, damping_ratio=0.5)
    >>> design.k1, design.k2
    ((10.0, 10.0, 10.0), (100.0, 100.0, 100.0))
    """
    given = {
        name: value
        for name, value in (
            ("natural_frequency", natural_frequency),
            ("damping_ratio", damping_ratio),
            ("bandwidth", bandwidth),
            ("noise_ceiling", noise_ceiling),
            ("ramp_error_ceiling", ramp_error_ceiling),
            ("separation_ratio", separation_ratio),
            ("rejection_bandwidth", rejection_bandwidth),
        )
        if value is not None
    }
    pair = frozenset(given)
    if pair not in SPECIFICATION_PAIRS:
        choices = "; ".join(_pair_text(option) for option in SPECIFICATION_PAIRS)
        named = ", ".join(sorted(given)) or "nothing"
        argument = sorted(given)[-1] if given else "damping_ratio"
        raise SpecificationError(
            argument, f"got {named}; give exactly one of these pairs: {choices}"
        )
    values = {name: _check_positive(name, value) for name, value in given.items()}
    if noise_intensity is not None:
        noise_intensity = _check_positive("noise_intensity", noise_intensity)
    if sample_period is not None:
        sample_period = _check_positive("sample_period", sample_period)
    design = controller if isinstance(controller, Design) else None
    if design is not None:
        if noise_intensity is None:
            noise_intensity = design_noise_intensity(design)
        if sample_period is None and design.simulation.sample_rate:
            sample_period = 1.0 / design.simulation.sample_rate
        controller = design.controller

    notes: list[str] = []
    if pair == {"natural_frequency", "damping_ratio"}:
        omega = [values["natural_frequency"]] * 3
        zeta = values["damping_ratio"]
    elif pair == {"bandwidth", "damping_ratio"}:
        zeta = values["damping_ratio"]
        omega = [values["bandwidth"] / _bandwidth_per_natural_frequency(zeta)] * 3
    elif pair == {"rejection_bandwidth", "damping_ratio"}:
        zeta = values["damping_ratio"]
        omega = [values["rejection_bandwidth"] / _rejection_per_natural_frequency(zeta)] * 3
    elif pair == {"bandwidth", "noise_ceiling"}:
        omega, zeta = _bandwidth_with_noise(values["bandwidth"], values["noise_ceiling"], notes)
    elif pair == {"ramp_error_ceiling", "damping_ratio"}:
        zeta = values["damping_ratio"]
        omega = [2.0 * zeta / values["ramp_error_ceiling"]] * 3
        notes.append(
            "k1/k2 = 2ζ/ωn equals the ceiling; any larger ωn also meets it but raises the "
            "noise peak gain k2/k1 = ωn/(2ζ) and the bandwidth."
        )
    else:
        zeta = values["damping_ratio"]
        omega = _separated(values["separation_ratio"], zeta, controller)

    k1 = tuple(2.0 * zeta * w for w in omega)
    k2 = tuple(w * w for w in omega)
    achieved = analyze_observer(
        np.asarray(k1),
        np.asarray(k2),
        controller=controller,
        noise_intensity=noise_intensity,
        sample_period=sample_period,
    )
    loop = None
    if design is not None:
        if sample_period is not None:
            simulation = design.simulation.with_sample_rate(1.0 / sample_period)
            design = replace(design, simulation=simulation)
        loop = analyze_loop(design, k1=np.asarray(k1), k2=np.asarray(k2))
    return GainDesign(
        specification=tuple((name, float(value)) for name, value in given.items()),
        k1=k1,  # type: ignore[arg-type]
        k2=k2,  # type: ignore[arg-type]
        achieved=achieved,
        notes=tuple(notes),
        loop=loop,
    )


def _bandwidth_with_noise(
    bandwidth: float, ceiling: float, notes: list[str]
) -> tuple[list[float], float]:
    """Least-noise design at ``bandwidth`` if it meets ``ceiling``; the admissible ζ range."""
    least = FRONTIER_NOISE_RATIO * bandwidth
    if ceiling < least:
        raise SpecificationError(
            "noise_ceiling",
            f"infeasible: a d→d̂ bandwidth of {bandwidth:g} rad/s needs a noise peak gain "
            f"k2/k1 ≥ 10^(−3/20)·bandwidth = {least:.6g} 1/s for every stable observer "
            f"(least at ζ = {FRONTIER_DAMPING_RATIO:.4f}); raise the ceiling to at least "
            f"{least:.6g} 1/s or lower the bandwidth to at most "
            f"{ceiling / FRONTIER_NOISE_RATIO:.6g} rad/s",
        )
    # At bandwidth ω_b the noise ratio m = (ω_b/N)² = 4ζ²y, with y = 1 ± √(10^0.3 − m).
    m = (bandwidth / ceiling) ** 2
    root = math.sqrt(max(1.0 / BANDWIDTH_LEVEL - m, 0.0))
    zetas = [0.5 * math.sqrt(m / y) for y in (1.0 + root, 1.0 - root) if y > 0.0]
    upper = f"{max(zetas):.4f}" if len(zetas) == 2 else "∞"
    notes.append(
        f"least-noise design on the bandwidth–noise frontier: ζ = {FRONTIER_DAMPING_RATIO:.4f}, "
        f"ωn = bandwidth, noise peak gain {least:.6g} 1/s; every ζ in "
        f"[{min(zetas):.4f}, {upper}] meets the ceiling at this bandwidth."
    )
    return [bandwidth] * 3, FRONTIER_DAMPING_RATIO


def _separated(ratio: float, zeta: float, controller: Controller | None) -> list[float]:
    """ωn per axis that puts the observer bandwidth at ``ratio`` × the backstepping bandwidth."""
    if controller is None:
        raise SpecificationError(
            "separation_ratio", "needs the controller gains (a design or Controller)"
        )
    per_unit = _bandwidth_per_natural_frequency(zeta)
    omega = []
    for index, axis in enumerate(AXES):
        alpha_odd, alpha_even = controller.axis_gains(index)
        loop = controller_bandwidth(alpha_odd, alpha_even)
        if loop is None:
            raise SpecificationError(
                "separation_ratio",
                f"the {axis} backstepping loop (α = {alpha_odd:g}, {alpha_even:g}) is not "
                "stable (it needs α_odd > 0 and α_even > α_odd), so it has no bandwidth",
            )
        omega.append(ratio * loop / per_unit)
    return omega
