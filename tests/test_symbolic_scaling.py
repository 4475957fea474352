"""ρ-scaling laws and their limits (docs/theory.md §6), symbolic limits against numerics.

References: docs/theory.md §6 (linear law: one pole → −∞, the other → −k2⁰/k1⁰, ramp error k1⁰/k2⁰
constant; high-gain: both poles ∝ ρ, ζ fixed; bandwidth law: double pole −ω_o, ζ = 1), paper
eq. 5 for the rescaled matrices, python-control ``bandwidth`` for the bandwidth limit.
"""

from __future__ import annotations

import control
import numpy as np
import pytest
import sympy as sp

from pidob_design.symbolic import bridge
from pidob_design.symbolic.scaling import (
    SCALING_LAWS,
    base_gain_1,
    base_gain_2,
    paper_rescaled_dynamics,
    scale,
    scaling_law,
    scaling_law_gains,
)

K1_BASE, K2_BASE = 10.0, 100.0
BASE = {base_gain_1: K1_BASE, base_gain_2: K2_BASE}
a = sp.Symbol("a", real=True)


@pytest.mark.parametrize(
    ("law", "expected_k1", "expected_k2"),
    [
        ("linear", scale * base_gain_1, scale * base_gain_2),
        ("high-gain", scale * base_gain_1, scale**2 * base_gain_2),
        ("bandwidth", 2 * scale * sp.sqrt(base_gain_2), scale**2 * base_gain_2),
    ],
    ids=SCALING_LAWS,
)
def test_law_gains(law, expected_k1, expected_k2):
    k1, k2 = scaling_law_gains(law)
    assert sp.simplify(k1 - expected_k1) == 0 and sp.simplify(k2 - expected_k2) == 0


def test_unknown_law():
    with pytest.raises(ValueError, match="law: unknown scaling law 'cubic'"):
        scaling_law_gains("cubic")


def test_linear_law_limits_and_numbers():
    law = scaling_law("linear")
    assert law.limits[0] == -sp.oo
    assert sp.simplify(law.limits[1] + base_gain_2 / base_gain_1) == 0
    assert sp.simplify(law.ramp_steady_error_limit - a * base_gain_1 / base_gain_2) == 0
    assert not law.converges
    # Numbers: the slow pole approaches −k2⁰/k1⁰ = −10 and the fast one grows like −ρ k1⁰.
    rho = np.array([1e2, 1e4, 1e6])
    k1, k2 = bridge.scaled_gains("linear", rho, K1_BASE, K2_BASE)
    poles = bridge.observer_poles(k1, k2)
    slow = poles[..., 1].real
    errors = np.abs(slow + K2_BASE / K1_BASE)
    assert np.all(np.diff(errors) < 0) and errors[-1] < 1e-4
    # Fast pole = −k1 − slow pole (Vieta), so λ_fast/ρ = −k1⁰ + O(1/ρ): growth rate −k1⁰.
    assert law.growth_rates == (-base_gain_1, 0)
    np.testing.assert_allclose(poles[..., 0].real, -k1 - slow, rtol=1e-12)
    assert poles[-1, 0].real / rho[-1] == pytest.approx(-K1_BASE, rel=1e-5)
    np.testing.assert_allclose(bridge.observer_ramp_error(k1, k2), K1_BASE / K2_BASE, rtol=1e-14)
    # The d → d̂ bandwidth saturates at (k2⁰/k1⁰)·√(10^0.3 − 1) (python-control at ρ = 1e4).
    limit = float(law.bandwidth_limit.subs(BASE))
    assert limit == pytest.approx(K2_BASE / K1_BASE * np.sqrt(10**0.3 - 1), rel=1e-14)
    reference = control.bandwidth(control.tf([k2[1]], [1, k1[1], k2[1]]))
    assert reference == pytest.approx(limit, rel=1e-3)


def test_high_gain_law_scales_both_poles():
    law = scaling_law("high-gain")
    assert law.limits == (-sp.oo, -sp.oo)
    assert law.converges
    assert sp.simplify(law.damping_ratio - base_gain_1 / (2 * sp.sqrt(base_gain_2))) == 0
    assert sp.simplify(law.ramp_steady_error * scale - a * base_gain_1 / base_gain_2) == 0
    base_poles = bridge.observer_poles(K1_BASE, K2_BASE)
    for rho in (3.0, 300.0):
        k1, k2 = bridge.scaled_gains("high-gain", rho, K1_BASE, K2_BASE)
        np.testing.assert_allclose(bridge.observer_poles(k1, k2) / rho, base_poles, rtol=1e-12)
    growth = np.array([complex(sp.N(g.subs(BASE))) for g in law.growth_rates])
    np.testing.assert_allclose(growth, base_poles, rtol=1e-12)


def test_bandwidth_law_double_pole():
    law = scaling_law("bandwidth")
    omega_o = scale * sp.sqrt(base_gain_2)
    assert all(sp.simplify(v + omega_o) == 0 for v in law.eigenvalues)
    assert law.damping_ratio == 1 and law.converges
    assert sp.simplify(law.ramp_steady_error - 2 * a / omega_o) == 0
    k1, k2 = bridge.scaled_gains("bandwidth", 5.0, K1_BASE, K2_BASE)
    np.testing.assert_allclose(bridge.observer_poles(k1, k2), [-50.0, -50.0], rtol=1e-12)


def test_paper_eq5_rescaling_and_singular_limit():
    rescaled = paper_rescaled_dynamics()
    # Paper eq. 5 (per axis): (1/ρ)ẋ = [[−ρ1⁰, 1/ρ], [−ρ2⁰, 0]] x + [0; 1/ρ] ζ.
    assert sp.Matrix(rescaled.A_over_rho) == sp.Matrix(
        [[-base_gain_1, 1 / scale], [-base_gain_2, 0]]
    )
    assert sp.Matrix(rescaled.B_over_rho) == sp.Matrix([[0], [1 / scale]])
    assert sorted(rescaled.A_limit_eigenvalues, key=str) == sorted([-base_gain_1, 0], key=str)
