"""The report's "Independent plant" section: the rotorpy flight, or the command that adds it."""

from __future__ import annotations

import re
import sys
from pathlib import Path

import numpy as np
import pytest

from pidob_design.design import load_design
from pidob_design.display import format_number
from pidob_design.report.builder import (
    Stopwatch,
    compute_report,
    draw_figures,
    render_sections,
)
from pidob_design.report.context import RenderContext
from pidob_design.report.disk_cache import CACHE_ENVIRONMENT
from pidob_design.report.sections import SECTION_MODULES
from pidob_design.report.sections.independent_plant import SECTION, cached_fly, fly_baseline
from pidob_design.sim.rotorpy_flight import fly
from pidob_design.sim.rotorpy_vehicle import INSTALL_COMMAND

SHORT = ("simulation.duration=2.0", "simulation.transient=1.0")
SMALL_QUAD = Path(__file__).resolve().parents[1] / "analysis" / "small-quad.toml"
"""A design other than the paper's: 250 Hz, motor lag, gyro noise (seeded)."""


def test_section_is_registered_after_the_verification() -> None:
    assert SECTION_MODULES.index("independent_plant") == SECTION_MODULES.index("verification") + 1
    assert SECTION.title == "Independent plant"


def test_without_rotorpy_the_section_names_the_install_command(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setitem(sys.modules, "rotorpy", None)
    computed = compute_report(load_design("paper", SHORT), Stopwatch("t", None), sections=[SECTION])
    reason = computed.results["independent_plant"]["unavailable"]
    assert INSTALL_COMMAND in reason
    (rendered,) = render_sections(computed.sections, computed.results, RenderContext({}))
    assert rendered.title == "Independent plant"
    assert INSTALL_COMMAND in rendered.blocks[0].html


@pytest.mark.slow
def test_section_shows_the_numbers_of_results_json() -> None:
    pytest.importorskip("rotorpy")
    computed = compute_report(load_design("paper", SHORT), Stopwatch("t", None), sections=[SECTION])
    data = computed.results["independent_plant"]
    figures = draw_figures(computed, Stopwatch("t", None))
    assert list(figures) == ["independent-plant-attitude"]
    (rendered,) = render_sections(computed.sections, computed.results, RenderContext(figures))
    (subsection,) = rendered.subsections()
    intro, figure, table = subsection.blocks[:3]
    assert "rotorpy 3." in str(intro.html) and f"Figure {figure.number}" in str(intro.html)
    assert table.rows[0][0].content == "Late attitude error"
    late = table.rows[:3]
    for row, axis in zip(late, ("roll", "pitch", "yaw"), strict=True):
        key = "max_error_after_transient"
        assert row[3].content == format_number(data["flight"]["axes"][axis][key])
        assert row[4].content == format_number(data["toolbox"]["axes"][axis][key])
        assert row[5].content == format_number(data["ratio"][axis][key], 3)
    attachment = SECTION.attachments(
        computed.results, computed.outcomes["independent_plant"].artifacts
    )
    text = attachment["traces/independent-plant-flight.csv"].decode("utf-8")
    assert re.match(r"time,attitude_roll,", text)
    assert len(text.splitlines()) == 1 + 501


@pytest.mark.slow
def test_cached_flight_is_the_flight_array_for_array(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    pytest.importorskip("rotorpy")
    monkeypatch.setenv(CACHE_ENVIRONMENT, str(tmp_path))
    design = load_design(SMALL_QUAD, SHORT)
    flown = fly(design, "composite", baseline=True)
    first = cached_fly(design, "composite", baseline=True)
    again = cached_fly(design, "composite", baseline=True)
    assert len(list((tmp_path / "flights").iterdir())) == 2  # the flight and its baseline
    for item in (first, again):
        assert item.to_dict() == flown.to_dict()
        for name in ("time", "attitude", "torque", "disturbance_estimate", "rotor_speed"):
            np.testing.assert_array_equal(getattr(item, name), getattr(flown, name))
    reseeded = load_design(SMALL_QUAD, [*SHORT, "simulation.seed=8"])
    other = cached_fly(reseeded, "composite", baseline=True)
    assert len(list((tmp_path / "flights").iterdir())) == 4
    assert not np.array_equal(other.rates, flown.rates)  # the seed is part of the key


@pytest.mark.slow
def test_an_observer_edit_flies_anew_and_reads_the_baseline(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """k₁ and ε reach the observer alone: the edited design's baseline is the one kept, and
    its improvement over it is the one a fresh flight of both gives."""
    pytest.importorskip("rotorpy")
    monkeypatch.setenv(CACHE_ENVIRONMENT, str(tmp_path))
    cached_fly(load_design(SMALL_QUAD, SHORT), "composite", baseline=True)
    edited = load_design(SMALL_QUAD, [*SHORT, "observer.k1=12"])
    flight = cached_fly(edited, "composite", baseline=True, epsilon=[0.1, -0.1, 0.05])
    assert len(list((tmp_path / "flights").iterdir())) == 3  # one new flight, no new baseline
    fresh = fly(edited, "composite", baseline=True, epsilon=[0.1, -0.1, 0.05])
    assert flight.to_dict() == fresh.to_dict()
    np.testing.assert_array_equal(flight.metrics.improvement, fresh.metrics.improvement)


@pytest.mark.slow
def test_the_prefetched_baseline_is_the_one_the_flight_reads(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """fly_baseline keeps the baseline under the key fly's own baseline call reads: the flight
    after it adds one entry, its own, and flies no second baseline."""
    pytest.importorskip("rotorpy")
    monkeypatch.setenv(CACHE_ENVIRONMENT, str(tmp_path))
    design = load_design(SMALL_QUAD, SHORT)
    fly_baseline(design)
    assert len(list((tmp_path / "flights").iterdir())) == 1
    flight = cached_fly(design, "composite", baseline=True)
    assert len(list((tmp_path / "flights").iterdir())) == 2
    fresh = fly(design, "composite", baseline=True)
    np.testing.assert_array_equal(flight.metrics.improvement, fresh.metrics.improvement)
