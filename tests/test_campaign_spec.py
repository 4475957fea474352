"""Campaign files: schema, defaults, grid construction and errors that name key, file and line."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pidob_design.campaign.spec import format_toml_value, load_campaign
from pidob_design.design.loader import apply_override
from pidob_design.errors import DesignError
from tests.campaign_support import write_tiny_campaign


def test_tiny_campaign_parses_with_its_values(tmp_path):
    spec = load_campaign(write_tiny_campaign(tmp_path))
    assert spec.name == "tiny"
    assert spec.design_reference == "paper"
    assert spec.shape == (2, 2)
    assert spec.cell_count == 4
    assert spec.random.samples == 5
    assert spec.random.chunk_size == 2
    assert spec.random.epsilon == (-0.2, 0.2)
    assert [metric.column for metric in spec.metrics] == [
        "max_error_after_transient",
        "rms_error.roll",
        "settling_time",
    ]
    assert spec.metrics[0].upper == 0.355
    assert spec.percentiles == (5.0, 50.0, 95.0)


def test_cells_are_c_ordered_and_carry_the_overrides(tmp_path):
    spec = load_campaign(write_tiny_campaign(tmp_path))
    cells = spec.cells()
    assert [cell.position for cell in cells] == [(0, 0), (0, 1), (1, 0), (1, 1)]
    assert cells[2].overrides[-2:] == ("observer.k1=12.0", "observer.k2=80.0")
    # Each cell's design is the paper design with the base and cell overrides applied.
    assert cells[2].design.observer.k1 == (12.0, 12.0, 12.0)
    assert cells[2].design.observer.k2 == (80.0, 80.0, 80.0)
    assert cells[2].design.simulation.duration == 0.6


def test_range_axes_linear_and_log(tmp_path):
    path = write_tiny_campaign(tmp_path)
    text = path.read_text().replace(
        "values = [80.0, 120.0]", 'start = 25.0\nstop = 400.0\ncount = 5\nspacing = "log"'
    )
    text = text.replace("values = [8.0, 12.0]", "start = 5.0\nstop = 20.0\ncount = 4")
    path.write_text(text)
    spec = load_campaign(path)
    np.testing.assert_allclose(spec.axes[0].values, [5.0, 10.0, 15.0, 20.0], rtol=0, atol=1e-12)
    # geometric: ratio (400/25)^(1/4) = 2 exactly
    np.testing.assert_allclose(spec.axes[1].values, [25, 50, 100, 200, 400], rtol=1e-12, atol=0)


def test_overrides_of_campaign_entries(tmp_path):
    spec = load_campaign(
        write_tiny_campaign(tmp_path), ["random.samples=9", 'random.streams="independent"']
    )
    assert spec.random.samples == 9
    assert spec.random.streams == "independent"


def test_rho_times_law_axes_over_any_design_key(tmp_path):
    path = write_tiny_campaign(tmp_path)
    text = path.read_text()
    text = text.replace(
        'key = "observer.k1"\nvalues = [8.0, 12.0]',
        'key = "observer.scaling.rho"\nvalues = [1.0, 2.0]',
    )
    text = text.replace(
        'key = "observer.k2"\nvalues = [80.0, 120.0]',
        'key = "observer.scaling.law"\nvalues = ["linear", "high-gain", "bandwidth"]',
    )
    text = text.replace(
        'overrides = ["',
        'overrides = ["observer.scaling.k1_base=10", "observer.scaling.k2_base=100", "',
    )
    path.write_text(text)
    cells = load_campaign(path).cells()
    by_position = {cell.position: cell.design.observer for cell in cells}
    # rho = 2: linear (paper eq. 5) k = (20, 200); high-gain (20, 400); bandwidth ω = 20:
    # k1 = 2ω = 40, k2 = ω² = 400 (BRIEF §3.4).
    assert by_position[(1, 0)].k1[0] == 20.0 and by_position[(1, 0)].k2[0] == 200.0
    assert by_position[(1, 1)].k1[0] == 20.0 and by_position[(1, 1)].k2[0] == 400.0
    assert by_position[(1, 2)].k1[0] == 40.0 and by_position[(1, 2)].k2[0] == 400.0


@pytest.mark.parametrize(
    "value",
    [0.1, -2.5e-07, 1e300, 5e-324, 0.30000000000000004, 12345678.901234567],
    ids=["tenth", "small", "huge", "subnormal", "inexact-sum", "long"],
)
def test_float_text_round_trips_bit_for_bit_through_set(value):
    # --set reads the value as TOML; repr gives the shortest text that parses back exactly.
    text = format_toml_value([value, -value, value])
    data = apply_override({}, f"mismatch.epsilon={text}")
    assert data["mismatch"]["epsilon"] == [value, -value, value]


def test_toml_values_of_other_types():
    assert format_toml_value("high-gain") == '"high-gain"'
    assert format_toml_value(True) == "true"
    assert format_toml_value({"kind": "step", "value": 1.5}) == '{"kind" = "step", "value" = 1.5}'
    assert format_toml_value(math.inf) == "inf"


def _error(path, overrides=()):
    with pytest.raises(DesignError) as caught:
        load_campaign(path, overrides).cells()
    return caught.value


def _line_of(text: str, fragment: str) -> int:
    return next(number for number, line in enumerate(text.splitlines(), 1) if fragment in line)


@pytest.mark.parametrize(
    ("old", "new", "key", "message", "fragment"),
    [
        ("samples = 5", "samples = 0", "random.samples", "must be at least 1", "samples = 0"),
        (
            'streams = "common"',
            'streams = "shared"',
            "random.streams",
            "expected one of",
            "streams",
        ),
        ("seed = 11", "seed = 11\nwobble = 1", "random.wobble", "unknown key", "wobble"),
        (
            "epsilon = [-0.2, 0.2]",
            "epsilon = [0.2, -0.2]",
            "random.epsilon",
            "min 0.2 > max",
            "epsilon",
        ),
        (
            'name = "max_error_after_transient"',
            'name = "max_error"',
            "metrics[0].name",
            "expected one of",
            'max_error"',
        ),
        ('axis = "roll"', 'axis = "x"', "metrics[1].axis", "expected one of", 'axis = "x"'),
        ("values = [8.0, 12.0]", "values = []", "axes[0].values", "non-empty array", "values = []"),
        ("upper = 0.355", "upper = 0.355\nlower = 0.1", "metrics[0].lower", "only one of", "lower"),
    ],
    ids=["samples", "streams", "unknown", "interval", "metric", "axis", "empty-axis", "two-limits"],
)
def test_errors_name_the_key_the_file_and_the_line(tmp_path, old, new, key, message, fragment):
    path = write_tiny_campaign(tmp_path)
    text = path.read_text().replace(old, new, 1)
    path.write_text(text)
    error = _error(path)
    assert error.key == key
    assert message in error.message
    assert error.source == str(path)
    assert error.line == _line_of(text, fragment)


def test_a_refused_axis_value_names_the_axis_and_its_line(tmp_path):
    path = write_tiny_campaign(tmp_path)
    text = path.read_text().replace("values = [8.0, 12.0]", 'values = [8.0, "ten"]')
    path.write_text(text)
    error = _error(path)
    assert error.key == "axes[0].values"
    assert 'observer.k1 = "ten"' in error.message
    assert "expected a number" in error.message
    assert error.line == _line_of(text, "[[axes]]")


def test_a_requirement_missing_from_the_design_is_refused(tmp_path):
    path = write_tiny_campaign(tmp_path)
    path.write_text(path.read_text().replace("upper = 0.355", 'requirement = "max_settling_time"'))
    error = _error(path)
    assert "max_settling_time" in error.message
    assert "not set" in error.message


def test_an_override_error_names_the_override(tmp_path):
    error = _error(write_tiny_campaign(tmp_path), ["random.samples=-3"])
    assert error.source == "--set random.samples"
    assert "must be at least 1" in error.message


def test_missing_file_and_bad_toml(tmp_path):
    error = _error(tmp_path / "none.toml")
    assert error.message == "no such campaign file"
    path = tmp_path / "bad.toml"
    path.write_text('name = "x"\naxes = [\n')
    error = _error(path)
    assert "invalid TOML" in error.message
    assert error.source == str(path)


def test_fingerprint_follows_designs_and_seeds_not_metrics(tmp_path):
    path = write_tiny_campaign(tmp_path)
    base = load_campaign(path)
    reference = base.fingerprint(base.cells())
    relimited = load_campaign(path, ["report.best_cells=2"])
    assert relimited.fingerprint(relimited.cells()) == reference
    for override in (
        "random.seed=12",
        "random.chunk_size=3",
        'overrides=["simulation.duration=0.5", "simulation.transient=0.3"]',
    ):
        other = load_campaign(path, [override])
        assert other.fingerprint(other.cells()) != reference, override
