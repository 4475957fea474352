"""Derivations computed once per process, whose results one process can hand to another.

Every derivation of this layer is a pure function of its arguments (most take none) and costs
tenths of a second of sympy, so each is remembered, as by :func:`functools.lru_cache`. Unlike
``lru_cache``, :func:`derivation` keeps its results where :func:`computed_derivations` can
collect them and :func:`adopt_derivations` can put them back: a report derives in a forked
process while the main one imports the rest of the toolbox, and the main one adopts the
results instead of deriving them again (:mod:`pidob_design.report.early`). The results cross
between the processes of one run as a pickle (sympy expressions and the frozen dataclasses of
this layer), which the report also keeps in its disk cache for the next run.

While such results are on their way (:func:`await_derivations`), the first derivation this
process would compute waits for them instead, and so does every fork: no process computes what
another is computing, and no child inherits a wait that is not its own.
"""

from __future__ import annotations

import copyreg
import functools
import os
from collections import OrderedDict
from collections.abc import Callable, Hashable, Mapping
from types import MappingProxyType
from typing import Any, Generic, TypeVar

__all__ = [
    "Derivation",
    "Snapshot",
    "adopt_derivations",
    "await_derivations",
    "computed_derivations",
    "derivation",
    "derive_all",
    "read_only_mapping",
    "settle_derivations",
]

Result = TypeVar("Result")

Snapshot = dict[str, list[tuple[tuple[Hashable, ...], Any]]]
"""Results of every derivation: qualified function name → [(arguments, result), ...]."""

_REGISTRY: dict[str, Derivation[Any]] = {}
_PENDING: list[Callable[[], None]] = []
"""Functions that adopt results computed elsewhere (:func:`await_derivations`), not yet run."""


def settle_derivations() -> None:
    """Adopt the results on their way now (:func:`await_derivations`), in the order awaited."""
    while _PENDING:
        _PENDING.pop(0)()


os.register_at_fork(before=settle_derivations)


def read_only_mapping(items: dict[Any, Any]) -> MappingProxyType:
    """``MappingProxyType(items)``: how the results' read-only mappings are unpickled."""
    return MappingProxyType(items)


# The results' read-only mappings (types.MappingProxyType) pickle as the dict they show.
copyreg.pickle(MappingProxyType, lambda proxy: (read_only_mapping, (dict(proxy),)))


class Derivation(Generic[Result]):
    """A remembered derivation: ``function(*arguments)`` computed once per argument tuple.

    Parameters
    ----------
    function : callable
        A pure function of hashable positional arguments.
    maxsize : int
        Results kept; the least recently used goes first.
    """

    def __init__(self, function: Callable[..., Result], maxsize: int) -> None:
        functools.update_wrapper(self, function)
        self._function = function
        self._maxsize = maxsize
        self._results: OrderedDict[tuple[Hashable, ...], Result] = OrderedDict()
        self.name = f"{function.__module__}.{function.__qualname__}"

    def __call__(self, *arguments: Hashable) -> Result:
        if arguments not in self._results and _PENDING:
            settle_derivations()  # results computed elsewhere may hold this one
        try:
            result = self._results[arguments]
        except KeyError:
            result = self._function(*arguments)
            self._keep(arguments, result)
        else:
            self._results.move_to_end(arguments)
        return result

    def _keep(self, arguments: tuple[Hashable, ...], result: Result) -> None:
        self._results[arguments] = result
        self._results.move_to_end(arguments)
        while len(self._results) > self._maxsize:
            self._results.popitem(last=False)

    def cache_clear(self) -> None:
        """Forget every result (as ``lru_cache``'s method of that name)."""
        self._results.clear()

    def results(self) -> list[tuple[tuple[Hashable, ...], Result]]:
        """The results kept, oldest first."""
        return list(self._results.items())

    def adopt(self, results: list[tuple[tuple[Hashable, ...], Result]]) -> None:
        """Keep ``results`` as if computed here; a result already computed here stays."""
        for arguments, result in results:
            if arguments not in self._results:
                self._keep(arguments, result)


def derivation(maxsize: int = 1) -> Callable[[Callable[..., Result]], Derivation[Result]]:
    """Decorate a derivation: remembered like ``lru_cache(maxsize)``, and collectable."""

    def decorate(function: Callable[..., Result]) -> Derivation[Result]:
        remembered = Derivation(function, maxsize)
        _REGISTRY[remembered.name] = remembered
        return remembered

    return decorate


def computed_derivations() -> Snapshot:
    """The results every derivation of this process has kept."""
    return {name: item.results() for name, item in _REGISTRY.items() if item.results()}


def adopt_derivations(snapshot: Mapping[str, list[tuple[tuple[Hashable, ...], Any]]]) -> None:
    """Keep the results of ``snapshot`` (from :func:`computed_derivations` in a process of the
    same code); names no derivation of this process has are ignored."""
    for name, results in snapshot.items():
        remembered = _REGISTRY.get(name)
        if remembered is not None:
            remembered.adopt(results)


def await_derivations(adopt: Callable[[], None]) -> None:
    """Have ``adopt`` run before the next derivation computed here, and before the next fork.

    ``adopt`` waits for results computed in another process and passes them to
    :func:`adopt_derivations`; it runs once, whichever comes first.
    """
    _PENDING.append(adopt)


def derive_all() -> Snapshot:
    """Run every derivation a report typesets and return them all (about 1.7 s of sympy).

    The observer (eqs. 1–4), the backstepping loop and its switching law (eqs. 8–13), the
    ρ-scaling laws (eq. 5 and the others), the lumped disturbance (eq. 16) and their LaTeX.
    """
    from pidob_design.symbolic.backstepping import (
        backstepping_error_dynamics,
        switching_law_dynamics,
    )
    from pidob_design.symbolic.latex import derivation_latex
    from pidob_design.symbolic.mismatch import inertia_mismatch
    from pidob_design.symbolic.observer import observer_error_dynamics
    from pidob_design.symbolic.scaling import scaling_laws

    observer_error_dynamics()
    backstepping_error_dynamics()
    switching_law_dynamics()
    scaling_laws()
    inertia_mismatch()
    derivation_latex()
    return computed_derivations()
