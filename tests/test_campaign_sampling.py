"""Per-sample random streams: the SeedSequence.spawn tree, independent of chunking, and the same
sampler as ``pidob montecarlo``."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from pidob_design.campaign import load_campaign, run_campaign
from pidob_design.campaign.sampling import FACTORS, draw_samples, sample_seed_sequence
from pidob_design.design.schema import AXES
from pidob_design.sim.montecarlo import run_montecarlo

SEED = 20240611


def _state(sequence: np.random.SeedSequence) -> np.ndarray:
    return sequence.generate_state(4, np.uint64)


@pytest.mark.parametrize("sample", [0, 3, 99], ids=["first", "middle", "last"])
def test_common_stream_is_the_spawn_child(sample):
    spawned = np.random.SeedSequence(SEED).spawn(100)[sample]
    np.testing.assert_array_equal(_state(sample_seed_sequence(SEED, sample)), _state(spawned))


@pytest.mark.parametrize(("cell", "sample"), [(0, 0), (7, 42)], ids=["origin", "inner"])
def test_independent_stream_is_the_grandchild(cell, sample):
    spawned = np.random.SeedSequence(SEED).spawn(10)[cell].spawn(50)[sample]
    built = sample_seed_sequence(SEED, sample, cell=cell)
    np.testing.assert_array_equal(_state(built), _state(spawned))


def _draws(start, stop, **options):
    return draw_samples(
        SEED,
        start,
        stop,
        epsilon=(-0.2, 0.2),
        disturbance_scale=(0.8, 1.2),
        disturbance_bias=(-0.1, 0.1),
        **options,
    )


@pytest.mark.parametrize(
    "cuts", [(0, 3, 10), (0, 1, 2, 9, 10), (0, 10)], ids=["3+7", "uneven", "one"]
)
def test_any_cut_of_the_samples_draws_the_same_numbers(cuts):
    whole = _draws(0, 10)
    parts = [_draws(a, b) for a, b in itertools.pairwise(cuts)]
    for name in ("indices", "epsilon", "noise_seeds", "disturbance_scale", "disturbance_bias"):
        joined = np.concatenate([getattr(part, name) for part in parts])
        np.testing.assert_array_equal(joined, getattr(whole, name), err_msg=name)


def test_factors_have_their_own_streams():
    with_dispersion = _draws(0, 8)
    without = draw_samples(SEED, 0, 8, epsilon=(-0.2, 0.2))
    np.testing.assert_array_equal(with_dispersion.epsilon, without.epsilon)
    np.testing.assert_array_equal(with_dispersion.noise_seeds, without.noise_seeds)
    assert without.scale_interval is None and without.bias_interval is None
    np.testing.assert_array_equal(without.disturbance_scale, 1.0)
    np.testing.assert_array_equal(without.disturbance_bias, 0.0)
    assert FACTORS[0] == "epsilon"


def test_draws_are_uniform_on_their_intervals_and_seeds_fit_toml():
    draws = _draws(0, 2000)
    for values, (low, high) in (
        (draws.epsilon, (-0.2, 0.2)),
        (draws.disturbance_scale, (0.8, 1.2)),
        (draws.disturbance_bias, (-0.1, 0.1)),
    ):
        assert values.min() >= low and values.max() < high
        # mean of U(a, b) is (a+b)/2 with standard error (b−a)/√12/√6000 ≈ 1.5e-3 (b−a = 0.4)
        np.testing.assert_allclose(values.mean(), (low + high) / 2, rtol=0, atol=0.006)
    assert draws.noise_seeds.min() >= 0
    assert draws.noise_seeds.max() < 2**63
    assert np.unique(draws.noise_seeds).size == draws.noise_seeds.size


def test_common_streams_repeat_across_cells_and_independent_ones_do_not():
    common = draw_samples(SEED, 0, 4, epsilon=(-0.2, 0.2))
    cell_a = draw_samples(SEED, 0, 4, epsilon=(-0.2, 0.2), cell=0)
    cell_b = draw_samples(SEED, 0, 4, epsilon=(-0.2, 0.2), cell=1)
    assert not np.array_equal(cell_a.epsilon, cell_b.epsilon)
    assert not np.array_equal(common.epsilon, cell_a.epsilon)
    np.testing.assert_array_equal(
        draw_samples(SEED, 0, 4, epsilon=(-0.2, 0.2)).epsilon, common.epsilon
    )


ONE_CELL_CAMPAIGN = """\
name = "one-cell"
design = "paper"
overrides = ["simulation.duration=0.6", "simulation.transient=0.3", "simulation.step=0.002",
             "simulation.noise.gyro=0.01"]

[[axes]]
key = "observer.k1"
values = [10.0]

[random]
samples = 5
seed = 3
chunk_size = 2
epsilon = [-0.2, 0.2]
disturbance_scale = [0.8, 1.2]

[[metrics]]
name = "max_error_after_transient"
axis = "all"
"""


def test_montecarlo_and_a_one_cell_campaign_draw_and_compute_the_same_bits(tmp_path):
    # `pidob montecarlo --seed 3` and a one-cell campaign with seed 3 are the same experiment:
    # the same ε, noise seeds and dispersion per sample, hence the same metrics, bit for bit
    # (the campaign in chunks of two samples, the Monte Carlo in batches of three).
    path = tmp_path / "one-cell.toml"
    path.write_text(ONE_CELL_CAMPAIGN, encoding="utf-8")
    spec = load_campaign(path)
    campaign = run_campaign(spec, tmp_path / "out")
    design = spec.cells()[0].design
    montecarlo = run_montecarlo(design, 5, 3, disturbance_scale=(0.8, 1.2), batch_size=3)
    columns = campaign.columns
    np.testing.assert_array_equal(columns["noise_seed"], montecarlo.samples.noise_seeds)
    np.testing.assert_array_equal(columns["diverged"], montecarlo.diverged)
    for axis, name in enumerate(AXES):
        np.testing.assert_array_equal(
            columns[f"epsilon.{name}"], montecarlo.samples.epsilon[:, axis], err_msg=name
        )
        np.testing.assert_array_equal(
            columns[f"disturbance_scale.{name}"], montecarlo.samples.disturbance_scale[:, axis]
        )
        for metric in ("max_error_after_transient", "rms_error", "peak_torque", "settling_time"):
            np.testing.assert_array_equal(
                columns[f"{metric}.{name}"],
                np.asarray(getattr(montecarlo.metrics, metric))[:, axis],
                err_msg=f"{metric}.{name}",
            )
    assert np.unique(columns["epsilon.roll"]).size == 5  # the samples do differ


@pytest.mark.parametrize("factor", range(len(FACTORS)), ids=list(FACTORS))
def test_a_factor_stream_is_the_spawn_child_of_its_sample(factor):
    spawned = sample_seed_sequence(SEED, 7, cell=2).spawn(len(FACTORS))[factor]
    built = sample_seed_sequence(SEED, 7, cell=2, factor=factor)
    np.testing.assert_array_equal(_state(built), _state(spawned))
