"""Shared fixtures: the bundled designs, one full report build, and a runner for ``pidob``."""

from __future__ import annotations

import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING

import pytest

from pidob_design.design import Design, load_design

if TYPE_CHECKING:
    from pidob_design.report.builder import ReportOutput

REPOSITORY = Path(__file__).resolve().parent.parent
HOSTILE_NAME = "<script>alert(1)</script>"
"""A design name that must stay text wherever a report prints it."""


@pytest.fixture(scope="session", autouse=True)
def private_cache(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Path]:
    """The report's disk cache in a folder of this test session (shared by its subprocesses)."""
    from pidob_design.report.disk_cache import CACHE_ENVIRONMENT

    folder = tmp_path_factory.mktemp("cache")
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv(CACHE_ENVIRONMENT, str(folder))
        yield folder


@pytest.fixture(scope="session")
def hostile_paper_report(tmp_path_factory: pytest.TempPathFactory) -> ReportOutput:
    """The full report of the ``paper`` preset named :data:`HOSTILE_NAME`, built once a session.

    Every test that reads a whole paper report reads this one build (HTML, PDF, results.json,
    figures, traces); a test that writes into the folder must copy it first.
    """
    from pidob_design.report import build_report

    out = tmp_path_factory.mktemp("paper-report")
    return build_report(load_design("paper", [f"name={HOSTILE_NAME}"]), out)


@pytest.fixture(scope="session")
def paper_design() -> Design:
    """The bundled ``paper`` preset (paper section IV.C)."""
    return load_design("paper")


@pytest.fixture(scope="session")
def repository() -> Path:
    """Root of the source tree (holds analysis/ and reports/)."""
    return REPOSITORY


def run_cli(*arguments: str, cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
    """Run ``python -m pidob_design`` in a subprocess and capture its output."""
    return subprocess.run(
        [sys.executable, "-m", "pidob_design", *arguments],
        capture_output=True,
        text=True,
        cwd=cwd or REPOSITORY,
        timeout=600,
    )
