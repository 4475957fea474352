"""Campaign files: parsing, defaults, axes and errors that name key, file and line."""

from __future__ import annotations

import numpy as np
import pytest

from pidob_design.campaign.loader import load_campaign
from pidob_design.campaign.runner import plan_campaign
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
    assert error.key == "metrics[0].requirement"
    assert "max_settling_time" in error.message and "not set" in error.message
    assert error.line == _line_of(path.read_text(), "requirement =")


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


def test_bundled_robustness_campaign_is_valid(repository):
    spec = load_campaign(repository / "analysis" / "campaigns" / "robustness.toml")
    plan = plan_campaign(spec)
    assert spec.shape == (10, 10) and spec.random.samples == 100
    assert len(plan.tasks) == 100
    # the paper design (k1 = 10, k2 = 100, docs/theory.md §13) is one of the cells
    designs = [(cell.design.observer.k1[0], cell.design.observer.k2[0]) for cell in plan.cells]
    assert (10.0, 100.0) in designs
    assert spec.metrics[0].limit(plan.cells[0].design) == 5e-3
