"""Per-cell statistics on synthetic sample columns, checked against direct numpy computations."""

from __future__ import annotations

import json
import shlex

import numpy as np
import pytest

from pidob_design.campaign.aggregate import RunStatistics, aggregate_campaign
from pidob_design.campaign.loader import load_campaign
from pidob_design.campaign.steps import group_steps
from pidob_design.design import load_design
from pidob_design.design.schema import AXES
from pidob_design.errors import UsageError
from tests.campaign_support import write_tiny_campaign

SAMPLES = 7
STATISTICS = RunStatistics("local", 1, 8, 8, 0, 1.0, 10.0)


@pytest.fixture
def campaign(tmp_path):
    spec = load_campaign(write_tiny_campaign(tmp_path, samples=SAMPLES))
    return spec, spec.cells()


def _columns(cells: int, seed: int = 3) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(seed)
    count = cells * SAMPLES
    columns = {
        "cell": np.repeat(np.arange(cells), SAMPLES),
        "sample": np.tile(np.arange(SAMPLES), cells),
        "noise_seed": rng.integers(0, 2**62, count),
        "diverged": np.zeros(count, dtype=bool),
        "diverged_at": np.full(count, np.nan),
    }
    for axis in AXES:
        columns[f"epsilon.{axis}"] = rng.uniform(-0.2, 0.2, count)
        columns[f"max_error_after_transient.{axis}"] = rng.uniform(0.1, 0.4, count)
        columns[f"rms_error.{axis}"] = rng.uniform(0.0, 1.0, count)
        columns[f"settling_time.{axis}"] = rng.uniform(0.1, 0.5, count)
    return columns


def test_percentiles_worst_and_pass_rate_match_numpy(campaign):
    spec, cells = campaign
    columns = _columns(len(cells))
    result = aggregate_campaign(spec, cells, "fp", columns, STATISTICS)
    late = np.stack([columns[f"max_error_after_transient.{a}"] for a in AXES], -1).max(-1)
    late = late.reshape(len(cells), SAMPLES)
    summary = result.metrics[0]
    np.testing.assert_array_equal(summary.values, late)
    np.testing.assert_allclose(
        summary.percentiles, np.percentile(late, [5, 50, 95], axis=1).T, rtol=1e-15, atol=0
    )
    np.testing.assert_array_equal(summary.worst, late.max(axis=1))
    np.testing.assert_array_equal(summary.worst_sample, late.argmax(axis=1))
    np.testing.assert_allclose(summary.pass_rate, (late <= 0.355).mean(axis=1), rtol=0, atol=0)
    np.testing.assert_allclose(result.pass_rate, (late <= 0.355).mean(axis=1), rtol=0, atol=0)
    # rms_error.roll: one axis, no limit
    roll = columns["rms_error.roll"].reshape(len(cells), SAMPLES)
    np.testing.assert_array_equal(result.metrics[1].worst, roll.max(axis=1))
    assert result.metrics[1].pass_rate is None


def test_nan_and_divergence_count_as_the_worst_and_fail(campaign):
    spec, cells = campaign
    columns = _columns(len(cells))
    row = 2 * SAMPLES + 4
    columns["diverged"][row] = True
    for axis in AXES:
        columns[f"max_error_after_transient.{axis}"][row] = np.nan
    columns["settling_time.pitch"][SAMPLES + 1] = np.nan
    result = aggregate_campaign(spec, cells, "fp", columns, STATISTICS)
    late = result.metrics[0]
    assert late.worst[2] == np.inf and late.worst_sample[2] == 4
    assert result.diverged.tolist() == [0, 0, 1, 0]
    assert result.metrics[2].worst[1] == np.inf
    # percentiles stay defined: the 95th lies between two finite samples or at +inf
    assert not np.isnan(late.percentiles).any()
    data = json.loads(json.dumps(result.to_dict(), allow_nan=False))
    assert data["metrics"][0]["cells"][2]["worst"] is None
    assert data["cells"][2]["diverged"] == 1
    within = result.metrics[0].values[2] <= 0.355
    assert result.pass_rate[2] == pytest.approx(within.mean(), abs=0)


def test_best_cells_rank_by_pass_rate_then_worst_case(campaign):
    spec, cells = campaign
    columns = _columns(len(cells))
    result = aggregate_campaign(spec, cells, "fp", columns, STATISTICS)
    order = result.best_cells(4)
    keys = [(-result.pass_rate[c], result.metrics[0].worst[c]) for c in order]
    assert keys == sorted(keys)
    assert sorted(order) == [0, 1, 2, 3]


def test_replay_command_rebuilds_the_sample_exactly(campaign):
    spec, cells = campaign
    result = aggregate_campaign(spec, cells, "fp", _columns(len(cells)), STATISTICS)
    record = result.metrics[0].worst_records[3]
    arguments = shlex.split(record.replay)
    assert arguments[:3] == ["pidob", "simulate", "paper"]
    overrides = [arguments[i + 1] for i, item in enumerate(arguments) if item == "--set"]
    design = load_design("paper", overrides)
    assert design.observer.k1 == (12.0, 12.0, 12.0) and design.observer.k2 == (120.0,) * 3
    at = arguments.index("--epsilon")
    epsilon = [float(text) for text in arguments[at + 1 : at + 4]]
    seed = int(arguments[arguments.index("--noise-seed") + 1])
    row = 3 * SAMPLES + record.sample
    columns = result.columns
    assert epsilon == [columns[f"epsilon.{a}"][row] for a in AXES]
    assert seed == columns["noise_seed"][row]
    assert record.replay_exact


def test_columns_that_do_not_cover_the_grid_are_refused(campaign):
    spec, cells = campaign
    columns = _columns(len(cells))
    columns["sample"] = columns["sample"].copy()
    columns["sample"][3] = 2
    with pytest.raises(UsageError, match="exactly once"):
        aggregate_campaign(spec, cells, "fp", columns, STATISTICS)


def test_a_lower_limit_takes_the_smallest_value_as_the_worst(tmp_path):
    path = write_tiny_campaign(tmp_path, samples=SAMPLES)
    path.write_text(path.read_text().replace("upper = 0.355", "lower = 0.2"))
    spec = load_campaign(path)
    cells = spec.cells()
    columns = _columns(len(cells))
    summary = aggregate_campaign(spec, cells, "fp", columns, STATISTICS).metrics[0]
    late = np.stack([columns[f"max_error_after_transient.{a}"] for a in AXES], -1).min(-1)
    late = late.reshape(len(cells), SAMPLES)
    assert not summary.metric.lower_is_better
    np.testing.assert_array_equal(summary.worst, late.min(axis=1))
    np.testing.assert_array_equal(summary.worst_sample, late.argmin(axis=1))
    np.testing.assert_allclose(summary.pass_rate, (late >= 0.2).mean(axis=1), rtol=0, atol=0)


def test_each_cells_step_is_in_the_json_and_grouped(campaign):
    spec, cells = campaign
    auto = {
        "step": 0.004,
        "source": "auto",
        "tolerance": 1e-6,
        "estimated_error": 1.4e-7,
        "limited_by": "sampling",
    }
    explicit = {
        "step": 0.001,
        "source": "explicit",
        "tolerance": 1e-6,
        "estimated_error": None,
        "limited_by": "simulation.step given in the design",
    }
    steps = [auto, explicit, auto, {**explicit, "tolerance": 1e-8}]
    result = aggregate_campaign(spec, cells, "fp", _columns(len(cells)), STATISTICS, steps=steps)
    assert [cell["step"] for cell in result.to_dict()["cells"]] == steps
    assert result.step_groups() == group_steps(steps)
    assert [group.cells for group in result.step_groups()] == [(0, 2), (1, 3)]
    assert "step 0.004 s (auto" in result._repr_html_()
    with pytest.raises(ValueError, match="steps: 3 entries for 4 cells"):
        aggregate_campaign(spec, cells, "fp", _columns(len(cells)), STATISTICS, steps=steps[:3])


def test_without_a_plan_the_step_is_not_recorded(campaign):
    spec, cells = campaign
    result = aggregate_campaign(spec, cells, "fp", _columns(len(cells)), STATISTICS)
    assert all(cell["step"] is None for cell in result.to_dict()["cells"])
    assert result.step_groups() == ()
