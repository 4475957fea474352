"""The explorer's readouts: which quantity each row shows, under which metric's unit.

Every readout names a metric of :data:`pidob_design.design.requirements.METRIC_UNITS`, the one
table of units, so the observer readouts, the cockpit's loop readouts and the requirements
catalogue never disagree on a unit.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from pidob_design.design.requirements import METRIC_UNITS

__all__ = ["LOOP_READOUTS", "OBSERVER_READOUTS", "readout_rows"]

Readout = tuple[str, str, str, str, bool]
"""(data-quantity on the page, metric, label, help text, starts a group)."""

OBSERVER_READOUTS: tuple[Readout, ...] = (
    ("gain_k1", "k1", "k1 used", "gain after the scaling law", False),
    ("gain_k2", "k2", "k2 used", "gain after the scaling law", False),
    ("poles", "poles", "poles", "roots of s² + k1 s + k2", True),
    ("wn", "natural_frequency", "ωn", "natural frequency √k2", False),
    ("zeta", "damping_ratio", "ζ", "damping ratio k1/(2√k2)", False),
    (
        "settling_time",
        "settling_time",
        "2 % settling time of e",
        "last time |e| = 2 % after a step in d",
        False,
    ),
    (
        "bandwidth",
        "bandwidth",
        "d → d̂ bandwidth (−3 dB)",
        "python-control's definition",
        True,
    ),
    (
        "rejection_bandwidth",
        "rejection_bandwidth",
        "rejection bandwidth |e/d|",
        "|e/d| reaches −3 dB",
        False,
    ),
    ("ramp_error", "ramp_error", "ramp error per unit slope", "k1/k2", False),
    ("noise_peak_gain", "noise_peak_gain", "noise peak gain n → d̂", "k2/k1", False),
    ("noise_peak_frequency", "noise_peak_frequency", "noise peak frequency", "√k2", False),
    (
        "peak_gain_zeta_to_e",
        "peak_gain_zeta_to_e",
        "‖h‖₁ of ζ → e",
        "exact peak-to-peak gain",
        True,
    ),
    (
        "error_bound",
        "estimation_error_bound",
        "error bound bζ‖h‖₁",
        "exact worst case of |e|",
        False,
    ),
    (
        "attitude_bound",
        "attitude_error_bound",
        "attitude bound (cascade)",
        "bζ‖h‖₁ · ‖e → z1‖₁, constant law",
        False,
    ),
    (
        "separation_ratio",
        "separation_ratio",
        "separation ratio",
        "observer over backstepping bandwidth",
        True,
    ),
    (
        "discrete_stable",
        "euler_spectral_radius",
        "Euler |z|max at Tₛ",
        "stable when |1 + Tₛλ| < 1 for both poles",
        False,
    ),
    (
        "euler_max_period",
        "euler_stability_limit",
        "largest stable Tₛ (Euler)",
        "min of −2 Re λ/|λ|²",
        False,
    ),
)
"""The observer panel's readouts, per axis, recomputed in the page as the gains move."""

LOOP_READOUTS: tuple[Readout, ...] = (
    (
        "loop_stable",
        "loop_stable",
        "closed loop",
        "all closed-loop poles inside the stability region",
        False,
    ),
    (
        "loop_gain_margin",
        "gain_margin",
        "gain margin",
        "python-control's stability_margins (below 1: a gain-reduction margin)",
        True,
    ),
    (
        "loop_phase_margin",
        "phase_margin",
        "phase margin",
        "loop broken at the torque input",
        False,
    ),
    (
        "loop_crossover_frequency",
        "crossover_frequency",
        "crossover frequency",
        "|L(jω)| = 1",
        False,
    ),
    (
        "loop_delay_margin",
        "delay_margin",
        "delay margin",
        "smallest delay that destabilises",
        False,
    ),
    (
        "loop_sensitivity_peak",
        "sensitivity_peak",
        "sensitivity peak Ms",
        "max |1/(1 + L)|",
        False,
    ),
    (
        "loop_complementary_peak",
        "complementary_peak",
        "complementary peak Mt",
        "max |L/(1 + L)|",
        False,
    ),
    (
        "loop_epsilon_stable",
        "epsilon_stable",
        "ε stable interval",
        "inertia-model errors Ĵ = J(1 + ε) with a stable loop",
        True,
    ),
    (
        "estimate_noise_rms",
        "estimate_noise_rms",
        "d̂ noise RMS",
        "stationary RMS of d̂ from the design's gyro noise",
        False,
    ),
    (
        "late_error_nominal",
        "max_error_after_transient",
        "late attitude error, nominal",
        "max |x1ᵈ − x1| after the transient",
        True,
    ),
    (
        "late_error_mismatch",
        "max_error_after_transient",
        "late attitude error, with ε",
        "the run with ε",
        False,
    ),
    (
        "settling_time_nominal",
        "settling_time",
        "2 % settling time, nominal",
        "simulated attitude",
        False,
    ),
    ("peak_torque_nominal", "peak_torque", "peak torque, nominal", "max |τ| applied", False),
)
"""The cockpit's loop and simulation readouts, per axis."""


def readout_rows(readouts: Sequence[Readout]) -> list[dict[str, Any]]:
    """Template rows of ``readouts``: key, label, the metric's unit, help text and group."""
    return [
        {
            "key": key,
            "label": label,
            "unit": METRIC_UNITS[metric],
            "help": help_text,
            "group": group,
        }
        for key, metric, label, help_text, group in readouts
    ]
