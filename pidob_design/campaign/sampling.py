"""Random streams of a campaign: one :class:`numpy.random.SeedSequence` per sample.

Results must not depend on the executor or on the chunking, so randomness is attached to the
*sample*, never to the chunk or the worker. With root entropy ``seed`` the stream of sample
``j`` is

- ``common`` streams: ``SeedSequence(seed).spawn(samples)[j]``, the same in every grid cell
  (common random numbers: two cells see the same ε and noise, so their difference is the
  design's alone, which is what a gain grid compares);
- ``independent`` streams: ``SeedSequence(seed).spawn(cells)[cell].spawn(samples)[j]``.

Each factor then has its own child of the sample's stream (``.spawn(4)[factor]``: ε, noise
seed, disturbance scale, disturbance bias), so that switching one factor on or off leaves the
draws of the others unchanged.

A chunk holds samples ``start … stop − 1`` of one cell and builds exactly those streams, by
their spawn keys, in O(stop − start): no chunk needs another chunk's state, and cutting the
samples differently draws the same numbers.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "FACTORS",
    "SampleDraws",
    "draw_samples",
    "sample_seed_sequence",
]

FACTORS: tuple[str, ...] = ("epsilon", "noise_seed", "disturbance_scale", "disturbance_bias")
"""The random factors, in the order of their child streams."""

_NOISE_SEED_BITS = 63
"""Noise seeds are below 2⁶³: they fit int64, Parquet and a TOML ``simulation.seed``."""


def sample_seed_sequence(
    seed: int, sample: int, *, cell: int | None = None
) -> np.random.SeedSequence:
    """The stream of one sample: spawn child ``sample`` (of cell ``cell`` when given).

    Equal to ``SeedSequence(seed).spawn(n)[sample]`` for common streams and to
    ``SeedSequence(seed).spawn(m)[cell].spawn(n)[sample]`` for independent ones, built
    directly from the spawn key.
    """
    key = (sample,) if cell is None else (cell, sample)
    return np.random.SeedSequence(seed, spawn_key=key)


@dataclass(frozen=True)
class SampleDraws:
    """The random factors of a run of samples.

    Attributes
    ----------
    sample : ndarray of int64, shape (n,)
        Sample indices within the cell.
    epsilon : ndarray, shape (n, 3)
        Inertia mismatch ε per axis, dimensionless (Ĵ = J(I + diag ε)).
    noise_seed : ndarray of int64, shape (n,)
        Seed of each run's sensor noise, usable as ``simulation.seed``.
    disturbance_scale : ndarray, shape (n, 3) or None
        Factor on the disturbance per axis, dimensionless; ``None`` when not dispersed.
    disturbance_bias : ndarray, shape (n, 3) or None
        Bias added to the disturbance per axis in rad/s²; ``None`` when not dispersed.
    """

    sample: NDArray[np.int64]
    epsilon: NDArray[np.float64]
    noise_seed: NDArray[np.int64]
    disturbance_scale: NDArray[np.float64] | None = None
    disturbance_bias: NDArray[np.float64] | None = None


def _uniform(sequence: np.random.SeedSequence, interval: tuple[float, float]) -> NDArray:
    return np.random.default_rng(sequence).uniform(interval[0], interval[1], size=3)


def draw_samples(
    seed: int,
    start: int,
    stop: int,
    *,
    epsilon: tuple[float, float],
    cell: int | None = None,
    disturbance_scale: tuple[float, float] | None = None,
    disturbance_bias: tuple[float, float] | None = None,
) -> SampleDraws:
    """Draw the factors of samples ``start … stop − 1`` from their own streams.

    Parameters
    ----------
    seed : int
        Root entropy of the campaign.
    start, stop : int
        Sample range within the cell.
    epsilon : tuple of two floats
        Interval of ε_i ~ U(low, high).
    cell : int, optional
        Cell index for independent streams; ``None`` for common streams.
    disturbance_scale, disturbance_bias : tuple of two floats, optional
        Intervals of the per-axis disturbance scale (dimensionless) and bias (rad/s²).
    """
    count = stop - start
    eps = np.empty((count, 3))
    noise = np.empty(count, dtype=np.int64)
    scale = np.empty((count, 3)) if disturbance_scale is not None else None
    bias = np.empty((count, 3)) if disturbance_bias is not None else None
    for row, sample in enumerate(range(start, stop)):
        children = sample_seed_sequence(seed, sample, cell=cell).spawn(len(FACTORS))
        eps[row] = _uniform(children[0], epsilon)
        state = children[1].generate_state(1, np.uint64)[0]
        noise[row] = np.int64(state >> np.uint64(64 - _NOISE_SEED_BITS))
        if scale is not None:
            scale[row] = _uniform(children[2], disturbance_scale)
        if bias is not None:
            bias[row] = _uniform(children[3], disturbance_bias)
    return SampleDraws(
        sample=np.arange(start, stop, dtype=np.int64),
        epsilon=eps,
        noise_seed=noise,
        disturbance_scale=scale,
        disturbance_bias=bias,
    )
