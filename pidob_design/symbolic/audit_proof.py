"""Audit items of the controller's proof (paper section IV): the law of eq. 8, V̇(z1), the
inequality after eq. 14 and its undefined b_{e,t_e}.

Each item derives what the paper's step should give from the plant (eq. 1 with Euler rates
equal to body rates, eq. 6) and compares it with the claim typed in
:class:`~pidob_design.symbolic.paper_claims.PaperClaims`; a corrected claim turns the verdict.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence

import numpy as np
import sympy as sp

from pidob_design.symbolic.audit_items import AuditItem
from pidob_design.symbolic.audit_latex import joined_latex, stacked_latex
from pidob_design.symbolic.backstepping import alpha_even, alpha_odd, switching_gain
from pidob_design.symbolic.latex import (
    linear_combination_latex,
    signed_latex,
    transfer_function_latex,
)
from pidob_design.symbolic.observer import (
    laplace_variable,
    observer_error_dynamics,
    observer_model,
)
from pidob_design.symbolic.paper_claims import (
    PaperClaims,
    claim_alpha_even,
    claim_alpha_odd,
    claim_angle_rate,
    claim_error,
    claim_proof_bound,
    claim_reference_rate,
    claim_time,
    claim_z1,
    claim_z2,
)
from pidob_design.symbolic.text import formula_text, symbol_text

__all__ = ["in_paper_order", "proof_items"]

_reference_acceleration = sp.Symbol("xddot_1^d", real=True)
_TRACKING_AMPLITUDE = 0.1  # rad, of the reference x1ᵈ(t) = A sin(t) used as evidence
_GRID = (0.5, 1.0, 2.0)


def _number(value: float) -> str:
    return f"{float(value):.4g}"


def _roll_error_dynamics(claims: PaperClaims) -> tuple[sp.Expr, sp.Expr]:
    """(ż1, ż2) of roll under the law of eq. 8 with d known, for a moving reference x1ᵈ(t)."""
    model = observer_model()
    angle = sp.Function("x_1")(claim_time)
    rate = sp.Function("x_2")(claim_time)
    reference = sp.Function("x_1^d")(claim_time)
    z1 = reference - angle
    virtual = claims.roll_virtual_control.subs(
        {claim_z1: z1, claim_reference_rate: reference.diff(claim_time), claim_alpha_odd: alpha_odd}
    )
    z2 = virtual - rate
    law = claims.roll_law.subs(
        {claim_z1: z1, claim_z2: z2, claim_alpha_odd: alpha_odd, claim_alpha_even: alpha_even}
    )
    plant = model.plant_rate[0].subs({model.omega[0]: rate, model.torque[0]: law})
    kinematics = {angle.diff(claim_time): rate, rate.diff(claim_time): plant}
    z1_symbol, z2_symbol = sp.symbols("z_1 z_2", real=True)
    back = {
        reference.diff(claim_time, 2): _reference_acceleration,
        reference.diff(claim_time): claim_reference_rate,
    }
    states = {
        angle: reference - z1_symbol,
        rate: alpha_odd * z1_symbol + reference.diff(claim_time) - z2_symbol,
    }
    rates = []
    for error in (z1, z2):
        derived = error.diff(claim_time).subs(kinematics)
        derived = derived.subs(states).subs(back)
        rates.append(sp.expand(sp.simplify(derived)))
    return rates[0], rates[1]


def _tracking_item(claims: PaperClaims, alpha: Sequence[float]) -> AuditItem:
    first, second = _roll_error_dynamics(claims)
    z1, z2 = sp.symbols("z_1 z_2", real=True)
    leftover = sp.simplify(sp.diff(second, _reference_acceleration))
    tracks = leftover == 0 and sp.diff(first, _reference_acceleration) == 0
    # steady |z1| for x1ᵈ = A sin(t): ẍ1ᵈ → z1 through the derived (linear) error dynamics
    state = sp.Matrix([z1, z2])
    rates = sp.Matrix([first, second])
    matrix, column = rates.jacobian(state), rates.jacobian(sp.Matrix([_reference_acceleration]))
    s = laplace_variable
    transfer = sp.simplify((sp.Matrix([[1, 0]]) * (s * sp.eye(2) - matrix).inv() * column)[0, 0])
    at_gains = transfer.subs({alpha_odd: alpha[0], alpha_even: alpha[1]})
    gain = abs(complex(sp.N(at_gains.subs(s, sp.I))))
    amplitude = _TRACKING_AMPLITUDE * gain  # |ẍ1ᵈ| = A for ω = 1 rad/s
    return AuditItem(
        id="control-law-feedforward",
        location="Section IV.A, eq. (8)",
        claim=f"with x₂ᵈ = {formula_text(claims.roll_virtual_control)}, the law u₁ = "
        f"{formula_text(claims.roll_law)} makes the roll error z₁ = x₁ᵈ − x₁ converge for a "
        "desired x₁ᵈ(t)",
        derived=f"substituting eq. (8) into eqs. (1), (6): ż₁ = {formula_text(first)}, "
        f"ż₂ = {formula_text(second)}; "
        + (
            "no reference term remains"
            if tracks
            else f"ẍ₁ᵈ enters ż₂ with coefficient {formula_text(leftover)}: the law has no ẍ₁ᵈ "
            "feed-forward (+I_xx ẍ₁ᵈ), so it regulates set-points only"
        ),
        verdict="holds" if tracks else "fails",
        evidence=f"∂ż₂/∂ẍ₁ᵈ = {formula_text(leftover)}; for x₁ᵈ(t) = "
        f"{_TRACKING_AMPLITUDE:g} sin(t) rad at α₁ = {_number(alpha[0])}, "
        f"α₂ = {_number(alpha[1])} the steady roll error is |z₁| = {_number(amplitude)} rad "
        f"(|ẍ₁ᵈ → z₁| at 1 rad/s = {_number(gain)} s²), with d known exactly",
        values={
            "reference_coefficient": str(leftover),
            "tracking_error_amplitude": amplitude,
            "reference_gain_at_1_rad_s": gain,
        },
        claimed_latex=stacked_latex(
            (
                r"x_{2}^{d} = " + sp.latex(claims.roll_virtual_control),
                r"u_{1} = " + sp.latex(claims.roll_law),
            )
        ),
        derived_latex=joined_latex(
            (
                r"\dot{z}_{1} = " + linear_combination_latex(first, [z1, z2]),
                r"\dot{z}_{2} = "
                + linear_combination_latex(second, [z1, z2, _reference_acceleration]),
            )
        ),
    )


def _first_lyapunov_item(claims: PaperClaims) -> AuditItem:
    angle = sp.Function("x_1")(claim_time)
    reference = sp.Function("x_1^d")(claim_time)
    lyapunov = (reference - angle) ** 2 / 2
    derived = lyapunov.diff(claim_time).subs(
        {angle.diff(claim_time): claim_angle_rate, reference.diff(claim_time): claim_reference_rate}
    )
    derived = sp.factor(derived.subs(angle, reference - claim_z1))
    difference = sp.factor(sp.expand(claims.first_lyapunov_derivative - derived))
    # the virtual control of the same paragraph: ẋ1 = x2 = x2ᵈ = α1 z1 + ẋ1ᵈ
    virtual = {claim_angle_rate: claims.roll_virtual_control}
    with_law = {
        "claimed": sp.factor(sp.expand(claims.first_lyapunov_derivative.subs(virtual))),
        "derived": sp.factor(sp.expand(derived.subs(virtual))),
    }
    stated = sp.expand(claims.first_lyapunov_result)
    consistent = sp.expand(with_law["claimed"] - stated) == 0
    return AuditItem(
        id="lyapunov-derivative-z1",
        location="Section IV.A, before eq. (8)",
        claim=f"for z₁ = x₁ᵈ − x₁ and V = ½z₁², "
        f"V̇(z₁) = {formula_text(claims.first_lyapunov_derivative)}, which the virtual control "
        f"makes {formula_text(claims.first_lyapunov_result)}",
        derived=f"V̇ = z₁ ż₁ = {formula_text(derived)}; with "
        f"x₂ᵈ = {formula_text(claims.roll_virtual_control)}: "
        f"V̇ = {formula_text(with_law['derived'])}",
        verdict="holds" if difference == 0 and consistent else "fails",
        evidence=f"claimed − derived = {formula_text(difference)}; with the virtual control the "
        f"claimed expression gives {formula_text(with_law['claimed'])}, "
        + (
            "as the paper then states"
            if consistent
            else f"not the {formula_text(stated)} the paper states (the sign of "
            "z₁(ẋ₁ − ẋ₁ᵈ) is that of z₁ = x₁ − x₁ᵈ)"
        ),
        values={
            "difference": str(difference),
            "claimed_with_virtual_control": str(with_law["claimed"]),
            "derived_with_virtual_control": str(with_law["derived"]),
        },
        claimed_latex=joined_latex(
            (
                r"\dot{V}(z_{1}) = " + sp.latex(claims.first_lyapunov_derivative),
                r"\dot{V}\big|_{x_{2}^{d}} = " + sp.latex(claims.first_lyapunov_result),
            )
        ),
        derived_latex=joined_latex(
            (
                r"\dot{V} = z_{1} \dot{z}_{1} = " + sp.latex(derived),
                r"\dot{V}\big|_{x_{2}^{d} = "
                + sp.latex(claims.roll_virtual_control)
                + "} = "
                + sp.latex(with_law["derived"]),
            )
        ),
    )


def _switching_inequality_item(claims: PaperClaims) -> AuditItem:
    radius, bound, gap = sp.symbols("r b_e c", positive=True)
    claimed_rate = claims.switching_lyapunov_derivative.subs(switching_gain, bound + gap)
    inequality = claims.switching_inequality.subs(
        {claim_proof_bound: bound, switching_gain: bound + gap}
    )
    branches = []
    bounds_shown: dict[str, sp.Expr] = {}
    for label, z2 in (("z2 > 0", radius), ("z2 < 0", -radius), ("z2 = 0", sp.S.Zero)):
        # eq. 14 is linear in e: its supremum over |e| ≤ b is at e = ±b
        supremum = sp.Max(
            *(
                sp.simplify(claimed_rate.subs({claim_z2: z2, claim_error: v}))
                for v in (-bound, bound)
            )
        )
        claimed_bound = sp.simplify(inequality.subs(claim_z2, z2))
        bounds_shown[label] = claimed_bound.subs(radius, sp.Abs(claim_z2))
        margin = sp.simplify(supremum - claimed_bound)
        holds = bool(margin.is_negative)
        counterexample = None
        if not holds:
            counterexample = _counterexample(margin, z2, radius, bound, gap)
        branches.append(
            {
                "branch": label,
                "supremum": str(supremum),
                "claimed_bound": str(claimed_bound),
                "holds": holds or counterexample is None,
                "counterexample": counterexample,
            }
        )
    failed = [item for item in branches if not item["holds"]]
    derived_bound = sp.simplify(
        sp.Max(*(claimed_rate.subs({claim_z2: radius, claim_error: v}) for v in (-bound, bound)))
    ).subs({gap: switching_gain - bound, radius: sp.Abs(claim_z2)})
    parts = []
    for item in failed:
        example = item["counterexample"]
        parts.append(
            f"{item['branch'].replace('z2', 'z₂')}: the largest V̇ of eq. (14) over |e| ≤ bₑ is "
            "not below "
            f"{formula_text(bounds_shown[item['branch']])}; e.g. z₂ = "
            f"{_number(example['z2'])}, bₑ = {_number(example['b'])}, "
            f"β = {_number(example['beta'])} gives V̇ − bound = {_number(example['margin'])} ≥ 0"
        )
    return AuditItem(
        id="inequality-after-eq14",
        location="Section IV.B, after eq. (14)",
        claim="for t > tₑ, with β > b_{e,t_e}: V̇ < " + formula_text(claims.switching_inequality),
        derived="from eq. (14) as printed, |e| ≤ bₑ and β > bₑ give V̇ ≤ "
        f"{formula_text(sp.factor(derived_bound))} for z₂ ≠ 0, and V̇ = 0 at z₂ = 0",
        verdict="fails" if failed else "holds",
        evidence="; ".join(parts) if parts else "the claimed bound holds on every branch",
        values={"branches": branches},
        claimed_latex=r"\dot{V} < " + sp.latex(claims.switching_inequality),
        derived_latex=r"\dot{V} \le "
        + _per_magnitude_latex(derived_bound, claim_z2)
        + r"\ \text{ for } z_{2} \ne 0,\quad \dot{V} = 0 \text{ at } z_{2} = 0",
    )


def _per_magnitude_latex(expression: sp.Expr, variable: sp.Symbol) -> str:
    """``c |variable|`` with the better-reading sign of c, e.g. −(β − b_e)|z₂|."""
    magnitude = sp.Abs(variable)
    coefficient = sp.simplify(expression / magnitude)
    if coefficient.has(variable):
        return signed_latex(expression)
    return signed_latex(coefficient) + " " + sp.latex(magnitude)


def _counterexample(
    margin: sp.Expr, z2: sp.Expr, radius: sp.Symbol, bound: sp.Symbol, gap: sp.Symbol
) -> dict[str, float] | None:
    """A grid point where ``margin`` ≥ 0 (other symbols, such as z1, from −1, 0, 1)."""
    others = sorted(margin.free_symbols - {radius, bound, gap}, key=sp.default_sort_key)
    symbols = [radius, bound, gap, *others]
    function = sp.lambdify(symbols, margin, "math")
    grids = [_GRID] * 3 + [(0.5, 1.0, 2.0) if v.is_positive else (-1.0, 0.0, 1.0) for v in others]
    for point in itertools.product(*grids):
        value = float(function(*point))
        if value >= 0.0:
            r, b, c = point[:3]
            return {"z2": float(z2.subs(radius, r)), "b": b, "beta": b + c, "margin": value}
    return None


def _undefined_symbol_item(
    claims: PaperClaims, error_bounds: Sequence[float], settling_times: Sequence[float]
) -> AuditItem:
    undefined = [name for name in claims.proof_symbols if name not in claims.defined_symbols]
    transfer = observer_error_dynamics().transfer_functions["zeta_to_e"]
    model_note = (
        "bₑ = b_ζ ‖h‖₁ (the exact ultimate bound, h the impulse response of ζ → e = "
        f"({formula_text(transfer.numerator)})/({formula_text(transfer.denominator)})) and "
        "tₑ = the time after which |e| stays within 1.05 × the invariant-ellipsoid bound"
    )
    values = ", ".join(
        f"{axis} bₑ = {_number(b) if np.isfinite(b) else '–'} rad/s², tₑ = "
        f"{_number(t) if np.isfinite(t) else '–'} s"
        for axis, b, t in zip(("roll", "pitch", "yaw"), error_bounds, settling_times, strict=True)
    )
    return AuditItem(
        id="undefined-bound-symbol",
        location="Section IV.B, eq. (14) and after",
        claim="β₁ > b_{e,t_e}, and V̇ < 0 for t > tₑ",
        derived=f"the toolbox reads {model_note}",
        verdict="ambiguous" if undefined else "holds",
        evidence=(
            f"used in the proof but never defined: {', '.join(map(symbol_text, undefined))}; read "
            f"as above: {values}"
            if undefined
            else f"every symbol of the proof is defined; {values}"
        ),
        values={
            "undefined": undefined,
            "error_bounds": list(error_bounds),
            "settling_times": list(settling_times),
        },
        claimed_latex=sp.latex(sp.Symbol("beta_1", positive=True) > claim_proof_bound)
        + r",\quad \dot{V} < 0 \text{ for } t > t_{e}",
        derived_latex=stacked_latex(
            (
                r"b_{e} = b_{\zeta} \|h_{\zeta \to e}\|_{1}",
                transfer_function_latex("zeta_to_e"),
            )
        ),
    )


def proof_items(
    claims: PaperClaims,
    alpha: Sequence[float],
    error_bounds: Sequence[float],
    settling_times: Sequence[float],
) -> dict[str, AuditItem]:
    """The proof items, by id.

    Parameters
    ----------
    claims : PaperClaims
    alpha : sequence of float
        α1 … α6 in 1/s (the roll pair is used for the tracking evidence).
    error_bounds, settling_times : sequence of three floats
        b_e in rad/s² and t_e in s per axis (NaN where unknown), the toolbox's reading of
        b_{e,t_e} and t_e.

    Returns
    -------
    dict of str to AuditItem
        ``control-law-feedforward``, ``lyapunov-derivative-z1``, ``inequality-after-eq14``,
        ``undefined-bound-symbol``.
    """
    items = (
        _tracking_item(claims, alpha),
        _first_lyapunov_item(claims),
        _switching_inequality_item(claims),
        _undefined_symbol_item(claims, error_bounds, settling_times),
    )
    return {item.id: item for item in items}


_AFTER = {
    "constant-gain-condition": ("lyapunov-derivative-z1", "control-law-feedforward"),
    "lyapunov-derivative-eq14": ("inequality-after-eq14", "undefined-bound-symbol"),
}
"""Where the proof items stand: after the item of the same passage of the paper."""


def in_paper_order(items: list[AuditItem], proof: dict[str, AuditItem]) -> list[AuditItem]:
    """Insert the proof items after the item of the same passage of the paper."""
    ordered = []
    for item in items:
        ordered.append(item)
        ordered.extend(proof[key] for key in _AFTER.get(item.id, ()))
    return ordered
