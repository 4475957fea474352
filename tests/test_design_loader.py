"""Design loading: the paper preset, overrides, and every kind of bad input."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from pidob_design.design import available_presets, load_design
from pidob_design.errors import DesignError

# Reference values: the paper, section IV.C and Table I (BRIEF §3.9).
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
    # High-gain law: k1 = ρ k1⁰, k2 = ρ² k2⁰ (BRIEF §3.4) with ρ = 3, k1⁰ = 10, k2⁰ = 100.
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
    ("missing-name", "[vehicle]\ninertia = 1\n", "name", "required", None),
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
