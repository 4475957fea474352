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
from sympy.physics import units

from pidob_design.design.laws import check_scaling_law
from pidob_design.display import format_number
from pidob_design.errors import UsageError
from pidob_design.symbolic import bridge
from pidob_design.symbolic.audit_items import (
    VERDICTS,
    AuditItem,
    AuditReport,
)
from pidob_design.symbolic.audit_proof import in_paper_order, proof_items
from pidob_design.symbolic.audit_references import equation_reference_item
from pidob_design.symbolic.backstepping import (
    alpha_even,
    alpha_odd,
    backstepping_error_dynamics,
    error_bound,
    routh_first_column,
    switching_gain,
    switching_law_dynamics,
)
from pidob_design.symbolic.mismatch import paper_torque_gain, relative_inertia_errors
from pidob_design.symbolic.observer import gain_1, gain_2, laplace_variable, observer_error_dynamics
from pidob_design.symbolic.paper_claims import (
    PAPER_CLAIMS,
    PaperClaims,
    claim_alpha_even,
    claim_alpha_odd,
    claim_error,
    claim_z2,
)
from pidob_design.symbolic.scaling import (
    base_gain_1,
    base_gain_2,
    paper_rescaled_dynamics,
    scaling_law,
)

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
            claim="ẋ = [[−L1, I3], [−L2, 0]] x + [0; I3] ζ for x = (η, e)",
            derived=f"per axis A = {derivation.A_axis.tolist()}, B = {derivation.B_axis.tolist()}"
            " (Jacobian of η̇, ė from eqs. 1 and 3 with Ĵ = J)",
            verdict="holds" if same_matrices else "fails",
            evidence=f"claimed − derived A = {matrix_difference.tolist()}, "
            f"B = {input_difference.tolist()}; gyroscopic/torque residual with Ĵ = J: "
            f"{derivation.nominal_residual.T.tolist()[0][:3]}",
            values={"matrix_difference_is_zero": bool(same_matrices)},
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
            + " and ".join(str(v) for v in claims.observer_eigenvalues),
            derived="det(sI − A) = s**2 + k_1*s + k_2, eigenvalues "
            + " and ".join(str(v) for v in derivation.eigenvalues)
            + f", ωn = {derivation.natural_frequency}, ζ = {derivation.damping_ratio}",
            verdict="holds" if agrees else "fails",
            evidence=f"at k1 = {_number(first['k1'])}, k2 = {_number(first['k2'])}: derived "
            f"{_numbers(first['derived'])} (ωn = "
            f"{_number(float(bridge.observer_natural_frequency(first['k1'], first['k2'])))} rad/s, "
            f"ζ = {_number(float(bridge.observer_damping_ratio(first['k1'], first['k2'])))}), "
            f"claimed {_numbers(first['claimed'])}; largest distance {_number(worst)} rad/s; "
            f"claimed polynomial − derived = {poly_difference}",
            values={
                "points": mismatches,
                "largest_distance": worst,
                "polynomial_difference": str(poly_difference),
            },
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
            + " and ".join(f"{v} > 0" for v in claims.observer_stability_symbols),
            derived=f"Routh first column {routh}: stable iff k_1 > 0 and k_2 > 0",
            verdict="holds" if sufficient else "fails",
            evidence="every Routh entry is positive under the claimed condition"
            if sufficient
            else "some Routh entry is not positive under the claimed condition",
            values={"routh_column": [str(c) for c in routh]},
        )
    )
    return items


def _scaling_items(claims: PaperClaims, k1: float, k2: float) -> list[AuditItem]:
    rescaled = paper_rescaled_dynamics()
    matrix_difference = sp.simplify(claims.rescaled_matrix - rescaled.A_over_rho)
    input_difference = sp.simplify(claims.rescaled_input - rescaled.B_over_rho)
    same = matrix_difference.is_zero_matrix and input_difference.is_zero_matrix
    items = [
        AuditItem(
            id="rescaled-dynamics",
            location="Section III, eq. (5)",
            claim="(1/ρ) ẋ = [[−ρ1⁰, I/ρ], [−ρ2⁰, 0]] x + [0; I/ρ] ζ for L = ρ(ρ1⁰, ρ2⁰)",
            derived=f"A/ρ = {rescaled.A_over_rho.tolist()}, B/ρ = {rescaled.B_over_rho.tolist()}",
            verdict="holds" if same else "fails",
            evidence=f"claimed − derived = {matrix_difference.tolist()}, "
            f"{input_difference.tolist()}; but lim A/ρ = {rescaled.A_limit.tolist()} has "
            f"eigenvalues {list(rescaled.A_limit_eigenvalues)}: a zero (slow) mode remains",
            values={"limit_eigenvalues": [str(v) for v in rescaled.A_limit_eigenvalues]},
        )
    ]
    check_scaling_law(claims.convergence_law, "convergence_law")
    law = scaling_law(claims.convergence_law)
    at_base = {base_gain_1: k1, base_gain_2: k2}
    rho_values = np.array([1.0, 1e2, 1e4, 1e6])
    scaled_k1, scaled_k2 = bridge.scaled_gains(claims.convergence_law, rho_values, k1, k2)
    slow = bridge.observer_poles(scaled_k1, scaled_k2)
    slowest = slow[np.arange(len(rho_values)), np.argmax(slow.real, axis=-1)]
    ramp = bridge.observer_ramp_error(scaled_k1, scaled_k2)
    bandwidth = bridge.observer_bandwidth(scaled_k1, scaled_k2)
    limits = [sp.N(v.subs(at_base)) for v in law.limits]
    ramp_limit = sp.N(law.ramp_steady_error_limit.subs(at_base).subs(sp.Symbol("a", real=True), 1))
    items.append(
        AuditItem(
            id="rho-convergence",
            location="Section III, after eq. (5)",
            claim=f"under the {law.law} law (k1, k2) = ({law.gains[0]}, {law.gains[1]}) the "
            "estimates converge (η → 0, e → 0) as ρ → ∞",
            derived=f"eigenvalue limits {[str(v) for v in law.limits]}, ramp error limit "
            f"{law.ramp_steady_error_limit}, bandwidth limit {law.bandwidth_limit}",
            verdict="holds" if law.converges else "fails",
            evidence=f"for k1⁰ = {_number(k1)}, k2⁰ = {_number(k2)} at ρ = "
            f"{_numbers(rho_values)}: slowest pole {_numbers(slowest)} rad/s "
            f"(limit {_numbers([complex(v) for v in limits if v.is_finite] or [np.inf])}), "
            f"ramp error per unit slope {_numbers(ramp)} s (limit {_number(float(ramp_limit))}), "
            f"d→d̂ bandwidth {_numbers(bandwidth)} rad/s",
            values={
                "rho": rho_values,
                "slowest_pole": slowest,
                "ramp_error_per_slope": ramp,
                "bandwidth": bandwidth,
                "converges": law.converges,
            },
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
    items = [
        AuditItem(
            id="constant-gain-condition",
            location="Section IV.A, eqs. (8)–(10)",
            claim=f"the law of eq. (8) stabilises the axis when {claims.constant_gain_condition}",
            derived=f"ż1 = {loop.rates[0]}, ż2 = {loop.rates[1]} (set-point: ẍ1ᵈ = 0); "
            f"poles {list(loop.eigenvalues)}; Routh ⇒ {loop.stability_condition}",
            verdict="fails" if counterexamples else "holds",
            evidence=(
                f"α1 = {_number(first['alpha_1'])}, α2 = {_number(first['alpha_2'])} meets the "
                f"claimed condition but has poles {_numbers(first['poles'])}; "
                f"{len(counterexamples)} of 25 grid points do"
                if first
                else "no grid point meets the claimed condition with a pole in Re ≥ 0"
            ),
            values={"counterexamples": counterexamples},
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
            claim=f"α1…α6 = {', '.join(_number(a) for a in alpha)} stabilise the attitude loops",
            derived=f"stable iff {loop.stability_condition} on each axis",
            verdict="holds" if stable else "fails",
            evidence="poles "
            + "; ".join(
                f"{name}: {_numbers(p)}"
                for name, p in zip(("roll", "pitch", "yaw"), poles, strict=True)
            )
            + "; ‖e→z1‖₁ = "
            + ", ".join(_number(v) for v in l1)
            + f" s²; V = ½(z1² + z2²) decreasing for e = 0: {definite}",
            values={"poles": poles, "l1_norm": l1, "lyapunov_definite": definite},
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
    claimed_value = float(claimed_rate.subs(at_initial))
    items.append(
        AuditItem(
            id="lyapunov-derivative-eq14",
            location="Section IV.B, eq. (14)",
            claim=f"with α2 = {claims.switching_gain_law}, "
            f"V̇ = {claims.switching_lyapunov_derivative}",
            derived=f"V = ½(z1² + z2²) gives V̇ = {switching.lyapunov_derivative}",
            verdict="holds" if difference == 0 else "fails",
            evidence=f"derived − claimed = {difference}; at the paper's initial state "
            f"(z1, z2) = ({_number(z_initial[0])}, {_number(z_initial[1])}), e = 0: derived "
            f"V̇ = {_number(derived_value)}, claimed {_number(claimed_value)}",
            values={
                "difference": str(difference),
                "initial_z": z_initial,
                "derived_value": derived_value,
                "claimed_value": claimed_value,
            },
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
            claim=f"α2 = {claims.switching_gain_law} with β > b_e makes V̇ < 0 for t > t_e "
            "(stability, no region stated)",
            derived=f"ż2 = {switching.z2_rate}; |z2| decreases for every |e| ≤ b_e only while "
            f"|z2| < {switching.attraction_radius}, and grows for every such e beyond "
            f"{switching.divergence_radius}",
            verdict="holds" if is_global else "fails",
            evidence="; ".join(
                f"{r['axis']}: radius {_number(r['radius'])} rad/s, z2(0) = "
                f"{_number(r['initial_z2'])} ({'inside' if r['inside'] else 'outside'})"
                for r in radius_values
            )
            + f" (β = {_numbers(beta)}, b_e = "
            + ", ".join(_number(value) if np.isfinite(value) else "–" for value in bounds)
            + " rad/s²)"
            + (
                f"; roll z2(5 s) = {_number(escape_value)} rad/s with e = 0" if escape_value else ""
            ),
            values={"axes": radius_values, "roll_z2_at_5s": escape_value},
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
            claim=f"the simulation (α2 = {_number(alpha[1])}) demonstrates the proved law "
            f"α2 = {claims.switching_gain_law}",
            derived="the constant and the state-dependent α2 are different control laws",
            verdict="holds" if same else "ambiguous",
            evidence=f"at z2(0) = {_number(z_initial[1])}, β = {_number(beta[0])} the proved law "
            f"gives α2 = {_number(at_start)} against the simulation's {_number(alpha[1])}; the "
            "report analyses both (controller.law = constant | switching)",
            values={"proof_alpha_2_at_start": at_start, "simulation_alpha_2": alpha[1]},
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


def _document_items(
    claims: PaperClaims, k1: float, k2: float, rotor: tuple[float, float, float]
) -> list[AuditItem]:
    derived_unit = units.newton * units.meter / (units.radian / units.second**2)
    base = [units.kilogram, units.meter, units.second]
    derived_si = units.convert_to(derived_unit.subs(units.radian, 1), base)
    ratio = sp.simplify(units.convert_to(claims.inertia_unit / derived_si, base))
    items = [
        AuditItem(
            id="inertia-unit",
            location="Table I",
            claim=f"I_xx, I_yy, I_zz in {claims.inertia_unit}",
            derived=f"τ = J ω̇ ⇒ [J] = N·m / (rad/s²) = {derived_si}",
            verdict="holds" if ratio == 1 else "fails",
            evidence=f"claimed / derived unit = {ratio}",
            values={"ratio": str(ratio)},
        )
    ]

    lower, upper = claims.mismatch_interval
    gain = paper_torque_gain()[0, 0] * sp.Symbol("I_xx", positive=True)
    epsilon = relative_inertia_errors()[0]
    relative = [float(gain.subs(epsilon, v)) for v in (-0.2, 0.2, -0.5, 0.5)]
    valid = lower < upper
    items.append(
        AuditItem(
            id="mismatch-interval",
            location="Section IV.C, eq. (16)",
            claim=f"ε1,2,3 uniformly distributed on [{_number(lower)}, {_number(upper)}]",
            derived="observer estimates d_lumped = d + gyroscopic model error + (J⁻¹ − Ĵ⁻¹)τ "
            f"with I_xx (J⁻¹ − Ĵ⁻¹)_xx = {sp.simplify(gain)}",
            verdict="holds" if valid else "ambiguous",
            evidence=(
                f"lower − upper = {_number(lower - upper)} ≥ 0: not an interval; read as "
                f"U(−0.2, 0.2) (torque-gain error {_number(relative[0])} … {_number(relative[1])}) "
                f"with a Monte Carlo envelope to ±0.5 ({_number(relative[2])} … "
                f"{_number(relative[3])})"
                if not valid
                else f"a valid interval of width {_number(upper - lower)}"
            ),
            values={"lower_minus_upper": lower - upper, "relative_torque_gain": relative},
        )
    )

    missing = [r for r in claims.referenced_results if r not in claims.stated_results]
    items.append(
        AuditItem(
            id="theorem-reference",
            location="Section IV.C",
            claim=f"the observer gains follow from {', '.join(claims.referenced_results) or '-'}",
            derived="the toolbox checks the gains directly from the derived closed forms",
            verdict="fails" if missing else "holds",
            evidence=f"cited but not stated: {missing or 'none'}; "
            f"stated results: {len(claims.stated_results)}; k1 = {_number(k1)}, "
            f"k2 = {_number(k2)} give ωn = "
            f"{_number(float(bridge.observer_natural_frequency(k1, k2)))} rad/s, ζ = "
            f"{_number(float(bridge.observer_damping_ratio(k1, k2)))}, bandwidth "
            f"{_number(float(bridge.observer_bandwidth(k1, k2)))} rad/s",
            values={"missing": missing},
        )
    )

    thrust_coefficient, radius, air_density = rotor
    mass, gravity, speed = sp.symbols("m g Omega", positive=True)
    hover = sp.solve(
        sp.Eq(
            4 * thrust_coefficient * air_density * sp.pi * radius**2 * (speed * radius) ** 2,
            mass * gravity,
        ),
        speed,
    )[0].subs(gravity, 9.80665)
    given = claims.vehicle_mass is not None
    items.append(
        AuditItem(
            id="vehicle-mass",
            location="Table I",
            claim="the physical parameters of Table I suffice for the simulation",
            derived="hover: 4 C_T ρ π R² (Ω R)² = m g",
            verdict="holds" if given else "ambiguous",
            evidence=(
                f"Ω_hover = {_number(float(hover.subs(mass, claims.vehicle_mass)))} rad/s"
                if given
                else f"Ω_hover = {sp.N(hover, 4)} rad/s still depends on m: rotor speeds need "
                "a user-given mass (vehicle.mass)"
            ),
            values={"hover_speed": str(sp.N(hover, 6))},
        )
    )
    return items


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
        *_scaling_items(claims, gains[0][0], gains[0][1]),
        *_backstepping_items(
            claims,
            beta_axes,
            bounds,
            _per_axis("initial_attitude", initial_attitude),
            _per_axis("initial_rates", initial_rates),
            _per_axis("target", target),
        ),
        *_document_items(claims, gains[0][0], gains[0][1], rotor),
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
