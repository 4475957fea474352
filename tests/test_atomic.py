"""Atomic output: an interrupted write never replaces what was there."""

from __future__ import annotations

import pytest

from pidob_design.atomic import atomic_directory, atomic_write_text


def test_write_replaces_whole_file(tmp_path):
    target = tmp_path / "sub" / "out.txt"
    atomic_write_text(target, "first")
    atomic_write_text(target, "second")
    assert target.read_text() == "second"
    assert sorted(path.name for path in target.parent.iterdir()) == ["out.txt"]


def test_directory_swapped_in_on_success(tmp_path):
    target = tmp_path / "report"
    with atomic_directory(target) as staging:
        (staging / "a.txt").write_text("one")
    with atomic_directory(target) as staging:
        (staging / "b.txt").write_text("two")
    assert sorted(path.name for path in target.iterdir()) == ["b.txt"]
    assert sorted(path.name for path in tmp_path.iterdir()) == ["report"]


def test_failure_leaves_previous_directory(tmp_path):
    target = tmp_path / "report"
    with atomic_directory(target) as staging:
        (staging / "a.txt").write_text("one")
    with pytest.raises(RuntimeError, match="stage failed"), atomic_directory(target) as staging:
        (staging / "partial.txt").write_text("half")
        raise RuntimeError("stage failed")
    assert sorted(path.name for path in target.iterdir()) == ["a.txt"]
    assert sorted(path.name for path in tmp_path.iterdir()) == ["report"]
