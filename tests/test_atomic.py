"""Atomic output: an interrupted write never replaces what was there."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
from pathlib import Path

import pytest

from pidob_design import atomic
from pidob_design.atomic import (
    atomic_directory,
    atomic_write_text,
    exchange_paths,
    exclusive_folder,
    output_problem,
    publish_directory,
    remove_stale_temporaries,
)
from pidob_design.errors import UsageError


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


# --- Exchange, stale temporaries, locks and output checks -----------------------------------


def _names(folder: Path) -> list[str]:
    return sorted(path.name for path in folder.iterdir())


def test_exchange_swaps_two_folders(tmp_path: Path) -> None:
    first, second = tmp_path / "first", tmp_path / "second"
    first.mkdir()
    second.mkdir()
    (first / "one").write_text("1")
    (second / "two").write_text("2")
    assert exchange_paths(first, second)  # renameat2 exists on Linux ext4 and tmpfs
    assert _names(first) == ["two"] and _names(second) == ["one"]


def test_exchange_of_missing_path_raises(tmp_path: Path) -> None:
    (tmp_path / "present").mkdir()
    with pytest.raises(FileNotFoundError):
        exchange_paths(tmp_path / "present", tmp_path / "absent")


@pytest.mark.parametrize("exchange", [True, False], ids=["renameat2", "two-renames"])
def test_concurrent_writers_never_raise_and_target_never_absent(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, exchange: bool
) -> None:
    if not exchange:
        monkeypatch.setattr(atomic, "exchange_paths", lambda first, second: False)
    target = tmp_path / "report"
    with atomic_directory(target) as staging:
        (staging / "index.html").write_text("writer -1")
    errors: list[BaseException] = []
    missing: list[str] = []
    stop = threading.Event()

    def watch() -> None:
        while not stop.is_set():
            if not (target / "index.html").exists():
                missing.append("absent")

    def write(number: int) -> None:
        try:
            for round_ in range(25):
                with atomic_directory(target) as staging:
                    (staging / "index.html").write_text(f"writer {number} round {round_}")
        except BaseException as error:
            errors.append(error)

    watcher = threading.Thread(target=watch)
    watcher.start()
    writers = [threading.Thread(target=write, args=(number,)) for number in range(6)]
    for thread in writers:
        thread.start()
    for thread in writers:
        thread.join()
    stop.set()
    watcher.join()
    assert errors == []
    assert (target / "index.html").read_text().startswith("writer ")
    assert _names(tmp_path) == ["report"]
    if exchange:
        assert missing == []  # the two-rename fallback has a window; the exchange has none


def test_stale_building_folder_of_dead_writer_removed(tmp_path: Path) -> None:
    target = tmp_path / "report"
    stale = tmp_path / ".report.building-deadbeef"
    stale.mkdir()
    (stale / "half.html").write_text("half")
    with atomic_directory(target) as staging:
        (staging / "index.html").write_text("whole")
    assert _names(tmp_path) == ["report"]


def test_writer_killed_mid_build_leaves_output_and_next_write_cleans(tmp_path: Path) -> None:
    target = tmp_path / "report"
    with atomic_directory(target) as staging:
        (staging / "index.html").write_text("previous")
    code = (
        "import os, signal, sys\n"
        "from pidob_design.atomic import atomic_directory\n"
        f"with atomic_directory({str(target)!r}) as staging:\n"
        "    (staging / 'index.html').write_text('half')\n"
        "    print('building', flush=True)\n"
        "    os.kill(os.getpid(), signal.SIGKILL)\n"
    )
    killed = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert killed.returncode == -signal.SIGKILL and "building" in killed.stdout
    assert (target / "index.html").read_text() == "previous"
    assert any(name.startswith(".report.building-") for name in _names(tmp_path))
    with atomic_directory(target) as staging:
        (staging / "index.html").write_text("next")
    assert _names(tmp_path) == ["report"]
    assert (target / "index.html").read_text() == "next"


def test_live_writer_temporaries_are_kept(tmp_path: Path) -> None:
    target = tmp_path / "report"
    with atomic_directory(target) as outer:
        (outer / "a").write_text("a")
        assert remove_stale_temporaries(target) == []  # held by this writer
        assert outer.exists()
    assert _names(target) == ["a"]


def test_previous_folder_set_aside_by_a_crash_is_restored(tmp_path: Path) -> None:
    target = tmp_path / "report"
    aside = tmp_path / ".report.old-crashed1"
    aside.mkdir()
    (aside / "index.html").write_text("previous")
    assert remove_stale_temporaries(target) == [aside]
    assert (target / "index.html").read_text() == "previous"


def test_publish_refuses_a_file_target(tmp_path: Path) -> None:
    (tmp_path / "report").write_text("a file")
    staging = tmp_path / ".report.building-x"
    staging.mkdir()
    with pytest.raises(UsageError, match="exists and is not a folder"):
        publish_directory(staging, tmp_path / "report")


def test_lock_held_elsewhere_refuses_with_one_line(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(atomic, "LOCK_TIMEOUT", 0.2)
    code = (
        "import fcntl, os, sys, time\n"
        f"descriptor = os.open({str(tmp_path)!r}, os.O_RDONLY)\n"
        "fcntl.flock(descriptor, fcntl.LOCK_EX)\n"
        "print('locked', flush=True)\n"
        "sys.stdin.read()\n"
    )
    holder = subprocess.Popen(
        [sys.executable, "-c", code], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True
    )
    try:
        assert holder.stdout is not None and holder.stdout.readline() == "locked\n"
        with pytest.raises(UsageError) as caught, atomic_directory(tmp_path / "report"):
            pass
        assert str(tmp_path) in str(caught.value) and "\n" not in str(caught.value)
    finally:
        holder.communicate("")
    assert not (tmp_path / "report").exists()


def test_exclusive_folder_refuses_a_second_holder(tmp_path: Path) -> None:
    with (
        exclusive_folder(tmp_path / "campaign"),
        pytest.raises(UsageError, match="another pidob process"),
        exclusive_folder(tmp_path / "campaign"),
    ):
        pass
    with exclusive_folder(tmp_path / "campaign"):
        pass


def _setup_file(tmp: Path) -> Path:
    (tmp / "file").write_text("x")
    return tmp / "file"


PROBLEM_CASES = [
    ("new-folder", lambda tmp: tmp / "a" / "b", True, None),
    ("existing-folder", lambda tmp: tmp, True, None),
    ("new-file", lambda tmp: tmp / "out.csv", False, None),
    ("file-where-folder-goes", _setup_file, True, "exists and is not a folder"),
    ("folder-where-file-goes", lambda tmp: tmp, False, "is a folder"),
    ("below-a-file", lambda tmp: _setup_file(tmp) / "x" / "y", True, "is a file, not a folder"),
    ("empty", lambda tmp: "", True, "empty path"),
    ("sysfs", lambda tmp: Path("/sys/pidob-out"), True, "cannot write in /sys"),
]


@pytest.mark.parametrize(
    ("make", "folder", "expected"),
    [case[1:] for case in PROBLEM_CASES],
    ids=[case[0] for case in PROBLEM_CASES],
)
def test_output_problem(tmp_path: Path, make, folder: bool, expected: str | None) -> None:
    problem = output_problem(make(tmp_path), folder=folder)
    if expected is None:
        assert problem is None
        assert not (tmp_path / "a").exists()  # nothing is made by the check
    else:
        assert problem is not None and expected in problem
    assert not any(name.startswith(".pidob-write-check-") for name in os.listdir(tmp_path))


def test_outputs_are_readable_by_everyone(tmp_path: Path) -> None:
    """Files 0644 and folders 0755 whatever tempfile's private defaults (0600, 0700)."""
    import stat

    from pidob_design.atomic import atomic_directory, atomic_write_text

    written = atomic_write_text(tmp_path / "page.html", "<p>x</p>")
    assert stat.S_IMODE(written.stat().st_mode) == 0o644
    with atomic_directory(tmp_path / "report") as staging:
        (staging / "a.txt").write_text("a")
    assert stat.S_IMODE((tmp_path / "report").stat().st_mode) == 0o755
