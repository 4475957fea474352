"""Discrete-time checks (pidob_design.lti.discrete) against python-control's sample_system.

References: control.sample_system(..., method="euler" | "zoh") (python-control 0.10, through
scipy.signal.cont2discrete), and the closed form |1 + Ts λ| < 1 ⇔ Ts < 2(−Re λ)/|λ|².
"""

from __future__ import annotations

import json

import control
import numpy as np
import pytest

from pidob_design.errors import UsageError
from pidob_design.lti.discrete import check_discretisation, euler_stability_limit
from pidob_design.lti.observer_metrics import observer_poles

GAINS = {"paper": (10.0, 100.0), "overdamped": (50.0, 100.0), "critical": (20.0, 100.0)}


def _error_system(k1: float, k2: float) -> control.StateSpace:
    return control.ss([[-k1, 1.0], [-k2, 0.0]], [[0.0], [1.0]], np.eye(2), np.zeros((2, 1)))


def _assert_same_eigenvalues(actual, expected, rtol):
    actual = np.sort_complex(np.asarray(actual, dtype=complex))
    expected = np.sort_complex(np.asarray(expected, dtype=complex))
    # Eigenvalues of a computed matrix are accurate to about eps·‖Φ‖ in absolute terms.
    np.testing.assert_allclose(actual, expected, rtol=rtol, atol=1e-14)


@pytest.mark.parametrize("name", list(GAINS))
@pytest.mark.parametrize("period", [1e-3, 0.05, 0.3])
def test_eigenvalues_match_python_control_sampling(name, period):
    k1, k2 = GAINS[name]
    check = check_discretisation(observer_poles(k1, k2), period)
    system = _error_system(k1, k2)
    for method, eigenvalues in (("euler", check.euler_eigenvalues), ("zoh", check.zoh_eigenvalues)):
        sampled = control.sample_system(system, period, method=method)
        # A double pole (critical damping) is only √eps-conditioned in np.linalg.eigvals.
        _assert_same_eigenvalues(
            eigenvalues, control.poles(sampled), 1e-7 if name == "critical" else 1e-12
        )


def test_paper_gains_euler_limit_and_flags():
    poles = observer_poles(10.0, 100.0)
    # Complex poles: Ts < k1/k2 = 0.1 s.
    np.testing.assert_allclose(euler_stability_limit(poles), 0.1, rtol=1e-14)
    inside = check_discretisation(poles, 0.1 * (1 - 1e-9))
    outside = check_discretisation(poles, 0.1 * (1 + 1e-9))
    assert inside.euler_stable and not outside.euler_stable
    assert inside.euler_stability_margin > 0 > outside.euler_stability_margin
    # ZOH of a stable observer is stable for every Ts: |exp(λ Ts)| = exp(Re λ Ts) < 1.
    assert outside.zoh_stable and outside.zoh_largest_stable_period is None
    np.testing.assert_allclose(
        outside.zoh_spectral_radius, np.exp(-5.0 * outside.sample_period), rtol=1e-14
    )


def test_real_poles_euler_limit_is_two_over_the_fast_pole():
    poles = observer_poles(50.0, 100.0)
    fast = np.max(np.abs(poles))
    np.testing.assert_allclose(euler_stability_limit(poles), 2.0 / fast, rtol=1e-14)


def test_unstable_and_marginal_observers_have_no_stable_period():
    for k1, k2 in [(-1.0, 4.0), (0.0, 4.0), (3.0, 0.0)]:
        check = check_discretisation(observer_poles(k1, k2), 0.01)
        assert not check.euler_stable and not check.zoh_stable
        assert check.euler_largest_stable_period == 0.0
        assert check.zoh_largest_stable_period == 0.0
        json.dumps(check.to_dict(), allow_nan=False)


@pytest.mark.parametrize("period", [0.0, -1.0, float("nan"), float("inf")])
def test_bad_sample_period_is_a_usage_error(period):
    with pytest.raises(UsageError, match="sample_period"):
        check_discretisation(observer_poles(10.0, 100.0), period)


def test_to_dict_and_html():
    check = check_discretisation(observer_poles(10.0, 100.0), 0.01)
    data = check.to_dict()
    assert data["ts"] == 0.01
    assert data["zoh"]["largest_stable_ts"] is None
    assert data["euler"]["eigenvalues"][0] == pytest.approx([0.95, -0.0866025403784439], rel=1e-12)
    assert "<table>" in check._repr_html_()
