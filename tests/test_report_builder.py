"""The full report of the paper design, built once for the module and checked as a reader would:
files, a self-contained and escaped HTML page, a PDF whose text holds the numbers of
results.json, reproducibility, and a real browser that loads every image without errors.

The design is the bundled ``paper`` preset with a hostile name, ``<script>alert(1)</script>``,
so that every test also checks that user text stays text.
"""

from __future__ import annotations

import json
import re
import subprocess
from collections.abc import Iterator
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np
import pypdf
import pytest
from PIL import Image
from playwright.sync_api import sync_playwright

from pidob_design.design import load_design
from pidob_design.display import format_number, format_percent
from pidob_design.report import provenance
from pidob_design.report.builder import ReportOutput, Stopwatch, compute_report, draw_figures
from pidob_design.report.sections import available_sections
from tests.conftest import HOSTILE_NAME
from tests.report_pages import check_pages_read_well

pytestmark = pytest.mark.slow

MALICIOUS = HOSTILE_NAME
ESCAPED = "&lt;script&gt;alert(1)&lt;/script&gt;"
CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]
SMALL = ("simulation.duration=1.5", "simulation.transient=1.0", "montecarlo.samples=6")


@dataclass(frozen=True)
class BuiltReport:
    output: ReportOutput
    results: dict[str, Any]
    html: str
    pdf: pypdf.PdfReader
    pdf_text: str


def _normalise(text: str) -> str:
    return re.sub(r"\s+", " ", text.replace("\u00a0", " "))


@pytest.fixture(scope="module")
def report(hostile_paper_report: ReportOutput) -> BuiltReport:
    """The paper design with a hostile name, built once a session (HTML, PDF, results, figures)."""
    output = hostile_paper_report
    folder = output.folder
    results = json.loads((folder / "results.json").read_text(encoding="utf-8"))
    reader = pypdf.PdfReader(folder / f"{output.slug}.pdf")
    text = _normalise("\n".join(page.extract_text() for page in reader.pages))
    return BuiltReport(output, results, (folder / "index.html").read_text("utf-8"), reader, text)


def test_folder_holds_every_output(report: BuiltReport) -> None:
    folder, slug = report.output.folder, report.output.slug
    assert slug == "script-alert-1-script"
    for name in ("index.html", f"{slug}.pdf", "results.json", "explorer.html"):
        assert (folder / name).stat().st_size > 0, name
    svgs = sorted(path.stem for path in (folder / "figures").glob("*.svg"))
    pngs = sorted(path.stem for path in (folder / "figures").glob("*.png"))
    assert svgs == pngs and len(svgs) >= 10
    traces = {path.name for path in (folder / "traces").glob("*.csv")}
    assert {"nominal.csv", "paper-figures.csv", "montecarlo-envelope.csv"} <= traces
    header = (folder / "traces" / "nominal.csv").open(encoding="utf-8").readline()
    assert header.startswith("time,attitude_roll,attitude_pitch,attitude_yaw")
    assert {path.name for path in (folder / "sweeps").glob("*.csv")} == {
        "rho-linear.csv",
        "rho-high-gain.csv",
        "rho-bandwidth.csv",
    }
    assert not [path for path in folder.parent.iterdir() if path.name.startswith(".")]


def test_results_json_is_the_documented_record(report: BuiltReport) -> None:
    results = report.results
    assert results["sections"] == [section.key for section in available_sections()]
    assert results["design"]["name"] == MALICIOUS
    for key in results["sections"]:
        assert isinstance(results[key], dict), key
    text = (report.output.folder / "results.json").read_text(encoding="utf-8")
    assert "NaN" not in text and "Infinity" not in text


def test_html_is_self_contained_and_escapes_the_name(report: BuiltReport) -> None:
    html = report.html
    assert MALICIOUS not in html
    assert ESCAPED in html
    assert "<script" not in html and "<link" not in html
    references = re.findall(r'(?:src|href)="([^"]+)"', html)
    external = [
        ref
        for ref in references
        if not ref.startswith(("data:", "#"))
        and ref not in ("explorer.html", "results.json", f"{report.output.slug}.pdf")
    ]
    assert external == []
    assert re.search(r"url\((?!data:)", html) is None
    # the title block carries the name as text
    assert f'<h1 class="doc-title">{ESCAPED}</h1>' in html


def test_pdf_is_a4_with_page_numbers_and_contents(report: BuiltReport) -> None:
    reader = report.pdf
    pages = len(reader.pages)
    assert pages >= 12
    box = reader.pages[0].mediabox
    assert float(box.width) == pytest.approx(595.28, abs=0.5)  # A4, 210 mm in pt
    assert float(box.height) == pytest.approx(841.89, abs=0.5)
    assert f"Page 1 of {pages}" in report.pdf_text
    # page 1 is the decision summary alone; the contents follow on page 2
    first_page = _normalise(reader.pages[0].extract_text())
    assert "Decision summary" in first_page and "What would change the verdict" in first_page
    assert "contents" not in first_page.lower()
    contents = _normalise(reader.pages[1].extract_text())
    for section in available_sections():
        # the contents list every section with the page it starts on
        assert re.search(rf"{re.escape(section.title)}\W*\.*\s*\d+", contents), section.title
    assert MALICIOUS in report.pdf_text  # printed as text, not interpreted


def _key_numbers(results: dict[str, Any]) -> dict[str, str]:
    observer = results["observer"]["analysis"]["axes"]["roll"]
    bounds = results["bounds"]["axes"]["roll"]
    late = results["verification"]["paper_figures"]["late_error"]
    scaling = results["scaling"]["linear_saturation"]
    requirements = {item["id"]: item for item in results["summary"]["requirements"]}
    return {
        "bandwidth": format_number(observer["bandwidth"]),
        "natural frequency": format_number(observer["wn"]),
        "ramp error": format_number(observer["ramp_error"]),
        "exact bound": format_number(bounds["exact"]),
        "ellipsoid bound": format_number(bounds["ellipsoid"]),
        "lyapunov bound": format_number(bounds["lyapunov"]),
        "lyapunov conservativeness": format_number(bounds["conservativeness"]["lyapunov"], 3),
        "attitude bound": format_number(bounds["attitude_bound"]),
        "late error, no compensation": format_number(late["no_compensation"]["roll"]),
        "late error, composite": format_number(late["nominal"]["roll"]),
        "late error, mismatch": format_number(late["mismatch"]["roll"]),
        "Monte Carlo p95": format_number(
            results["verification"]["montecarlo"]["axes"]["roll"]["max_error_after_transient"][
                "p95"
            ]
        ),
        "linear-law bandwidth limit": format_number(scaling["bandwidth_limit"]),
        "bandwidth margin": format_percent(requirements["min_observer_bandwidth"]["margin"]),
        "audit failures": f"{results['audit']['counts']['fails']} fail",
    }


def test_pdf_text_holds_the_key_numbers_of_results_json(report: BuiltReport) -> None:
    text = report.pdf_text
    missing = {
        name: value
        for name, value in _key_numbers(report.results).items()
        if _normalise(value) not in text
    }
    assert missing == {}
    # long identifiers may wrap: compare without whitespace
    compact = re.sub(r"\s+", "", text)
    assert report.results["provenance"]["design_sha256"] in compact


def test_html_holds_the_same_numbers(report: BuiltReport) -> None:
    html = report.html.replace("\u00a0", " ")
    for name, value in _key_numbers(report.results).items():
        assert value.replace("\u00a0", " ") in html, name


def _small_run(moment: datetime) -> tuple[str, dict[str, bytes]]:
    design = load_design("paper", list(SMALL))
    computed = compute_report(design, Stopwatch("t", None), now=moment, companions=())
    chosen = [s for s in computed.sections if s.key in ("observer", "bounds", "scaling")]
    partial = type(computed)(
        computed.design,
        tuple(chosen),
        computed.outcomes,
        computed.results_text,
        computed.results,
    )
    figures = draw_figures(partial, Stopwatch("t", None))
    return computed.results_text, {key: figure.svg for key, figure in figures.items()}


def test_two_runs_differ_only_in_the_generation_time(monkeypatch: pytest.MonkeyPatch) -> None:
    # the toolbox's own commit is an input: hold it fixed while other work lands in the tree
    monkeypatch.setattr(provenance, "git_commit", lambda: ("0" * 40, False))
    first_text, first_svgs = _small_run(datetime(2024, 1, 1, tzinfo=UTC))
    second_text, second_svgs = _small_run(datetime(2025, 2, 3, 4, 5, 6, tzinfo=UTC))
    first, second = json.loads(first_text), json.loads(second_text)
    assert first["provenance"].pop("generated_at") == "2024-01-01T00:00:00Z"
    assert second["provenance"].pop("generated_at") == "2025-02-03T04:05:06Z"
    assert first == second
    assert first_svgs == second_svgs


@pytest.fixture(scope="module")
def browser_page(report: BuiltReport) -> Iterator[tuple[Any, list[str], list[str]]]:
    """index.html in headless Chromium with every non-file request refused and recorded."""
    errors: list[str] = []
    requests: list[str] = []
    with sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        page = browser.new_page(viewport={"width": 1200, "height": 900})
        page.on("console", lambda message: message.type == "error" and errors.append(message.text))
        page.on("pageerror", lambda error: errors.append(str(error)))

        def refuse(route: Any) -> None:
            if not route.request.url.startswith(("file:", "data:")):
                requests.append(route.request.url)
                route.abort()
            else:
                route.continue_()

        page.route("**/*", refuse)
        page.goto((report.output.folder / "index.html").resolve().as_uri(), wait_until="load")
        page.screenshot(path=str(report.output.folder / "screenshot.png"), full_page=False)
        yield page, errors, requests
        browser.close()


@pytest.mark.browser
def test_browser_loads_without_errors_or_network(browser_page: tuple) -> None:
    _, errors, requests = browser_page
    assert errors == []
    assert requests == []


@pytest.mark.browser
def test_browser_every_image_and_equation_renders(browser_page: tuple) -> None:
    page, _, _ = browser_page
    images = page.eval_on_selector_all(
        "img", "items => items.map(i => [i.alt, i.complete, i.naturalWidth])"
    )
    assert len(images) >= 10
    assert [item for item in images if not (item[1] and item[2] > 0)] == []
    boxes = page.eval_on_selector_all(
        "svg.equation",
        "items => items.map(s => [s.getBoundingClientRect().width, "
        "s.getBoundingClientRect().height])",
    )
    assert len(boxes) >= 20
    assert [box for box in boxes if not (box[0] > 0 and box[1] > 0)] == []


@pytest.mark.browser
def test_browser_every_section_heading_and_anchor(browser_page: tuple, report: BuiltReport) -> None:
    page, _, _ = browser_page
    # the decision page is printed first, before the contents; the other sections are in <main>
    headings = page.eval_on_selector_all(
        "section.report-section > h2", "items => items.map(h => h.textContent)"
    )
    titles = {section.key: section.title for section in available_sections()}
    expected = [
        f"{number} {titles[key]}" for number, key in enumerate(report.results["sections"], start=1)
    ]
    assert [" ".join(text.split()) for text in headings] == expected
    broken = page.eval_on_selector_all(
        "nav.toc a", "links => links.filter(a => !document.getElementById(a.hash.slice(1))).length"
    )
    assert broken == 0
    assert page.title() == f"Design review: {MALICIOUS}"


def test_pages_read_well(report: BuiltReport, tmp_path: Path) -> None:
    """No empty table, no text past the right margin, the decision summary on one page."""
    check_pages_read_well(report.output.folder, report.output.slug, tmp_path)


def test_pdf_pages_render_with_content(report: BuiltReport, tmp_path: Path) -> None:
    """Every PDF page rasterises (pdftoppm, poppler) to a page that carries ink."""
    pdf = report.output.folder / f"{report.output.slug}.pdf"
    subprocess.run(
        ["pdftoppm", "-r", "20", "-png", str(pdf), str(tmp_path / "page")],
        check=True,
        capture_output=True,
        timeout=120,
    )
    pages = sorted(tmp_path.glob("page-*.png"))
    assert len(pages) == len(report.pdf.pages)
    for path in pages:
        grey = np.asarray(Image.open(path).convert("L"))
        inked = int(np.count_nonzero(grey < 240))
        # A4 at 20 dpi is 166 × 234 px; text and figures leave well over 1 % non-white.
        assert inked > 0.01 * grey.size, path.name
