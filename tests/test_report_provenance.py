"""Provenance of a report (pidob_design.report.provenance)."""

from __future__ import annotations

import hashlib
import subprocess
import tomllib
from datetime import UTC, datetime
from pathlib import Path

import pytest

from pidob_design.design import Design, load_design
from pidob_design.report import provenance
from pidob_design.report.provenance import collect_provenance, compact_toml, package_versions


def test_compact_toml_round_trips_the_resolved_design(paper_design: Design) -> None:
    text = compact_toml(paper_design.to_dict())
    assert tomllib.loads(text) == paper_design.to_dict()
    assert "inertia = [0.177, 0.177, 0.334]" in text  # short arrays on one line


def test_provenance_records_the_file_as_given(tmp_path: Path) -> None:
    text = 'preset = "paper"\nname = "trial"\n'
    path = tmp_path / "trial.toml"
    path.write_text(text, encoding="utf-8")
    design = load_design(path, ["observer.k1=20"])
    moment = datetime(2024, 1, 2, 3, 4, 5, tzinfo=UTC)
    record = collect_provenance(design, moment)
    assert record.design_text == text
    assert record.design_sha256 == hashlib.sha256(text.encode("utf-8")).hexdigest()
    assert record.overrides == ("observer.k1=20",)
    assert record.preset == "paper"
    assert tomllib.loads(record.resolved_toml)["observer"]["k1"] == [20.0, 20.0, 20.0]
    assert record.generated_at == "2024-01-02T03:04:05Z"
    assert record.seeds == {"simulation": 0, "montecarlo": 1}


def test_only_the_generation_time_changes_between_calls(paper_design: Design) -> None:
    first = collect_provenance(paper_design, datetime(2024, 1, 1, tzinfo=UTC)).to_dict()
    second = collect_provenance(paper_design, datetime(2025, 6, 1, tzinfo=UTC)).to_dict()
    assert first.pop("generated_at") != second.pop("generated_at")
    assert first == second


def test_package_versions_marks_missing_distributions() -> None:
    versions = package_versions(("numpy", "surely-not-an-installed-distribution"))
    assert versions["numpy"]
    assert versions["surely-not-an-installed-distribution"] is None


def test_git_commit_tolerates_a_tree_without_git(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(provenance, "_REPOSITORY", tmp_path)
    assert provenance.git_commit() == (None, None)


def test_git_commit_tolerates_missing_git(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("PATH", "")
    assert provenance.git_commit() == (None, None)


def test_git_commit_is_the_checkout_head(repository: Path) -> None:
    head = subprocess.run(
        ["git", "-C", str(repository), "rev-parse", "HEAD"], capture_output=True, text=True
    )
    commit, dirty = provenance.git_commit()
    if head.returncode != 0:  # an installed copy outside a checkout
        assert (commit, dirty) == (None, None)
    else:
        assert commit == head.stdout.strip()
        assert isinstance(dirty, bool)
