"""The campaign schema: grid cells and their overrides, TOML value text, the fingerprint."""

from __future__ import annotations

import math

import pytest

from pidob_design.campaign.loader import load_campaign
from pidob_design.campaign.spec import format_toml_value
from pidob_design.design.loader import apply_override
from tests.campaign_support import write_tiny_campaign


def test_cells_are_c_ordered_and_carry_the_overrides(tmp_path):
    spec = load_campaign(write_tiny_campaign(tmp_path))
    cells = spec.cells()
    assert [cell.position for cell in cells] == [(0, 0), (0, 1), (1, 0), (1, 1)]
    assert cells[2].overrides[-2:] == ("observer.k1=12.0", "observer.k2=80.0")
    # Each cell's design is the paper design with the base and cell overrides applied.
    assert cells[2].design.observer.k1 == (12.0, 12.0, 12.0)
    assert cells[2].design.observer.k2 == (80.0, 80.0, 80.0)
    assert cells[2].design.simulation.duration == 0.6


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
    # k1 = 2ω = 40, k2 = ω² = 400 (docs/theory.md §6).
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
