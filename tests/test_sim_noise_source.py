"""Measurement noise of the engines (pidob_design.sim.noise_source): each sample's own stream."""

from __future__ import annotations

import numpy as np
import pytest

from pidob_design.design import load_design
from pidob_design.sim.noise_source import NoiseSource


@pytest.mark.parametrize(
    "rate", [250.0, 1000.0], ids=["250Hz", "1kHz"]
)  # fmt: skip
def test_gyro_noise_from_a_density_has_that_one_sided_psd(rate: float) -> None:
    # Reference: scipy.signal.welch (one-sided, scaling="density") of the gyro noise the engine
    # draws, 2**17 ticks. Its mean level over the open band (0, f_s/2) must be D² within 2 %:
    # ~250 Hann segments × 512 bins average down to ≈ 0.3 % scatter.
    from scipy.signal import welch

    from pidob_design.lti.observer_analysis import design_noise_intensity

    density = 8.7e-5
    design = load_design(
        "paper", [f"simulation.sample_rate={rate!r}", f"simulation.noise.gyro_density={density!r}"]
    )
    source = NoiseSource([11], 0.0, design.simulation.noise.gyro)
    gyro = np.array([source.draw()[1][0, 0] for _ in range(2**17)])
    frequencies, power = welch(gyro, fs=rate, nperseg=1024, scaling="density")
    inside = (frequencies > 0.0) & (frequencies < rate / 2)
    np.testing.assert_allclose(power[inside].mean(), density**2, rtol=0.02)
    # flat: no band of 1/8 of the spectrum departs from D² by more than 10 %
    bands = power[inside][: 8 * (inside.sum() // 8)].reshape(8, -1).mean(axis=1)
    np.testing.assert_allclose(bands, density**2, rtol=0.10)
    # the analysis's intensity is the two-sided W = σ²h = D²/2
    assert design_noise_intensity(design) == pytest.approx(density**2 / 2, rel=1e-12)


@pytest.mark.parametrize("draws", [1, 7, 256, 300], ids=lambda n: f"{n}-draws")
def test_noise_blocks_hold_the_tick_by_tick_draws(draws):
    """Reference: the same seeds drawn tick by tick (``NoiseSource.draw``, one
    ``standard_normal(6)`` per tick and sample), compared to the bit."""
    seeds = [3, 2**62 + 5, 11]
    ticked = NoiseSource(seeds, 0.002, 0.05)
    expected = np.empty((len(seeds), draws, 6))
    for index in range(draws):
        attitude, rate = ticked.draw()
        expected[:, index, 0:3], expected[:, index, 3:6] = attitude, rate
    block = np.empty((len(seeds), draws, 6))
    NoiseSource(seeds, 0.002, 0.05).fill(block)
    np.testing.assert_array_equal(block, expected)
