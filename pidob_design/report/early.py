"""The symbolic derivations of a report, started before the report stack is imported.

A report command spends its first seconds on one core: importing matplotlib, WeasyPrint,
scipy.signal and the sections (about 2 s), then deriving the observer and the loop in sympy
(about 2 s, :func:`pidob_design.symbolic.memo.derive_all`). Neither needs the other, so the
command forks the derivation first, imports while it runs, and adopts its results
(:func:`pidob_design.symbolic.memo.adopt_derivations`): the same expressions, pickled between
two processes of the same code. This module imports only the forking helper and the symbolic
layer's memo, so that starting it costs nothing.
"""

from __future__ import annotations

from collections.abc import Callable

from pidob_design.report.background import (
    BackgroundCompute,
    BackgroundOutcome,
    available_cpus,
    may_fork,
)
from pidob_design.symbolic.memo import adopt_derivations, await_derivations, derive_all

__all__ = ["EarlyDerivations"]


class EarlyDerivations:
    """:func:`~pidob_design.symbolic.memo.derive_all` in a forked process, when a second CPU
    can run it.

    Its results are adopted when this process first needs a derivation, or forks, or calls
    :meth:`adopt` (:func:`~pidob_design.symbolic.memo.await_derivations`), whichever comes
    first. On one CPU, or where this process may not fork
    (:func:`~pidob_design.report.background.may_fork`: no fork start method, a daemonic
    process, other threads running), nothing is started: the derivations run when the report
    first needs them, as they would without this class.

    Parameters
    ----------
    announce : callable, optional
        Receives the derivations' outcome (their wall and CPU time in their process) when
        they are adopted.
    """

    def __init__(self, announce: Callable[[BackgroundOutcome], None] | None = None) -> None:
        self._running: BackgroundCompute | None = None
        self._announce = announce
        if available_cpus() > 1 and may_fork():
            self._running = BackgroundCompute(derive_all)
            await_derivations(self.adopt)

    def adopt(self) -> BackgroundOutcome | None:
        """Wait for the derivations and keep their results in this process (once).

        Returns
        -------
        BackgroundOutcome or None
            The derivations' wall and CPU time in their process; None when none was started,
            it was already adopted, or it failed (the report then derives here, and meets the
            same failure if it is one).
        """
        running, self._running = self._running, None
        if running is None:
            return None
        try:
            outcome = running.result()
        except Exception:  # deriving here again reports any real failure
            return None
        adopt_derivations(outcome.value)
        if self._announce is not None:
            self._announce(outcome)
        return outcome

    def cancel(self) -> None:
        """Stop the derivations if they still run (the command ends early)."""
        running, self._running = self._running, None
        if running is not None:
            running.cancel()
