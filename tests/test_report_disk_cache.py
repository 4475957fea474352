"""The report's disk cache (pidob_design.report.disk_cache) and the equations kept in it."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest

from pidob_design.report import equations
from pidob_design.report.disk_cache import CACHE_ENVIRONMENT, cache_folder, cache_key, cached_text

MATRIX = r"A = \begin{bmatrix} -k_1 & 1 \\ -k_2 & 0 \end{bmatrix}"


@pytest.fixture
def folder(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Iterator[Path]:
    """An empty cache folder, and equation_svg's in-process memory cleared around the test."""
    monkeypatch.setenv(CACHE_ENVIRONMENT, str(tmp_path))
    equations.equation_svg.cache_clear()
    yield tmp_path
    equations.equation_svg.cache_clear()


def _entries(folder: Path) -> list[Path]:
    return sorted((folder / "equations").glob("*.txt"))


def test_cached_equation_is_the_typeset_one_byte_for_byte(folder: Path) -> None:
    typeset = equations._typeset(MATRIX, equations.EQUATION_SIZE)
    first = str(equations.equation_svg(MATRIX))
    assert first == typeset
    [entry] = _entries(folder)
    assert entry.read_text(encoding="utf-8") == typeset
    equations.equation_svg.cache_clear()  # the next call reads the disk entry
    assert str(equations.equation_svg(MATRIX)) == typeset
    assert _entries(folder) == [entry]


def test_size_and_latex_are_part_of_the_key(folder: Path) -> None:
    equations.equation_svg(MATRIX)
    equations.equation_svg(MATRIX, 13.0)
    equations.equation_svg(r"k_1 > 0")
    assert len(_entries(folder)) == 3


def test_damaged_entry_is_typeset_again(folder: Path) -> None:
    expected = str(equations.equation_svg(MATRIX))
    [entry] = _entries(folder)
    entry.write_text('<svg class="equation" role="img" aria-label="trunc', encoding="utf-8")
    equations.equation_svg.cache_clear()
    assert str(equations.equation_svg(MATRIX)) == expected
    assert entry.read_text(encoding="utf-8") == expected


def test_empty_variable_turns_the_cache_off(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv(CACHE_ENVIRONMENT, "")
    assert cache_folder("equations") is None
    calls: list[int] = []
    for _ in range(2):
        assert cached_text("equations", ("x",), lambda: calls.append(1) or "text") == "text"
    assert calls == [1, 1]
    assert list(tmp_path.iterdir()) == []


def test_default_folder_follows_xdg(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv(CACHE_ENVIRONMENT, raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert cache_folder("equations") == tmp_path / "pidob_design" / "equations"


def test_unwritable_folder_still_gives_the_text(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    blocker = tmp_path / "a-file"
    blocker.write_text("not a folder", encoding="utf-8")
    monkeypatch.setenv(CACHE_ENVIRONMENT, str(blocker))
    assert cached_text("equations", ("x",), lambda: "text") == "text"


def test_failed_computation_stores_nothing(folder: Path) -> None:
    with pytest.raises(ValueError, match="cannot typeset"):
        equations.equation_svg(r"\frac{1}{")
    assert _entries(folder) == []


@pytest.mark.parametrize(
    ("first", "second"),
    [(("ab", "c"), ("a", "bc")), (("a",), ("a", "")), (("x", "1.0"), ("x", "1"))],
    ids=["boundary", "empty-part", "size-text"],
)
def test_keys_do_not_collide(first: tuple[str, ...], second: tuple[str, ...]) -> None:
    assert cache_key(first) != cache_key(second)
