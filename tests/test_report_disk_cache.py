"""The report's disk cache (pidob_design.report.disk_cache): equations, and result objects."""

from __future__ import annotations

import os
import pickle
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from pidob_design.report import equations
from pidob_design.report.disk_cache import (
    CACHE_ENVIRONMENT,
    cache_folder,
    cache_key,
    cached_object,
    cached_text,
    read_batch,
    source_text,
    store_batch,
)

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


@dataclass(frozen=True)
class _Entry:
    """A frozen result of the kind object entries hold: a name and an array."""

    name: str
    values: np.ndarray


class _Payload:
    """Unpickles as a call of ``os.system``: what a tampered entry could hold."""

    def __init__(self, command: str) -> None:
        self.command = command

    def __reduce__(self) -> tuple:
        return (os.system, (self.command,))


def _object_entries(folder: Path) -> list[Path]:
    return sorted((folder / "objects").glob("*.pickle"))


def _entry() -> _Entry:
    values = np.random.default_rng(7).standard_normal((4, 3))
    values.flags.writeable = False
    return _Entry("flight", values)


def test_object_entry_comes_back_equal_and_is_not_computed_again(folder: Path) -> None:
    calls: list[int] = []

    def compute() -> _Entry:
        calls.append(1)
        return _entry()

    first = cached_object("objects", ("a",), compute, expected=_Entry)
    second = cached_object("objects", ("a",), compute, expected=_Entry)
    assert calls == [1]
    assert second.name == first.name
    np.testing.assert_array_equal(second.values, first.values)  # bit for bit
    assert not second.values.flags.writeable
    assert len(_object_entries(folder)) == 1
    cached_object("objects", ("b",), compute, expected=_Entry)
    assert calls == [1, 1] and len(_object_entries(folder)) == 2


@pytest.mark.parametrize(
    "content",
    [
        pytest.param(lambda marker: pickle.dumps(_Payload(f"touch {marker}")), id="foreign-call"),
        pytest.param(lambda marker: pickle.dumps({"not": "an entry"}), id="wrong-type"),
        pytest.param(lambda marker: pickle.dumps(_entry())[:40], id="truncated"),
        pytest.param(lambda marker: b"plain text", id="not-a-pickle"),
    ],
)
def test_bad_object_entry_is_computed_again_and_never_run(
    folder: Path, content: Callable[[Path], bytes]
) -> None:
    marker = folder / "ran"
    cached_object("objects", ("a",), _entry, expected=_Entry)
    [entry] = _object_entries(folder)
    entry.write_bytes(content(marker))
    value = cached_object("objects", ("a",), _entry, expected=_Entry)
    np.testing.assert_array_equal(value.values, _entry().values)
    assert not marker.exists()
    assert pickle.loads(entry.read_bytes()).name == "flight"  # rewritten whole


def test_source_text_follows_every_file_in_a_fixed_order(tmp_path: Path) -> None:
    package = tmp_path / "package"
    (package / "inner").mkdir(parents=True)
    (package / "b.py").write_text("B = 1\n", encoding="utf-8")
    (package / "inner" / "a.py").write_text("A = 1\n", encoding="utf-8")
    (package / "notes.txt").write_text("not code\n", encoding="utf-8")
    before = source_text([package])
    assert before == "b.py\nB = 1\n\ninner/a.py\nA = 1\n"
    (package / "notes.txt").write_text("changed\n", encoding="utf-8")
    assert source_text([package]) == before
    (package / "inner" / "a.py").write_text("A = 2\n", encoding="utf-8")
    assert source_text([package]) != before
    assert source_text([package / "b.py"]) == "b.py\nB = 1\n"


def test_object_entries_beyond_the_limit_go_least_recently_used_first(
    folder: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr("pidob_design.report.disk_cache.MAX_OBJECT_ENTRIES", 2)
    path = {part: folder / "objects" / f"{cache_key((part,))}.pickle" for part in "abc"}
    cached_object("objects", ("a",), _entry, expected=_Entry)
    cached_object("objects", ("b",), _entry, expected=_Entry)
    os.utime(path["a"], (1, 1))
    os.utime(path["b"], (2, 2))  # a is the older entry ...
    cached_object("objects", ("a",), _entry, expected=_Entry)  # ... until a read uses it
    cached_object("objects", ("c",), _entry, expected=_Entry)
    assert set(_object_entries(folder)) == {path["a"], path["c"]}


def _batch(
    folder: Path, names: list[str], calls: list[list[str]], keep: int = 8
) -> dict[str, bytes]:
    """Read ``names``, compute the lacking ones in one call, store them: the printing's use."""
    parts = {name: ("batch test", name) for name in names}
    found, missing = read_batch("batch", parts, valid=lambda data: data.startswith(b"bytes"))
    if missing:
        calls.append(missing)
        computed = {name: f"bytes of {name}".encode() for name in missing if name != "refused"}
        store_batch("batch", parts, computed, keep=keep)
        found.update(computed)
    return found


def test_batch_computes_only_what_it_lacks_in_one_call(folder: Path) -> None:
    calls: list[list[str]] = []
    first = _batch(folder, ["a", "b"], calls)
    assert first == {"a": b"bytes of a", "b": b"bytes of b"}
    assert _batch(folder, ["b", "c", "a"], calls) == {**first, "c": b"bytes of c"}
    assert calls == [["a", "b"], ["c"]]
    assert _batch(folder, ["a", "b", "c"], calls) == {**first, "c": b"bytes of c"}
    assert len(calls) == 2


def test_batch_recomputes_invalid_entries_and_stores_nothing_left_out(folder: Path) -> None:
    calls: list[list[str]] = []
    _batch(folder, ["a", "refused"], calls)
    (entry,) = (folder / "batch").glob("*.bin")
    entry.write_bytes(b"damaged")
    assert _batch(folder, ["a", "refused"], calls) == {"a": b"bytes of a"}
    assert calls == [["a", "refused"], ["a", "refused"]]


def test_batch_keeps_the_most_recently_used(folder: Path) -> None:
    calls: list[list[str]] = []
    _batch(folder, ["old", "used"], calls, keep=2)
    for age, path in enumerate(sorted((folder / "batch").glob("*.bin"))):
        os.utime(path, (1_000_000 + age, 1_000_000 + age))
    _batch(folder, ["used"], calls, keep=2)  # read: now the most recent
    _batch(folder, ["new"], calls, keep=2)
    assert len(list((folder / "batch").glob("*.bin"))) == 2
    _batch(folder, ["used", "new"], calls, keep=2)
    assert calls[-1] == ["new"]  # "used" was read back, "old" went
    _batch(folder, ["old"], calls, keep=2)
    assert calls[-1] == ["old"]


def test_batch_with_the_cache_off_computes_everything(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setenv(CACHE_ENVIRONMENT, "")
    calls: list[list[str]] = []
    assert _batch(Path(), ["a"], calls) == {"a": b"bytes of a"}
    assert _batch(Path(), ["a"], calls) == {"a": b"bytes of a"}
    assert calls == [["a"], ["a"]]
