"""The one Monte Carlo sampler: observer mismatch ε, disturbance dispersion and noise seeds.

``pidob montecarlo``, every campaign chunk and the design's "with mismatch" run draw their
random inputs here, so the same root seed gives the same samples everywhere (a one-cell
campaign with seed 3 draws exactly the samples of ``pidob montecarlo --seed 3``).

Randomness is attached to the *sample*, never to a batch, chunk or worker. With root entropy
``seed`` the stream of sample ``j`` is

- ``SeedSequence(seed).spawn(samples)[j]`` (``cell=None``: the Monte Carlo of one design, and a
  campaign's common random numbers, the same in every grid cell);
- ``SeedSequence(seed).spawn(cells)[cell].spawn(samples)[j]`` (a campaign's independent
  streams).

Each factor has its own child of the sample's stream, ``.spawn(4)[factor]`` in the order of
:data:`FACTORS`, so switching one factor on or off leaves the draws of the others unchanged:

- ε: three draws of U(low, high), one per axis (Ĵ = J (I + diag ε), paper eq. 16);
- noise seed: the top 63 bits of one 64-bit word of the child's state (fits int64, Parquet and
  a TOML ``simulation.seed``);
- disturbance scale and bias: three draws of U(low, high) each (d = scale ⊙ d + bias).

Samples ``start … stop − 1`` are built directly from their spawn keys, in O(stop − start): no
batch needs another's state, and cutting the samples differently draws the same numbers.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from pidob_design.errors import UsageError
from pidob_design.sim.disturbances import DisturbanceParameters
from pidob_design.sim.results import read_only

__all__ = ["FACTORS", "MonteCarloSamples", "draw_samples", "sample_seed_sequence"]

Array = NDArray[np.float64]

FACTORS: tuple[str, ...] = ("epsilon", "noise_seed", "disturbance_scale", "disturbance_bias")
"""The random factors, in the order of their child streams."""

_NOISE_SEED_BITS = 63
"""Noise seeds are below 2⁶³: they fit int64, Parquet and a TOML ``simulation.seed``."""


def sample_seed_sequence(
    seed: int, sample: int, *, cell: int | None = None, factor: int | None = None
) -> np.random.SeedSequence:
    """The stream of one sample: spawn child ``sample`` (of cell ``cell`` when given).

    Equal to ``SeedSequence(seed).spawn(n)[sample]`` without a cell and to
    ``SeedSequence(seed).spawn(m)[cell].spawn(n)[sample]`` with one, built directly from the
    spawn key. With ``factor`` it is that stream's child ``factor`` (the factor's position in
    :data:`FACTORS`), equal to ``.spawn(len(FACTORS))[factor]`` of the sample's stream.
    """
    key = (sample,) if cell is None else (cell, sample)
    if factor is not None:
        key = (*key, factor)
    return np.random.SeedSequence(seed, spawn_key=key)


@dataclass(frozen=True)
class MonteCarloSamples:
    """The drawn inputs of samples ``start … stop − 1``.

    Attributes
    ----------
    seed : int
        Root entropy.
    cell : int or None
        Grid cell of independent campaign streams; None for the common streams.
    indices : ndarray of int64, shape (n,)
        Sample indices.
    epsilon : ndarray, shape (n, 3)
        Observer inertia mismatch ε per axis, dimensionless (Ĵ = J (I + diag ε)).
    noise_seeds : ndarray of int64, shape (n,)
        Seed of each run's sensor noise, usable as ``simulation.seed``.
    disturbance_scale : ndarray, shape (n, 3)
        Factor on the disturbance per axis, dimensionless (1 when not dispersed).
    disturbance_bias : ndarray, shape (n, 3)
        Bias added to the disturbance per axis in rad/s² (0 when not dispersed).
    epsilon_interval : tuple of two floats
        The interval ε was drawn from.
    scale_interval, bias_interval : tuple of two floats or None
        The intervals of the dispersion; None when that factor was not dispersed.
    """

    seed: int
    cell: int | None
    indices: NDArray[np.int64]
    epsilon: Array
    noise_seeds: NDArray[np.int64]
    disturbance_scale: Array
    disturbance_bias: Array
    epsilon_interval: tuple[float, float]
    scale_interval: tuple[float, float] | None = None
    bias_interval: tuple[float, float] | None = None

    @property
    def count(self) -> int:
        """Number of samples."""
        return int(self.epsilon.shape[0])

    def disturbance_parameters(self, rows: slice | NDArray | None = None) -> DisturbanceParameters:
        """The disturbance dispersion of all samples, or of ``rows``."""
        rows = slice(None) if rows is None else rows
        return DisturbanceParameters(
            np.array(self.disturbance_scale[rows]), np.array(self.disturbance_bias[rows])
        )


def _interval(value: tuple[float, float] | None, name: str) -> tuple[float, float] | None:
    if value is None:
        return None
    low, high = (float(item) for item in value)
    if not (np.isfinite(low) and np.isfinite(high)) or low > high:
        raise UsageError(f"{name}: expected finite LOW ≤ HIGH, got [{low:g}, {high:g}]")
    return low, high


def _uniform(sequence: np.random.SeedSequence, interval: tuple[float, float]) -> Array:
    low, high = interval
    return np.random.default_rng(sequence).uniform(low, high, size=3)


def draw_samples(
    seed: int,
    start: int,
    stop: int,
    *,
    epsilon: tuple[float, float],
    cell: int | None = None,
    disturbance_scale: tuple[float, float] | None = None,
    disturbance_bias: tuple[float, float] | None = None,
) -> MonteCarloSamples:
    """Draw the random inputs of samples ``start … stop − 1`` from their own streams.

    Parameters
    ----------
    seed : int
        Root entropy (``montecarlo.seed``, a campaign's seed, or ``simulation.seed`` for the
        design's mismatch run).
    start, stop : int
        Sample range, ``0 ≤ start < stop``.
    epsilon : tuple of two floats
        Interval of ε_i ~ U(low, high); low must exceed −1.
    cell : int, optional
        Cell index for a campaign's independent streams; None for the common streams.
    disturbance_scale, disturbance_bias : tuple of two floats, optional
        Intervals of the per-axis disturbance scale (dimensionless) and bias (rad/s²); None
        leaves that factor at its nominal value (scale 1, bias 0), as does a degenerate
        interval (1, 1) or (0, 0).

    Returns
    -------
    MonteCarloSamples

    Examples
    --------
    >>> drawn = draw_samples(3, 0, 4, epsilon=(-0.2, 0.2))
    >>> drawn.epsilon.shape, bool(abs(drawn.epsilon).max() <= 0.2)
    ((4, 3), True)
    >>> bool((draw_samples(3, 2, 4, epsilon=(-0.2, 0.2)).epsilon == drawn.epsilon[2:]).all())
    True
    """
    if not 0 <= start < stop:
        raise UsageError(f"samples: expected 0 ≤ start < stop, got {start} and {stop}")
    epsilon_interval = _interval(epsilon, "epsilon_interval")
    if epsilon_interval[0] <= -1.0:
        raise UsageError("epsilon_interval: ε ≤ −1 makes the observer inertia non-positive")
    scale_interval = _interval(disturbance_scale, "disturbance_scale")
    bias_interval = _interval(disturbance_bias, "disturbance_bias")
    count = stop - start
    noise = np.empty(count, dtype=np.int64)
    columns: dict[str, Array] = {}
    drawn = []
    for name, interval, nominal in (
        ("epsilon", epsilon_interval, 0.0),
        ("disturbance_scale", scale_interval, 1.0),
        ("disturbance_bias", bias_interval, 0.0),
    ):
        if interval is None or interval[0] == interval[1]:
            # low + (high − low)·U is low exactly: the draw is skipped, not changed
            columns[name] = np.full((count, 3), nominal if interval is None else interval[0])
        else:
            columns[name] = np.empty((count, 3))
            drawn.append((FACTORS.index(name), columns[name], interval))
    noise_factor = FACTORS.index("noise_seed")
    for row, sample in enumerate(range(start, stop)):
        for factor, values, interval in drawn:
            stream = sample_seed_sequence(seed, sample, cell=cell, factor=factor)
            values[row] = _uniform(stream, interval)
        stream = sample_seed_sequence(seed, sample, cell=cell, factor=noise_factor)
        state = stream.generate_state(1, np.uint64)[0]
        noise[row] = np.int64(state >> np.uint64(64 - _NOISE_SEED_BITS))
    eps, scale, bias = (
        columns["epsilon"],
        columns["disturbance_scale"],
        columns["disturbance_bias"],
    )
    return MonteCarloSamples(
        seed=int(seed),
        cell=cell,
        indices=read_only(np.arange(start, stop, dtype=np.int64)),
        epsilon=read_only(eps),
        noise_seeds=read_only(noise),
        disturbance_scale=read_only(scale),
        disturbance_bias=read_only(bias),
        epsilon_interval=epsilon_interval,
        scale_interval=scale_interval,
        bias_interval=bias_interval,
    )
