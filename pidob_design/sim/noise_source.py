"""The measurement noise of a batch: per-sample white noise, each sample from its own generator.

A sample's noise is the consecutive ``standard_normal(6)`` draws of ``default_rng(seed)`` for
its own seed (attitude noise in columns 0–2, gyro noise in 3–5 of each draw), so it does not
depend on the batch the sample runs in. Both engines draw from :class:`NoiseSource`.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

__all__ = ["NoiseSource"]

Array = NDArray[np.float64]


class NoiseSource:
    """Per-sample white noise, each sample from its own generator, drawn in blocks.

    Sample i's draws are the consecutive ``standard_normal(6)`` values of
    ``default_rng(seed_i)`` whatever the block size; the buffer is (block, 6, samples) so that
    each draw is a Fortran-ordered (samples, 6) array like the state blocks.
    """

    def __init__(self, seeds: Sequence[int], attitude_std: float, gyro_std: float) -> None:
        self.generators = [np.random.default_rng(int(seed)) for seed in seeds]
        self.scale = np.array([attitude_std] * 3 + [gyro_std] * 3)[:, None]
        self.block = 256
        self.buffer = np.empty((0, 6, len(self.generators)))
        self.position = 0

    def fill(self, block: Array) -> None:
        """Write the next ``block.shape[1]`` draws of every sample into ``block``.

        ``block`` is C-contiguous, shape (samples, draws, 6): each sample's row of draws is
        one ``standard_normal`` call on its generator, the same values as that many calls of
        :meth:`draw`, times the same σ. Not to be mixed with :meth:`draw` on one source.
        """
        if self.buffer.shape[0]:
            raise RuntimeError("fill: this noise source already draws tick by tick")
        for generator, row in zip(self.generators, block, strict=True):
            generator.standard_normal(out=row)
        block *= self.scale[:, 0]

    def draw(self) -> tuple[Array, Array]:
        if self.position >= self.buffer.shape[0]:
            draws = [item.standard_normal((self.block, 6)) for item in self.generators]
            self.buffer = np.stack(draws, axis=-1) * self.scale
            self.position = 0
        values = self.buffer[self.position].T
        self.position += 1
        return values[:, 0:3], values[:, 3:6]
