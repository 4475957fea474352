"""Documented size limits: every one is checked before work starts, and an input beyond one is
refused with one line that names the key or argument and the limit.

The limits keep a run within the memory and time of a workstation; none of them is close to
what a real design needs (the paper's set-up uses 10,000 steps and 200 samples).
"""

from __future__ import annotations

import math

from pidob_design.errors import DesignError

__all__ = [
    "LARGEST_AUTO_STEP",
    "MAX_CAMPAIGN_CELLS",
    "MAX_CAMPAIGN_CHUNKS",
    "MAX_CAMPAIGN_SAMPLES",
    "MAX_FILE_BYTES",
    "MAX_MAGNITUDE",
    "MAX_NESTING",
    "MAX_SAMPLES",
    "MAX_SAMPLE_STEPS",
    "MAX_SEARCH_STEPS",
    "MAX_SEED",
    "MAX_STEPS",
    "MAX_SWEEP_POINTS",
    "SMALLEST_AUTO_STEP",
    "auto_step_floor",
    "check_campaign_size",
    "check_count",
    "check_run_size",
    "describe_integer",
    "integration_steps",
]

MAX_FILE_BYTES = 1_048_576
"""Largest design or campaign file read, bytes (1 MiB)."""

MAX_NESTING = 32
"""Deepest nesting of arrays, inline tables and tables in a design or campaign file."""

MAX_MAGNITUDE = 1e100
"""Largest magnitude of any number in a design: products of two stay far from overflow."""

MAX_SEED = 2**128 - 1
"""Largest seed: 128 bits of entropy for :class:`numpy.random.SeedSequence`."""

MAX_STEPS = 2_000_000
"""Most integration steps in one run (duration / step): about 1 GB of recorded traces."""

MAX_SAMPLES = 20_000
"""Most samples of one ``pidob montecarlo`` run (its envelopes are held in memory, about
50 kB per sample); a campaign stores its samples on disk and takes more."""

MAX_SAMPLE_STEPS = 2_000_000_000
"""Most samples × steps of one Monte Carlo run (about half an hour on one core)."""

SMALLEST_AUTO_STEP = 1e-6
"""Smallest step the automatic step search tries, s (``simulation.step = "auto"``)."""

MAX_SEARCH_STEPS = 400_000
"""Most integration steps of one run of the automatic step search (ten mismatch cases each,
every point recorded); a design that needs finer steps sets ``simulation.step``."""

LARGEST_AUTO_STEP = 0.05
"""Largest step the automatic search tries in continuous time, s (a tenth of the fastest
transient of the bundled designs)."""

MAX_SWEEP_POINTS = 1_000_000
"""Most ρ points of one sweep."""

MAX_CAMPAIGN_SAMPLES = 100_000_000
"""Most closed-loop runs of one campaign (cells × samples per cell)."""

MAX_CAMPAIGN_CHUNKS = 1_000_000
"""Most chunks of one campaign (each is a task and a file)."""

MAX_CAMPAIGN_CELLS = 10_000
"""Most grid cells of one campaign (each cell's design is built and validated up front)."""


def check_count(key: str, value: int, limit: int, what: str) -> int:
    """Return ``value``, or refuse it under ``key`` when it exceeds ``limit``.

    Parameters
    ----------
    key : str
        Dotted key or argument named in the error.
    value : int
        The count asked for.
    limit : int
        The documented limit.
    what : str
        What is counted, for the message ("samples", "integration steps").

    Raises
    ------
    DesignError
    """
    if value > limit:
        raise DesignError(key, f"{_count(value)} exceeds the limit of {limit:,} {what}")
    return value


def _count(value: int) -> str:
    return describe_integer(value) if value.bit_length() > 64 else f"{value:,}"


def describe_integer(value: int) -> str:
    """``value`` as text, or its size in digits when it is too long to print usefully."""
    if value.bit_length() <= 64:
        return str(value)
    return f"an integer of about {math.floor(value.bit_length() * math.log10(2)) + 1} digits"


def integration_steps(duration: float, step: float, sample_rate: float | None) -> float:
    """Integration steps of one run, duration / min(step, 1/sample_rate) (s / s)."""
    largest = step if sample_rate is None else min(step, 1.0 / sample_rate)
    return duration / largest


def auto_step_floor(duration: float) -> float:
    """Smallest step of the automatic search for a run of ``duration`` s: at least
    :data:`SMALLEST_AUTO_STEP`, and at most :data:`MAX_SEARCH_STEPS` steps per run (within
    :data:`MAX_STEPS`), which bounds the search's time and memory."""
    return max(SMALLEST_AUTO_STEP, duration / MAX_STEPS, duration / MAX_SEARCH_STEPS)


def check_run_size(
    duration: float,
    step: float,
    sample_rate: float | None,
    samples: int | None = None,
    *,
    automatic: bool = False,
) -> None:
    """Refuse a run of more than :data:`MAX_STEPS` steps, or ``samples`` × steps above
    :data:`MAX_SAMPLE_STEPS`, naming ``simulation.duration``, ``simulation.step`` or
    ``montecarlo.samples``.

    The duration is named when it alone is too long for a 1 ms step, or when the step is
    ``"auto"`` (``automatic``; ``step`` is then the largest the search can take).

    Raises
    ------
    DesignError
    """
    steps = integration_steps(duration, step, sample_rate)
    if steps > MAX_STEPS:
        long_alone = automatic or duration / 1e-3 > MAX_STEPS
        key = "simulation.duration" if long_alone else "simulation.step"
        kind = "the largest automatic step" if automatic else "steps"
        raise DesignError(
            key,
            f"{duration:g} s in {kind} of {step:g} s makes {steps:.3g} integration steps, "
            f"beyond the limit of {MAX_STEPS:,}",
        )
    if samples is not None and samples * steps > MAX_SAMPLE_STEPS:
        at = " at the largest automatic step" if automatic else ""
        raise DesignError(
            "montecarlo.samples",
            f"{samples:,} samples × {steps:,.0f} steps{at} exceeds the limit of "
            f"{MAX_SAMPLE_STEPS:,} sample-steps",
        )


def check_campaign_size(cells: int, samples: int, chunk_size: int) -> None:
    """Refuse a campaign beyond :data:`MAX_CAMPAIGN_CELLS`, :data:`MAX_CAMPAIGN_SAMPLES` or
    :data:`MAX_CAMPAIGN_CHUNKS`, naming ``axes``, ``random.samples`` or ``random.chunk_size``.

    Raises
    ------
    DesignError
    """
    check_count("axes", cells, MAX_CAMPAIGN_CELLS, "grid cells")
    if cells * samples > MAX_CAMPAIGN_SAMPLES:
        raise DesignError(
            "random.samples",
            f"{cells:,} cells × {_count(samples)} samples exceeds the limit of "
            f"{MAX_CAMPAIGN_SAMPLES:,} closed-loop runs per campaign",
        )
    chunks = cells * -(-samples // chunk_size)
    if chunks > MAX_CAMPAIGN_CHUNKS:
        raise DesignError(
            "random.chunk_size",
            f"{chunk_size:,} samples per chunk make {chunks:,} chunks, beyond the limit of "
            f"{MAX_CAMPAIGN_CHUNKS:,}; use larger chunks",
        )
