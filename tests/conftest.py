"""Shared fixtures: the bundled designs and a runner for the ``pidob`` command line."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from pidob_design.design import Design, load_design

REPOSITORY = Path(__file__).resolve().parent.parent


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
