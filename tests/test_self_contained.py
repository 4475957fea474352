"""The project's text and everything it generates cite only what a user has.

Sources, tests, documentation and generated outputs cite ``docs/theory.md`` sections or the
paper's equations, never a document outside the repository (a brief, an issue tracker).
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from pidob_design.cli import main
from pidob_design.report.builder import ReportOutput
from tests.conftest import REPOSITORY

FORBIDDEN = re.compile(r"brief|issue\s+#?\d|\bissue\s", re.IGNORECASE)
SOURCE_ROOTS = ("pidob_design", "tests", "docs", "analysis")
SOURCE_FILES = ("README.md", "Makefile", "pyproject.toml")
TEXT_SUFFIXES = {".py", ".md", ".toml", ".j2", ".js", ".css", ".html", ".txt", ".json", ".cfg"}


def _offences(text: str) -> list[str]:
    return [match.group(0) for match in FORBIDDEN.finditer(text)]


def _source_paths() -> list[Path]:
    paths = [REPOSITORY / name for name in SOURCE_FILES]
    for root in SOURCE_ROOTS:
        paths.extend(
            path
            for path in sorted((REPOSITORY / root).rglob("*"))
            if path.is_file()
            and path.suffix in TEXT_SUFFIXES
            and "__pycache__" not in path.parts
            and path != Path(__file__).resolve()
        )
    return paths


def test_pattern_catches_what_it_must() -> None:
    assert _offences("see BRIEF §3.5") == ["BRIEF"]
    assert _offences("fixed in issue 17") == ["issue 1"]
    assert _offences("an issue with the law") == ["issue "]
    assert _offences("docs/theory.md §7 and paper eq. 4") == []


def test_sources_tests_and_docs_cite_only_the_repository() -> None:
    found = {}
    for path in _source_paths():
        offences = _offences(path.read_text(encoding="utf-8", errors="replace"))
        if offences:
            found[str(path.relative_to(REPOSITORY))] = offences
    assert found == {}
    assert (REPOSITORY / "docs" / "theory.md").stat().st_size > 10_000


@pytest.mark.parametrize(
    "arguments",
    [
        ["validate", "paper"],
        ["show", "paper"],
        ["derive"],
        ["audit"],
        ["analyze", "paper"],
        ["analyze", "paper", "--json"],
        ["bounds", "paper"],
        ["bounds", "paper", "--json"],
        ["sweep", "paper", "--law", "linear"],
        ["design", "paper", "--bandwidth", "20", "--zeta", "0.7"],
    ],
    ids=lambda arguments: "-".join(arguments).replace("--", ""),
)
def test_command_output_cites_only_the_repository(
    arguments: list[str], capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(arguments) == 0
    captured = capsys.readouterr()
    assert captured.out.strip()
    assert _offences(captured.out + captured.err) == []


def test_explorer_page_cites_only_the_repository(tmp_path: Path) -> None:
    page = tmp_path / "explorer.html"
    assert main(["explore", "paper", "--out", str(page)]) == 0
    assert _offences(page.read_text(encoding="utf-8")) == []


@pytest.mark.slow
def test_report_cites_only_the_repository(hostile_paper_report: ReportOutput) -> None:
    output = hostile_paper_report
    texts = {
        name: (output.folder / name).read_text(encoding="utf-8")
        for name in ("index.html", "results.json", "explorer.html")
    }
    json.loads(texts["results.json"])
    assert {name: _offences(text) for name, text in texts.items()} == {name: [] for name in texts}
