"""The report's disk cache (pidob_design.report.disk_cache): equations, and result objects."""

from __future__ import annotations

import multiprocessing
import os
import pickle
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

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
    shared_entries,
    source_text,
)

MATRIX = r"A = \begin{bmatrix} -k_1 & 1 \\ -k_2 & 0 \end{bmatrix}"


@pytest.fixture
def folder(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Iterator[Path]:
    """An empty cache folder, and equation_svg's in-process memory cleared around the test."""
    monkeypatch.setenv(CACHE_ENVIRONMENT, str(tmp_path))
    equations._typeset_markup.cache_clear()
    yield tmp_path
    equations._typeset_markup.cache_clear()


def _entries(folder: Path) -> list[Path]:
    return sorted((folder / "equations").glob("*.txt"))


def test_cached_equation_is_the_typeset_one_byte_for_byte(folder: Path) -> None:
    typeset = equations._typeset(MATRIX, equations.EQUATION_SIZE)
    first = str(equations.equation_svg(MATRIX))
    assert first == typeset
    [entry] = _entries(folder)
    assert entry.read_text(encoding="utf-8") == typeset
    equations._typeset_markup.cache_clear()  # the next call reads the disk entry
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
    equations._typeset_markup.cache_clear()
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
    """Read ``names`` and compute the lacking ones in one call, as the printing does."""
    parts = {name: ("batch test", name) for name in names}
    found, missing = read_batch("batch", parts, valid=lambda data: data.startswith(b"bytes"))
    if missing:
        found.update(shared_entries("batch", parts, _recorded(calls), **_BATCH, keep=keep))
    return found


def _recorded(calls: list[list[str]]) -> Callable[[list[str]], dict[str, bytes]]:
    def compute(names: list[str]) -> dict[str, bytes]:
        calls.append(list(names))
        return {name: f"bytes of {name}".encode() for name in names if name != "refused"}

    return compute


_BATCH = {"suffix": ".bin", "valid": lambda data: data.startswith(b"bytes"), "chunk": 100}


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


# ----------------------------------------------------------------------------- shared entries


def _share(folder: str, names: list[str], results: Any) -> None:
    """One of two processes computing the same entries at once (20 ms each)."""
    os.environ[CACHE_ENVIRONMENT] = folder

    def compute(chosen: list[str]) -> dict[str, bytes]:
        time.sleep(0.02 * len(chosen))
        return {name: f"bytes of {name} by {os.getpid()}".encode() for name in chosen}

    parts = {name: ("shared test", name) for name in names}
    found = shared_entries("shared", parts, compute, suffix=".bin", valid=bool)
    results.put((os.getpid(), {name: data.decode() for name, data in found.items()}))


def test_two_processes_lacking_the_same_entries_compute_each_once(tmp_path: Path) -> None:
    context = multiprocessing.get_context("fork")
    results = context.Queue()
    names = [f"n{index}" for index in range(24)]
    workers = [
        context.Process(target=_share, args=(str(tmp_path), names, results)) for _ in range(2)
    ]
    for worker in workers:
        worker.start()
    outcomes = dict(results.get(timeout=60) for _ in workers)
    for worker in workers:
        worker.join(timeout=60)
        assert worker.exitcode == 0
    first, second = outcomes.values()
    assert first == second and set(first) == set(names)  # both have every entry, the same
    by_process = {
        pid: [n for n, text in first.items() if text.endswith(str(pid))] for pid in outcomes
    }
    assert all(len(done) >= 4 for done in by_process.values()), by_process  # work was shared
    assert not list((tmp_path / "shared").glob(".*.claim"))  # every claim released


def test_a_claim_of_an_ended_process_is_taken_over(folder: Path) -> None:
    ended = multiprocessing.get_context("fork").Process(target=lambda: None)
    ended.start()
    ended.join()
    parts = {"a": ("claimed", "a")}
    (folder / "claimed").mkdir()
    (folder / "claimed" / f".{cache_key(parts['a'])}.claim").write_text(str(ended.pid))
    calls: list[list[str]] = []
    assert shared_entries("claimed", parts, _recorded(calls), **_BATCH) == {"a": b"bytes of a"}
    assert calls == [["a"]]


def test_a_live_claim_is_waited_for_then_computed_here(
    folder: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A live process that claimed an entry and never wrote it is waited for CLAIM_PATIENCE,
    no longer; an entry it writes meanwhile is read, not computed."""
    monkeypatch.setattr("pidob_design.report.disk_cache.CLAIM_PATIENCE", 0.2)
    parts = {"a": ("live", "a"), "b": ("live", "b")}
    (folder / "live").mkdir()
    for name in parts:
        claim = folder / "live" / f".{cache_key(parts[name])}.claim"
        claim.write_text(str(os.getppid()))  # alive: the process that started the tests
    (folder / "live" / f"{cache_key(parts['b'])}.bin").write_bytes(b"bytes written elsewhere")
    calls: list[list[str]] = []
    start = time.monotonic()
    found = shared_entries("live", parts, _recorded(calls), **_BATCH)
    assert found == {"a": b"bytes of a", "b": b"bytes written elsewhere"}
    assert calls == [["a"]] and time.monotonic() - start >= 0.2


def test_collected_equations_are_typeset_at_once_as_shown(folder: Path) -> None:
    """Collecting typesets nothing; typeset_equations then keeps what equation_svg shows."""
    with equations.collecting_equations() as collected:
        placeholder = str(equations.equation_svg(MATRIX)) + str(equations.equation_svg("x<1", 13))
    assert collected == [(MATRIX, equations.EQUATION_SIZE), ("x<1", 13.0)]
    assert not _entries(folder)
    assert 'aria-label="x&lt;1"' in placeholder  # escaped like the real one
    equations.typeset_equations(collected)
    assert len(_entries(folder)) == 2
    typeset = {entry.read_text(encoding="utf-8") for entry in _entries(folder)}
    assert typeset == {
        equations._typeset(MATRIX, equations.EQUATION_SIZE),
        equations._typeset("x<1", 13.0),
    }
    assert str(equations.equation_svg("x<1", 13)) in typeset


def _store_later(folder: str, claim: str) -> None:
    """Claim an object entry, compute it for 0.3 s, keep it, release the claim."""
    os.environ[CACHE_ENVIRONMENT] = folder
    from pidob_design.report import disk_cache

    assert disk_cache._claim(Path(claim))
    time.sleep(0.3)
    disk_cache.store_object("objects", ("later",), _Entry("kept elsewhere", np.arange(3.0)))
    Path(claim).unlink()


def test_an_object_another_process_computes_is_waited_for(folder: Path) -> None:
    (folder / "objects").mkdir()
    claim = folder / "objects" / f".{cache_key(('later',))}.claim"
    other = multiprocessing.get_context("fork").Process(
        target=_store_later, args=(str(folder), str(claim))
    )
    other.start()
    deadline = time.monotonic() + 10.0
    while not claim.exists() and time.monotonic() < deadline:
        time.sleep(0.01)
    calls = []
    value = cached_object(
        "objects", ("later",), lambda: calls.append(1) or _entry(), expected=_Entry
    )
    other.join(timeout=10)
    assert value.name == "kept elsewhere" and calls == []


def test_a_free_core_typesets_half_of_the_equations(
    folder: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """With a core free, a helper process typesets beside this one: each equation once."""
    log = folder / "typeset-by.txt"
    typeset = equations._typeset

    def logged(latex: str, size: float) -> str:
        time.sleep(0.05)
        with log.open("a", encoding="ascii") as stream:
            stream.write(f"{os.getpid()}\n")
        return typeset(latex, size)

    monkeypatch.setattr(equations, "_typeset", logged)
    monkeypatch.setattr(equations, "free_cores", lambda: 2)
    wanted = [(f"x_{index} = {index}", equations.EQUATION_SIZE) for index in range(12)]
    equations.typeset_equations(wanted)
    assert len(_entries(folder)) == 12
    processes = log.read_text(encoding="ascii").split()
    assert len(processes) == 12 and len(set(processes)) == 2
    assert str(equations.equation_svg("x_3 = 3")) == typeset("x_3 = 3", equations.EQUATION_SIZE)
