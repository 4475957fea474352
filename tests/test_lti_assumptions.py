"""Which assumptions of the bounds a design or a run breaks (pidob_design.lti.assumptions).

The bounds of paper eqs. 1–4 (docs/theory.md §7–9) hold for the continuous-time loop with
Ĵ = J, exact rates, the torque applied at once and without limit, and the state inside the
bζ envelope; each case below breaks exactly one of them.
"""

from __future__ import annotations

import pytest

from pidob_design.design import load_design
from pidob_design.lti.assumptions import (
    ACTUATOR_LAG,
    ENVELOPE,
    FULL_KINEMATICS,
    INERTIA_MISMATCH,
    SAMPLING,
    SATURATION,
    SENSOR_NOISE,
    BrokenAssumptions,
    design_broken_assumptions,
    guarantee_label,
    run_broken_assumptions,
)

SMALL_QUADROTOR = (
    "vehicle.inertia=[0.0123, 0.0123, 0.0224]",
    "vehicle.rotor.motor_time_constant=0.03",
    "simulation.sample_rate=250",
    "simulation.noise.gyro=0.002",
)


def test_the_paper_design_breaks_nothing():
    broken = design_broken_assumptions(load_design("paper"), rate_sources=("model",) * 3)
    assert broken == BrokenAssumptions((), ())


def test_the_small_quadrotor_breaks_lag_sampling_and_noise():
    design = load_design("paper", SMALL_QUADROTOR)
    broken = design_broken_assumptions(design, rate_sources=("model",) * 3)
    assert broken.observer == (ACTUATOR_LAG, SAMPLING, SENSOR_NOISE)
    assert broken.cascade == broken.observer


@pytest.mark.parametrize(
    ("overrides", "observer", "cascade"),
    [
        # the design's mismatch ε is its mismatch run's: the nominal run keeps Ĵ = J
        (("mismatch.epsilon=[0.1, 0, 0]",), (), ()),
        (("simulation.kinematics='full'",), (), (FULL_KINEMATICS,)),
        (("simulation.initial_attitude=[0.7, 0, 0]",), (ENVELOPE,), (ENVELOPE,)),
        (
            ("simulation.step=1e-3", "simulation.noise.attitude=0.001"),
            (SENSOR_NOISE,),
            (SENSOR_NOISE,),
        ),
    ],
    ids=["mismatch-run-epsilon", "full-kinematics", "outside-envelope", "attitude-noise"],
)
def test_each_assumption_alone(overrides, observer, cascade):
    broken = design_broken_assumptions(load_design("paper", overrides), rate_sources=("model",))
    assert (broken.observer, broken.cascade) == (observer, cascade)


def test_envelope_and_sampled_rate_depend_on_where_b_zeta_comes_from():
    design = load_design("paper", ("simulation.initial_attitude=[0.7, 0, 0]",))
    # a given bζ does not rest on the envelope; a sampled one is an estimate
    assert design_broken_assumptions(design, rate_sources=("given",)).observer == ()
    sampled = design_broken_assumptions(design, rate_sources=("estimate",))
    assert sampled.observer == (ENVELOPE, "sampled rate bound")


def test_a_run_with_inertia_mismatch_breaks_it():
    design = load_design("paper")
    assert design_broken_assumptions(design, epsilon=(0.0, 0.0, 0.0)).observer == ()
    assert design_broken_assumptions(design, epsilon=(0, 0.2, 0)).observer == (INERTIA_MISMATCH,)


@pytest.mark.parametrize(
    ("attitude", "rate", "saturated", "matters", "expected"),
    [
        (0.5, 0.9, (0.0, 0.0), True, ()),
        (0.61, 0.9, (), True, (ENVELOPE,)),
        (0.5, 1.2, (), True, (ENVELOPE,)),
        (0.9, 1.2, (), False, ()),
        (0.5, 0.9, (0.0, 0.004, None), True, (SATURATION,)),
        (0.9, 0.9, (0.1,), True, (SATURATION, ENVELOPE)),
    ],
    ids=["inside", "attitude-out", "rate-out", "given-rate", "saturated", "both"],
)
def test_a_run_breaks_saturation_or_the_envelope(attitude, rate, saturated, matters, expected):
    found = run_broken_assumptions(
        max_abs_attitude=attitude,
        max_abs_rate=rate,
        envelope_attitude=0.6,
        envelope_rate=1.0,
        envelope_matters=matters,
        time_saturated=saturated,
    )
    assert found == expected


def test_saturation_breaks_the_cascade_only():
    merged = BrokenAssumptions((SAMPLING,), (SAMPLING,)).merged((SATURATION, ENVELOPE))
    assert merged.observer == (SAMPLING, ENVELOPE)
    assert merged.cascade == (SAMPLING, SATURATION, ENVELOPE)


def test_labels():
    assert guarantee_label(True, ()) == "guaranteed"
    assert guarantee_label(False, (SAMPLING,)) == "estimate (not guaranteed: sampling)"
    assert guarantee_label(False, ()) == "estimate (no a-priori bound)"
