"""The derivations of a report started in a forked process (pidob_design.report.early).

Reference: the derivation computed in this process; the adopted one must equal it.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import threading
from pathlib import Path

import pytest

from pidob_design.report import early
from pidob_design.report.disk_cache import CACHE_ENVIRONMENT, cache_key
from pidob_design.report.early import DERIVATION_CACHE_KIND, EarlyDerivations, derivation_parts
from pidob_design.symbolic.observer import observer_error_dynamics
from tests.conftest import REPOSITORY

EARLY = """
import json
from pidob_design.report.early import EarlyDerivations
from pidob_design.symbolic.latex import derivation_latex
from pidob_design.symbolic.memo import settle_derivations
from pidob_design.symbolic.observer import observer_error_dynamics

computed, latex = observer_error_dynamics(), dict(derivation_latex())
observer_error_dynamics.cache_clear()
derivation_latex.cache_clear()
announced = []
started = EarlyDerivations(lambda outcome, kept: announced.append((outcome.seconds, kept)))
adopted = observer_error_dynamics()  # waits for the forked process, or reads the disk cache
settle_derivations()  # as a report does before it forks: the reading is announced
print(json.dumps({
    "announced": announced,
    "equal": adopted == computed and dict(derivation_latex()) == latex,
    "adopted": adopted is not computed,
    "again": started.adopt() is None,
}))
"""


@pytest.fixture(autouse=True)
def empty_cache(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """A disk cache of this test alone: no derivations kept by the session's other tests."""
    folder = tmp_path / "cache"
    monkeypatch.setenv(CACHE_ENVIRONMENT, str(folder))
    return folder


def _early(cache: Path) -> dict:
    """Run :data:`EARLY` in a fresh process with the disk cache in ``cache``."""
    environment = {**os.environ, CACHE_ENVIRONMENT: str(cache)}
    done = subprocess.run(
        [sys.executable, "-c", EARLY],
        capture_output=True,
        text=True,
        cwd=REPOSITORY,
        timeout=300,
        env=environment,
    )
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout)


def test_the_first_derivation_needed_adopts_the_early_results(tmp_path: Path) -> None:
    """Run in a fresh process: a test session has other threads, and then nothing is forked."""
    outcome = _early(tmp_path)
    (announced,) = outcome["announced"]
    assert announced[0] > 0.0 and announced[1] is False  # derived in the forked process
    assert outcome["equal"] and outcome["adopted"]  # the same expressions, built elsewhere
    assert outcome["again"]  # adopted once only
    assert len(list((tmp_path / DERIVATION_CACHE_KIND).glob("*.pickle"))) == 1


def test_a_later_report_reads_the_kept_derivations(tmp_path: Path) -> None:
    _early(tmp_path)
    outcome = _early(tmp_path)
    (announced,) = outcome["announced"]
    assert announced[1] is True  # read from the disk cache, nothing forked
    assert outcome["equal"] and outcome["adopted"] and outcome["again"]


@pytest.mark.parametrize(
    ("foreign", "arguments"),
    [
        pytest.param(("os", "system"), b"S'true'\n", id="outside-the-families"),
        pytest.param(("sympy", "sympify"), b"S'1'\n", id="sympy-function-not-expression"),
        pytest.param(("pidob_design.symbolic.memo", "derive_all"), b"", id="symbolic-function"),
    ],
)
def test_an_entry_naming_other_globals_is_refused(
    empty_cache: Path, monkeypatch: pytest.MonkeyPatch, foreign: tuple[str, str], arguments: bytes
) -> None:
    """A tampered entry builds nothing: it is not adopted, and the derivations run here."""
    module, name = foreign
    call = b"c" + module.encode() + b"\n" + name.encode() + b"\n(" + arguments + b"tR"
    payload = b"\x80\x04" + call + b"0}."  # the call's value is dropped: a dict is loaded
    key = cache_key(derivation_parts())
    folder = empty_cache / DERIVATION_CACHE_KIND
    folder.mkdir(parents=True)
    (folder / f"{key}.pickle").write_bytes(payload)
    announced: list[bool] = []
    monkeypatch.setattr(early, "available_cpus", lambda: 1)  # derive here if refused
    started = EarlyDerivations(lambda outcome, kept: announced.append(kept))
    assert started.adopt() is None and announced == []  # nothing was read


def test_other_threads_start_nothing() -> None:
    release = threading.Event()
    waiting = threading.Thread(target=release.wait)
    waiting.start()
    try:
        assert EarlyDerivations().adopt() is None
    finally:
        release.set()
        waiting.join()


def test_one_cpu_starts_nothing(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(early, "available_cpus", lambda: 1)
    started = EarlyDerivations()
    assert started.adopt() is None


def test_cancelled_derivations_are_derived_here() -> None:
    computed = observer_error_dynamics()
    observer_error_dynamics.cache_clear()
    started = EarlyDerivations()
    started.cancel()
    assert started.adopt() is None
    assert observer_error_dynamics() == computed


def test_no_fork_start_method_starts_nothing(monkeypatch: pytest.MonkeyPatch) -> None:
    """Where processes cannot be forked (Windows), the command derives as it would alone."""
    from pidob_design.report import background

    monkeypatch.setattr(background.threading, "active_count", lambda: 1)  # only the start method
    monkeypatch.setattr(background.multiprocessing, "get_all_start_methods", lambda: ["spawn"])
    assert EarlyDerivations().adopt() is None
