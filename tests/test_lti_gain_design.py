"""Gain design from specification pairs (pidob_design.lti.gain_design).

Each designed pair is checked by analysing the returned gains independently (the vectorised
engine and python-control's ``bandwidth``), not by re-deriving the design formulas; the
frontier bound 10^(−3/20)·bandwidth is from pidob_design.lti.sweep (tested there).
"""

from __future__ import annotations

import json
import tomllib

import control
import pytest

from pidob_design.design import load_design
from pidob_design.design.schema import Controller
from pidob_design.errors import UsageError
from pidob_design.lti.gain_design import SpecificationError, design_gains
from pidob_design.lti.observer_metrics import evaluate_gains
from pidob_design.lti.sweep import FRONTIER_DAMPING_RATIO, FRONTIER_NOISE_RATIO


def test_natural_frequency_and_damping_give_the_paper_gains():
    design = design_gains(natural_frequency=10.0, damping_ratio=0.5)
    assert design.k1 == (10.0, 10.0, 10.0) and design.k2 == (100.0, 100.0, 100.0)


@pytest.mark.parametrize("zeta", [0.2, 0.7, 1.0, 3.0])
def test_bandwidth_and_damping(zeta):
    design = design_gains(bandwidth=12.0, damping_ratio=zeta)
    k1, k2 = design.k1[0], design.k2[0]
    assert control.bandwidth(control.tf([k2], [1.0, k1, k2])) == pytest.approx(12.0, rel=1e-9)
    assert float(evaluate_gains(k1, k2).damping_ratio) == pytest.approx(zeta, rel=1e-14)
    roll = design.achieved.axis("roll")
    assert roll.bandwidth == pytest.approx(12.0, rel=1e-13)


def test_bandwidth_and_noise_ceiling_returns_the_least_noise_design():
    design = design_gains(bandwidth=12.0, noise_ceiling=9.0)
    roll = design.achieved.axis("roll")
    assert roll.bandwidth == pytest.approx(12.0, rel=1e-13)
    assert roll.damping_ratio == pytest.approx(FRONTIER_DAMPING_RATIO, rel=1e-14)
    assert roll.noise_peak_gain == pytest.approx(FRONTIER_NOISE_RATIO * 12.0, rel=1e-13)
    assert roll.noise_peak_gain <= 9.0
    assert "least-noise" in design.notes[0]


def test_noise_ceiling_note_gives_the_admissible_damping_range():
    design = design_gains(bandwidth=12.0, noise_ceiling=9.0)
    text = design.notes[0]
    low, high = (float(value) for value in text.split("[")[1].split("]")[0].split(","))
    for zeta in (low, high):
        bounded = design_gains(bandwidth=12.0, damping_ratio=zeta).achieved.axis("roll")
        # Rounded to 4 decimals in the note: the ends hit the ceiling to that precision.
        assert bounded.noise_peak_gain == pytest.approx(9.0, rel=2e-3)


def test_infeasible_noise_ceiling_explains_the_bound():
    least = FRONTIER_NOISE_RATIO * 12.0
    with pytest.raises(SpecificationError) as caught:
        design_gains(bandwidth=12.0, noise_ceiling=0.99 * least)
    assert caught.value.argument == "noise_ceiling"
    assert "infeasible" in str(caught.value) and f"{least:.6g}" in str(caught.value)
    assert isinstance(caught.value, UsageError)


def test_ramp_ceiling_and_damping_meet_the_ceiling_exactly():
    design = design_gains(ramp_error_ceiling=0.05, damping_ratio=0.8)
    roll = design.achieved.axis("roll")
    assert roll.ramp_error == pytest.approx(0.05, rel=1e-14)
    assert roll.damping_ratio == pytest.approx(0.8, rel=1e-14)


def test_separation_ratio_per_axis_with_the_paper_controller(paper_design):
    design = design_gains(separation_ratio=6.0, damping_ratio=0.7, controller=paper_design)
    for axis in design.achieved.axes:
        assert axis.separation_ratio == pytest.approx(6.0, rel=1e-13)
        assert axis.damping_ratio == pytest.approx(0.7, rel=1e-14)
    # Roll and pitch share α = (5, 8); yaw (4, 6) has a slower loop, so lower gains.
    assert design.k1[0] == design.k1[1] > design.k1[2]


def test_separation_needs_a_stable_controller():
    with pytest.raises(SpecificationError, match="controller"):
        design_gains(separation_ratio=5.0, damping_ratio=0.7)
    unstable = Controller(alpha=(5.0, 4.0, 5.0, 8.0, 4.0, 6.0))
    with pytest.raises(SpecificationError, match="roll backstepping loop"):
        design_gains(separation_ratio=5.0, damping_ratio=0.7, controller=unstable)


@pytest.mark.parametrize(
    "specification",
    [
        {"natural_frequency": 10.0},
        {"natural_frequency": 10.0, "bandwidth": 12.0},
        {"natural_frequency": 10.0, "damping_ratio": 0.5, "bandwidth": 12.0},
        {"noise_ceiling": 5.0, "damping_ratio": 0.5},
        {},
    ],
    ids=["one", "wn-bandwidth", "three", "noise-zeta", "none"],
)
def test_inconsistent_pairs_are_refused(specification):
    with pytest.raises(SpecificationError, match="exactly one of these pairs"):
        design_gains(**specification)


@pytest.mark.parametrize("value", [0.0, -1.0, float("nan"), float("inf")])
def test_non_positive_specifications_are_named(value):
    with pytest.raises(SpecificationError, match="damping_ratio") as caught:
        design_gains(natural_frequency=10.0, damping_ratio=value)
    assert caught.value.argument == "damping_ratio"


def test_toml_block_round_trips_through_a_design_file(tmp_path):
    design = design_gains(bandwidth=12.0, damping_ratio=0.7)
    block = tomllib.loads(design.to_toml())
    assert block["observer"]["k1"] == design.k1[0]
    path = tmp_path / "designed.toml"
    path.write_text('preset = "paper"\nname = "designed"\n\n' + design.to_toml())
    loaded = load_design(path)
    assert loaded.observer.k1 == design.k1 and loaded.observer.k2 == design.k2


def test_per_axis_toml_and_json(paper_design):
    design = design_gains(separation_ratio=5.0, damping_ratio=0.7, controller=paper_design)
    block = tomllib.loads(design.to_toml())
    assert block["observer"]["k1"] == list(design.k1)
    data = design.to_dict()
    assert data["specification"] == {"damping_ratio": 0.7, "separation_ratio": 5.0}
    assert set(data["achieved"]) == {"roll", "pitch", "yaw"}
    json.dumps(data, allow_nan=False)


SMALL_QUADROTOR = (
    "vehicle.inertia=[0.0123, 0.0123, 0.0224]",
    "vehicle.rotor.motor_time_constant=0.03",
    "simulation.sample_rate=250",
    "simulation.noise.gyro=0.002",
)


def test_achieved_noise_variance_uses_the_design_noise_intensity():
    # small quadrotor: gyro σ = 0.002 rad/s per 250 Hz tick ⇒ W = σ²/250 = 1.6e-8 (rad/s)²·s;
    # n → d̂ = k2 s/(s² + k1 s + k2) has variance W k2²/(2 k1) (closed form of the Lyapunov solve).
    quad = load_design("paper", SMALL_QUADROTOR)
    designed = design_gains(natural_frequency=30.0, damping_ratio=2.0 / 3.0, controller=quad)
    k1, k2 = designed.k1[0], designed.k2[0]
    intensity = 0.002**2 / 250.0
    assert designed.achieved.noise_intensity == pytest.approx(intensity, rel=1e-15)
    roll = designed.achieved.axis("roll")
    assert roll.noise_variance == pytest.approx(intensity * k2**2 / (2.0 * k1), rel=1e-9)
    given = design_gains(natural_frequency=30.0, damping_ratio=2.0 / 3.0, noise_intensity=2.0)
    assert given.achieved.axis("roll").noise_variance == pytest.approx(
        2.0 * k2**2 / (2.0 * k1), rel=1e-9
    )
    with pytest.raises(SpecificationError, match="noise_intensity"):
        design_gains(natural_frequency=30.0, damping_ratio=0.5, noise_intensity=0.0)


# --- rejection bandwidth, sample period and the loop checks ---------------------------------


@pytest.mark.parametrize("zeta", [0.3, 0.7, 1.0, 2.5], ids=["z0.3", "z0.7", "z1", "z2.5"])
@pytest.mark.parametrize("target", [2.0, 15.0, 400.0], ids=["slow", "quad", "fast"])
def test_rejection_bandwidth_and_damping_solve_back(zeta, target):
    # Reference: scipy brentq on |e/d|² − 10^(−3/10) with e/d = s(s + k1)/(s² + k1 s + k2)
    # evaluated by numpy (unique crossing from below: lti.observer_metrics), rtol 1e-9.
    import numpy as np
    from scipy.optimize import brentq

    design = design_gains(rejection_bandwidth=target, damping_ratio=zeta)
    k1, k2 = design.k1[0], design.k2[0]

    def excess(omega: float) -> float:
        s = 1j * omega
        return abs(s * (s + k1) / (s * s + k1 * s + k2)) ** 2 - 10 ** (-0.3)

    crossing = brentq(excess, 1e-6 * target, 1e3 * target, xtol=1e-14 * target, rtol=1e-15)
    assert crossing == pytest.approx(target, rel=1e-9)
    assert k1 == pytest.approx(2.0 * zeta * np.sqrt(k2), rel=1e-14)
    # closed form: ω_r² = k2·y with y the positive root of (1−c)y² + (4ζ²(1−c) + 2c)y − c = 0
    c = 10 ** (-0.3)
    root = max(np.roots([1 - c, 4 * zeta**2 * (1 - c) + 2 * c, -c]).real)
    assert target**2 == pytest.approx(k2 * root, rel=1e-12)
    assert design.achieved.axis("yaw").rejection_bandwidth == pytest.approx(target, rel=1e-12)


def test_rejection_bandwidth_needs_a_damping_ratio():
    with pytest.raises(SpecificationError, match="exactly one of these pairs"):
        design_gains(rejection_bandwidth=10.0, bandwidth=20.0)


def test_sample_period_gives_the_discrete_check_of_the_poles():
    # Reference: z = exp(p·Ts) for the ZOH, z = 1 + p·Ts for forward Euler (lti.discrete).
    import numpy as np

    designed = design_gains(natural_frequency=30.0, damping_ratio=0.7, sample_period=0.004)
    roll = designed.achieved.axis("roll")
    poles = np.roots([1.0, designed.k1[0], designed.k2[0]])
    assert roll.discrete.zoh_spectral_radius == pytest.approx(
        max(abs(np.exp(poles * 0.004))), rel=1e-12
    )
    assert roll.discrete.euler_spectral_radius == pytest.approx(
        max(abs(1 + poles * 0.004)), rel=1e-12
    )
    assert designed.to_dict()["sample_period"] == 0.004
    assert (
        design_gains(natural_frequency=30.0, damping_ratio=0.7).achieved.axis("roll").discrete
        is None
    )
    with pytest.raises(SpecificationError, match="sample_period"):
        design_gains(natural_frequency=30.0, damping_ratio=0.7, sample_period=0.0)


def test_a_design_gets_the_loop_checks_at_the_given_sample_period():
    # The loop of the designed gains is `analyze_loop` of the design with them, sampled at Ts.
    from dataclasses import replace

    import numpy as np

    from pidob_design.lti.loop import analyze_loop

    quad = load_design("paper", SMALL_QUADROTOR)
    designed = design_gains(
        rejection_bandwidth=15.0, damping_ratio=0.7, controller=quad, sample_period=0.002
    )
    assert designed.loop.sample_period == pytest.approx(0.002, rel=1e-15)
    resampled = replace(quad, simulation=replace(quad.simulation, sample_rate=500.0))
    reference = analyze_loop(resampled, k1=np.asarray(designed.k1), k2=np.asarray(designed.k2))
    assert designed.loop.to_dict() == reference.to_dict()
    data = designed.to_dict()
    assert (
        data["loop"]["axes"]["roll"]["phase_margin"] == reference.axis("roll").margins.phase_margin
    )
    # without Ts: the design's own 250 Hz
    own = design_gains(rejection_bandwidth=15.0, damping_ratio=0.7, controller=quad)
    assert own.loop.sample_period == pytest.approx(1 / 250.0, rel=1e-15)
    assert own.achieved.sample_period == pytest.approx(1 / 250.0, rel=1e-15)
    assert json.loads(json.dumps(data))["loop"]["stable"] is True
