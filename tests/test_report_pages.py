"""The report of a design of one's own reads well page by page: the small quadrotor of
``analysis/small-quad.toml`` (30 ms motor lag, 250 Hz sampling, gyro noise).

Built once for the module (Monte Carlo shortened to 40 samples), rasterised with pdftoppm and
checked as tests.report_pages describes: no empty table, no ink past the right margin, the
decision summary alone on page 1. The paper preset's report gets the same checks in
test_report_builder.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from pidob_design.design import load_design
from pidob_design.report import build_report
from tests.conftest import REPOSITORY
from tests.report_pages import check_pages_read_well

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    design = load_design(
        str(REPOSITORY / "analysis" / "small-quad.toml"), ["montecarlo.samples=40"]
    )
    return build_report(design, tmp_path_factory.mktemp("reports")).folder


def test_small_quad_report_reads_well_page_by_page(folder: Path, tmp_path: Path) -> None:
    check_pages_read_well(folder, "small-quad", tmp_path)


def test_small_quad_report_leaves_the_paper_sections_out_and_says_so(folder: Path) -> None:
    results = json.loads((folder / "results.json").read_text(encoding="utf-8"))
    assert "audit" not in results["sections"] and "scaling" not in results["sections"]
    assert results["sections"][0] == "decision"
    html = (folder / "index.html").read_text(encoding="utf-8")
    assert "Interpretation of the paper's typos" not in html
    assert "Left out, as the design file does not list them" in html
    # the motor lag is in the model's table and assumptions
    assert "motor time constant" in html and "0.03\u00a0s" in html


def test_small_quad_noisy_traces_are_drawn_raw_and_filtered(folder: Path) -> None:
    results = json.loads((folder / "results.json").read_text(encoding="utf-8"))
    assert results["design"]["parameters"]["simulation"]["noise"]["gyro"] > 0
    html = (folder / "index.html").read_text(encoding="utf-8")
    assert "light lines are the raw traces" in html


def test_every_output_file_is_readable_by_everyone(folder: Path) -> None:
    paths = [folder, *folder.rglob("*")]
    assert {path.stat().st_mode & 0o777 for path in paths if path.is_file()} == {0o644}
    assert {path.stat().st_mode & 0o777 for path in paths if path.is_dir()} == {0o755}
