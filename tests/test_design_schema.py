"""The schema's dataclasses check their own invariants, so ``dataclasses.replace`` cannot skip
what the loader refuses, and both refuse a value with the same dotted key and message."""

from __future__ import annotations

import math
from dataclasses import replace

import pytest

from pidob_design.design import design_from_dict, load_design
from pidob_design.design.expression import parse_expression
from pidob_design.design.limits import MAX_SAMPLES
from pidob_design.design.schema import (
    Controller,
    Design,
    Disturbance,
    DisturbanceTerm,
    Mismatch,
    MonteCarlo,
    Noise,
    Observer,
    ObserverScaling,
    Requirements,
    RotorData,
    Simulation,
    Vehicle,
)
from pidob_design.errors import DesignError
from tests.conftest import REPOSITORY

SMALL_QUADROTOR = REPOSITORY / "tests" / "fixtures" / "small_quadrotor.toml"


@pytest.fixture(scope="module", params=["paper", "small-quadrotor"])
def design(request) -> Design:
    return load_design("paper" if request.param == "paper" else SMALL_QUADROTOR)


# (part of the design, field, bad value, key named, fragment of the message)
BAD_REPLACEMENTS = [
    ("observer", "k1", (math.nan, 1.0, 1.0), "observer.k1[0]", "finite"),
    ("observer", "k1", (1.0, 2.0), "observer.k1", "expected 3 values"),
    ("observer", "k1", 20.0, "observer.k1", "expected 3 values"),
    ("observer", "k2", ("ten", 1.0, 1.0), "observer.k2[0]", 'got "ten"'),
    ("observer", "k2", (True, 1.0, 1.0), "observer.k2[0]", "got true"),
    ("observer", "k1", (1e200, 1.0, 1.0), "observer.k1[0]", "beyond the limit"),
    ("vehicle", "inertia", (0.1, 0.0, 0.3), "vehicle.inertia[1]", "must be positive, got 0"),
    ("vehicle", "inertia", (-1.0, -1.0, -1.0), "vehicle.inertia", "must be positive, got -1"),
    ("vehicle", "configuration", "y", "vehicle.configuration", 'got "y"'),
    ("vehicle", "mass", -2.0, "vehicle.mass", "must be positive"),
    ("vehicle", "max_torque", (1.0, 0.0, 1.0), "vehicle.max_torque[1]", "must be positive"),
    ("controller", "law", "magic", "controller.law", 'got "magic"'),
    ("controller", "alpha", (1.0,) * 5, "controller.alpha", "expected 6 values"),
    ("controller", "beta", (1.0, -1.0, 1.0), "controller.beta[1]", "must be positive"),
    ("controller", "switching", "saturation", "controller.boundary_layer", "must be positive"),
    ("mismatch", "epsilon", (-1.0, 0.0, 0.0), "mismatch.epsilon", "non-positive"),
    ("mismatch", "interval", (0.5, 0.2), "mismatch.interval", "min 0.5 > max 0.2"),
    ("mismatch", "envelope_interval", (-1.5, 0.5), "mismatch.envelope_interval", "non-positive"),
    ("simulation", "step", 0.0, "simulation.step", "must be positive"),
    ("simulation", "transient", 20.0, "simulation.transient", "not before the end"),
    ("simulation", "kinematics", "quaternion", "simulation.kinematics", '"quaternion"'),
    ("simulation", "seed", -1, "simulation.seed", "at least 0"),
    ("simulation", "seed", 1.5, "simulation.seed", "expected an integer"),
    ("simulation", "duration", 1e6, "simulation.duration", "integration steps"),
    ("simulation", "sample_rate", 0.0, "simulation.sample_rate", "must be positive"),
    ("montecarlo", "samples", 0, "montecarlo.samples", "at least 1"),
    ("montecarlo", "samples", MAX_SAMPLES + 1, "montecarlo.samples", "at most 20,000"),
    ("montecarlo", "disturbance_scale", (2.0, 1.0), "montecarlo.disturbance_scale", "min 2"),
    ("disturbance", "model", "gusts", "disturbance.model", '"gusts"'),
    ("disturbance", "envelope_rate", 0.0, "disturbance.envelope_rate", "must be positive"),
    ("disturbance", "rate_bound", (-1.0, 0.0, 0.0), "disturbance.rate_bound[0]", "non-negative"),
    ("disturbance", "terms", ("constant",), "disturbance.terms", "DisturbanceTerm"),
    ("requirements", "max_attitude_error", 0.0, "requirements.max_attitude_error", "positive"),
    ("requirements", "min_phase_margin", math.inf, "requirements.min_phase_margin", "finite"),
    (
        "requirements",
        "epsilon_interval_stable",
        (-1.0, 0.5),
        "requirements.epsilon_interval_stable",
        "non-positive",
    ),
    ("report", "sections", ("audti",), "report.sections", "did you mean 'audit'?"),
    ("report", "sections", "audit", "report.sections", "expected a list of section names"),
    ("simulation", "step", "fast", "simulation.step", 'or "auto", got "fast"'),
    ("simulation", "step", True, "simulation.step", 'or "auto", got true'),
    ("simulation", "step", -1.0, "simulation.step", "must be positive"),
    ("simulation", "tolerance", 0.0, "simulation.tolerance", "must be positive"),
    ("simulation", "tolerance", math.inf, "simulation.tolerance", "finite"),
    ("simulation", "tolerance", "tight", "simulation.tolerance", "expected a number"),
]


@pytest.mark.parametrize(
    ("part", "name", "value", "key", "fragment"),
    BAD_REPLACEMENTS,
    ids=[f"{case[0]}.{case[1]}={case[2]!r}" for case in BAD_REPLACEMENTS],
)
def test_replace_with_a_bad_value_names_the_key(design, part, name, value, key, fragment):
    with pytest.raises(DesignError) as caught:
        replace(getattr(design, part), **{name: value})
    assert caught.value.key == key
    assert fragment in caught.value.message
    assert "\n" not in str(caught.value) and str(caught.value).startswith(key + ": ")


def test_a_gyro_sigma_that_disagrees_with_its_density_names_the_key(design):
    # an explicit step gives continuous time a noise period (h = step) to judge σ by
    noise = Noise(gyro=0.002, gyro_density=8.7e-5)
    with pytest.raises(DesignError) as caught:
        replace(design.simulation, step=1e-3, noise=noise)
    assert caught.value.key == "simulation.noise.gyro"
    assert "disagrees with simulation.noise.gyro_density" in caught.value.message


@pytest.mark.parametrize(
    ("name", "value"),
    [("gyro", 0.002), ("gyro_density", 8.7e-5), ("attitude", 1e-3)],
    ids=["gyro", "gyro_density", "attitude"],
)
def test_continuous_noise_needs_an_explicit_step(name, value):
    simulation = load_design("paper").simulation
    assert simulation.step == "auto" and simulation.sample_rate is None
    noise = Noise(**{name: value})
    with pytest.raises(DesignError) as caught:
        replace(simulation, noise=noise)
    assert caught.value.key == f"simulation.noise.{name}"
    assert "set simulation.step or simulation.sample_rate" in caught.value.message
    assert "\n" not in str(caught.value)
    if name != "gyro_density":  # a density alone would disagree with σ = 0 (tested above)
        assert replace(simulation, step=1e-3, noise=noise).noise == noise
        assert replace(simulation, sample_rate=250.0, noise=noise).noise == noise
    else:
        sampled = load_design(
            "paper", ["simulation.sample_rate=250.0", f"simulation.noise.{name}={value}"]
        )
        assert sampled.simulation.noise.gyro == pytest.approx(value * math.sqrt(125.0), rel=1e-12)


def test_auto_step_round_trips_and_an_explicit_step_wins():
    design = load_design("paper")
    assert design.simulation.step == "auto" and design.simulation.tolerance == 1e-6
    data = design.to_dict()
    assert data["simulation"]["step"] == "auto" and data["simulation"]["tolerance"] == 1e-6
    assert design_from_dict(data).simulation == design.simulation
    pinned = load_design("paper", ["simulation.step=0.002", "simulation.tolerance=1e-8"])
    assert pinned.simulation.explicit_step == 0.002
    assert design.simulation.explicit_step is None
    # the largest step a run can take: the largest continuous candidate, or one tick
    assert design.simulation.largest_step == 0.05
    sampled = replace(design.simulation, sample_rate=250.0)
    assert sampled.largest_step == pytest.approx(4e-3, rel=1e-15)


def test_replace_with_good_values_keeps_working(design):
    observer = replace(design.observer, k1=(20.0, 20.0, 20.0), scaling=None)
    assert replace(design, observer=observer).observer.k1 == (20.0, 20.0, 20.0)
    unstable = replace(design.observer, k1=(-1.0, -1.0, -1.0), k2=(0.0, 0.0, 0.0), scaling=None)
    assert unstable.k1 == (-1.0,) * 3  # unstable gains are analysed, not refused
    assert replace(design.simulation, duration=2.0, transient=1.0).duration == 2.0


def test_nested_tables_are_checked_where_they_are_built():
    rotor = RotorData(thrust_coefficient=0.008, torque_coefficient=0.0013, radius=0.12)
    with pytest.raises(DesignError, match=r"^vehicle\.rotor\.speed_min: speed_min 2 exceeds"):
        replace(rotor, speed_min=2.0, speed_max=1.0)
    with pytest.raises(DesignError, match=r"^vehicle\.rotor\.radius: must be positive"):
        replace(rotor, radius=0.0)
    with pytest.raises(DesignError, match=r"^simulation\.noise\.gyro: must be non-negative"):
        Noise(gyro=-0.1)
    with pytest.raises(DesignError, match=r"^simulation\.divergence\.attitude_limit: must be"):
        replace(Simulation().divergence, attitude_limit=0.0)
    with pytest.raises(DesignError, match=r"^disturbance\.terms\.kind: .*got \"square\""):
        DisturbanceTerm("square", (1.0, 1.0, 1.0))
    with pytest.raises(DesignError, match=r"^disturbance\.terms\.start: must be non-negative"):
        DisturbanceTerm("step", (1.0, 1.0, 1.0), start=-1.0)
    with pytest.raises(DesignError, match=r"^observer\.scaling\.law: .*got \"cubic\""):
        ObserverScaling("cubic", 2.0, (10.0,) * 3, (100.0,) * 3)
    with pytest.raises(DesignError, match=r"^disturbance\.expression: expected three"):
        Disturbance(expression=(parse_expression("t"),))


def test_gains_must_agree_with_their_scaling_law():
    # linear law (paper eq. 5): k1 = ρ k1⁰ = 2 · 10 = 20, k2 = ρ k2⁰ = 2 · 100 = 200
    scaling = ObserverScaling("linear", 2.0, (10.0,) * 3, (100.0,) * 3)
    observer = Observer((20.0,) * 3, (200.0,) * 3, scaling)
    # high-gain law: k1 = ρ k1⁰ = 20 still agrees, k2 = ρ² k2⁰ = 400 does not
    with pytest.raises(DesignError, match=r"^observer\.k2: \[200\.0, 200\.0, 200\.0\] disagrees"):
        replace(observer, scaling=replace(scaling, law="high-gain"))
    with pytest.raises(
        DesignError,
        match=r"^observer\.k1: .* disagrees with observer\.scaling, which gives \[20\.0, 20\.0,",
    ):
        replace(observer, k1=(21.0, 20.0, 20.0))


def test_design_checks_its_name_parts_and_run_size(design):
    with pytest.raises(DesignError, match=r"^name: required but missing or empty$"):
        replace(design, name="  ")
    with pytest.raises(
        DesignError, match=r"^observer: expected an instance of Observer, got dict$"
    ):
        replace(design, observer={"k1": 1})
    # 2000 s in 1 ms steps is 2e6 steps, the most one run may take; 20,000 samples of it are
    # 4e10 sample-steps, beyond the 2e9 a Monte Carlo run may take
    long = replace(design.simulation, duration=2000.0, step=1e-3, transient=1.0)
    with pytest.raises(DesignError, match=r"^montecarlo\.samples: "):
        replace(design, simulation=long, montecarlo=MonteCarlo(samples=MAX_SAMPLES))


def test_loader_and_dataclass_give_the_same_error(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text('preset = "paper"\n[vehicle]\ninertia = [0.1, 0, 0.3]\n')
    with pytest.raises(DesignError) as from_file:
        load_design(path)
    with pytest.raises(DesignError) as from_python:
        replace(load_design("paper").vehicle, inertia=(0.1, 0.0, 0.3))
    assert (from_file.value.key, from_file.value.message) == (
        from_python.value.key,
        from_python.value.message,
    )
    assert str(from_file.value) == f"{path}:3: {from_python.value}"


def test_defaults_are_valid():
    for kind in (Mismatch, MonteCarlo, Noise, Requirements, Simulation, Disturbance):
        assert kind() == kind()
    assert Vehicle(inertia=(0.0123, 0.0123, 0.0224)).configuration == "+"
    assert Controller(alpha=(5.0, 8.0, 5.0, 8.0, 4.0, 6.0)).law == "constant"


def test_schema_gathers_the_tables_defined_by_concept():
    from pidob_design.design import (
        disturbance,
        gains,
        report_options,
        requirement_table,
        schema,
        simulation,
        vehicle,
    )

    modules = (vehicle, gains, disturbance, simulation, requirement_table, report_options)
    for module in modules:
        for name in module.__all__:
            assert getattr(schema, name) is getattr(module, name), name
            assert name in schema.__all__, name
    assert schema.SCALING_LAWS == ("linear", "high-gain", "bandwidth")
