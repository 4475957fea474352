"""The campaign report: files, sections, heatmaps, numbers in the PDF, escaped user text."""

from __future__ import annotations

import io
import json
from datetime import UTC, datetime

import numpy as np
import pytest
from pypdf import PdfReader

from pidob_design.campaign import load_campaign, run_campaign
from pidob_design.campaign.aggregate import RunStatistics, aggregate_campaign
from pidob_design.campaign.report import campaign_figures, write_campaign_report
from pidob_design.design.schema import AXES
from pidob_design.display import format_number
from tests.campaign_support import write_step_campaign, write_tiny_campaign

MOMENT = datetime(2024, 6, 11, 12, 0, tzinfo=UTC)


@pytest.fixture(scope="module")
def result(tmp_path_factory):
    folder = tmp_path_factory.mktemp("report")
    spec = load_campaign(write_tiny_campaign(folder, samples=3, chunk_size=3))
    return run_campaign(spec, folder / "out")


@pytest.fixture(scope="module")
def report(result, tmp_path_factory):
    folder = tmp_path_factory.mktemp("written") / "report"
    files = write_campaign_report(result, folder, now=MOMENT)
    return folder, files


def test_report_files(report, result):
    folder, files = report
    assert {"index.html", "results.json", "tiny.pdf"} <= set(files)
    figures = {name for name in files if name.startswith("figures/")}
    # pass rate + one worst-case heatmap per metric, as SVG and PNG
    assert len(figures) == 2 * (1 + len(result.metrics))
    assert json.loads((folder / "results.json").read_text()) == json.loads(
        json.dumps(result.to_dict())
    )


def test_html_has_every_section_and_inline_figures(report):
    folder, _ = report
    html = (folder / "index.html").read_text()
    for title in (
        "Summary",
        "Pass rate and worst case over the grid",
        "Best cells",
        "Replay commands",
        "Campaign definition and provenance",
    ):
        assert title in html, title
    assert html.count('src="data:image/svg+xml;base64,') == 4
    assert "http://" not in html.split("<style>")[0]


def test_pdf_text_holds_the_numbers_of_results_json(report):
    folder, _ = report
    data = json.loads((folder / "results.json").read_text())
    reader = PdfReader(io.BytesIO((folder / "tiny.pdf").read_bytes()))
    text = " ".join(page.extract_text() for page in reader.pages).replace("\n", " ")
    best = data["best_cells"][0]
    worst = data["metrics"][0]["cells"][best]["worst"]
    assert format_number(worst) in text
    assert data["fingerprint"] in text.replace(" ", "")
    assert "pidob simulate paper" in text
    assert "Campaign report" in text


def test_user_text_is_escaped(result, tmp_path):
    hostile = "<script>alert('x')</script>"
    spec = load_campaign(
        write_tiny_campaign(tmp_path, samples=3, chunk_size=3),
        [f'name="{hostile}"', 'description="<img src=x onerror=alert(1)>"'],
    )
    patched = aggregate_campaign(
        spec, spec.cells(), result.fingerprint, result.columns, result.statistics
    )
    files = write_campaign_report(patched, tmp_path / "report", pdf=False, now=MOMENT)
    html = (tmp_path / "report" / "index.html").read_text()
    assert "index.html" in files
    assert "<script>alert" not in html and "<img src=x" not in html
    assert "&lt;script&gt;" in html


def _synthetic(tmp_path, axes_text: str, cells: int, samples: int = 3):
    path = write_tiny_campaign(tmp_path, samples=samples, chunk_size=samples)
    text = path.read_text()
    start = text.index("[[axes]]")
    end = text.index("[random]")
    path.write_text(text[:start] + axes_text + "\n" + text[end:])
    spec = load_campaign(path)
    rng = np.random.default_rng(8)
    count = cells * samples
    columns = {
        "cell": np.repeat(np.arange(cells), samples),
        "sample": np.tile(np.arange(samples), cells),
        "noise_seed": rng.integers(0, 2**62, count),
        "diverged": np.zeros(count, dtype=bool),
    }
    for axis in AXES:
        columns[f"epsilon.{axis}"] = rng.uniform(-0.2, 0.2, count)
        for name in ("max_error_after_transient", "rms_error", "settling_time"):
            columns[f"{name}.{axis}"] = rng.uniform(0.3, 0.4, count)
    columns["settling_time.roll"][0] = np.nan
    statistics = RunStatistics("local", 1, cells, cells, 0, 1.0, 1.0)
    return aggregate_campaign(spec, spec.cells(), "fp", columns, statistics)


@pytest.mark.parametrize(
    ("axes_text", "cells"),
    [
        ('[[axes]]\nkey = "observer.k1"\nvalues = [6.0, 8.0, 10.0]\n', 3),
        (
            '[[axes]]\nkey = "observer.k1"\nvalues = [8.0, 10.0]\n'
            '[[axes]]\nkey = "observer.k2"\nvalues = [80.0, 100.0]\n'
            '[[axes]]\nkey = "controller.alpha"\n'
            "values = [[5.0, 8.0, 5.0, 8.0, 4.0, 6.0], [4.0, 8.0, 4.0, 8.0, 4.0, 6.0]]\n",
            8,
        ),
    ],
    ids=["one-axis", "three-axes"],
)
def test_heatmaps_for_one_and_three_axes(tmp_path, axes_text, cells):
    figures = campaign_figures(_synthetic(tmp_path, axes_text, cells))
    assert set(figures) == {"pass-rate", "worst-0", "worst-1", "worst-2"}
    for figure in figures.values():
        assert figure.svg.startswith(b"<?xml") and figure.png.startswith(b"\x89PNG")


def _text(html: str) -> str:
    """The page's visible text, tags dropped and spaces (no-break ones too) collapsed."""
    import html as markup
    import re

    body = re.sub(r"<(style|svg)\b.*?</\1>", " ", html, flags=re.S)
    return " ".join(markup.unescape(re.sub(r"<[^>]+>", " ", body)).replace("\u00a0", " ").split())


def test_a_step_shared_by_every_cell_is_stated_once(report):
    folder, _ = report
    text = _text((folder / "index.html").read_text())
    # the tiny campaign gives simulation.step = 0.002 to every cell
    assert "All 4 cells run at one integration step 0.002 s (explicit: simulation.step" in text
    assert "Step (s)" not in text  # no per-cell column when the step does not vary
    # the summary, and the replay of each cell (all 4 rank among the 5 best)
    assert text.count("integration step 0.002 s (explicit") == 1 + 4


def test_steps_that_differ_are_shown_per_cell(tmp_path):
    result = run_campaign(load_campaign(write_step_campaign(tmp_path)), tmp_path / "out")
    write_campaign_report(result, tmp_path / "report", pdf=False, now=MOMENT)
    text = _text((tmp_path / "report" / "index.html").read_text())
    data = result.to_dict()
    # the explicit 1 ms cells share one row whatever their tolerance: 3 distinct steps
    assert "Integration step of the cells: 3 steps over 4 cells." in text
    auto = data["cells"][0]["step"]  # small-quad at 1e-6 rad: 1/250 s, set by sampling
    assert auto["step"] == 0.004
    error = format_number(auto["estimated_error"], 2).replace("\u00a0", " ")
    assert f"0.004 auto {error} rad 1 × 10⁻⁶ rad {auto['limited_by']} 0 " in text
    assert "0.001 explicit — not used simulation.step given in the design 2, 3 " in text
    # the best-cells table gains a step column, one entry per ranked cell
    assert "Step (s)" in text
    best = data["best_cells"][0]
    step = data["cells"][best]["step"]["step"]
    assert f"integration step {format_number(step, 6)} s" in text
