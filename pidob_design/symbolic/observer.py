"""Symbolic derivation of the PI-observer error dynamics (paper eqs. 1–4).

Everything here is derived by sympy from the plant (eq. 1) and the observer (eq. 3): the error
matrices come out of a Jacobian, never out of a typed-in matrix. The numeric side uses these
expressions only through :mod:`pidob_design.symbolic.bridge`.

Conventions
-----------
- ω = (ω_x, ω_y, ω_z) body rates in rad/s, J = diag(I_xx, I_yy, I_zz) in kg·m², τ in N·m,
  d an angular acceleration in rad/s², ζ = ḋ in rad/s³ (paper eq. 2).
- η = ω − ω̂ and e = d − d̂; the error state is x = (η, e).
- Per-axis gains L1 = diag(k_1x, k_1y, k_1z) in 1/s and L2 = diag(k_2x, k_2y, k_2z) in 1/s².
- Rate-sensor noise n enters as the measured rate ω + n, both in the innovation and in the
  observer's gyroscopic term.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

import sympy as sp

from pidob_design.symbolic.memo import derivation

__all__ = [
    "AXIS_LABELS",
    "BANDWIDTH_LEVEL",
    "TRANSFER_FUNCTION_NAMES",
    "ObserverDerivation",
    "ObserverModel",
    "TransferFunctionExpression",
    "bandwidth_level",
    "gain_1",
    "gain_2",
    "laplace_variable",
    "observer_error_dynamics",
    "observer_model",
    "rational_cancel",
    "time_derivative",
]

AXIS_LABELS: tuple[str, str, str] = ("x", "y", "z")
"""Body axes, in the order roll, pitch, yaw."""

TRANSFER_FUNCTION_NAMES: tuple[str, ...] = ("d_to_dhat", "d_to_e", "zeta_to_e", "noise_to_dhat")

BANDWIDTH_LEVEL = sp.Integer(10) ** sp.Rational(-3, 10)
"""|G(jω)|² at the bandwidth: −3 dB exactly, the definition of MATLAB and python-control."""

bandwidth_level = sp.Symbol("gamma", positive=True)
"""γ = 1/|G(jω_BW)|² = 10^(3/10), kept symbolic in :attr:`ObserverDerivation.bandwidth_in_level`."""

laplace_variable = sp.Symbol("s")
"""The Laplace variable s."""
gain_1 = sp.Symbol("k_1", positive=True)
"""Per-axis proportional observer gain k1 in 1/s."""
gain_2 = sp.Symbol("k_2", positive=True)
"""Per-axis integral observer gain k2 in 1/s²."""


def _vector(stem: str, **assumptions: Any) -> sp.ImmutableMatrix:
    return sp.ImmutableMatrix([sp.Symbol(f"{stem}_{axis}", **assumptions) for axis in AXIS_LABELS])


def _inertia(stem: str) -> sp.ImmutableMatrix:
    return sp.ImmutableMatrix(
        sp.diag(*[sp.Symbol(f"{stem}_{axis}{axis}", positive=True) for axis in AXIS_LABELS])
    )


def _cross(left: sp.MatrixBase, right: sp.MatrixBase) -> sp.ImmutableMatrix:
    return sp.ImmutableMatrix(sp.Matrix(left).cross(sp.Matrix(right)))


def _rigid_body_rate(
    omega: sp.MatrixBase, inertia: sp.MatrixBase, torque: sp.MatrixBase
) -> sp.ImmutableMatrix:
    """−J⁻¹(ω × Jω) + J⁻¹τ, the rigid-body part of eqs. 1 and 3."""
    inverse = inertia.inv()
    return sp.ImmutableMatrix(-inverse * _cross(omega, inertia * omega) + inverse * torque)


@dataclass(frozen=True)
class ObserverModel:
    """Symbols and right-hand sides of the plant (eq. 1) and the PI observer (eq. 3).

    Attributes
    ----------
    omega, omega_hat, torque, disturbance, disturbance_hat : ImmutableMatrix
        3×1 vectors ω, ω̂, τ, d, d̂.
    disturbance_rate, noise : ImmutableMatrix
        ζ = ḋ and rate-sensor noise n.
    inertia, inertia_model : ImmutableMatrix
        J = diag(I_xx, I_yy, I_zz) of the vehicle and Ĵ = diag(Î_xx, Î_yy, Î_zz) of the observer.
    proportional_gain, integral_gain : ImmutableMatrix
        General 3×3 gain matrices L1, L2 with entries ``l1_ij`` and ``l2_ij``.
    per_axis_gains : Mapping
        Substitution L1 = diag(k_1x, k_1y, k_1z), L2 = diag(k_2x, k_2y, k_2z).
    plant_rate : ImmutableMatrix
        ω̇ of eq. 1.
    observer_rate, estimate_rate : ImmutableMatrix
        ω̂̇ and d̂̇ of eq. 3, driven by the measured rate ω + n.
    """

    omega: sp.ImmutableMatrix
    omega_hat: sp.ImmutableMatrix
    torque: sp.ImmutableMatrix
    disturbance: sp.ImmutableMatrix
    disturbance_hat: sp.ImmutableMatrix
    disturbance_rate: sp.ImmutableMatrix
    noise: sp.ImmutableMatrix
    inertia: sp.ImmutableMatrix
    inertia_model: sp.ImmutableMatrix
    proportional_gain: sp.ImmutableMatrix
    integral_gain: sp.ImmutableMatrix
    per_axis_gains: Mapping[sp.Symbol, sp.Expr]
    plant_rate: sp.ImmutableMatrix
    observer_rate: sp.ImmutableMatrix
    estimate_rate: sp.ImmutableMatrix

    def per_axis_gain_symbols(self, axis: int) -> tuple[sp.Symbol, sp.Symbol]:
        """Return (k_1, k_2) symbols of axis 0, 1 or 2."""
        label = AXIS_LABELS[axis]
        return sp.Symbol(f"k_1{label}", positive=True), sp.Symbol(f"k_2{label}", positive=True)


@derivation(maxsize=1)
def observer_model() -> ObserverModel:
    """Return the symbols and equations of the plant (eq. 1) and the observer (eq. 3)."""
    omega = _vector("omega", real=True)
    omega_hat = _vector("omegahat", real=True)
    torque = _vector("tau", real=True)
    disturbance = _vector("d", real=True)
    disturbance_hat = _vector("dhat", real=True)
    disturbance_rate = _vector("zeta", real=True)
    noise = _vector("n", real=True)
    inertia = _inertia("I")
    inertia_model = _inertia("Ihat")
    proportional_gain = sp.ImmutableMatrix(3, 3, lambda i, j: sp.Symbol(f"l1_{i + 1}{j + 1}"))
    integral_gain = sp.ImmutableMatrix(3, 3, lambda i, j: sp.Symbol(f"l2_{i + 1}{j + 1}"))
    substitution: dict[sp.Symbol, sp.Expr] = {}
    for i, label in enumerate(AXIS_LABELS):
        for j in range(3):
            diagonal = i == j
            substitution[proportional_gain[i, j]] = (
                sp.Symbol(f"k_1{label}", positive=True) if diagonal else sp.S.Zero
            )
            substitution[integral_gain[i, j]] = (
                sp.Symbol(f"k_2{label}", positive=True) if diagonal else sp.S.Zero
            )
    measured = omega + noise
    innovation = measured - omega_hat
    plant_rate = sp.ImmutableMatrix(_rigid_body_rate(omega, inertia, torque) + disturbance)
    observer_rate = sp.ImmutableMatrix(
        _rigid_body_rate(measured, inertia_model, torque)
        + proportional_gain * innovation
        + disturbance_hat
    )
    estimate_rate = sp.ImmutableMatrix(integral_gain * innovation)
    return ObserverModel(
        omega=omega,
        omega_hat=omega_hat,
        torque=torque,
        disturbance=disturbance,
        disturbance_hat=disturbance_hat,
        disturbance_rate=disturbance_rate,
        noise=noise,
        inertia=inertia,
        inertia_model=inertia_model,
        proportional_gain=proportional_gain,
        integral_gain=integral_gain,
        per_axis_gains=MappingProxyType(substitution),
        plant_rate=plant_rate,
        observer_rate=observer_rate,
        estimate_rate=estimate_rate,
    )


@dataclass(frozen=True)
class TransferFunctionExpression:
    """One per-axis transfer function of the observer error dynamics.

    Attributes
    ----------
    name : str
        ``"d_to_dhat"``, ``"d_to_e"``, ``"zeta_to_e"`` or ``"noise_to_dhat"``.
    input, output : str
        Signal names (``"d"``, ``"zeta"``, ``"n"``; ``"dhat"``, ``"e"``).
    expression : sympy.Expr
        The rational function of s in k1, k2, fully cancelled.
    numerator, denominator : sympy.Poly
        Polynomials in s; the denominator is monic.
    """

    name: str
    input: str
    output: str
    expression: sp.Expr
    numerator: sp.Poly
    denominator: sp.Poly

    def to_dict(self) -> dict[str, Any]:
        """Return a JSON-safe dictionary with the expressions as strings."""
        return {
            "name": self.name,
            "input": self.input,
            "output": self.output,
            "expression": str(self.expression),
            "numerator": [str(c) for c in self.numerator.all_coeffs()],
            "denominator": [str(c) for c in self.denominator.all_coeffs()],
        }


def _transfer_function(name: str, source: str, target: str, expression: sp.Expr) -> Any:
    s = laplace_variable
    numerator, denominator = sp.fraction(sp.cancel(sp.together(expression)))
    numerator_poly = sp.Poly(numerator, s)
    denominator_poly = sp.Poly(denominator, s)
    leading = denominator_poly.LC()
    numerator_poly = sp.Poly(sp.expand(numerator_poly.as_expr() / leading), s)
    denominator_poly = sp.Poly(sp.expand(denominator_poly.as_expr() / leading), s)
    return TransferFunctionExpression(
        name=name,
        input=source,
        output=target,
        expression=sp.factor(numerator_poly.as_expr()) / denominator_poly.as_expr(),
        numerator=numerator_poly,
        denominator=denominator_poly,
    )


@dataclass(frozen=True)
class ObserverDerivation:
    """The derived error dynamics ẋ = A x + B ζ of the PI observer (eq. 4) and what follows.

    Attributes
    ----------
    state : ImmutableMatrix
        x = (η_x, η_y, η_z, e_x, e_y, e_z).
    A_general, B : ImmutableMatrix
        6×6 and 6×3 matrices for general 3×3 gains L1, L2 (Ĵ = J), from the Jacobian.
    block_form : ImmutableMatrix
        2×2 matrix of block symbols (−L_1, I_3, −L_2, 0) recognised in ``A_general``.
    A : ImmutableMatrix
        6×6 A with per-axis diagonal gains k_1x … k_2z.
    noise_input : ImmutableMatrix
        6×3 map of rate noise n into ẋ, linearised at hover (ω = 0).
    noise_input_general : ImmutableMatrix
        The same map at an arbitrary rate ω (the gyroscopic Jacobian appears).
    nominal_residual : ImmutableMatrix
        η̇ − (A x + B ζ)-part with Ĵ = J: the gyroscopic and torque terms, identically zero.
    mismatch_residual : ImmutableMatrix
        The same with Ĵ ≠ J (not zero): the model-error terms, see :mod:`.mismatch`.
    A_axis, B_axis : ImmutableMatrix
        Per-axis 2×2 and 2×1 matrices in k1, k2 for the state (η, e).
    noise_input_axis : ImmutableMatrix
        Per-axis 2×1 noise map at hover.
    characteristic_polynomial : sympy.Poly
        det(sI − A_axis) = s² + k1 s + k2.
    eigenvalues : tuple of sympy.Expr
        (−k1/2 − √(k1² − 4k2)/2, −k1/2 + √(k1² − 4k2)/2).
    natural_frequency, damping_ratio : sympy.Expr
        ωn = √k2 in rad/s and ζ = k1/(2√k2), from s² + 2ζωn s + ωn².
    transfer_functions : Mapping[str, TransferFunctionExpression]
        ``d_to_dhat``, ``d_to_e``, ``zeta_to_e``, ``noise_to_dhat``.
    noise_peak_frequency, noise_peak_gain : sympy.Expr
        Argmax √k2 (rad/s) and max k2/k1 of |G_{n→d̂}(jω)|.
    bandwidth : sympy.Expr
        −3 dB bandwidth of d → d̂ in rad/s, the positive root of |G(jω)|² = 10^(−3/10)
        (:data:`BANDWIDTH_LEVEL`, the definition of MATLAB and python-control).
    bandwidth_in_level : sympy.Expr
        The bandwidth with the level kept as the symbol γ = 10^(3/10) (> 1), for display.
    bandwidth_stable : sympy.Expr
        The same root as a Piecewise that avoids cancellation for k1² ≫ k2 (for numbers).
    ramp_slope : sympy.Symbol
        Slope a of a ramp disturbance d = a t, in rad/s³.
    ramp_steady_error : sympy.Expr
        lim e(t) = a k1 / k2 by the final-value theorem.
    """

    state: sp.ImmutableMatrix
    A_general: sp.ImmutableMatrix
    B: sp.ImmutableMatrix
    block_form: sp.ImmutableMatrix
    A: sp.ImmutableMatrix
    noise_input: sp.ImmutableMatrix
    noise_input_general: sp.ImmutableMatrix
    nominal_residual: sp.ImmutableMatrix
    mismatch_residual: sp.ImmutableMatrix
    A_axis: sp.ImmutableMatrix
    B_axis: sp.ImmutableMatrix
    noise_input_axis: sp.ImmutableMatrix
    characteristic_polynomial: sp.Poly
    eigenvalues: tuple[sp.Expr, sp.Expr]
    natural_frequency: sp.Expr
    damping_ratio: sp.Expr
    transfer_functions: Mapping[str, TransferFunctionExpression]
    noise_peak_frequency: sp.Expr
    noise_peak_gain: sp.Expr
    bandwidth: sp.Expr
    bandwidth_in_level: sp.Expr
    bandwidth_stable: sp.Expr
    ramp_slope: sp.Symbol
    ramp_steady_error: sp.Expr

    def to_dict(self) -> dict[str, Any]:
        """Return a JSON-safe dictionary with every expression as a string."""
        return {
            "A": [[str(v) for v in row] for row in self.A.tolist()],
            "B": [[str(v) for v in row] for row in self.B.tolist()],
            "A_axis": [[str(v) for v in row] for row in self.A_axis.tolist()],
            "B_axis": [[str(v) for v in row] for row in self.B_axis.tolist()],
            "char_poly": descending_string(self.characteristic_polynomial),
            "eigenvalues": [str(v) for v in self.eigenvalues],
            "natural_frequency": str(self.natural_frequency),
            "damping_ratio": str(self.damping_ratio),
            "transfer_functions": {
                name: tf.to_dict() for name, tf in self.transfer_functions.items()
            },
            "noise_peak_frequency": str(self.noise_peak_frequency),
            "noise_peak_gain": str(self.noise_peak_gain),
            "bandwidth": str(self.bandwidth),
            "ramp_steady_error": str(self.ramp_steady_error),
        }


def rational_cancel(matrix: sp.MatrixBase) -> sp.ImmutableMatrix:
    """Cancel every entry of a matrix of rational functions (zero entries become 0)."""
    return sp.ImmutableMatrix(sp.Matrix(matrix).applyfunc(sp.cancel))


def descending_string(polynomial: sp.Poly) -> str:
    """Return ``polynomial`` as a string in descending powers, e.g. ``s**2 + k_1*s + k_2``."""
    text = ""
    for (power,), coefficient in polynomial.terms():
        negative = coefficient.could_extract_minus_sign()
        magnitude = -coefficient if negative else coefficient
        factor = sp.sstr(magnitude)
        if isinstance(magnitude, sp.Add):
            factor = f"({factor})"
        monomial = sp.sstr(polynomial.gen**power)
        if power == 0:
            body = factor
        elif magnitude == 1:
            body = monomial
        else:
            body = f"{factor}*{monomial}"
        if not text:
            text = f"-{body}" if negative else body
        else:
            text += f" - {body}" if negative else f" + {body}"
    return text or "0"


def time_derivative(
    expression: sp.MatrixBase, rates: Mapping[sp.Symbol, sp.Expr]
) -> sp.ImmutableMatrix:
    """d/dt of ``expression`` by the chain rule, Σ_v ∂expression/∂v · v̇, with v̇ = ``rates[v]``.

    Every symbol that changes in time must be a key of ``rates``; the others are constants.
    """
    matrix = sp.Matrix(expression)
    variables = list(rates)
    return sp.ImmutableMatrix(matrix.jacobian(variables) * sp.Matrix([rates[v] for v in variables]))


def _error_rates(model: ObserverModel) -> tuple[sp.ImmutableMatrix, sp.ImmutableMatrix]:
    """η̇ and ė from eqs. 1–3, by differentiating η = ω − ω̂ and e = d − d̂ in time."""
    rates: dict[sp.Symbol, sp.Expr] = {}
    for vector, rate in (
        (model.omega, model.plant_rate),
        (model.omega_hat, model.observer_rate),
        (model.disturbance, model.disturbance_rate),  # eq. 2: ḋ = ζ
        (model.disturbance_hat, model.estimate_rate),
    ):
        rates.update(zip(vector, rate, strict=True))
    eta_rate = time_derivative(model.omega - model.omega_hat, rates)
    error_rate = time_derivative(model.disturbance - model.disturbance_hat, rates)
    return eta_rate, error_rate


def _identify_block(block: sp.MatrixBase, candidates: Mapping[str, sp.MatrixBase]) -> sp.Expr:
    for label, candidate in candidates.items():
        for sign in (1, -1):
            if (block - sign * candidate).applyfunc(sp.expand).is_zero_matrix:
                return sign * sp.Symbol(label)
    raise ValueError("block of A is not one of the recognised blocks")  # pragma: no cover


@derivation(maxsize=1)
def observer_error_dynamics() -> ObserverDerivation:
    """Derive the observer error dynamics (paper eq. 4) and its per-axis properties.

    Returns
    -------
    ObserverDerivation
        A, B by Jacobian of (η̇, ė) with respect to x = (η, e) and ζ; the per-axis 2×2 form,
        characteristic polynomial, eigenvalues, ωn, damping ratio, transfer functions,
        noise peak, bandwidth and ramp steady error, all in closed form.

    Examples
    --------
    >>> derivation = observer_error_dynamics()
    >>> derivation.characteristic_polynomial.as_expr()
    k_1*s + k_2 + s**2
    """
    model = observer_model()
    s, k1, k2 = laplace_variable, gain_1, gain_2
    eta = _vector("eta", real=True)
    error = _vector("e", real=True)
    state = sp.ImmutableMatrix.vstack(eta, error)
    eta_rate, error_rate = _error_rates(model)
    in_state = {
        **dict(zip(model.omega_hat, model.omega - eta, strict=True)),
        **dict(zip(model.disturbance_hat, model.disturbance - error, strict=True)),
    }
    rate = sp.ImmutableMatrix.vstack(eta_rate, error_rate).subs(in_state)
    nominal = {hat: true for hat, true in zip(model.inertia_model, model.inertia, strict=True)}
    noiseless = {n: 0 for n in model.noise}
    nominal_rate = sp.ImmutableMatrix(rational_cancel(rate.subs(nominal)))
    clean_rate = nominal_rate.subs(noiseless)
    A_general = sp.ImmutableMatrix(clean_rate.jacobian(state))
    B = sp.ImmutableMatrix(clean_rate.jacobian(model.disturbance_rate))
    affine_rest = sp.ImmutableMatrix(
        rational_cancel(clean_rate - A_general * state - B * model.disturbance_rate)
    )
    if affine_rest != sp.zeros(6, 1):  # pragma: no cover - a derivation bug, not bad input
        raise ArithmeticError(f"error dynamics not linear in (x, ζ): rest {affine_rest}")
    mismatch_rate = rate.subs(noiseless)
    mismatch_residual = sp.ImmutableMatrix(
        rational_cancel(mismatch_rate - A_general * state - B * model.disturbance_rate)
    )
    nominal_residual = sp.ImmutableMatrix(rational_cancel(mismatch_residual.subs(nominal)))

    noise_general = sp.ImmutableMatrix(nominal_rate.jacobian(model.noise).subs(noiseless))
    hover = {w: 0 for w in model.omega}
    noise_hover = sp.ImmutableMatrix(noise_general.subs(hover))

    identity, zero = sp.eye(3), sp.zeros(3, 3)
    blocks = {"L_1": model.proportional_gain, "L_2": model.integral_gain, "I_3": identity}
    block_form = sp.ImmutableMatrix(
        [
            [
                _identify_block(A_general[:3, :3], blocks),
                _identify_block(A_general[:3, 3:], blocks),
            ],
            [
                _identify_block(A_general[3:, :3], blocks),
                sp.S.Zero if A_general[3:, 3:] == zero else sp.nan,
            ],
        ]
    )
    A = sp.ImmutableMatrix(A_general.subs(model.per_axis_gains))
    noise_input = sp.ImmutableMatrix(noise_hover.subs(model.per_axis_gains))
    noise_input_general = sp.ImmutableMatrix(noise_general.subs(model.per_axis_gains))

    generic_x = dict(zip(model.per_axis_gain_symbols(0), (k1, k2), strict=True))
    rows = [0, 3]
    A_axis = sp.ImmutableMatrix(A.extract(rows, rows).subs(generic_x))
    B_axis = sp.ImmutableMatrix(B.extract(rows, [0]))
    noise_input_axis = sp.ImmutableMatrix(noise_input.extract(rows, [0]).subs(generic_x))

    char_poly = A_axis.charpoly(s)
    char_poly = sp.Poly(char_poly.as_expr(), s)
    roots = list(sp.roots(char_poly, s))
    sample = {k1: 3, k2: 1}  # real distinct roots, to fix the order (−, +)
    roots.sort(key=lambda root: float(root.subs(sample)))
    eigenvalues = (roots[0], roots[1])

    omega_n, damping = sp.symbols("omega_n zeta", positive=True)
    # Match s² + c1 s + c0 with s² + 2ζωn s + ωn² (ωn, ζ > 0), one coefficient at a time.
    _, c1, c0 = char_poly.all_coeffs()
    natural_frequency = sp.solve(sp.Eq(omega_n**2, c0), omega_n)[0]
    damping_ratio = sp.solve(sp.Eq(2 * damping * natural_frequency, c1), damping)[0]

    resolvent = (s * sp.eye(2) - A_axis).inv()
    error_row = sp.Matrix([[0, 1]])
    zeta_to_e = sp.cancel((error_row * resolvent * B_axis)[0, 0])
    d_to_e = sp.cancel(s * zeta_to_e)  # ζ = ḋ ⇒ Z(s) = s D(s) at rest
    d_to_dhat = sp.cancel(1 - d_to_e)  # d̂ = d − e
    noise_to_dhat = sp.cancel((-error_row * resolvent * noise_input_axis)[0, 0])  # d = 0
    transfer_functions = MappingProxyType(
        {
            "d_to_dhat": _transfer_function("d_to_dhat", "d", "dhat", d_to_dhat),
            "d_to_e": _transfer_function("d_to_e", "d", "e", d_to_e),
            "zeta_to_e": _transfer_function("zeta_to_e", "zeta", "e", zeta_to_e),
            "noise_to_dhat": _transfer_function("noise_to_dhat", "n", "dhat", noise_to_dhat),
        }
    )

    frequency = sp.Symbol("omega", positive=True)
    squared = sp.Symbol("u", positive=True)  # u = ω²
    noise_gain_squared = sp.cancel(
        sp.expand(
            noise_to_dhat.subs(s, sp.I * frequency) * noise_to_dhat.subs(s, -sp.I * frequency)
        ).subs(frequency, sp.sqrt(squared))
    )
    stationary = list(
        sp.roots(sp.Poly(sp.numer(sp.together(sp.diff(noise_gain_squared, squared))), squared))
    )
    peak_u = _single_positive(stationary)
    noise_peak_frequency = sp.sqrt(peak_u)
    noise_peak_gain = sp.simplify(sp.sqrt(noise_gain_squared.subs(squared, peak_u)))

    tracking_gain_squared = sp.cancel(
        sp.expand(d_to_dhat.subs(s, sp.I * frequency) * d_to_dhat.subs(s, -sp.I * frequency)).subs(
            frequency, sp.sqrt(squared)
        )
    )
    level = bandwidth_level
    crossing = sp.Poly(sp.numer(sp.together(tracking_gain_squared - 1 / level)), squared)
    bandwidth_in_level = sp.sqrt(_single_positive(list(sp.roots(crossing))))
    bandwidth = bandwidth_in_level.subs(level, 1 / BANDWIDTH_LEVEL)
    bandwidth_stable = _stable_positive_root(
        sp.Poly(crossing.as_expr().subs(level, 1 / BANDWIDTH_LEVEL), squared), bandwidth**2
    )

    slope = sp.Symbol("a", real=True)
    ramp_rate = slope / s  # d = a t  ⇒  ζ = a, a step
    ramp_steady_error = sp.limit(s * zeta_to_e * ramp_rate, s, 0)

    return ObserverDerivation(
        state=state,
        A_general=A_general,
        B=B,
        block_form=block_form,
        A=A,
        noise_input=noise_input,
        noise_input_general=noise_input_general,
        nominal_residual=nominal_residual,
        mismatch_residual=mismatch_residual,
        A_axis=A_axis,
        B_axis=B_axis,
        noise_input_axis=noise_input_axis,
        characteristic_polynomial=char_poly,
        eigenvalues=eigenvalues,
        natural_frequency=natural_frequency,
        damping_ratio=damping_ratio,
        transfer_functions=transfer_functions,
        noise_peak_frequency=noise_peak_frequency,
        noise_peak_gain=noise_peak_gain,
        bandwidth=bandwidth,
        bandwidth_in_level=bandwidth_in_level,
        bandwidth_stable=bandwidth_stable,
        ramp_slope=slope,
        ramp_steady_error=ramp_steady_error,
    )


def _single_positive(candidates: list[sp.Expr]) -> sp.Expr:
    """The one candidate that is positive for all positive k1, k2.

    The candidates are the roots of a quadratic in u = ω² whose product is negative or whose
    other roots are non-positive; the sign is decided at a sample of gains, which is enough
    because exactly one root stays positive on the whole domain.
    """
    sample = {gain_1: sp.Rational(7, 3), gain_2: sp.Rational(5, 2), bandwidth_level: 2}
    positive = [c for c in candidates if sp.N(c.subs(sample)).is_positive]
    if len(positive) != 1:  # pragma: no cover - a derivation bug
        raise ArithmeticError(f"expected one positive root among {candidates}")
    return sp.simplify(positive[0])


def _stable_positive_root(quadratic: sp.Poly, root: sp.Expr) -> sp.Expr:
    """√ of the positive root of u² + p u + q (q < 0) in a cancellation-free Piecewise form.

    (−p + √(p² − 4q))/2 is used for p ≤ 0 and the equal −2q/(p + √(p² − 4q)) for p > 0; both
    are checked against ``root``.
    """
    _, p, q = (sp.factor(sp.expand(c / quadratic.LC())) for c in quadratic.all_coeffs())
    discriminant = sp.sqrt(p**2 - 4 * q)
    direct = (-p + discriminant) / 2
    rationalised = -2 * q / (p + discriminant)
    # Both forms solve the quadratic and are positive (q < 0 ⇒ √(p² − 4q) > |p|), and the
    # quadratic has one positive root, so both equal ``root``.
    u = quadratic.gen
    residuals = [
        sp.expand(quadratic.as_expr().subs(u, direct) / quadratic.LC()),
        sp.expand(sp.numer(sp.together(quadratic.as_expr().subs(u, rationalised)))),
    ]
    if not (
        q.is_negative
        and all(sp.expand(r.subs(discriminant**2, p**2 - 4 * q)) == 0 for r in residuals)
    ):  # pragma: no cover - a derivation bug
        raise ArithmeticError("stable root form does not solve the bandwidth quadratic")
    del root
    return sp.sqrt(sp.Piecewise((direct, p <= 0), (rationalised, True)))
