"""Figures kept in the disk cache (pidob_design.report.figure_cache): the bytes a drawing gives,
read back only for the very inputs they were drawn from."""

from __future__ import annotations

import dataclasses
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from pidob_design.design import load_design
from pidob_design.report import builder
from pidob_design.report.builder import Stopwatch, compute_report, draw_figures
from pidob_design.report.disk_cache import CACHE_ENVIRONMENT
from pidob_design.report.figure_cache import (
    FIGURE_CACHE_KIND,
    figure_inputs,
    figure_parts,
    keep_figures,
    kept_figures,
)
from pidob_design.report.figures import Figure, report_style
from pidob_design.report.sections import design_sections

REPOSITORY = Path(__file__).resolve().parents[1]
SHORT = ("simulation.duration=2.0", "simulation.transient=1.0", "montecarlo.samples=8")
DESIGNS = {
    "paper": ("paper", SHORT),
    "small-quad": (str(REPOSITORY / "analysis" / "small-quad.toml"), SHORT),
}
"""The bundled paper design and one that is not the paper's (250 Hz, motor lag, gyro noise)."""


@dataclasses.dataclass(frozen=True)
class _Run:
    values: np.ndarray
    label: str
    elapsed: float


def _sections(design):
    return [item for item in design_sections(design) if item.key != "independent_plant"]


@pytest.fixture(scope="module", params=list(DESIGNS), ids=list(DESIGNS))
def computed(request: pytest.FixtureRequest):
    source, overrides = DESIGNS[request.param]
    design = load_design(source, list(overrides))
    return compute_report(design, Stopwatch("t", None), sections=_sections(design))


@pytest.fixture
def own_cache(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    monkeypatch.setenv(CACHE_ENVIRONMENT, str(tmp_path))
    return tmp_path


def _counting_draws(monkeypatch: pytest.MonkeyPatch) -> list[int]:
    """Record how many sections each call of draw_tasks is given to draw."""
    counts: list[int] = []
    real = builder.draw_tasks

    def counted(tasks, workers=1):
        counts.append(len(tasks))
        return real(tasks, workers)

    monkeypatch.setattr(builder, "draw_tasks", counted)
    return counts


def _drawings(figures: dict[str, Figure]) -> dict[str, tuple[bytes, bytes]]:
    return {key: (figure.svg, figure.png) for key, figure in figures.items()}


@pytest.mark.slow
def test_figures_read_back_are_the_bytes_drawn(
    computed, own_cache: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    counts = _counting_draws(monkeypatch)
    drawn = draw_figures(computed, Stopwatch("t", None))
    kept = draw_figures(computed, Stopwatch("t", None))
    sections = sum(1 for item in computed.sections if item.figures is not None)
    assert counts == [sections, 0]  # the second build draws nothing
    assert len(list((own_cache / FIGURE_CACHE_KIND).glob("*.pickle"))) == sections
    assert list(kept) == list(drawn)
    assert _drawings(kept) == _drawings(drawn)
    assert [(item.caption, item.alt, item.width_percent) for item in kept.values()] == [
        (item.caption, item.alt, item.width_percent) for item in drawn.values()
    ]


@pytest.mark.slow
def test_an_edited_result_draws_again(
    computed, own_cache: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    draw_figures(computed, Stopwatch("t", None))
    results = json.loads(computed.results_text)
    results["observer"]["analysis"]["axes"]["roll"]["poles"][0][0] *= 1.5
    edited = dataclasses.replace(computed, results=results)
    counts = _counting_draws(monkeypatch)
    draw_figures(edited, Stopwatch("t", None))
    sections = sum(1 for item in computed.sections if item.figures is not None)
    assert counts == [sections]  # any figure may read any result: all are drawn again


def test_the_figures_are_not_given_the_provenance(computed) -> None:
    seen = figure_inputs(computed.results)
    assert "provenance" in computed.results and "provenance" not in seen
    assert set(seen) == set(computed.results) - {"provenance"}


@pytest.mark.parametrize(
    ("change", "same"),
    [
        pytest.param({"elapsed": 9.0}, True, id="timing-left-out"),
        pytest.param({"label": "other"}, False, id="text-counts"),
        pytest.param({"values": np.array([1.0, 2.0, 3.0 + 1e-15])}, False, id="last-bit-counts"),
    ],
)
def test_fingerprint_sees_values_not_timings(change: dict, same: bool) -> None:
    run = _Run(np.array([1.0, 2.0, 3.0]), "run", 1.0)
    first = figure_parts("s", {}, run)
    second = figure_parts("s", {}, dataclasses.replace(run, **change))
    assert first is not None and second is not None
    assert (first == second) is same


def test_fingerprint_ignores_array_flags_and_sharing() -> None:
    values = np.linspace(0.0, 1.0, 7)
    frozen = values.copy()
    frozen.flags.writeable = False
    shared = figure_parts("s", {}, [values, values])
    apart = figure_parts("s", {}, [frozen, np.asfortranarray(values)])
    assert shared == apart


def test_a_users_matplotlib_setting_draws_again() -> None:
    """A setting the report's style leaves to the user (a matplotlibrc) is part of the key."""
    import matplotlib

    before = figure_parts("s", {}, None)
    with matplotlib.rc_context({"lines.dash_capstyle": "round"}):
        changed = figure_parts("s", {}, None)
    assert before != changed and figure_parts("s", {}, None) == before


def test_unpicklable_artifacts_are_drawn_and_not_kept(own_cache: Path) -> None:
    assert figure_parts("s", {}, lambda: None) is None
    keep_figures(None, [])
    assert kept_figures(None) is None
    assert not (own_cache / FIGURE_CACHE_KIND).exists()


def test_a_damaged_entry_is_drawn_again(own_cache: Path) -> None:
    parts = figure_parts("s", {"a": 1}, None)
    figure = Figure("k", "caption", "alt", b"<svg/>", b"\x89PNG")
    keep_figures(parts, [figure])
    assert kept_figures(parts) == [figure]
    (entry,) = (own_cache / FIGURE_CACHE_KIND).glob("*.pickle")
    entry.write_bytes(entry.read_bytes()[:-7])
    assert kept_figures(parts) is None


def test_the_montecarlo_timing_is_not_drawn(computed) -> None:
    """The fingerprint may leave out the timings only because no figure draws them."""
    verification = next(item for item in computed.sections if item.key == "verification")
    artifacts = computed.outcomes["verification"].artifacts
    retimed = dataclasses.replace(
        artifacts,
        montecarlo=dataclasses.replace(artifacts.montecarlo, elapsed=123.0),
        envelope=dataclasses.replace(artifacts.envelope, elapsed=456.0),
    )
    seen = figure_inputs(computed.results)
    with report_style():
        first = [item.svg for item in verification.figures(seen, artifacts)]
        second = [item.svg for item in verification.figures(seen, retimed)]
    assert first == second


FINGERPRINT = """
import sys
from pidob_design.design import load_design
from pidob_design.report.builder import Stopwatch, compute_report
from pidob_design.report.disk_cache import cache_key
from pidob_design.report.figure_cache import figure_inputs, figure_parts
from pidob_design.report.sections import design_sections
design = load_design("paper", sys.argv[1:])
sections = [item for item in design_sections(design) if item.key != "independent_plant"]
computed = compute_report(design, Stopwatch("t", None), sections=sections)
seen = figure_inputs(computed.results)
for item in computed.sections:
    if item.figures is not None:
        parts = figure_parts(item.key, seen, computed.outcomes[item.key].artifacts)
        print(item.key, cache_key(parts))
"""


@pytest.mark.slow
def test_keys_agree_across_processes_and_hash_seeds() -> None:
    """Two processes, each with its own string hashing, find the same entries."""

    def keys(seed: str) -> str:
        environment = {"PYTHONHASHSEED": seed, CACHE_ENVIRONMENT: ""}
        finished = subprocess.run(
            [sys.executable, "-c", FINGERPRINT, *SHORT],
            capture_output=True,
            text=True,
            check=True,
            env={**os.environ, **environment},
        )
        return finished.stdout

    first, second = keys("1"), keys("2")
    assert first.count("\n") >= 4
    assert first == second
