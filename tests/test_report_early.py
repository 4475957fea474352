"""The derivations of a report started in a forked process (pidob_design.report.early).

Reference: the derivation computed in this process; the adopted one must equal it.
"""

from __future__ import annotations

import pytest

from pidob_design.report import early
from pidob_design.report.background import BackgroundOutcome
from pidob_design.report.early import EarlyDerivations
from pidob_design.symbolic.latex import derivation_latex
from pidob_design.symbolic.observer import observer_error_dynamics


def test_the_first_derivation_needed_adopts_the_early_results() -> None:
    computed, latex = observer_error_dynamics(), dict(derivation_latex())
    observer_error_dynamics.cache_clear()
    derivation_latex.cache_clear()
    announced: list[BackgroundOutcome] = []
    started = EarlyDerivations(announced.append)
    adopted = observer_error_dynamics()  # waits for the forked process and adopts
    assert len(announced) == 1 and announced[0].seconds > 0.0
    assert adopted == computed and adopted is not computed
    assert dict(derivation_latex()) == latex
    assert started.adopt() is None  # once only


def test_one_cpu_starts_nothing(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(early, "_cpus", lambda: 1)
    started = EarlyDerivations()
    assert started.adopt() is None


def test_cancelled_derivations_are_derived_here() -> None:
    computed = observer_error_dynamics()
    observer_error_dynamics.cache_clear()
    started = EarlyDerivations()
    started.cancel()
    assert started.adopt() is None
    assert observer_error_dynamics() == computed
