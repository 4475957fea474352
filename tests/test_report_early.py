"""The derivations of a report started in a forked process (pidob_design.report.early).

Reference: the derivation computed in this process; the adopted one must equal it.
"""

from __future__ import annotations

import json
import subprocess
import sys
import threading

import pytest

from pidob_design.report import early
from pidob_design.report.early import EarlyDerivations
from pidob_design.symbolic.observer import observer_error_dynamics
from tests.conftest import REPOSITORY

EARLY = """
import json
from pidob_design.report.early import EarlyDerivations
from pidob_design.symbolic.latex import derivation_latex
from pidob_design.symbolic.observer import observer_error_dynamics

computed, latex = observer_error_dynamics(), dict(derivation_latex())
observer_error_dynamics.cache_clear()
derivation_latex.cache_clear()
announced = []
started = EarlyDerivations(announced.append)
adopted = observer_error_dynamics()  # waits for the forked process and adopts
print(json.dumps({
    "announced": len(announced),
    "seconds": announced[0].seconds if announced else 0.0,
    "equal": adopted == computed and dict(derivation_latex()) == latex,
    "adopted": adopted is not computed,
    "again": started.adopt() is None,
}))
"""


def test_the_first_derivation_needed_adopts_the_early_results() -> None:
    """Run in a fresh process: a test session has other threads, and then nothing is forked."""
    done = subprocess.run(
        [sys.executable, "-c", EARLY], capture_output=True, text=True, cwd=REPOSITORY, timeout=300
    )
    assert done.returncode == 0, done.stderr
    outcome = json.loads(done.stdout)
    assert outcome["announced"] == 1 and outcome["seconds"] > 0.0
    assert outcome["equal"] and outcome["adopted"]  # the same expressions, built elsewhere
    assert outcome["again"]  # adopted once only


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
