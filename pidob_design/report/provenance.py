"""Provenance of a report: the design as given and as resolved, versions, commit and seeds.

Everything here is a pure function of the inputs and the installed software, except the
generation time, so two runs on the same inputs give the same provenance but for
``generated_at``.
"""

from __future__ import annotations

import platform
import re
import subprocess
from dataclasses import dataclass
from datetime import UTC, datetime
from importlib import metadata
from pathlib import Path
from typing import Any

import tomli_w

from pidob_design.design import Design
from pidob_design.serialisation import Serialisable

__all__ = [
    "PACKAGES",
    "Provenance",
    "collect_provenance",
    "compact_toml",
    "git_commit",
    "package_versions",
]

PACKAGES: tuple[str, ...] = (
    "pidob-design",
    "numpy",
    "scipy",
    "sympy",
    "control",
    "matplotlib",
    "jinja2",
    "weasyprint",
    "ziamath",
    "tomli-w",
)
"""Distributions whose versions a report records."""

_REPOSITORY = Path(__file__).resolve().parents[2]
_NUMBER_ARRAY = re.compile(r"\[\n((?:\s+[^\[\]\n{}]+,\n)+)\]")


@dataclass(frozen=True)
class Provenance(Serialisable):
    """Where a report's numbers came from.

    Attributes
    ----------
    origin : str
        The design file path as given, or ``preset:<name>``.
    design_text : str
        The file exactly as given.
    design_sha256 : str
        SHA-256 of ``design_text`` (UTF-8).
    preset : str or None
        The preset the file builds on.
    overrides : tuple of str
        ``--set`` overrides, in order.
    resolved_toml : str
        The resolved design (preset, file, overrides, defaults) as TOML.
    packages : dict
        Distribution name → version (``None`` when not installed).
    python : str
        Python version.
    git_commit : str or None
        Commit of the toolbox source tree, when it is a git checkout.
    git_dirty : bool or None
        Whether tracked files differ from that commit.
    seeds : dict
        ``simulation`` (noise and drawn ε) and ``montecarlo`` seeds.
    generated_at : str
        UTC time of generation, ISO 8601; the only field that changes between two runs.
    """

    origin: str
    design_text: str
    design_sha256: str
    preset: str | None
    overrides: tuple[str, ...]
    resolved_toml: str
    packages: dict[str, str | None]
    python: str
    git_commit: str | None
    git_dirty: bool | None
    seeds: dict[str, int]
    generated_at: str


def compact_toml(data: dict[str, Any]) -> str:
    """Serialise with tomli_w and put short arrays of scalars back on one line."""
    text = tomli_w.dumps(data)

    def join(match: re.Match[str]) -> str:
        items = [line.strip().rstrip(",") for line in match.group(1).splitlines()]
        return "[" + ", ".join(items) + "]"

    return _NUMBER_ARRAY.sub(join, text)


def package_versions(names: tuple[str, ...] = PACKAGES) -> dict[str, str | None]:
    """Installed versions of ``names`` (``None`` for a distribution that is not installed)."""
    versions: dict[str, str | None] = {}
    for name in names:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = None
    return versions


def _git(*arguments: str) -> subprocess.CompletedProcess[str] | None:
    try:
        return subprocess.run(
            ["git", "-C", str(_REPOSITORY), *arguments],
            capture_output=True,
            text=True,
            timeout=10,
            check=False,
        )
    except (OSError, subprocess.SubprocessError):
        return None


def git_commit() -> tuple[str | None, bool | None]:
    """Commit of the toolbox's source tree and whether it has local changes.

    Returns ``(None, None)`` when the package is not in a git checkout or git is missing.
    """
    head = _git("rev-parse", "--verify", "HEAD")
    if head is None or head.returncode != 0:
        return None, None
    status = _git("status", "--porcelain", "--untracked-files=no")
    dirty = None if status is None or status.returncode != 0 else bool(status.stdout.strip())
    return head.stdout.strip(), dirty


def collect_provenance(design: Design, now: datetime | None = None) -> Provenance:
    """Collect the provenance of a report on ``design``.

    Parameters
    ----------
    design : Design
        A loaded design (its ``source`` holds the file as given).
    now : datetime, optional
        Generation time; defaults to the current UTC time.
    """
    source = design.source
    commit, dirty = git_commit()
    moment = (now or datetime.now(UTC)).astimezone(UTC)
    return Provenance(
        origin=source.origin if source else "(constructed in Python)",
        design_text=source.text if source else "",
        design_sha256=source.sha256 if source else "",
        preset=source.preset if source else None,
        overrides=source.overrides if source else (),
        resolved_toml=compact_toml(design.to_dict()),
        packages=package_versions(),
        python=platform.python_version(),
        git_commit=commit,
        git_dirty=dirty,
        seeds={"simulation": design.simulation.seed, "montecarlo": design.montecarlo.seed},
        generated_at=moment.isoformat(timespec="seconds").replace("+00:00", "Z"),
    )
