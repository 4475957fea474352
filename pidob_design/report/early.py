"""The symbolic derivations of a report, started before the report stack is imported.

A report command spends its first seconds on one core: importing matplotlib, WeasyPrint,
scipy.signal and the sections (about 2 s), then deriving the observer and the loop in sympy
(about 2 s, :func:`pidob_design.symbolic.memo.derive_all`). Neither needs the other, so the
command forks the derivation first, imports while it runs, and adopts its results
(:func:`pidob_design.symbolic.memo.adopt_derivations`): the same expressions, pickled between
two processes of the same code.

The derivations depend on no design, only on the code that derives them, so the pickle is also
kept in the report's disk cache (:mod:`pidob_design.report.disk_cache`), keyed on sympy's and
mpmath's versions, Python's and the source of the design and symbolic layers (and of the
package's top-level modules). A later report adopts it from there at once and forks nothing.
Only sympy expressions and the symbolic layer's dataclasses are built from an entry.

This module imports only the forking helper, the disk cache and the symbolic layer's memo, so
that starting it costs nothing.
"""

from __future__ import annotations

import dataclasses
import sys
import time
from collections.abc import Callable
from functools import lru_cache
from typing import Any

from pidob_design.report.background import (
    BackgroundCompute,
    BackgroundOutcome,
    available_cpus,
    may_fork,
)
from pidob_design.report.disk_cache import (
    library_versions,
    package_source,
    read_object,
    store_object,
)
from pidob_design.symbolic import memo
from pidob_design.symbolic.memo import adopt_derivations, await_derivations, derive_all

__all__ = ["DERIVATION_CACHE_KIND", "EarlyDerivations"]

DERIVATION_CACHE_KIND = "derivations"
"""Sub-folder of the disk cache holding the derivations' pickle."""

Announce = Callable[[BackgroundOutcome, bool], None]
"""Receives the derivations' wall and CPU time and whether they were read from the cache."""


@lru_cache(maxsize=1)
def derivation_parts() -> tuple[str, ...]:
    """What the derivations depend on: sympy, mpmath, Python and the code that derives them."""
    versions = library_versions(("sympy", "mpmath"))
    return (*versions, f"python {sys.version}", package_source(("design", "symbolic")))


def _sympy_expression(found: Any) -> bool:
    basic = sys.modules["sympy"].Basic  # imported by the module pickle has just imported
    return isinstance(found, type) and issubclass(found, basic)


def _symbolic_result(found: Any) -> bool:
    """The symbolic layer's frozen result dataclasses, and the memo's read-only mappings."""
    if found is memo.read_only_mapping:
        return True
    return isinstance(found, type) and dataclasses.is_dataclass(found)


_FAMILIES = {"sympy": _sympy_expression, "pidob_design.symbolic": _symbolic_result}


class EarlyDerivations:
    """:func:`~pidob_design.symbolic.memo.derive_all` in a forked process, when a second CPU
    can run it.

    Its results are adopted when this process first needs a derivation, or forks, or calls
    :meth:`adopt` (:func:`~pidob_design.symbolic.memo.await_derivations`), whichever comes
    first. On one CPU, or where this process may not fork
    (:func:`~pidob_design.report.background.may_fork`: no fork start method, a daemonic
    process, other threads running), nothing is started: the derivations run when the report
    first needs them, as they would without this class.

    When the disk cache holds them, they are adopted from there at once and nothing is forked;
    derivations computed in the forked process are kept there when adopted.

    Parameters
    ----------
    announce : callable, optional
        Receives the derivations' outcome (their wall and CPU time in their process, or those
        of reading them) and True if they were read from the disk cache, when they are
        adopted.
    """

    def __init__(self, announce: Announce | None = None) -> None:
        self._running: BackgroundCompute | None = None
        self._read: BackgroundOutcome | None = None
        self._announce = announce
        start, cpu = time.perf_counter(), time.process_time()
        kept = read_object(
            DERIVATION_CACHE_KIND, derivation_parts(), expected=dict, families=_FAMILIES
        )
        if kept is not None:
            adopt_derivations(kept)
            self._read = BackgroundOutcome(
                None, time.perf_counter() - start, time.process_time() - cpu
            )
            await_derivations(self.adopt)  # announced when the report first needs them
        elif available_cpus() > 1 and may_fork():
            self._running = BackgroundCompute(derive_all)
            await_derivations(self.adopt)

    def adopt(self) -> BackgroundOutcome | None:
        """Wait for the derivations and keep their results in this process (once).

        Returns
        -------
        BackgroundOutcome or None
            The derivations' wall and CPU time in their process (or those of reading them from
            the disk cache); None when none was started, it was already adopted, or it failed
            (the report then derives here, and meets the same failure if it is one).
        """
        read, self._read = self._read, None
        if read is not None:
            if self._announce is not None:
                self._announce(read, True)
            return read
        running, self._running = self._running, None
        if running is None:
            return None
        try:
            outcome = running.result()
        except Exception:  # deriving here again reports any real failure
            return None
        adopt_derivations(outcome.value)
        store_object(DERIVATION_CACHE_KIND, derivation_parts(), outcome.value)
        if self._announce is not None:
            self._announce(outcome, False)
        return outcome

    def cancel(self) -> None:
        """Stop the derivations if they still run (the command ends early)."""
        running, self._running = self._running, None
        if running is not None:
            running.cancel()
