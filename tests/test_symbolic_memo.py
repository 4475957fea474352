"""Remembered derivations (pidob_design.symbolic.memo): computed once, carried between processes.

Reference: the derivation computed afresh in this process; a result adopted from a pickle must
equal it and be used instead of computing it again.
"""

from __future__ import annotations

import os
import pickle

import sympy as sp

from pidob_design.symbolic import memo
from pidob_design.symbolic.memo import (
    adopt_derivations,
    await_derivations,
    computed_derivations,
    derivation,
    derive_all,
)
from pidob_design.symbolic.observer import observer_error_dynamics

CALLS: list[int] = []


@derivation(maxsize=2)
def _square(value: int) -> int:
    CALLS.append(value)
    return value * value


def _fresh() -> None:
    _square.cache_clear()
    CALLS.clear()


def test_each_argument_is_computed_once_and_the_least_recent_goes_first() -> None:
    _fresh()
    assert [_square(2), _square(2), _square(3)] == [4, 4, 9]
    assert CALLS == [2, 3]
    _square(2)  # 2 is now the most recent: 4 pushes 3 out
    _square(4)
    _square(2)
    _square(3)
    assert CALLS == [2, 3, 4, 3]


def test_adopted_results_are_used_instead_of_computing() -> None:
    _fresh()
    _square(5)
    snapshot = pickle.loads(pickle.dumps(computed_derivations()))
    assert snapshot[_square.name] == [((5,), 25)]
    _fresh()
    adopt_derivations({**snapshot, "no.such.derivation": [((), 1)]})
    assert _square(5) == 25
    assert CALLS == []


def test_a_result_computed_here_is_kept_over_an_adopted_one() -> None:
    _fresh()
    _square(6)
    adopt_derivations({_square.name: [((6,), -1)]})
    assert _square(6) == 36


def test_a_pending_adoption_runs_once_before_the_next_derivation_computed_here() -> None:
    _fresh()
    adoptions: list[str] = []

    def adopt() -> None:
        adoptions.append("adopted")
        adopt_derivations({_square.name: [((7,), 49)]})

    await_derivations(adopt)
    assert _square(7) == 49
    _square(8)
    assert adoptions == ["adopted"]
    assert CALLS == [8]


def test_a_pending_adoption_runs_before_a_fork() -> None:
    adoptions: list[str] = []
    await_derivations(lambda: adoptions.append("adopted"))
    child = os.fork()
    if child == 0:  # the child inherits nothing pending
        os._exit(3 if memo._PENDING else 0)
    _, status = os.waitpid(child, 0)
    assert os.waitstatus_to_exitcode(status) == 0
    assert adoptions == ["adopted"]


def test_every_derivation_of_a_report_crosses_a_pickle_unchanged() -> None:
    snapshot = pickle.loads(pickle.dumps(derive_all(), protocol=pickle.HIGHEST_PROTOCOL))
    computed = observer_error_dynamics()
    (adopted,) = [result for _, result in snapshot[observer_error_dynamics.name]]
    assert adopted == computed and adopted is not computed
    assert sp.simplify(adopted.A - computed.A) == sp.zeros(*computed.A.shape)
    assert dict(adopted.transfer_functions) == dict(computed.transfer_functions)
    names = {name.rsplit(".", 1)[-1] for name in snapshot}
    assert {"observer_error_dynamics", "backstepping_error_dynamics", "derivation_latex"} <= names
    observer_error_dynamics.cache_clear()
    adopt_derivations(snapshot)
    assert observer_error_dynamics() is adopted
