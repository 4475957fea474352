"""Tiny campaign files for the campaign tests: a 2 × 2 grid of short runs of the paper design.

The runs are the paper scenario shortened to 0.6 s (transient 0.3 s) at a 2 ms step, so a chunk
costs a few hundredths of a second and the real engine can be used everywhere.
"""

from __future__ import annotations

from pathlib import Path

TINY_CAMPAIGN = """\
name = "{name}"
description = "tiny test campaign"
design = "paper"
overrides = ["simulation.duration=0.6", "simulation.transient=0.3", "simulation.step={step}"]

[[axes]]
key = "observer.k1"
values = [8.0, 12.0]

[[axes]]
key = "observer.k2"
values = [80.0, 120.0]

[random]
samples = {samples}
seed = 11
chunk_size = {chunk_size}
streams = "{streams}"
epsilon = [-0.2, 0.2]
{extra_random}
[[metrics]]
name = "max_error_after_transient"
axis = "all"
upper = {limit}

[[metrics]]
name = "rms_error"
axis = "roll"

[[metrics]]
name = "settling_time"
"""


def write_tiny_campaign(
    folder: Path,
    *,
    name: str = "tiny",
    samples: int = 5,
    chunk_size: int = 2,
    streams: str = "common",
    limit: float = 0.355,
    extra_random: str = "",
    filename: str = "tiny.toml",
    step: float = 0.002,
) -> Path:
    """Write the tiny campaign into ``folder`` and return its path (``step``: the runs'
    integration step in s; smaller makes each chunk proportionally longer)."""
    path = folder / filename
    path.write_text(
        TINY_CAMPAIGN.format(
            name=name,
            samples=samples,
            chunk_size=chunk_size,
            streams=streams,
            limit=limit,
            extra_random=extra_random,
            step=repr(step),
        ),
        encoding="utf-8",
    )
    return path


SMALL_QUAD = Path(__file__).resolve().parents[1] / "analysis" / "small-quad.toml"
"""The bundled small quadrotor design (250 Hz sampled loop, 30 ms motor lag, gyro noise)."""

STEP_CAMPAIGN = """\
name = "steps"
description = "cells at different integration steps"
design = "{design}"
overrides = ["simulation.duration=1.5", "simulation.transient=0.5"]

[[axes]]
key = "simulation.step"
values = ["auto", 0.001]

[[axes]]
key = "simulation.tolerance"
values = [{tolerances}]

[random]
samples = 2
seed = 3
chunk_size = 1

[[metrics]]
name = "max_error_after_transient"
upper = 0.3
"""


def write_step_campaign(
    folder: Path,
    *,
    design: Path | str = "small-quad",
    tolerances: tuple[float, ...] = (1e-6, 1e-8),
    filename: str = "steps.toml",
) -> Path:
    """Write a 2 × 2 campaign whose cells run at different integration steps: the automatic
    step (docs/theory.md section 14) at each tolerance, and an explicit 1 ms step; ``design``
    "small-quad" is the bundled analysis/small-quad.toml (250 Hz, its auto step at 1e-6 rad
    limited by sampling)."""
    if design == "small-quad":
        design = SMALL_QUAD
    path = folder / filename
    path.write_text(
        STEP_CAMPAIGN.format(
            design=str(design).replace("\\", "/"),
            tolerances=", ".join(repr(value) for value in tolerances),
        ),
        encoding="utf-8",
    )
    return path
