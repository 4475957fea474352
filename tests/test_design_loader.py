"""Design loading: the paper preset, overrides, and every kind of bad input."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from pidob_design.design import available_presets, load_design
from pidob_design.errors import DesignError, MultipleDesignError

# Reference values: the paper, section IV.C and Table I (docs/theory.md §13).
PAPER_INERTIA = (0.177, 0.177, 0.334)
PAPER_ALPHA = (5.0, 8.0, 5.0, 8.0, 4.0, 6.0)


def test_paper_preset_holds_section_iv_c(paper_design):
    assert paper_design.vehicle.inertia == PAPER_INERTIA
    assert paper_design.observer.k1 == (10.0, 10.0, 10.0)
    assert paper_design.observer.k2 == (100.0, 100.0, 100.0)
    assert paper_design.controller.alpha == PAPER_ALPHA
    assert paper_design.simulation.initial_attitude == (0.5, 0.5, 0.0)
    assert paper_design.simulation.initial_rates == (0.5, 0.5, 0.0)
    assert paper_design.disturbance.model == "paper"
    assert paper_design.mismatch.interval == (-0.2, 0.2)
    rotor = paper_design.vehicle.rotor
    assert (rotor.thrust_coefficient, rotor.torque_coefficient, rotor.radius) == (
        0.008,
        0.0013,
        0.15,
    )
    assert paper_design.vehicle.arm_length == 0.40
    assert paper_design.vehicle.mass is None


def test_presets_are_listed():
    assert "paper" in available_presets()


@pytest.mark.parametrize(
    ("path", "name"),
    [("analysis/paper.toml", "paper"), ("analysis/high-gain.toml", "high-gain")],
    ids=["paper", "high-gain"],
)
def test_bundled_analysis_files_load(repository, path, name):
    design = load_design(repository / path)
    assert design.name == name
    assert (
        design.source.sha256
        == __import__("hashlib").sha256((repository / path).read_bytes()).hexdigest()
    )


def test_high_gain_law_resolves_gains(repository):
    # High-gain law: k1 = ρ k1⁰, k2 = ρ² k2⁰ (docs/theory.md §6) with ρ = 3, k1⁰ = 10, k2⁰ = 100.
    design = load_design(repository / "analysis/high-gain.toml")
    assert design.observer.k1 == pytest.approx((30.0,) * 3, rel=1e-15)
    assert design.observer.k2 == pytest.approx((900.0,) * 3, rel=1e-15)
    assert design.observer.scaling.law == "high-gain"


@pytest.mark.parametrize(
    ("overrides", "check"),
    [
        (["observer.k1=20"], lambda d: d.observer.k1 == (20.0, 20.0, 20.0)),
        (["observer.k2=[100, 200, 300]"], lambda d: d.observer.k2 == (100.0, 200.0, 300.0)),
        (["name=trial run"], lambda d: d.name == "trial run"),
        (["simulation.sample_rate=500"], lambda d: d.simulation.sample_rate == 500.0),
        (["observer.k1=20", "observer.k1=30"], lambda d: d.observer.k1[0] == 30.0),
        (["mismatch.epsilon=[0.1, -0.1, 0.2]"], lambda d: d.mismatch.epsilon[2] == 0.2),
    ],
    ids=["scalar-broadcasts", "vector", "bare-string", "new-key", "last-wins", "epsilon"],
)
def test_overrides(overrides, check):
    assert check(load_design("paper", overrides))


def test_gain_override_replaces_scaling_law(repository):
    design = load_design(repository / "analysis/high-gain.toml", ["observer.k1=20"])
    assert design.observer.scaling is None
    assert design.observer.k1 == (20.0,) * 3
    assert design.observer.k2 == pytest.approx((900.0,) * 3, rel=1e-15)


def test_unstable_gains_are_valid_input():
    design = load_design("paper", ["observer.k1=-1", "observer.k2=0"])
    assert design.observer.k1 == (-1.0,) * 3


def test_round_trip_through_show(tmp_path):
    import tomli_w

    design = load_design("analysis/high-gain.toml")
    path = tmp_path / "resolved.toml"
    path.write_text(tomli_w.dumps(design.to_dict()))
    assert load_design(path) == design


def test_expression_disturbance_loads(tmp_path):
    path = tmp_path / "expr.toml"
    path.write_text(
        'preset = "paper"\n[disturbance]\nmodel = "none"\n'
        '[disturbance.expression]\nroll = "0.5 + sin(phi + theta) + 0.2*sin(t)"\n'
    )
    expression = load_design(path).disturbance.expression
    value = expression[0](t=math.pi / 2, phi=0.0, theta=0.0)
    assert float(value) == pytest.approx(0.7, rel=1e-15, abs=1e-15)
    assert expression[1].text == "0"


def _write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "bad.toml"
    path.write_text(text)
    return path


BASE = 'preset = "paper"\n'

BAD_FILES = [
    ("malformed", "name = \n", "", "invalid TOML", 1),
    ("unknown-key", BASE + "[observer]\nk3 = 1\n", "observer.k3", "unknown key", 3),
    ("wrong-type", BASE + '[observer]\nk1 = "ten"\n', "observer.k1", 'got "ten"', 3),
    ("non-finite", BASE + "[observer]\nk2 = nan\n", "observer.k2", "finite", 3),
    ("infinite", BASE + "[observer]\nk2 = inf\n", "observer.k2", "finite", 3),
    (
        "zero-inertia",
        BASE + "[vehicle]\ninertia = [0.1, 0, 0.3]\n",
        "vehicle.inertia[1]",
        "positive",
        3,
    ),
    ("negative-inertia", BASE + "[vehicle]\ninertia = -1\n", "vehicle.inertia", "positive", 3),
    ("wrong-length", BASE + "[observer]\nk1 = [1, 2]\n", "observer.k1", "expected 3 values", 3),
    (
        "interval-reversed",
        BASE + "[mismatch]\ninterval = [0.5, 0.2]\n",
        "mismatch.interval",
        "min 0.5 > max 0.2",
        3,
    ),
    ("bad-choice", BASE + '[controller]\nlaw = "magic"\n', "controller.law", '"magic"', 3),
    ("boolean", BASE + "[observer]\nk1 = true\n", "observer.k1", "got true", 3),
    ("unknown-table", BASE + "[observer.extra]\nx = 1\n", "observer.extra", "", 2),
    (
        "missing-name",
        "[vehicle]\ninertia = 1\n[observer]\nk1 = 1\nk2 = 1\n"
        "[controller]\nalpha = [1, 2, 1, 2, 1, 2]\n",
        "name",
        "required",
        None,
    ),
    ("unknown-preset", 'preset = "nope"\n', "preset", "unknown preset", 1),
    (
        "unknown-requirement",
        BASE + "[requirements]\nfoo = 1\n",
        "requirements.foo",
        "unknown requirement",
        3,
    ),
    (
        "expression-import",
        BASE + "[disturbance.expression]\nroll = \"__import__('os')\"\n",
        "disturbance.expression.roll",
        "unknown function",
        3,
    ),
    (
        "expression-attribute",
        BASE + '[disturbance.expression]\npitch = "t.real"\n',
        "disturbance.expression.pitch",
        "Attribute is not allowed",
        3,
    ),
    (
        "scaling-disagrees",
        BASE + "[observer]\nk1 = 1\nk2 = 1\n[observer.scaling]\nrho = 2\n"
        "k1_base = 10\nk2_base = 100\n",
        "observer.k1",
        "disagrees",
        3,
    ),
    (
        "epsilon-too-negative",
        BASE + "[mismatch]\nepsilon = [-1, 0, 0]\n",
        "mismatch.epsilon",
        "non-positive",
        3,
    ),
    (
        "term-kind",
        BASE + '[[disturbance.terms]]\nkind = "square"\nvalue = 1\n',
        "disturbance.terms[0].kind",
        '"square"',
        3,
    ),
    (
        "gyro-disagrees-with-density",
        BASE + "[simulation]\nsample_rate = 250.0\n[simulation.noise]\ngyro_density = 8.7e-5\n"
        "gyro = 0.002\n",
        "simulation.noise.gyro",
        "disagrees with simulation.noise.gyro_density",
        6,
    ),
    (
        "report-section-misspelt",
        BASE + '[report]\nsections = ["audti"]\n',
        "report.sections",
        "unknown section \"audti\"; did you mean 'audit'? (choose from audit, typos, scaling)",
        3,
    ),
    (
        "report-sections-not-a-list",
        BASE + '[report]\nsections = "audit"\n',
        "report.sections",
        'expected a list of section names, got "audit"',
        3,
    ),
]


@pytest.mark.parametrize(
    ("text", "key", "fragment", "line"),
    [case[1:] for case in BAD_FILES],
    ids=[case[0] for case in BAD_FILES],
)
def test_bad_files_name_key_file_and_line(tmp_path, text, key, fragment, line):
    path = _write(tmp_path, text)
    with pytest.raises(DesignError) as caught:
        load_design(path)
    error = caught.value
    assert error.key == key
    assert fragment in error.message
    assert error.source == str(path)
    assert error.line == line
    rendered = str(error)
    assert "\n" not in rendered
    assert rendered.startswith(f"{path}:{line}:" if line else f"{path}:")


def test_missing_file():
    with pytest.raises(DesignError, match="no such design file"):
        load_design("analysis/does-not-exist.toml")


def test_unknown_preset_name():
    with pytest.raises(DesignError, match='unknown preset "nopreset"'):
        load_design("nopreset")


@pytest.mark.parametrize(
    ("override", "fragment"),
    [
        ("observer.k1", "expected dotted.key=value"),
        ("observer..k1=2", "not a dotted key path"),
        ("=3", "not a dotted key path"),
        ("observer.k1=", "missing value"),
        ("observer.k1=ten", 'expected a number, got "ten"'),
        ("observer.k9=1", "unknown key"),
        ("name.first=1", "is not a table"),
    ],
    ids=[
        "no-equals",
        "empty-part",
        "empty-key",
        "empty-value",
        "wrong-type",
        "unknown",
        "not-table",
    ],
)
def test_bad_overrides(override, fragment):
    with pytest.raises(DesignError) as caught:
        load_design("paper", [override])
    assert fragment in str(caught.value)
    assert str(caught.value).startswith("--set")


def test_several_problems_are_listed_together_with_their_lines(tmp_path):
    path = tmp_path / "several.toml"
    path.write_text(
        'name = "several"\npreset = "paper"\n[observer]\nk1 = "ten"\n[controller]\n'
        "alpha = [5, 8, 5]\n[simulation]\nduraton = 10\n[requirements]\n"
        "max_attitude_eror = 1e-3\n",
        encoding="utf-8",
    )
    with pytest.raises(MultipleDesignError) as caught:
        load_design(path)
    found = [(error.key, error.line) for error in caught.value.errors]
    assert found == [
        ("observer.k1", 4),
        ("controller.alpha", 6),
        ("simulation.duraton", 8),
        ("requirements.max_attitude_eror", 10),
    ]
    lines = str(caught.value).splitlines()
    assert len(lines) == 4 and all(line.startswith(f"{path}:") for line in lines)
    assert lines[2].endswith("unknown key; did you mean 'duration'?")
    assert lines[3].endswith("unknown requirement; did you mean 'max_attitude_error'?")


@pytest.mark.parametrize(
    ("override", "suggestion"),
    [
        ("simulation.sample_rte=250", "'sample_rate'"),
        ("vehicle.inertai=[1, 1, 1]", "'inertia'"),
        ("observer.scalng={rho = 2, k2_base = 1}", "'scaling'"),
    ],
    ids=["sample-rate", "inertia", "scaling"],
)
def test_misspelt_key_names_the_closest_one(override, suggestion):
    with pytest.raises(DesignError, match=f"unknown key; did you mean {suggestion}"):
        load_design("paper", [override])


def test_unrelated_unknown_key_has_no_suggestion():
    with pytest.raises(DesignError) as caught:
        load_design("paper", ["simulation.zzz=1"])
    assert caught.value.message == "unknown key"


# --- vehicle.max_torque and the gyro noise density ------------------------------------------


def test_max_torque_is_a_positive_vector_per_axis():
    design = load_design("paper", ["vehicle.max_torque=[0.6, 0.6, 0.15]"])
    assert design.vehicle.max_torque == (0.6, 0.6, 0.15)
    assert load_design("paper", ["vehicle.max_torque=0.5"]).vehicle.max_torque == (0.5,) * 3
    assert load_design("paper").vehicle.max_torque is None
    with pytest.raises(DesignError, match=r"vehicle\.max_torque.*positive"):
        load_design("paper", ["vehicle.max_torque=[0.6, 0.0, 0.15]"])


@pytest.mark.parametrize(
    ("overrides", "period"),
    [
        (["simulation.sample_rate=250.0"], 1 / 250.0),
        (["simulation.step=2e-3"], 2e-3),
    ],
    ids=["sampled-250Hz", "continuous-step"],
)
def test_gyro_density_gives_the_per_sample_deviation(overrides, period):
    # One-sided PSD of white samples of std σ every h s: S₁ = 2σ²h, so σ = D/√(2h).
    design = load_design("paper", [*overrides, "simulation.noise.gyro_density=8.7e-5"])
    noise = design.simulation.noise
    assert noise.gyro_density == 8.7e-5
    assert noise.gyro == pytest.approx(8.7e-5 * math.sqrt(0.5 / period), rel=1e-15)
    # the resolved design reloads as itself (both keys exported, and they agree)
    shown = load_design("paper", [*overrides, f"simulation.noise.gyro={noise.gyro!r}",
                                  "simulation.noise.gyro_density=8.7e-5"])  # fmt: skip
    assert shown.simulation.noise == noise


def test_disagreeing_gyro_std_and_density_are_refused_naming_both_keys():
    with pytest.raises(DesignError) as raised:
        load_design(
            "paper",
            [
                "simulation.sample_rate=250.0",
                "simulation.noise.gyro=0.002",
                "simulation.noise.gyro_density=8.7e-5",
            ],
        )
    message = str(raised.value)
    assert "simulation.noise.gyro:" in message and "simulation.noise.gyro_density" in message
    assert "\n" not in message
    # within 0.1 % they agree (σ from D is 9.7269e-4 rad/s at 250 Hz)
    load_design(
        "paper",
        [
            "simulation.sample_rate=250.0",
            "simulation.noise.gyro=0.000973",
            "simulation.noise.gyro_density=8.7e-5",
        ],
    )


def test_negative_gyro_density_is_refused_under_its_key():
    with pytest.raises(DesignError, match=r"simulation\.noise\.gyro_density.*non-negative"):
        load_design("paper", ["simulation.noise.gyro_density=-1e-4"])


def test_small_quad_states_its_torque_limit_and_gyro_density(repository):
    design = load_design(repository / "analysis" / "small-quad.toml")
    assert design.vehicle.max_torque == (0.6, 0.6, 0.15)
    noise = design.simulation.noise
    # σ = D·√(f_s/2) at 250 Hz agrees with the per-sample σ the file also states
    assert noise.gyro == 0.002
    assert noise.gyro_density * math.sqrt(250.0 / 2) == pytest.approx(0.002, rel=1e-3)


def test_a_density_keeps_its_density_at_another_sample_rate():
    design = load_design(
        "paper", ["simulation.sample_rate=250.0", "simulation.noise.gyro_density=8.7e-5"]
    )
    faster = design.simulation.with_sample_rate(1000.0)
    assert faster.sample_rate == 1000.0 and faster.noise.gyro_density == 8.7e-5
    assert faster.noise.gyro == pytest.approx(8.7e-5 * math.sqrt(500.0), rel=1e-15)
    plain = load_design("paper", ["simulation.step=1e-3", "simulation.noise.gyro=0.002"]).simulation
    assert plain.with_sample_rate(500.0).noise.gyro == 0.002  # a σ per sample is kept as given
