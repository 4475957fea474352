"""Symbolic derivation of the backstepping loop (paper eqs. 6–14, docs/theory.md §8–9).

The paper's model takes Euler rates equal to body rates: X = (φ, φ̇, θ, θ̇, ψ, ψ̇) with
ω = (x2, x4, x6) and ẋ2 from eq. 1. With the tracking errors z1 = x1ᵈ − x1, the virtual
control x2ᵈ = α1 z1 + ẋ1ᵈ and z2 = x2ᵈ − x2, the composite law (eqs. 11–13) is substituted into
the plant and the z-dynamics are obtained by differentiating z1, z2 in time, never typed in.

Per axis the result is ż1 = −α1 z1 + z2 and ż2 = −(α2 − α1) z2 − e + ẍ1ᵈ, where e = d − d̂ is
the observer's estimation error of that axis; the last term vanishes for a set-point, as in
the paper's simulation (x1ᵈ = 0).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import sympy as sp

from pidob_design.serialisation import Serialisable
from pidob_design.symbolic.memo import derivation
from pidob_design.symbolic.observer import laplace_variable, observer_model, rational_cancel
from pidob_design.symbolic.serialise import expression_text

__all__ = [
    "BacksteppingDerivation",
    "SwitchingLawDerivation",
    "alpha_even",
    "alpha_odd",
    "backstepping_error_dynamics",
    "error_bound",
    "routh_first_column",
    "switching_gain",
    "switching_law_dynamics",
]

alpha_odd = sp.Symbol("alpha_1", positive=True)
"""Per-axis first backstepping gain (α1, α3 or α5) in 1/s."""
alpha_even = sp.Symbol("alpha_2", positive=True)
"""Per-axis second backstepping gain (α2, α4 or α6) in 1/s."""
switching_gain = sp.Symbol("beta", positive=True)
"""Switching gain β of the law α2 = β/|z2|, in rad/s²."""
error_bound = sp.Symbol("b_e", nonnegative=True)
"""Bound b_e ≥ sup |e| of the observer's estimation error, in rad/s²."""

_time = sp.Symbol("t", real=True)
_axis_names = ("roll", "pitch", "yaw")


def routh_first_column(polynomial: sp.Poly) -> tuple[sp.Expr, ...]:
    """Return the first column of the Routh array of ``polynomial`` (descending powers).

    A polynomial with positive leading coefficient is Hurwitz iff every entry is positive.
    """
    coefficients = polynomial.all_coeffs()
    rows = [coefficients[0::2], coefficients[1::2]]
    width = len(rows[0])
    rows = [row + [sp.S.Zero] * (width - len(row)) for row in rows]
    while len(rows) < len(coefficients):
        upper, lower = rows[-2], rows[-1]
        pivot = lower[0]
        new = [
            sp.simplify((pivot * upper[j + 1] - upper[0] * lower[j + 1]) / pivot)
            for j in range(width - 1)
        ] + [sp.S.Zero]
        rows.append(new)
    return tuple(sp.factor(row[0]) for row in rows)


@dataclass(frozen=True)
class BacksteppingDerivation:
    """Per-axis closed-loop error dynamics of the constant-gain backstepping law.

    Attributes
    ----------
    state : ImmutableMatrix
        (z1, z2) of the roll axis; the other axes have the same form with (α3, α4), (α5, α6).
    tracking_errors : ImmutableMatrix
        (z1, z2) in terms of the measured x_1, x_2 and the reference x_1^d, xdot_1^d:
        z1 = x1ᵈ − x1 and z2 = α1 z1 + ẋ1ᵈ − x2.
    estimation_error : sympy.Symbol
        e = d_x − d̂_x.
    reference_acceleration : sympy.Symbol
        ẍ1ᵈ, which the law of eq. 11 does not feed forward.
    rates : ImmutableMatrix
        (ż1, ż2) as derived, including the ẍ1ᵈ term.
    axis_rates : tuple of ImmutableMatrix
        (ż1, ż2) of roll, pitch and yaw, each in its own gains.
    gyroscopic_residual : ImmutableMatrix
        Gyroscopic terms left in ẋ2, ẋ4, ẋ6 after the law's compensation: zero.
    A_z, B_z : ImmutableMatrix
        ż = A_z z + B_z e at a set-point (ẍ1ᵈ = 0), by Jacobian.
    characteristic_polynomial : sympy.Poly
        det(sI − A_z) = s² + α2 s + α1(α2 − α1).
    eigenvalues : tuple of sympy.Expr
        −α1 and −(α2 − α1).
    routh_column : tuple of sympy.Expr
        First column of the Routh array.
    stability_condition : sympy.Expr
        The Routh conditions reduced for α1 > 0: α2 > α1.
    lyapunov_function, lyapunov_derivative : sympy.Expr
        V = ½(z1² + z2²) and V̇ along the set-point dynamics.
    lyapunov_definite_condition : sympy.Expr
        Condition for V̇ < 0 when e = 0 (Sylvester): α1(α2 − α1) > 1/4.
    error_to_z1 : sympy.Expr
        Transfer function e → z1: −1/((s + α1)(s + α2 − α1)).
    error_to_z1_l1_norm : sympy.Expr
        ‖h‖₁ = 1/(α1(α2 − α1)); h is sign-definite (a product of two first-order lags).
    """

    state: sp.ImmutableMatrix
    tracking_errors: sp.ImmutableMatrix
    estimation_error: sp.Symbol
    reference_acceleration: sp.Symbol
    rates: sp.ImmutableMatrix
    axis_rates: tuple[sp.ImmutableMatrix, sp.ImmutableMatrix, sp.ImmutableMatrix]
    gyroscopic_residual: sp.ImmutableMatrix
    A_z: sp.ImmutableMatrix
    B_z: sp.ImmutableMatrix
    characteristic_polynomial: sp.Poly
    eigenvalues: tuple[sp.Expr, sp.Expr]
    routh_column: tuple[sp.Expr, ...]
    stability_condition: sp.Expr
    lyapunov_function: sp.Expr
    lyapunov_derivative: sp.Expr
    lyapunov_definite_condition: sp.Expr
    error_to_z1: sp.Expr
    error_to_z1_l1_norm: sp.Expr

    def to_dict(self) -> dict[str, Any]:
        """Return a JSON-safe dictionary with the expressions as strings."""
        return {
            "rates": [str(v) for v in self.rates],
            "A_z": [[str(v) for v in row] for row in self.A_z.tolist()],
            "B_z": [[str(v) for v in row] for row in self.B_z.tolist()],
            "char_poly": str(self.characteristic_polynomial.as_expr()),
            "eigenvalues": [str(v) for v in self.eigenvalues],
            "stability_condition": str(self.stability_condition),
            "lyapunov_derivative": str(self.lyapunov_derivative),
            "lyapunov_definite_condition": str(self.lyapunov_definite_condition),
            "error_to_z1": str(self.error_to_z1),
            "error_to_z1_l1_norm": str(self.error_to_z1_l1_norm),
        }


def _composite_law(
    states: list[sp.Expr], errors: list[tuple[sp.Expr, sp.Expr]], gains: list[tuple[sp.Symbol, ...]]
) -> sp.ImmutableMatrix:
    """The composite law of eqs. 11–13, as the paper writes it."""
    model = observer_model()
    I_xx, I_yy, I_zz = (model.inertia[i, i] for i in range(3))
    x2, x4, x6 = states[1], states[3], states[5]
    dhat = model.disturbance_hat
    compensation = ((I_zz - I_yy) * x4 * x6, (I_xx - I_zz) * x2 * x6, (I_yy - I_xx) * x2 * x4)
    inertia = (I_xx, I_yy, I_zz)
    return sp.ImmutableMatrix(
        [
            compensation[i]
            + inertia[i] * (gains[i][1] * errors[i][1] - gains[i][0] ** 2 * errors[i][0] - dhat[i])
            for i in range(3)
        ]
    )


@derivation(maxsize=1)
def backstepping_error_dynamics() -> BacksteppingDerivation:
    """Derive the z-dynamics of the composite backstepping law (eqs. 11–13) and its properties.

    Returns
    -------
    BacksteppingDerivation

    Examples
    --------
    >>> backstepping_error_dynamics().eigenvalues
    (-alpha_1, alpha_1 - alpha_2)
    """
    model = observer_model()
    s = laplace_variable
    gains = [
        (
            sp.Symbol(f"alpha_{2 * i + 1}", positive=True),
            sp.Symbol(f"alpha_{2 * i + 2}", positive=True),
        )
        for i in range(3)
    ]
    angle = [sp.Function(f"x_{2 * i + 1}")(_time) for i in range(3)]
    rate = [sp.Function(f"x_{2 * i + 2}")(_time) for i in range(3)]
    reference = [sp.Function(f"x_{2 * i + 1}^d")(_time) for i in range(3)]
    states = [value for pair in zip(angle, rate, strict=True) for value in pair]
    z_odd = [reference[i] - angle[i] for i in range(3)]
    virtual = [gains[i][0] * z_odd[i] + reference[i].diff(_time) for i in range(3)]
    z_even = [virtual[i] - rate[i] for i in range(3)]
    law = _composite_law(states, list(zip(z_odd, z_even, strict=True)), gains)
    omega_subs = dict(zip(model.omega, rate, strict=True))  # Euler rates = body rates
    plant = model.plant_rate.subs(omega_subs).subs(dict(zip(model.torque, law, strict=True)))
    gyroscopic_residual = sp.ImmutableMatrix(
        rational_cancel(
            plant
            - sp.ImmutableMatrix(
                [
                    gains[i][1] * z_even[i]
                    - gains[i][0] ** 2 * z_odd[i]
                    + model.disturbance[i]
                    - model.disturbance_hat[i]
                    for i in range(3)
                ]
            )
        )
    )
    kinematics = {}
    for i in range(3):
        kinematics[angle[i].diff(_time)] = rate[i]
        kinematics[rate[i].diff(_time)] = plant[i]

    axis_rates = []
    for i in range(3):
        z1, z2 = sp.symbols(f"z_{2 * i + 1} z_{2 * i + 2}", real=True)
        error = sp.Symbol(f"e_{model.disturbance[i].name[-1]}", real=True)
        acceleration = sp.Symbol(f"xddot_{2 * i + 1}^d", real=True)
        velocity = sp.Symbol(f"xdot_{2 * i + 1}^d", real=True)
        position = sp.Symbol(f"x_{2 * i + 1}^d", real=True)
        raw = [z_odd[i].diff(_time).subs(kinematics), z_even[i].diff(_time).subs(kinematics)]
        in_errors = {
            reference[i].diff(_time, 2): acceleration,
            reference[i].diff(_time): velocity,
        }
        back = {
            angle[i]: position - z1,
            rate[i]: gains[i][0] * z1 + velocity - z2,
            reference[i]: position,
            model.disturbance_hat[i]: model.disturbance[i] - error,
        }
        axis_rates.append(
            sp.ImmutableMatrix([sp.expand(sp.cancel(v.subs(in_errors).subs(back))) for v in raw])
        )

    generic = {gains[0][0]: alpha_odd, gains[0][1]: alpha_even}
    measured = {
        reference[0].diff(_time): sp.Symbol("xdot_1^d", real=True),
        reference[0]: sp.Symbol("x_1^d", real=True),
        angle[0]: sp.Symbol("x_1", real=True),
        rate[0]: sp.Symbol("x_2", real=True),
    }
    tracking_errors = sp.ImmutableMatrix(
        [sp.expand(z_odd[0].subs(measured)), sp.expand(z_even[0].subs(measured).subs(generic))]
    )
    z1, z2 = sp.symbols("z_1 z_2", real=True)
    error = sp.Symbol("e_x", real=True)
    acceleration = sp.Symbol("xddot_1^d", real=True)
    rates = sp.ImmutableMatrix(axis_rates[0].subs(generic))
    state = sp.ImmutableMatrix([z1, z2])
    set_point = rates.subs(acceleration, 0)
    A_z = sp.ImmutableMatrix(set_point.jacobian(state))
    B_z = sp.ImmutableMatrix(set_point.jacobian(sp.Matrix([error])))
    rest = (set_point - A_z * state - B_z * error).applyfunc(sp.expand)
    if rest != sp.zeros(2, 1):  # pragma: no cover - a derivation bug
        raise ArithmeticError(f"z-dynamics not linear in (z, e): rest {rest}")

    char_poly = sp.Poly(sp.Matrix(A_z).charpoly(s).as_expr(), s)
    eigenvalues = tuple(sorted(sp.roots(char_poly, s), key=lambda v: sp.default_sort_key(v)))
    routh = routh_first_column(char_poly)
    stability_condition = _reduce_positive(routh)

    lyapunov = (z1**2 + z2**2) / 2
    lyapunov_rate = sp.expand(
        sum(sp.diff(lyapunov, v) * r for v, r in zip(state, set_point, strict=True))
    )
    quadratic = sp.hessian(lyapunov_rate.subs(error, 0), state) / 2
    minors = [sp.factor(quadratic[0, 0]), sp.factor(sp.Matrix(quadratic).det())]
    if minors[0] != -alpha_odd:  # pragma: no cover - a derivation bug
        raise ArithmeticError("unexpected leading minor")
    definite = sp.solve(minors[1] > 0, alpha_even)
    output = sp.Matrix([[1, 0]])
    error_to_z1 = sp.factor(sp.cancel((output * (s * sp.eye(2) - A_z).inv() * B_z)[0, 0]))
    return BacksteppingDerivation(
        state=state,
        tracking_errors=tracking_errors,
        estimation_error=error,
        reference_acceleration=acceleration,
        rates=rates,
        axis_rates=(axis_rates[0], axis_rates[1], axis_rates[2]),
        gyroscopic_residual=gyroscopic_residual,
        A_z=A_z,
        B_z=B_z,
        characteristic_polynomial=char_poly,
        eigenvalues=(eigenvalues[0], eigenvalues[1]),
        routh_column=routh,
        stability_condition=stability_condition,
        lyapunov_function=lyapunov,
        lyapunov_derivative=lyapunov_rate,
        lyapunov_definite_condition=definite,
        error_to_z1=error_to_z1,
        error_to_z1_l1_norm=_stable_l1_norm(error_to_z1),
    )


def _stable_l1_norm(transfer_function: sp.Expr) -> sp.Expr:
    """‖h‖₁ of e → z1 on the stable region α2 > α1.

    h = −(e^{−α1 t} ⋆ e^{−(α2−α1) t}) is a convolution of two positive functions, so it keeps
    one sign and ‖h‖₁ = |H(0)|; |·| is resolved with α2 = α1 + c, c > 0.
    """
    gap = sp.Symbol("c", positive=True)
    dc_gain = transfer_function.subs(laplace_variable, 0).subs(alpha_even, alpha_odd + gap)
    return sp.factor(sp.simplify(sp.Abs(dc_gain)).subs(gap, alpha_even - alpha_odd))


def _reduce_positive(column: tuple[sp.Expr, ...]) -> sp.Expr:
    """Reduce "every Routh entry > 0" to one relation in α2, given α1 > 0.

    The reduced form α2 > α1 is accepted only after checking that it implies every entry is
    positive (α2 = α1 + t, t > 0) and that its violation makes one entry non-positive
    (α2 = α1 − t, t ≥ 0).
    """
    t_positive = sp.Symbol("t", positive=True)
    t_nonnegative = sp.Symbol("t", nonnegative=True)
    inside = all(
        sp.simplify(c.subs(alpha_even, alpha_odd + t_positive)).is_positive for c in column
    )
    outside = any(
        sp.simplify(c.subs(alpha_even, alpha_odd - t_nonnegative)).is_nonpositive for c in column
    )
    if not (inside and outside):  # pragma: no cover - a derivation bug
        raise ArithmeticError(f"Routh column {column} does not reduce to alpha_2 > alpha_1")
    return sp.StrictGreaterThan(alpha_even, alpha_odd)


@dataclass(frozen=True)
class SwitchingLawDerivation(Serialisable):
    """The z2-dynamics under the switching law α2 = β/|z2| (paper section IV.B, eq. 14).

    Attributes
    ----------
    gain_law : sympy.Expr
        α2 as a function of z2: β/|z2|.
    z2_rate : sympy.Expr
        ż2 = α1 z2 − β sign(z2) − e, valid for z2 ≠ 0 (checked on both signs).
    lyapunov_derivative : sympy.Expr
        V̇ for V = ½(z1² + z2²): −α1 z1² + z1 z2 + α1 z2² − β|z2| − z2 e.
    attraction_radius : sympy.Expr
        (β − b_e)/α1: |z2| shrinks for every |e| ≤ b_e iff |z2| is below it (needs β > b_e).
    divergence_radius : sympy.Expr
        (β + b_e)/α1: above it |z2| grows for every |e| ≤ b_e.
    """

    gain_law: sp.Expr
    z2_rate: sp.Expr
    lyapunov_derivative: sp.Expr
    attraction_radius: sp.Expr
    divergence_radius: sp.Expr

    json_fallback = staticmethod(expression_text)


def switching_law_dynamics(gain_law: sp.Expr | None = None) -> SwitchingLawDerivation:
    """Derive the z2-dynamics and the region of attraction of a state-dependent α2.

    Parameters
    ----------
    gain_law : sympy.Expr, optional
        α2 as an expression in ``z_2`` (real symbol), α1 and β; even in z2. Defaults to the
        paper's β/|z2|.

    Returns
    -------
    SwitchingLawDerivation
        ``attraction_radius`` is ``oo`` when no positive radius bounds the region (global).

    Examples
    --------
    >>> switching_law_dynamics().attraction_radius
    (-b_e + beta)/alpha_1
    """
    z2 = sp.Symbol("z_2", real=True)
    if gain_law is None:
        gain_law = switching_gain / sp.Abs(z2)
    return _switching_law_dynamics(sp.sympify(gain_law))


@derivation(maxsize=8)
def _switching_law_dynamics(gain_law: sp.Expr) -> SwitchingLawDerivation:
    constant = backstepping_error_dynamics()
    z1, z2 = constant.state
    error = constant.estimation_error
    radius = sp.Symbol("r", positive=True)
    general = constant.rates.subs(constant.reference_acceleration, 0)
    branches = [
        sp.simplify(general[1].subs(alpha_even, gain_law).subs(z2, v)) for v in (radius, -radius)
    ]
    candidate = sp.expand(alpha_odd * z2 - switching_gain * sp.sign(z2) - error)
    for value, branch in zip((radius, -radius), branches, strict=True):
        if sp.simplify(candidate.subs(z2, value) - branch) != 0:
            candidate = sp.expand(general[1].subs(alpha_even, gain_law))
            candidate = candidate.subs(z2 / sp.Abs(z2), sp.sign(z2))
            break
    z2_rate = candidate
    lyapunov_rate = sp.expand(z1 * general[0] + z2 * z2_rate)
    lyapunov_rate = lyapunov_rate.subs(z2 * sp.sign(z2), sp.Abs(z2))
    # d/dt ½ z2² at z2 = r > 0 with the worst error e = −b_e (and e = +b_e for the divergence).
    worst = sp.simplify(radius * branches[0].subs(error, -error_bound))
    best = sp.simplify(radius * branches[0].subs(error, error_bound))
    attraction = _smallest_positive_root(worst, radius)
    divergence = _smallest_positive_root(best, radius)
    return SwitchingLawDerivation(
        gain_law=gain_law,
        z2_rate=z2_rate,
        lyapunov_derivative=lyapunov_rate,
        attraction_radius=attraction,
        divergence_radius=divergence,
    )


def _smallest_positive_root(expression: sp.Expr, radius: sp.Symbol) -> sp.Expr:
    """Smallest r > 0 where d/dt ½z2² = ``expression`` changes sign.

    When ``expression``/r does not depend on r its sign is the same everywhere: the radius is
    ∞ where it is negative and 0 elsewhere.
    """
    per_radius = sp.simplify(expression / radius)
    if radius not in per_radius.free_symbols:
        return sp.Piecewise((sp.oo, per_radius < 0), (sp.S.Zero, True))
    roots = [r for r in sp.solve(sp.Eq(per_radius, 0), radius) if r.is_positive is not False]
    if not roots:  # pragma: no cover - none of the laws in the toolbox
        return sp.oo
    if len(roots) == 1:
        return sp.simplify(roots[0])
    return sp.Min(*roots)  # pragma: no cover - none of the laws in the toolbox
