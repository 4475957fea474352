"""The kernel's disk cache is stamped with all its source files (pidob_design.sim.kernel_cache).

Nothing here compiles: the stamp is checked on copies of the sources, and the kernel's
dispatchers are only inspected.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import numba
import pytest

from pidob_design.sim import kernel_layout
from pidob_design.sim.kernel_cache import (
    KERNEL_SOURCES,
    KernelFunctionCache,
    cache_on_disk,
    sources_stamp,
)


@pytest.fixture
def copies(tmp_path: Path) -> list[Path]:
    paths = []
    for source in KERNEL_SOURCES:
        target = tmp_path / source.name
        shutil.copyfile(source, target)
        paths.append(target)
    return paths


def test_the_sources_are_the_three_kernel_modules() -> None:
    assert [path.name for path in KERNEL_SOURCES] == [
        "kernel.py",
        "kernel_model.py",
        "kernel_layout.py",
    ]
    assert all(path.is_file() for path in KERNEL_SOURCES)


@pytest.mark.parametrize("edited", range(3), ids=[path.name for path in KERNEL_SOURCES])
def test_an_edit_of_any_source_changes_the_stamp(copies: list[Path], edited: int) -> None:
    before = sources_stamp(copies)
    assert sources_stamp(copies) == before  # deterministic
    assert before == sources_stamp(KERNEL_SOURCES)  # by content, not by folder
    original = copies[edited].read_bytes()
    copies[edited].write_bytes(original.replace(b"\n", b"\n ", 1))
    edited_stamp = sources_stamp(copies)
    assert edited_stamp != before
    # the same size, one byte different: still a new stamp (not a size or time check)
    copies[edited].write_bytes(original[:-1] + bytes([original[-1] ^ 1]))
    assert sources_stamp(copies) not in {before, edited_stamp}
    copies[edited].write_bytes(original)
    assert sources_stamp(copies) == before


def test_a_missing_source_is_an_error(copies: list[Path]) -> None:
    copies[1].unlink()
    with pytest.raises(OSError):
        sources_stamp(copies)


def test_kernel_functions_carry_the_stamp_of_all_sources() -> None:
    from pidob_design.sim import kernel, kernel_model

    for dispatcher in (kernel.run_points, kernel_model.evaluate, kernel_layout.sin_cos):
        cache = dispatcher._cache
        assert isinstance(cache, KernelFunctionCache), dispatcher
        assert cache._cache_file._source_stamp == sources_stamp()


def test_the_cache_goes_to_numba_cache_dir_when_set(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(numba.config, "CACHE_DIR", str(tmp_path))

    def twice(value: float) -> float:
        return 2.0 * value

    dispatcher = cache_on_disk(numba.njit(twice))
    assert Path(dispatcher._cache.cache_path).parent == tmp_path
    assert dispatcher._cache._cache_file._source_stamp == sources_stamp()


def test_a_plain_function_is_left_alone() -> None:
    def plain(value: float) -> float:
        return value

    assert cache_on_disk(plain) is plain
