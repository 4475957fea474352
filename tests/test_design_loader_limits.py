"""Design-file limits: nesting, magnitude, counts and seeds, judged before any work."""

from __future__ import annotations

import numpy as np
import pytest

from pidob_design.design import load_design
from pidob_design.design.limits import (
    MAX_MAGNITUDE,
    MAX_NESTING,
    MAX_SEED,
    MAX_STEPS,
    check_run_size,
    describe_integer,
    integration_steps,
)
from pidob_design.design.tables import _nesting_line, check_nesting, read_toml
from pidob_design.errors import DesignError
from pidob_design.sim import simulate_batch

NESTING_CASES = [
    ("arrays-at-limit", "x = " + "[" * MAX_NESTING + "]" * MAX_NESTING, None),
    ("arrays-over-limit", "x = " + "[" * (MAX_NESTING + 1) + "]" * (MAX_NESTING + 1), 1),
    ("brackets-in-basic-string", 'x = "' + "[" * 100 + '"', None),
    ("brackets-in-literal-string", "x = '" + "{" * 100 + "'", None),
    ("escaped-quote-then-brackets", 'x = "a\\"' + "[" * 100 + '"', None),
    ("escaped-backslash-ends-string", 'x = "a\\\\"\ny = ' + "[" * 40, 2),
    ("brackets-in-comment", "# " + "[" * 100 + "\nx = 1", None),
    ("multi-line-string", 'x = """\n' + "[" * 100 + '\n"""\ny = ' + "[" * 40, 4),
    ("multi-line-array", "x = [\n" + "[" * 20 + "\n" + "[" * 20, 3),
    ("header-at-limit", "[" + ".".join(["a"] * MAX_NESTING) + "]", None),
    ("header-over-limit", "y = 1\n[" + ".".join(["a"] * (MAX_NESTING + 1)) + "]", 2),
    ("quoted-dotted-header", '["' + "." * 100 + '"]', None),
    ("dotted-key-over-limit", ".".join(["k"] * (MAX_NESTING + 1)) + " = 1", 1),
    ("float-values-are-not-keys", "x = 1.5\ny = [1.5, 2.5]", None),
]


@pytest.mark.parametrize(
    ("text", "line"),
    [case[1:] for case in NESTING_CASES],
    ids=[case[0] for case in NESTING_CASES],
)
def test_nesting_scan(text: str, line: int | None) -> None:
    assert _nesting_line(text) == line


@pytest.mark.parametrize(
    "text",
    [case[1] for case in NESTING_CASES if case[2] is None and "limit" not in case[0]],
    ids=[case[0] for case in NESTING_CASES if case[2] is None and "limit" not in case[0]],
)
def test_scan_accepts_what_toml_parses(text: str) -> None:
    assert isinstance(read_toml(text, "test"), dict)


def test_check_nesting_is_iterative_and_names_the_key() -> None:
    data: dict = {}
    cursor = data
    for _ in range(50_000):  # far beyond Python's recursion limit
        cursor["deep"] = {}
        cursor = cursor["deep"]
    with pytest.raises(DesignError, match="nested deeper") as caught:
        check_nesting(data, "file.toml")
    assert caught.value.key == "deep.deep.deep…"
    assert caught.value.source == "file.toml"
    check_nesting({"a": [[1.0, 2.0]], "b": {"c": 1}}, "file.toml")


@pytest.mark.parametrize(
    ("value", "expected"),
    [(12, "12"), (2**64 - 1, str(2**64 - 1)), (10**400, "an integer of about 401 digits")],
    ids=["small", "64-bit", "401-digit"],
)
def test_describe_integer(value: int, expected: str) -> None:
    assert describe_integer(value) == expected


@pytest.mark.parametrize(
    ("duration", "step", "rate", "expected"),
    [(10.0, 1e-3, None, 1e4), (10.0, 1e-2, 250.0, 2.5e3), (2.0, 1e-4, 250.0, 2e4)],
    ids=["continuous", "rate-finer-than-step", "step-finer-than-rate"],
)
def test_integration_steps(
    duration: float, step: float, rate: float | None, expected: float
) -> None:
    assert integration_steps(duration, step, rate) == pytest.approx(expected, rel=1e-12)


def test_run_size_at_and_over_the_limit() -> None:
    check_run_size(10.0, 10.0 / MAX_STEPS, None)
    with pytest.raises(DesignError, match="integration steps") as caught:
        check_run_size(10.0, 10.0 / MAX_STEPS / 1.01, None)
    assert caught.value.key == "simulation.step"  # a fine step, not a long run
    with pytest.raises(DesignError, match="integration steps") as caught:
        check_run_size(MAX_STEPS * 1e-3 * 1.01, 1e-3, None)
    assert caught.value.key == "simulation.duration"  # too long even at the default 1 ms


def test_magnitude_limit_is_inclusive() -> None:
    design = load_design("paper", [f"disturbance.envelope_rate={MAX_MAGNITUDE:.17g}"])
    assert design.disturbance.envelope_rate == MAX_MAGNITUDE
    with pytest.raises(DesignError, match="beyond the limit"):
        load_design("paper", [f"disturbance.envelope_rate={MAX_MAGNITUDE * 1.0000001:.17g}"])


@pytest.mark.parametrize("seed", [2**63, 2**100, MAX_SEED], ids=["2^63", "2^100", "2^128-1"])
def test_large_seeds_simulate(seed: int) -> None:
    """Noise seeded beyond int64 draws as numpy.random.default_rng(seed) does."""
    design = load_design(
        "paper",
        [
            f"simulation.seed={seed}",
            "simulation.duration=0.05",
            "simulation.transient=0.02",
            "simulation.step=1e-3",  # continuous-time noise is drawn per step
            "simulation.noise.gyro=1e-3",
        ],
    )
    assert design.simulation.seed == seed
    batch = simulate_batch(design, np.zeros((2, 3)), [seed, 7], record=())
    assert [int(value) for value in batch.noise_seeds] == [seed, 7]
    alone = simulate_batch(design, np.zeros((1, 3)), None, record=())
    again = simulate_batch(design, np.zeros((1, 3)), [seed], record=())
    # Same seed, same noise: the two runs agree to the last bit (numpy default_rng stream).
    np.testing.assert_array_equal(alone.metrics.rms_error, again.metrics.rms_error)
    np.testing.assert_array_equal(batch.metrics.rms_error[:1], alone.metrics.rms_error)


def test_readme_states_every_limit() -> None:
    from pidob_design.design import limits
    from tests.conftest import REPOSITORY

    table = (REPOSITORY / "README.md").read_text(encoding="utf-8").split("### Limits", 1)[1]
    table = table.split("\n\n", 3)[2]
    stated = {
        limits.MAX_FILE_BYTES: "1 MiB",
        limits.MAX_NESTING: "32 levels",
        limits.MAX_MAGNITUDE: "1e100",
        limits.MAX_SEED: "2¹²⁸ − 1",
        limits.MAX_STEPS: f"{limits.MAX_STEPS:,}",
        limits.MAX_SAMPLES: f"{limits.MAX_SAMPLES:,}",
        limits.MAX_SAMPLE_STEPS: f"{limits.MAX_SAMPLE_STEPS:,}",
        limits.MAX_SWEEP_POINTS: f"{limits.MAX_SWEEP_POINTS:,}",
        limits.MAX_CAMPAIGN_CELLS: f"{limits.MAX_CAMPAIGN_CELLS:,}",
        limits.MAX_CAMPAIGN_SAMPLES: f"{limits.MAX_CAMPAIGN_SAMPLES:,}",
        limits.MAX_CAMPAIGN_CHUNKS: f"{limits.MAX_CAMPAIGN_CHUNKS:,}",
    }
    assert limits.MAX_FILE_BYTES == 2**20 and limits.MAX_SEED == 2**128 - 1
    for text in stated.values():
        assert text in table, text
