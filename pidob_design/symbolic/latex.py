"""LaTeX of the derived expressions, written the way a person would (for the report).

Every string is printed by ``sympy.latex`` from the derived expressions; only the layout
(descending powers of s, factors such as α2 − α1, "±" for a conjugate pair) is chosen here.
The output uses only ``bmatrix``, ``\\frac``, ``\\sqrt``, ``\\pm``, ``\\lim`` and
``\\left(…\\right)``, which ziamath renders.
"""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType

import sympy as sp

from pidob_design.symbolic.backstepping import (
    backstepping_error_dynamics,
    switching_law_dynamics,
)
from pidob_design.symbolic.memo import derivation
from pidob_design.symbolic.mismatch import inertia_mismatch
from pidob_design.symbolic.observer import (
    TRANSFER_FUNCTION_NAMES,
    ObserverDerivation,
    observer_error_dynamics,
)
from pidob_design.symbolic.scaling import SCALING_LAWS, scaling_law

__all__ = [
    "backstepping_latex",
    "characteristic_polynomial_latex",
    "derivation_latex",
    "eigenvalues_latex",
    "error_dynamics_latex",
    "factored_latex",
    "lumped_disturbance_latex",
    "matrix_latex",
    "polynomial_latex",
    "rational_latex",
    "rho_limits_latex",
    "transfer_function_latex",
]

_SIGNAL_LATEX = {"d": "d", "dhat": r"\hat{d}", "e": "e", "zeta": r"\zeta", "n": "n"}


def _tidy_polynomial(expression: sp.Expr) -> sp.Expr:
    coefficient, factors = sp.factor_list(sp.expand(expression))
    if coefficient < 0:
        for index, (factor, power) in enumerate(factors):
            if isinstance(factor, sp.Add) and power % 2 == 1:
                factors[index] = (-factor, power)
                coefficient = -coefficient
                break
    return sp.Mul(coefficient, *[f**p for f, p in factors])


def _tidy(expression: sp.Expr) -> sp.Expr:
    """Factor ``expression`` and move a leading minus sign into a binomial factor.

    −α1(α1 − α2) becomes α1(α2 − α1), and −1/(α1(α1 − α2)) becomes 1/(α1(α2 − α1)).
    Expressions that are not rational functions are returned unchanged.
    """
    expression = sp.sympify(expression)
    if not expression.is_rational_function() or expression.has(sp.oo, -sp.oo, sp.zoo):
        return expression
    numerator, denominator = sp.fraction(sp.cancel(expression))
    numerator, denominator = _tidy_polynomial(numerator), _tidy_polynomial(denominator)
    if numerator.could_extract_minus_sign() and denominator != 1:
        flipped = _tidy_polynomial(-denominator)
        if _minus_count(sp.latex(flipped)) <= _minus_count(sp.latex(denominator)):
            numerator, denominator = -numerator, flipped
    if denominator == 1:
        return numerator
    if numerator == 1:
        return sp.Pow(denominator, -1)
    return sp.Mul(numerator, sp.Pow(denominator, -1), evaluate=False)


def _minus_count(text: str) -> int:
    return text.count("-")


def _signed_parts(expression: sp.Expr) -> tuple[bool, sp.Expr]:
    """(negative, core) with expression = ±core, choosing the sign that reads better.

    The negated form wins when the plain one starts with a minus sign and the negated one
    does not, so α1 − α2 becomes −(α2 − α1), −α1 stays −α1 and β − b_e stays as it is.
    """
    plain = _tidy(expression)
    negated = _tidy(-expression)
    plain_text = sp.latex(plain, order="rev-lex")
    negated_text = sp.latex(negated, order="rev-lex")
    if plain_text.startswith("-") and not negated_text.startswith("-"):
        return True, negated
    return False, plain


def _core_latex(core: sp.Expr) -> str:
    text = sp.latex(core, order="rev-lex")
    return rf"\left({text}\right)" if isinstance(core, sp.Add) else text


def signed_latex(expression: sp.Expr) -> str:
    """LaTeX of ``expression`` with the sign that reads better: α1 − α2 → −(α2 − α1)."""
    negative, core = _signed_parts(expression)
    if negative:
        return "- " + _core_latex(core)
    return sp.latex(core, order="rev-lex")


def linear_combination_latex(expression: sp.Expr, terms: list[sp.Expr]) -> str:
    """LaTeX of ``expression`` = Σ c_i · terms_i, in the order of ``terms``.

    Each coefficient is printed with its better sign, so −(α2 − α1) z2 keeps its factor;
    whatever is left over (the constant term) comes last.
    """
    rest = sp.expand(expression)
    parts: list[tuple[bool, str]] = []
    for term in terms:
        coefficient = rest.coeff(term)
        if coefficient == 0:
            continue
        rest = sp.expand(rest - coefficient * term)
        negative, core = _signed_parts(coefficient)
        term_text = sp.latex(term, order="rev-lex")
        body = term_text if core == 1 else _core_latex(core) + " " + term_text
        parts.append((negative, body))
    if rest != 0:
        negative, core = _signed_parts(rest)
        parts.append((negative, _core_latex(core) if parts else sp.latex(core, order="rev-lex")))
    text = ""
    for negative, body in parts:
        if not text:
            text = ("- " if negative else "") + body
        else:
            text += (" - " if negative else " + ") + body
    return text or "0"


def factored_latex(expression: sp.Expr) -> str:
    """LaTeX of a factored expression with s and α2 leading, e.g. ``s \\left(s + k_{1}\\right)``."""
    return sp.latex(_tidy(expression), order="rev-lex")


def polynomial_latex(polynomial: sp.Poly) -> str:
    """LaTeX of ``polynomial`` in descending powers of its generator, e.g. s² + k1 s + k2."""
    variable = polynomial.gen
    powers = [variable**power for (power,), _ in polynomial.terms() if power > 0]
    return linear_combination_latex(polynomial.as_expr(), powers)


def rational_latex(numerator: sp.Poly, denominator: sp.Poly) -> str:
    """``\\frac{numerator}{denominator}``: numerator factored, denominator in descending powers."""
    return rf"\frac{{{factored_latex(numerator.as_expr())}}}{{{polynomial_latex(denominator)}}}"


def matrix_latex(matrix: sp.MatrixBase) -> str:
    """A ``bmatrix`` of the entries of ``matrix``."""
    return sp.latex(sp.Matrix(matrix), mat_str="bmatrix", mat_delim="", order="rev-lex")


def _block_latex(matrix: sp.MatrixBase, size: int) -> str:
    """Name the size×size blocks of ``matrix`` that are 0 or I (used for B)."""
    rows = []
    for i in range(0, matrix.shape[0], size):
        cells = []
        for j in range(0, matrix.shape[1], size):
            block = sp.Matrix(matrix[i : i + size, j : j + size])
            if block.is_zero_matrix:
                cells.append("0")
            elif block == sp.eye(size):
                cells.append(f"I_{{{size}}}")
            else:
                cells.append(matrix_latex(block))
        rows.append(" & ".join(cells))
    return r"\begin{bmatrix}" + r" \\ ".join(rows) + r"\end{bmatrix}"


def error_dynamics_latex(derivation: ObserverDerivation | None = None) -> Mapping[str, str]:
    """ẋ = A x + B ζ as the block form, the full 6×6 form and the per-axis 2×2 form."""
    derivation = derivation or observer_error_dynamics()
    block = matrix_latex(derivation.block_form)
    axis_state = r"\begin{bmatrix}\eta \\ e\end{bmatrix}"
    return MappingProxyType(
        {
            "block": (
                r"\begin{bmatrix}\dot{\eta} \\ \dot{e}\end{bmatrix} = "
                + block
                + r"\begin{bmatrix}\eta \\ e\end{bmatrix} + "
                + _block_latex(derivation.B, 3)
                + r"\zeta"
            ),
            "full": r"A = " + matrix_latex(derivation.A),
            "axis": (
                r"\begin{bmatrix}\dot{\eta} \\ \dot{e}\end{bmatrix} = "
                + matrix_latex(derivation.A_axis)
                + axis_state
                + " + "
                + matrix_latex(derivation.B_axis)
                + r"\zeta"
            ),
        }
    )


def characteristic_polynomial_latex(derivation: ObserverDerivation | None = None) -> str:
    """det(sI − A) = s² + k1 s + k2, in that order."""
    derivation = derivation or observer_error_dynamics()
    return r"\det(sI - A) = " + polynomial_latex(derivation.characteristic_polynomial)


def _pair_latex(first: sp.Expr, second: sp.Expr) -> str:
    """Print two roots as centre ± radius (or one double root)."""
    centre = sp.simplify((first + second) / 2)
    radius = sp.simplify((second - first) / 2)
    if radius == 0:
        return sp.latex(centre) + r" \text{ (double)}"
    return sp.latex(centre) + r" \pm " + sp.latex(radius)


def eigenvalues_latex(derivation: ObserverDerivation | None = None) -> Mapping[str, str]:
    """Eigenvalues, natural frequency and damping ratio of the per-axis error dynamics."""
    derivation = derivation or observer_error_dynamics()
    return MappingProxyType(
        {
            "eigenvalues": r"\lambda_{1,2} = " + _pair_latex(*derivation.eigenvalues),
            "natural_frequency": r"\omega_n = " + sp.latex(derivation.natural_frequency),
            "damping_ratio": r"\zeta_{\mathrm{obs}} = " + sp.latex(derivation.damping_ratio),
            "noise_peak": (
                r"\max_\omega |G_{n \to \hat{d}}(j\omega)| = "
                + sp.latex(derivation.noise_peak_gain)
                + r" \text{ at } \omega = "
                + sp.latex(derivation.noise_peak_frequency)
            ),
            "ramp_steady_error": (
                r"\lim_{t \to \infty} e(t) = " + factored_latex(derivation.ramp_steady_error)
            ),
        }
    )


def transfer_function_latex(name: str, derivation: ObserverDerivation | None = None) -> str:
    """``G_{d \\to \\hat{d}}(s) = \\frac{k_2}{s^2 + k_1 s + k_2}`` and the others."""
    derivation = derivation or observer_error_dynamics()
    tf = derivation.transfer_functions[name]
    label = rf"G_{{{_SIGNAL_LATEX[tf.input]} \to {_SIGNAL_LATEX[tf.output]}}}(s)"
    return label + " = " + rational_latex(tf.numerator, tf.denominator)


def rho_limits_latex(law: str) -> str:
    """Gains of ``law`` and the limits of the eigenvalues and the ramp error as ρ → ∞."""
    derivation = scaling_law(law)
    k1, k2 = derivation.gains
    limits = r",\ ".join(
        rf"\lim_{{\rho \to \infty}} \lambda_{{{i + 1}}} = {sp.latex(limit)}"
        for i, limit in enumerate(derivation.limits)
    )
    ramp = factored_latex(derivation.ramp_steady_error_limit)
    return (
        rf"k_1 = {sp.latex(k1)},\ k_2 = {sp.latex(k2)}:\ {limits},\ "
        rf"\lim_{{\rho \to \infty}} e_\infty = {ramp}"
    )


def backstepping_latex() -> Mapping[str, str]:
    """z-dynamics, stability condition, Lyapunov derivative, e → z1 and the switching law."""
    loop = backstepping_error_dynamics()
    switching = switching_law_dynamics()
    z1, z2 = loop.state
    error = loop.estimation_error
    set_point = loop.rates.subs(loop.reference_acceleration, 0)
    numerator, denominator = sp.fraction(sp.cancel(loop.error_to_z1))
    lyapunov_terms = [z1**2, z1 * z2, z2**2, error * z2]
    return MappingProxyType(
        {
            "z1_rate": r"\dot{z}_{1} = " + linear_combination_latex(set_point[0], [z1, z2]),
            "z2_rate": r"\dot{z}_{2} = " + linear_combination_latex(set_point[1], [z2, error]),
            "char_poly": polynomial_latex(loop.characteristic_polynomial),
            "eigenvalues": r"\lambda = " + r",\ ".join(signed_latex(v) for v in loop.eigenvalues),
            "stability_condition": sp.latex(loop.stability_condition),
            "lyapunov_derivative": r"\dot{V} = "
            + linear_combination_latex(loop.lyapunov_derivative, lyapunov_terms),
            "error_to_z1": r"G_{e \to z_1}(s) = "
            + sp.latex(
                sp.Mul(numerator, 1 / _tidy(sp.factor(denominator)), evaluate=False),
                order="rev-lex",
            ),
            "error_to_z1_l1_norm": r"\|h_{e \to z_1}\|_1 = "
            + factored_latex(loop.error_to_z1_l1_norm),
            "switching_z2_rate": r"\dot{z}_{2} = "
            + linear_combination_latex(switching.z2_rate, [z2, sp.sign(z2), error]),
            "switching_lyapunov_derivative": r"\dot{V} = "
            + linear_combination_latex(
                switching.lyapunov_derivative, [z1**2, z1 * z2, z2**2, sp.Abs(z2), error * z2]
            ),
            "switching_attraction": r"|z_{2}| < " + factored_latex(switching.attraction_radius),
        }
    )


def lumped_disturbance_latex() -> str:
    """d_lumped of the roll axis under mismatch Ĵ ≠ J."""
    mismatch = inertia_mismatch()
    return r"d_{\mathrm{lumped},x} = " + sp.latex(mismatch.lumped_disturbance[0])


@derivation(maxsize=1)
def derivation_latex() -> Mapping[str, str]:
    """Every LaTeX string of this module in one mapping (keys are stable for templates)."""
    observer = observer_error_dynamics()
    entries: dict[str, str] = {}
    for key, value in error_dynamics_latex(observer).items():
        entries[f"error_dynamics_{key}"] = value
    entries["char_poly"] = characteristic_polynomial_latex(observer)
    entries.update(eigenvalues_latex(observer))
    for name in TRANSFER_FUNCTION_NAMES:
        entries[f"tf_{name}"] = transfer_function_latex(name, observer)
    entries["bandwidth"] = r"\omega_{\mathrm{BW}} = " + sp.latex(observer.bandwidth)
    for law in SCALING_LAWS:
        entries[f"rho_limits_{law}"] = rho_limits_latex(law)
    for key, value in backstepping_latex().items():
        entries[f"backstepping_{key}"] = value
    entries["lumped_disturbance"] = lumped_disturbance_latex()
    return MappingProxyType(entries)
