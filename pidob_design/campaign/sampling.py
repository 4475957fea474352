"""Random streams of a campaign: the Monte Carlo sampler of :mod:`pidob_design.sim.sampling`.

A campaign draws its samples with the same function as ``pidob montecarlo``, so a one-cell
campaign with seed ``s`` runs exactly the samples of ``pidob montecarlo --seed s`` and gives the
same per-sample metrics. Results must not depend on the executor or on the chunking, so
randomness is attached to the *sample*, never to the chunk or the worker:

- ``common`` streams (``cell=None``): sample ``j`` has the same ε, noise and dispersion in every
  grid cell (common random numbers: the difference between two cells is the design's alone,
  which is what a gain grid compares);
- ``independent`` streams (``cell=c``): each cell has its own child of the root seed.

A chunk holds samples ``start … stop − 1`` of one cell and builds exactly those streams, by
their spawn keys: no chunk needs another chunk's state.
"""

from __future__ import annotations

from pidob_design.sim.sampling import (
    FACTORS,
    MonteCarloSamples,
    draw_samples,
    sample_seed_sequence,
)

__all__ = ["FACTORS", "MonteCarloSamples", "draw_samples", "sample_seed_sequence"]
