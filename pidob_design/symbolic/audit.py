"""The paper audit: each claim of the paper checked against the derivation (docs/theory.md §3–12).

A claim is data (:class:`PaperClaims`, what the paper states); the verdict and the evidence are
computed at call time from the symbolic derivation and the bridge. Feeding a
:class:`PaperClaims` whose claim is correct turns the verdict to ``"holds"``: the verdicts are
not typed in.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from typing import Any

import numpy as np
import sympy as sp

from pidob_design.display import format_number
from pidob_design.errors import UsageError
from pidob_design.symbolic import bridge
from pidob_design.symbolic.audit_document import document_items
from pidob_design.symbolic.audit_items import (
    VERDICTS,
    AuditItem,
    AuditReport,
)
from pidob_design.symbolic.audit_latex import (
    condition_latex,
    joined_latex,
    numbers_latex,
    stacked_latex,
    state_space_latex,
)
from pidob_design.symbolic.audit_proof import in_paper_order, proof_items
from pidob_design.symbolic.audit_references import equation_reference_item
from pidob_design.symbolic.audit_scaling import scaling_items
from pidob_design.symbolic.backstepping import (
    alpha_even,
    alpha_odd,
    backstepping_error_dynamics,
    error_bound,
    routh_first_column,
    switching_gain,
    switching_law_dynamics,
)
from pidob_design.symbolic.latex import (
    backstepping_latex,
    characteristic_polynomial_latex,
    eigenvalues_latex,
    error_dynamics_latex,
    factored_latex,
    linear_combination_latex,
)
from pidob_design.symbolic.observer import gain_1, gain_2, laplace_variable, observer_error_dynamics
from pidob_design.symbolic.paper_claims import (
    PAPER_CLAIMS,
    PaperClaims,
    claim_alpha_even,
    claim_alpha_odd,
    claim_error,
    claim_z2,
)
from pidob_design.symbolic.text import formula_text

__all__ = [
    "PAPER_CLAIMS",
    "VERDICTS",
    "AuditItem",
    "AuditReport",
    "PaperClaims",
    "audit_paper",
]


def _number(value: complex | float) -> str:
    return format_number(value, plain=True)


def _numbers(values: Sequence[complex | float]) -> str:
    return ", ".join(_number(value) for value in values)


def _per_axis(name: str, value: float | Sequence[float]) -> tuple[float, float, float]:
    array = np.broadcast_to(np.asarray(value, dtype=float), (3,))
    if not np.all(np.isfinite(array)):
        raise UsageError(f"{name}: expected finite numbers, got {value!r}")
    return (float(array[0]), float(array[1]), float(array[2]))


def _observer_items(claims: PaperClaims, gains: list[tuple[float, float]]) -> list[AuditItem]:
    derivation = observer_error_dynamics()
    s = laplace_variable
    matrix_difference = sp.simplify(claims.observer_matrix - derivation.A_axis)
    input_difference = sp.simplify(claims.observer_input - derivation.B_axis)
    same_matrices = matrix_difference.is_zero_matrix and input_difference.is_zero_matrix
    items = [
        AuditItem(
            id="observer-error-dynamics",
            location="Section III, eq. (4)",
            claim="ẋ = [[−L₁, I₃], [−L₂, 0]] x + [0; I₃] ζ for x = (η, e)",
            derived=f"per axis A = {formula_text(derivation.A_axis)}, "
            f"B = {formula_text(derivation.B_axis)} (Jacobian of η̇, ė from eqs. 1 and 3 with "
            "Ĵ = J)",
            verdict="holds" if same_matrices else "fails",
            evidence=f"claimed − derived A = {formula_text(matrix_difference)}, "
            f"B = {formula_text(input_difference)}; gyroscopic/torque residual with Ĵ = J: "
            f"{formula_text(derivation.nominal_residual.T.tolist()[0][:3])}",
            values={"matrix_difference_is_zero": bool(same_matrices)},
            claimed_latex=state_space_latex(claims.observer_matrix, claims.observer_input),
            derived_latex=error_dynamics_latex(derivation)["axis"],
        )
    ]

    claimed_poly = sp.Poly(sp.expand(sp.Mul(*[s - v for v in claims.observer_eigenvalues])), s)
    poly_difference = sp.simplify(
        claimed_poly.as_expr() - derivation.characteristic_polynomial.as_expr()
    )
    mismatches: list[dict[str, Any]] = []
    for k1, k2 in gains:
        derived = bridge.observer_poles(k1, k2)
        claimed = np.array(
            [complex(sp.N(v.subs({gain_1: k1, gain_2: k2}))) for v in claims.observer_eigenvalues]
        )
        distance = max(min(abs(c - d) for d in derived) for c in claimed)
        distance = max(distance, max(min(abs(d - c) for c in claimed) for d in derived))
        mismatches.append(
            {"k1": k1, "k2": k2, "derived": derived, "claimed": claimed, "distance": distance}
        )
    worst = max(m["distance"] for m in mismatches)
    agrees = poly_difference == 0 and worst <= 1e-9 * max(1.0, max(abs(g[0]) for g in gains))
    first = mismatches[0]
    items.append(
        AuditItem(
            id="observer-eigenvalues",
            location="Section III, after eq. (4)",
            claim="the eigenvalues of A are "
            + " and ".join(formula_text(v) for v in claims.observer_eigenvalues),
            derived=f"det(sI − A) = {formula_text(derivation.characteristic_polynomial)}, "
            "eigenvalues "
            + " and ".join(formula_text(v) for v in derivation.eigenvalues)
            + f", ωn = {formula_text(derivation.natural_frequency)}, "
            f"ζ = {formula_text(derivation.damping_ratio)}",
            verdict="holds" if agrees else "fails",
            evidence=f"at k₁ = {_number(first['k1'])}, k₂ = {_number(first['k2'])}: derived "
            f"{_numbers(first['derived'])} (ωn = "
            f"{_number(float(bridge.observer_natural_frequency(first['k1'], first['k2'])))} rad/s, "
            f"ζ = {_number(float(bridge.observer_damping_ratio(first['k1'], first['k2'])))}), "
            f"claimed {_numbers(first['claimed'])}; largest distance {_number(worst)} rad/s; "
            f"claimed polynomial − derived = {formula_text(poly_difference)}",
            values={
                "points": mismatches,
                "largest_distance": worst,
                "polynomial_difference": str(poly_difference),
            },
            claimed_latex=r"\lambda_{1,2} = "
            + r",\ ".join(sp.latex(v) for v in claims.observer_eigenvalues),
            derived_latex=stacked_latex(
                (
                    characteristic_polynomial_latex(derivation),
                    eigenvalues_latex(derivation)["eigenvalues"],
                )
            ),
        )
    )

    routh = routh_first_column(derivation.characteristic_polynomial)
    positive = {v: sp.Dummy(v.name, positive=True) for v in claims.observer_stability_symbols}
    free = {v: sp.Dummy(v.name, real=True) for v in (gain_1, gain_2) if v not in positive}
    sufficient = all(sp.sympify(c).subs({**positive, **free}).is_positive for c in routh)
    items.append(
        AuditItem(
            id="observer-stability",
            location="Section III, after eq. (4)",
            claim="A is stable when "
            + " and ".join(f"{formula_text(v)} > 0" for v in claims.observer_stability_symbols),
            derived=f"Routh first column {formula_text(routh)}: stable iff every entry is positive",
            verdict="holds" if sufficient else "fails",
            evidence="every Routh entry is positive under the claimed condition"
            if sufficient
            else "some Routh entry is not positive under the claimed condition",
            values={"routh_column": [str(c) for c in routh]},
            claimed_latex=r",\ ".join(
                sp.latex(v) + " > 0" for v in claims.observer_stability_symbols
            ),
            derived_latex=joined_latex(
                (
                    characteristic_polynomial_latex(derivation),
                    r"\text{Routh first column } " + sp.latex(sp.Tuple(*routh)) + " > 0",
                )
            ),
        )
    )
    return items


def _backstepping_items(
    claims: PaperClaims,
    beta: tuple[float, float, float],
    bounds: tuple[float, float, float],
    initial_attitude: tuple[float, float, float],
    initial_rates: tuple[float, float, float],
    target: tuple[float, float, float],
) -> list[AuditItem]:
    loop = backstepping_error_dynamics()
    alpha = claims.simulation_alpha
    counterexamples = []
    for a1, a2 in itertools.product((0.5, 1.0, 2.0, 4.0, 8.0), repeat=2):
        condition = claims.constant_gain_condition
        if bool(condition.subs({claim_alpha_odd: a1, claim_alpha_even: a2})):
            poles = bridge.backstepping_poles(a1, a2)
            if np.max(poles) >= 0:
                counterexamples.append({"alpha_1": a1, "alpha_2": a2, "poles": poles})
    first = max(counterexamples, key=lambda c: np.max(c["poles"])) if counterexamples else None
    loop_latex = backstepping_latex()
    stability_latex = r"\text{stable} \iff " + loop_latex["stability_condition"]
    items = [
        AuditItem(
            id="constant-gain-condition",
            location="Section IV.A, eqs. (8)–(10)",
            claim="the law of eq. (8) stabilises the axis when "
            f"{formula_text(claims.constant_gain_condition)}",
            derived=f"ż₁ = {formula_text(loop.rates[0])}, ż₂ = {formula_text(loop.rates[1])} "
            f"(set-point: ẍ₁ᵈ = 0); poles {formula_text(list(loop.eigenvalues))}; Routh ⇒ "
            f"{formula_text(loop.stability_condition)}",
            verdict="fails" if counterexamples else "holds",
            evidence=(
                f"α₁ = {_number(first['alpha_1'])}, α₂ = {_number(first['alpha_2'])} meets the "
                f"claimed condition but has poles {_numbers(first['poles'])}; "
                f"{len(counterexamples)} of 25 grid points do"
                if first
                else "no grid point meets the claimed condition with a pole in Re ≥ 0"
            ),
            values={"counterexamples": counterexamples},
            claimed_latex=condition_latex(claims.constant_gain_condition),
            derived_latex=stacked_latex(
                (
                    joined_latex((loop_latex["z1_rate"], loop_latex["z2_rate"])),
                    joined_latex((loop_latex["eigenvalues"], stability_latex)),
                )
            ),
        )
    ]

    axes = [(alpha[2 * i], alpha[2 * i + 1]) for i in range(3)]
    poles = [bridge.backstepping_poles(a1, a2) for a1, a2 in axes]
    stable = all(np.max(p) < 0 for p in poles)
    l1 = [float(bridge.backstepping_l1_norm(a1, a2)) for a1, a2 in axes]
    definite = [
        bool(loop.lyapunov_definite_condition.subs({alpha_odd: a, alpha_even: b})) for a, b in axes
    ]
    items.append(
        AuditItem(
            id="constant-gain-paper-values",
            location="Section IV.C",
            claim=f"α₁…α₆ = {', '.join(_number(a) for a in alpha)} stabilise the attitude loops",
            derived=f"stable iff {formula_text(loop.stability_condition)} on each axis",
            verdict="holds" if stable else "fails",
            evidence="poles "
            + "; ".join(
                f"{name}: {_numbers(p)}"
                for name, p in zip(("roll", "pitch", "yaw"), poles, strict=True)
            )
            + "; ‖e→z₁‖₁ = "
            + ", ".join(_number(v) for v in l1)
            + " s²; V = ½(z₁² + z₂²) decreasing for e = 0: "
            + ", ".join(
                f"{name} {'yes' if value else 'no'}"
                for name, value in zip(("roll", "pitch", "yaw"), definite, strict=True)
            ),
            values={"poles": poles, "l1_norm": l1, "lyapunov_definite": definite},
            claimed_latex=r"\alpha_{1}, \ldots, \alpha_{6} = " + numbers_latex(alpha),
            derived_latex=stacked_latex(
                (
                    stability_latex,
                    r",\quad ".join(
                        rf"\lambda_{{\text{{{name}}}}} = {numbers_latex(p)}"
                        for name, p in zip(("roll", "pitch", "yaw"), poles, strict=True)
                    ),
                )
            ),
        )
    )

    switching = switching_law_dynamics(claims.switching_gain_law)
    z1, z2 = loop.state
    claimed_rate = claims.switching_lyapunov_derivative.subs(
        {claim_z2: z2, claim_error: loop.estimation_error}
    )
    difference = sp.simplify(sp.expand(switching.lyapunov_derivative - claimed_rate))
    measured = {
        sp.Symbol("x_1", real=True): initial_attitude[0],
        sp.Symbol("x_2", real=True): initial_rates[0],
        sp.Symbol("x_1^d", real=True): target[0],
        sp.Symbol("xdot_1^d", real=True): 0.0,
        alpha_odd: alpha[0],
    }
    z_initial = [float(v.subs(measured)) for v in loop.tracking_errors]
    at_initial = {
        z1: z_initial[0],
        z2: z_initial[1],
        loop.estimation_error: 0,
        alpha_odd: alpha[0],
        switching_gain: beta[0],
    }
    derived_value = float(switching.lyapunov_derivative.subs(at_initial))
    lyapunov_terms = [z1**2, z1 * z2, z2**2, sp.Abs(z2), loop.estimation_error * z2]
    claimed_value = float(claimed_rate.subs(at_initial))
    items.append(
        AuditItem(
            id="lyapunov-derivative-eq14",
            location="Section IV.B, eq. (14)",
            claim=f"with α₂ = {formula_text(claims.switching_gain_law)}, "
            f"V̇ = {formula_text(claims.switching_lyapunov_derivative)}",
            derived=f"V = ½(z₁² + z₂²) gives V̇ = {formula_text(switching.lyapunov_derivative)}",
            verdict="holds" if difference == 0 else "fails",
            evidence=f"derived − claimed = {formula_text(difference)}; at the paper's initial "
            f"state (z₁, z₂) = ({_number(z_initial[0])}, {_number(z_initial[1])}), e = 0: derived "
            f"V̇ = {_number(derived_value)}, claimed {_number(claimed_value)}",
            values={
                "difference": str(difference),
                "initial_z": z_initial,
                "derived_value": derived_value,
                "claimed_value": claimed_value,
            },
            claimed_latex=joined_latex(
                (
                    r"\alpha_{2} = " + sp.latex(claims.switching_gain_law),
                    r"\dot{V} = " + sp.latex(claims.switching_lyapunov_derivative),
                )
            ),
            derived_latex=r"\dot{V} = "
            + linear_combination_latex(switching.lyapunov_derivative, lyapunov_terms),
        )
    )

    radius_values = []
    for axis in range(3):
        odd = alpha[2 * axis]
        bound = bounds[axis]
        substitution = {alpha_odd: odd, switching_gain: beta[axis], error_bound: bound}
        if np.isfinite(bound):
            radius = sp.N(switching.attraction_radius.subs(substitution))
            escape = sp.N(switching.divergence_radius.subs(substitution))
        else:  # no bound on |e|: no region can be given
            radius = escape = sp.nan
        axis_measured = {
            sp.Symbol("x_1", real=True): initial_attitude[axis],
            sp.Symbol("x_2", real=True): initial_rates[axis],
            sp.Symbol("x_1^d", real=True): target[axis],
            sp.Symbol("xdot_1^d", real=True): 0.0,
            alpha_odd: odd,
        }
        start = float(loop.tracking_errors[1].subs(axis_measured))
        radius_values.append(
            {
                "axis": ("roll", "pitch", "yaw")[axis],
                "radius": float(radius),
                "divergence_radius": float(escape),
                "initial_z2": start,
                "inside": bool(np.isfinite(float(radius)) and abs(start) < float(radius)),
            }
        )
    escape_value = _escape_value(
        switching.z2_rate, alpha[0], beta[0], radius_values[0]["initial_z2"]
    )
    is_global = all(np.isinf(r["radius"]) for r in radius_values)
    items.append(
        AuditItem(
            id="switching-law-stability",
            location="Section IV.B",
            claim=f"α₂ = {formula_text(claims.switching_gain_law)} with β > bₑ makes V̇ < 0 "
            "for t > tₑ (stability, no region stated)",
            derived=f"ż₂ = {formula_text(switching.z2_rate)}; |z₂| decreases for every "
            f"|e| ≤ bₑ only while |z₂| < {formula_text(switching.attraction_radius)}, and grows "
            f"for every such e beyond {formula_text(switching.divergence_radius)}",
            verdict="holds" if is_global else "fails",
            evidence="; ".join(
                f"{r['axis']}: radius {_number(r['radius'])} rad/s, z₂(0) = "
                f"{_number(r['initial_z2'])} ({'inside' if r['inside'] else 'outside'})"
                for r in radius_values
            )
            + f" (β = {_numbers(beta)}, bₑ = "
            + ", ".join(_number(value) if np.isfinite(value) else "–" for value in bounds)
            + " rad/s²)"
            + (
                f"; roll z₂(5 s) = {_number(escape_value)} rad/s with e = 0" if escape_value else ""
            ),
            values={"axes": radius_values, "roll_z2_at_5s": escape_value},
            claimed_latex=r"\alpha_{2} = "
            + sp.latex(claims.switching_gain_law)
            + r",\ \beta > b_{e} \Rightarrow \dot{V} < 0 \text{ for } t > t_{e}",
            derived_latex=stacked_latex(
                (
                    r"\dot{z}_{2} = "
                    + linear_combination_latex(
                        switching.z2_rate, [z2, sp.sign(z2), loop.estimation_error]
                    ),
                    r"|z_{2}| \text{ decreases only while } |z_{2}| < "
                    + factored_latex(switching.attraction_radius)
                    + r",\ \text{grows for } |z_{2}| > "
                    + factored_latex(switching.divergence_radius),
                )
            ),
        )
    )

    constant_law = bool(sp.sympify(claims.switching_gain_law).is_constant())
    at_start = (
        float(
            sp.N(
                sp.sympify(claims.switching_gain_law).subs(
                    {claim_z2: z_initial[1], switching_gain: beta[0], alpha_odd: alpha[0]}
                )
            )
        )
        if z_initial[1] != 0
        else float("nan")
    )
    same = constant_law and abs(at_start - alpha[1]) < 1e-12 * max(1.0, abs(alpha[1]))
    items.append(
        AuditItem(
            id="simulation-vs-proof-gain",
            location="Sections IV.B and IV.C",
            claim=f"the simulation (α₂ = {_number(alpha[1])}) demonstrates the proved law "
            f"α₂ = {formula_text(claims.switching_gain_law)}",
            derived="the constant and the state-dependent α₂ are different control laws",
            verdict="holds" if same else "ambiguous",
            evidence=f"at z₂(0) = {_number(z_initial[1])}, β = {_number(beta[0])} the proved law "
            f"gives α₂ = {_number(at_start)} against the simulation's {_number(alpha[1])}; the "
            "report analyses both (controller.law = constant | switching)",
            values={"proof_alpha_2_at_start": at_start, "simulation_alpha_2": alpha[1]},
            claimed_latex=rf"\alpha_{{2}} = {numbers_latex([alpha[1]])}\ \text{{(simulation)}}"
            rf",\quad \alpha_{{2}} = {sp.latex(claims.switching_gain_law)}\ \text{{(proof)}}",
            derived_latex=(
                rf"\alpha_{{2}}\big|_{{z_{{2}}(0) = {numbers_latex([z_initial[1]])},\ "
                rf"\beta = {numbers_latex([beta[0]])}}} = {numbers_latex([at_start])}"
                + (r" = " if same else r" \ne ")
                + numbers_latex([alpha[1]])
            ),
        )
    )
    return items


def _escape_value(z2_rate: sp.Expr, odd: float, beta: float, start: float) -> float | None:
    """z2(5 s) from the closed-form solution of ż2 with e = 0 for a start outside the region."""
    if start == 0:
        return None
    time = sp.Symbol("t", nonnegative=True)
    trajectory = sp.Function("z")(time)
    branch = z2_rate.subs({sp.sign(claim_z2): np.sign(start), claim_error: 0}).subs(
        {alpha_odd: odd, switching_gain: beta}
    )
    solution = sp.dsolve(
        sp.Eq(trajectory.diff(time), branch.subs(claim_z2, trajectory)),
        trajectory,
        ics={trajectory.subs(time, 0): start},
    )
    value = float(solution.rhs.subs(time, 5))
    return value if np.sign(value) == np.sign(start) else None


def audit_paper(
    k1: float | Sequence[float] = 10.0,
    k2: float | Sequence[float] = 100.0,
    *,
    claims: PaperClaims = PAPER_CLAIMS,
    beta: float | Sequence[float] = 1.0,
    error_bound: float | Sequence[float] = 0.0,
    settling_time: float | Sequence[float] = float("nan"),
    initial_attitude: Sequence[float] = (0.5, 0.5, 0.0),
    initial_rates: Sequence[float] = (0.5, 0.5, 0.0),
    target: Sequence[float] = (0.0, 0.0, 0.0),
    rotor: tuple[float, float, float] = (0.008, 0.15, 1.225),
) -> AuditReport:
    """Audit the paper's claims at a design point.

    Parameters
    ----------
    k1, k2 : float or sequence of three floats
        Observer gains in 1/s and 1/s² (per axis or shared); the paper's are 10 and 100.
    claims : PaperClaims
        What the paper states; :data:`PAPER_CLAIMS` by default. ``claims.simulation_alpha``
        holds α1 … α6.
    beta : float or sequence of three floats
        Switching gains β in rad/s² (the paper gives none; 1 by default).
    error_bound : float or sequence of three floats
        Bound b_e ≥ 0 on |e| in rad/s² per axis (or shared) for the switching-law region and
        the reading of the paper's b_{e,t_e}; NaN where no bound exists. 0 is the most
        favourable case for the paper; a design's own is
        ``pidob_design.lti.bounds.compute_bounds(design).error_bounds``.
    settling_time : float or sequence of three floats
        t_e in s per axis (NaN where unknown), the reading of the paper's t_e.
    initial_attitude, initial_rates, target : sequence of three floats
        Initial Euler angles (rad), rates (rad/s) and target attitude (rad) of section IV.C.
    rotor : tuple of float
        (C_T, R in m, ρ_air in kg/m³) of Table I for the hover check.

    Returns
    -------
    AuditReport

    Raises
    ------
    UsageError
        If a number is not finite, or ``error_bound`` or ``settling_time`` is negative or
        infinite.
    """
    k1_axes, k2_axes = _per_axis("k1", k1), _per_axis("k2", k2)
    beta_axes = _per_axis("beta", beta)
    bounds = _optional_per_axis("error_bound", error_bound)
    settling = _optional_per_axis("settling_time", settling_time)
    gains = list(dict.fromkeys(zip(k1_axes, k2_axes, strict=True)))
    proof = proof_items(claims, claims.simulation_alpha, bounds, settling)
    items = [
        *_observer_items(claims, gains),
        *scaling_items(claims, gains[0][0], gains[0][1]),
        *_backstepping_items(
            claims,
            beta_axes,
            bounds,
            _per_axis("initial_attitude", initial_attitude),
            _per_axis("initial_rates", initial_rates),
            _per_axis("target", target),
        ),
        *document_items(claims, gains[0][0], gains[0][1], rotor),
        equation_reference_item(claims),
    ]
    return AuditReport(items=tuple(in_paper_order(items, proof)))


def _optional_per_axis(name: str, value: float | Sequence[float]) -> tuple[float, float, float]:
    """Three values ≥ 0, NaN allowed (unknown), None read as NaN."""
    raw = [
        np.nan if item is None else item for item in np.atleast_1d(np.asarray(value, dtype=object))
    ]
    try:
        array = np.broadcast_to(np.asarray(raw, dtype=float), (3,))
    except ValueError:
        raise UsageError(f"{name}: expected one number or three, got {value!r}") from None
    if np.any(np.isinf(array)) or np.any(array[np.isfinite(array)] < 0.0):
        raise UsageError(f"{name}: expected finite numbers ≥ 0 (or NaN), got {value!r}")
    return (float(array[0]), float(array[1]), float(array[2]))
