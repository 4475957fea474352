"""Backstepping z-dynamics (paper eqs. 8–14) against hand forms and numeric evaluation.

References: docs/theory.md §8 (ż1 = −α1 z1 + z2, ż2 = −(α2 − α1) z2 − e, stable iff α2 > α1, e → z1
= −1/((s + α1)(s + α2 − α1)), ‖·‖₁ = 1/(α1(α2 − α1))), docs/theory.md §9 (switching law
ż2 = α1 z2 − β sign(z2) − e, region |z2| < (β − b_e)/α1), scipy ``solve_ivp`` for the region.
"""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp
from scipy.integrate import solve_ivp

from pidob_design.symbolic.backstepping import (
    alpha_even,
    alpha_odd,
    backstepping_error_dynamics,
    error_bound,
    routh_first_column,
    switching_gain,
    switching_law_dynamics,
)

s = sp.Symbol("s")


@pytest.fixture(scope="module")
def loop():
    return backstepping_error_dynamics()


def test_z_dynamics_match_hand_derivation(loop):
    z1, z2 = loop.state
    e, ref = loop.estimation_error, loop.reference_acceleration
    assert sp.expand(loop.rates[0] - (-alpha_odd * z1 + z2)) == 0
    assert sp.expand(loop.rates[1] - (-(alpha_even - alpha_odd) * z2 - e + ref)) == 0
    assert loop.gyroscopic_residual.is_zero_matrix
    # Pitch and yaw have the same form in (α3, α4) and (α5, α6).
    for axis, rates in enumerate(loop.axis_rates[1:], start=1):
        odd, even = sp.symbols(f"alpha_{2 * axis + 1} alpha_{2 * axis + 2}", positive=True)
        zo, ze = sp.symbols(f"z_{2 * axis + 1} z_{2 * axis + 2}", real=True)
        error = sp.Symbol(f"e_{'xyz'[axis]}", real=True)
        reference = sp.Symbol(f"xddot_{2 * axis + 1}^d", real=True)
        assert sp.expand(rates[0] - (-odd * zo + ze)) == 0
        assert sp.expand(rates[1] - (-(even - odd) * ze - error + reference)) == 0


def test_z_dynamics_match_numeric_chain_rule():
    """Evaluate plant (eq. 1) + law (eq. 11) in numpy and differentiate z by the chain rule."""
    rng = np.random.default_rng(41)
    loop = backstepping_error_dynamics()
    for _ in range(5):
        inertia = rng.uniform(0.1, 0.5, 3)
        x = rng.normal(size=6)  # (φ, p, θ, q, ψ, r), Euler rates = body rates
        alpha = rng.uniform(1.0, 9.0, 6)
        d, dhat = rng.normal(size=3), rng.normal(size=3)
        omega = x[1::2]
        z_odd = -x[0::2]  # set-point 0
        z_even = alpha[0::2] * z_odd - omega
        Ixx, Iyy, Izz = inertia
        compensation = np.array(
            [(Izz - Iyy) * x[3] * x[5], (Ixx - Izz) * x[1] * x[5], (Iyy - Ixx) * x[1] * x[3]]
        )
        torque = compensation + inertia * (alpha[1::2] * z_even - alpha[0::2] ** 2 * z_odd - dhat)
        omega_rate = (torque - np.cross(omega, inertia * omega)) / inertia + d
        z_odd_rate = -omega
        z_even_rate = alpha[0::2] * z_odd_rate - omega_rate
        for axis in range(3):
            symbols = {
                sp.Symbol(f"alpha_{2 * axis + 1}", positive=True): alpha[2 * axis],
                sp.Symbol(f"alpha_{2 * axis + 2}", positive=True): alpha[2 * axis + 1],
                sp.Symbol(f"z_{2 * axis + 1}", real=True): z_odd[axis],
                sp.Symbol(f"z_{2 * axis + 2}", real=True): z_even[axis],
                sp.Symbol(f"e_{'xyz'[axis]}", real=True): d[axis] - dhat[axis],
                sp.Symbol(f"xddot_{2 * axis + 1}^d", real=True): 0.0,
            }
            derived = [float(v.subs(symbols)) for v in loop.axis_rates[axis]]
            assert derived[0] == pytest.approx(z_odd_rate[axis], rel=1e-12, abs=1e-12)
            assert derived[1] == pytest.approx(z_even_rate[axis], rel=1e-12, abs=1e-12)


def test_matrices_poles_and_stability(loop):
    assert sp.Matrix(loop.A_z) == sp.Matrix([[-alpha_odd, 1], [0, -(alpha_even - alpha_odd)]])
    assert sp.Matrix(loop.B_z) == sp.Matrix([[0], [-1]])
    assert set(loop.eigenvalues) == {-alpha_odd, alpha_odd - alpha_even}
    assert loop.stability_condition == sp.StrictGreaterThan(alpha_even, alpha_odd)
    # e → z1 (docs/theory.md §8) and its L1 norm.
    expected = -1 / ((s + alpha_odd) * (s + alpha_even - alpha_odd))
    assert sp.cancel(loop.error_to_z1 - expected) == 0
    assert sp.simplify(loop.error_to_z1_l1_norm - 1 / (alpha_odd * (alpha_even - alpha_odd))) == 0


def test_routh_first_column_cubic():
    # s³ + 2s² + 3s + 4: Routh column 1, 2, (2·3 − 1·4)/2 = 1, 4 (textbook construction).
    assert routh_first_column(sp.Poly(s**3 + 2 * s**2 + 3 * s + 4, s)) == (1, 2, 1, 4)
    # s³ + s² + s + 2 is unstable: the third entry is (1 − 2)/1 = −1.
    assert routh_first_column(sp.Poly(s**3 + s**2 + s + 2, s))[2] == -1


def test_lyapunov_derivative(loop):
    z1, z2 = loop.state
    e = loop.estimation_error
    # V = ½(z1² + z2²): V̇ = z1 ż1 + z2 ż2 with the docs/theory.md §8 dynamics.
    expected = z1 * (-alpha_odd * z1 + z2) + z2 * (-(alpha_even - alpha_odd) * z2 - e)
    assert sp.expand(loop.lyapunov_derivative - expected) == 0
    # V̇ < 0 for e = 0 iff the quadratic form is negative definite: α1(α2 − α1) > 1/4.
    for a1, a2, negative in [(5.0, 8.0, True), (1.0, 1.2, False), (1.0, 1.3, True)]:
        form = np.array([[-a1, 0.5], [0.5, -(a2 - a1)]])
        assert bool(np.all(np.linalg.eigvalsh(form) < 0)) is negative
        assert bool(loop.lyapunov_definite_condition.subs({alpha_odd: a1, alpha_even: a2})) is (
            negative
        )


def test_switching_law_dynamics_and_region():
    switching = switching_law_dynamics()
    z2 = sp.Symbol("z_2", real=True)
    e = sp.Symbol("e_x", real=True)
    # docs/theory.md §9.
    assert sp.expand(switching.z2_rate - (alpha_odd * z2 - switching_gain * sp.sign(z2) - e)) == 0
    assert (
        sp.simplify(switching.attraction_radius - (switching_gain - error_bound) / alpha_odd) == 0
    )
    assert (
        sp.simplify(switching.divergence_radius - (switching_gain + error_bound) / alpha_odd) == 0
    )


@pytest.mark.parametrize(
    ("start_factor", "error_sign", "diverges"),
    [(0.9, -1.0, False), (1.1, 1.0, True), (1.1, -1.0, True)],
    ids=["inside-worst-error", "outside-divergence-radius", "outside-worst-error"],
)
def test_switching_region_by_simulation(start_factor, error_sign, diverges):
    """ż2 = α1 z2 − β sign(z2) − e with constant e = ±b_e, integrated with scipy."""
    a1, beta, bound = 5.0, 1.0, 0.2
    switching = switching_law_dynamics()
    values = {alpha_odd: a1, switching_gain: beta, error_bound: bound}
    radius = float(switching.attraction_radius.subs(values))
    outer = float(switching.divergence_radius.subs(values))
    start = start_factor * (radius if not diverges or error_sign < 0 else outer)
    error = error_sign * bound

    def rate(_t, z):
        return [a1 * z[0] - beta * np.sign(z[0]) - error]

    def reaches_origin(_t, z):
        return z[0] - 1e-3 * radius

    def escapes(_t, z):
        return abs(z[0]) - 10 * abs(start)

    reaches_origin.terminal = escapes.terminal = True
    solution = solve_ivp(
        rate, (0.0, 2.0), [start], rtol=1e-9, atol=1e-12, events=(reaches_origin, escapes)
    )
    assert solution.status == 1  # stopped by an event, before 2 s
    escaped = solution.t_events[1].size == 1
    assert escaped is diverges


def test_alternative_law_is_global():
    z2 = sp.Symbol("z_2", real=True)
    switching = switching_law_dynamics(alpha_odd + switching_gain / sp.Abs(z2))
    assert switching.attraction_radius.subs({switching_gain: 1, error_bound: 0.5}) == sp.oo
    assert switching.attraction_radius.subs({switching_gain: 1, error_bound: 2}) == 0
