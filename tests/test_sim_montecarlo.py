"""Tests of pidob_design.sim.montecarlo: reproducible seeded campaigns, envelopes, worst case."""

from __future__ import annotations

import dataclasses
import io
import json

import numpy as np
import pytest

from pidob_design.design import load_design
from pidob_design.display import format_number
from pidob_design.errors import UsageError
from pidob_design.sim import draw_samples, run_montecarlo, simulate
from pidob_design.sim.disturbances import DisturbanceParameters
from pidob_design.sim.montecarlo import ProgressBar

SHORT = [
    "simulation.duration=3.0",
    "simulation.transient=2.0",
    "simulation.step=1e-3",  # continuous-time noise is drawn per step
    "simulation.noise.gyro=0.005",
]


@pytest.fixture(scope="module")
def design():
    return load_design("paper", SHORT)


@pytest.fixture(scope="module")
def campaign(design):
    return run_montecarlo(design, 12, 7, disturbance_scale=(0.8, 1.2), disturbance_bias=(-0.1, 0.1))


def test_same_seed_same_numbers(design, campaign) -> None:
    again = run_montecarlo(
        design, 12, 7, disturbance_scale=(0.8, 1.2), disturbance_bias=(-0.1, 0.1), batch_size=5
    )
    np.testing.assert_array_equal(again.samples.epsilon, campaign.samples.epsilon)
    np.testing.assert_array_equal(again.samples.noise_seeds, campaign.samples.noise_seeds)
    np.testing.assert_allclose(
        again.metrics.max_error_after_transient,
        campaign.metrics.max_error_after_transient,
        rtol=1e-12,
    )
    assert again.to_dict() == campaign.to_dict()  # batch size changes nothing
    other = run_montecarlo(design, 12, 8)
    assert not np.array_equal(other.samples.epsilon, campaign.samples.epsilon)


def test_draws_are_prefix_stable_and_in_range() -> None:
    small = draw_samples(3, 0, 5, epsilon=(-0.2, 0.2))
    large = draw_samples(3, 0, 50, epsilon=(-0.2, 0.2))
    np.testing.assert_array_equal(small.epsilon, large.epsilon[:5])
    np.testing.assert_array_equal(small.noise_seeds, large.noise_seeds[:5])
    assert np.all(np.abs(large.epsilon) <= 0.2)
    assert len(set(large.noise_seeds.tolist())) == 50
    np.testing.assert_array_equal(large.disturbance_scale, 1.0)


def test_worst_case_reruns_alone(design, campaign) -> None:
    worst = campaign.worst
    late = np.asarray(campaign.metrics.max_error_after_transient)
    np.testing.assert_allclose(worst.max_error_after_transient, late.max(), rtol=1e-15)
    rerun = simulate(
        design,
        epsilon=worst.epsilon,
        noise_seed=worst.noise_seed,
        disturbance_parameters=DisturbanceParameters(
            worst.disturbance_scale[None, :].copy(), worst.disturbance_bias[None, :].copy()
        ),
        baseline=False,
    )
    np.testing.assert_allclose(
        rerun.metrics.max_error_after_transient, late[worst.sample], rtol=1e-10
    )


def test_envelopes_bracket_the_median(campaign) -> None:
    envelope = campaign.attitude_envelope
    assert envelope.shape == (5, campaign.time.size, 3)
    assert np.all(envelope[0] <= envelope[2] + 1e-15) and np.all(envelope[2] <= envelope[4] + 1e-15)
    data = campaign.to_dict()
    assert data["samples"] == 12 and data["diverged_count"] == 0
    assert data["worst_case"]["sample"] == campaign.worst.sample
    assert set(data["axes"]["roll"]["max_error_after_transient"]) == {
        "p0",
        "p5",
        "p50",
        "p95",
        "p100",
    }
    json.dumps(data, allow_nan=False)


def test_diverging_samples_are_counted() -> None:
    design = load_design("paper", [*SHORT, 'controller.law="switching"', "controller.beta=1.0"])
    result = run_montecarlo(design, 3, 1)
    assert result.diverged.all()
    assert result.worst is None
    assert result.to_dict()["diverged_count"] == 3


def test_progress_bar_only_on_a_terminal() -> None:
    quiet = io.StringIO()
    ProgressBar("x", quiet)(0.5)
    assert quiet.getvalue() == ""

    class Terminal(io.StringIO):
        def isatty(self) -> bool:
            return True

    loud = Terminal()
    bar = ProgressBar("montecarlo", loud)
    bar(0.5)
    bar(1.0)
    assert "50%" in loud.getvalue() and loud.getvalue().endswith("\n")


def test_bad_counts() -> None:
    with pytest.raises(UsageError, match="samples"):
        draw_samples(1, 0, 0, epsilon=(-0.2, 0.2))
    with pytest.raises(UsageError, match="epsilon_interval"):
        draw_samples(1, 0, 2, epsilon=(0.3, 0.2))
    with pytest.raises(UsageError, match="samples"):
        run_montecarlo(load_design("paper", SHORT), 0, 1)


def test_montecarlo_tables_for_pandas(campaign) -> None:
    samples = campaign.to_pandas()
    assert samples.shape[0] == 12 and samples.index.name == "sample"
    np.testing.assert_array_equal(samples["epsilon_pitch"], campaign.samples.epsilon[:, 1])
    np.testing.assert_array_equal(samples["noise_seed"], campaign.samples.noise_seeds)
    np.testing.assert_array_equal(
        samples["max_error_after_transient_yaw"], campaign.metrics.max_error_after_transient[:, 2]
    )
    np.testing.assert_array_equal(
        samples["disturbance_bias_roll"], campaign.samples.disturbance_bias[:, 0]
    )
    envelope = campaign.to_pandas("envelope")
    assert envelope.shape == (campaign.time.size, 2 * 3 * len(campaign.percentiles))
    median = campaign.percentiles.index(50.0)
    np.testing.assert_array_equal(
        envelope["attitude_roll_p50"], campaign.attitude_envelope[median, :, 0]
    )
    with pytest.raises(UsageError, match="table: expected 'samples' or 'envelope'"):
        campaign.to_pandas("cells")


def test_montecarlo_html_shows_the_percentiles_and_escapes_the_name(campaign) -> None:
    page = dataclasses.replace(campaign, design_name="<script>x</script>")._repr_html_()
    assert "<script>" not in page and "&lt;script&gt;x&lt;/script&gt;: 12 samples" in page
    assert page.count("<tr>") == 4  # header and one row per axis
    p95 = campaign.metric_percentiles("max_error_after_transient")[
        campaign.percentiles.index(95.0), 1
    ]
    assert f"<td>{format_number(p95, 3)}</td>" in page


@pytest.mark.parametrize("interval", [(1.0, 1.0), (0.0, 0.0), (-0.25, -0.25)], ids=str)
def test_a_degenerate_interval_gives_what_its_draw_would(interval) -> None:
    """Reference: numpy's Generator.uniform(low, low) on the factor's own stream returns low
    exactly, so skipping the draw changes nothing."""
    from pidob_design.sim.sampling import FACTORS, draw_samples, sample_seed_sequence

    drawn = draw_samples(5, 17, 18, epsilon=interval, disturbance_scale=interval,
                         disturbance_bias=interval)  # fmt: skip
    for name in ("epsilon", "disturbance_scale", "disturbance_bias"):
        factor = FACTORS.index(name)
        stream = sample_seed_sequence(5, 17).spawn(len(FACTORS))[factor]
        expected = np.random.default_rng(stream).uniform(interval[0], interval[1], size=3)
        np.testing.assert_array_equal(getattr(drawn, name)[0], expected, err_msg=name)


def test_envelopes_are_numpy_percentiles_over_the_survivors_of_the_batches() -> None:
    """Reference: numpy.percentile over the survivors of the same samples' traces, integrated
    in one simulate_batch call of their own (batches of 7 against one batch of 20)."""
    from pidob_design.sim.engine import simulate_batch

    design = load_design("analysis/small-quad.toml", ["simulation.duration=1.5",
                                                      "simulation.transient=0.5"])  # fmt: skip
    result = run_montecarlo(design, samples=20, seed=4, batch_size=7, record_every=3)
    batch = simulate_batch(design, result.samples.epsilon, result.samples.noise_seeds,
                           result.samples.disturbance_parameters(), record_every=3,
                           record=("attitude", "estimation_error"))  # fmt: skip
    survivors = ~batch.diverged
    np.testing.assert_array_equal(result.diverged, batch.diverged)
    for envelope, trace in (
        (result.attitude_envelope, batch.traces["attitude"]),
        (result.estimation_error_envelope, np.abs(batch.traces["estimation_error"])),
    ):
        expected = np.percentile(trace[survivors], result.percentiles, axis=0)
        np.testing.assert_array_equal(envelope, expected)


def test_percentiles_outside_0_to_100_are_a_usage_error() -> None:
    with pytest.raises(UsageError, match=r"percentiles: expected values in \[0, 100\]"):
        run_montecarlo(load_design("paper"), samples=2, percentiles=(5.0, 101.0))
