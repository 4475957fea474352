"""Audit items of the paper's document (Table I, section IV.C): the inertia unit, the mismatch
interval of eq. 16, the cited theorem and the missing vehicle mass.

As in :mod:`.audit`, the claim is data (:class:`~.paper_claims.PaperClaims`) and the verdict
and the evidence are computed; a corrected claim turns the verdict to ``"holds"``.
"""

from __future__ import annotations

import sympy as sp
from sympy.physics import units

from pidob_design.display import format_number
from pidob_design.symbolic import bridge
from pidob_design.symbolic.audit_items import AuditItem
from pidob_design.symbolic.audit_latex import (
    joined_latex,
    numbers_latex,
    stacked_latex,
    unit_latex,
)
from pidob_design.symbolic.latex import eigenvalues_latex, lumped_disturbance_latex
from pidob_design.symbolic.mismatch import paper_torque_gain, relative_inertia_errors
from pidob_design.symbolic.observer import observer_error_dynamics
from pidob_design.symbolic.paper_claims import PaperClaims
from pidob_design.symbolic.text import formula_text

__all__ = ["document_items"]

GRAVITY = 9.80665
"""Standard gravity in m/s² for the hover check."""


def _number(value: complex | float) -> str:
    return format_number(value, plain=True)


def _unit_item(claims: PaperClaims) -> AuditItem:
    derived_unit = units.newton * units.meter / (units.radian / units.second**2)
    base = [units.kilogram, units.meter, units.second]
    derived_si = units.convert_to(derived_unit.subs(units.radian, 1), base)
    ratio = sp.simplify(units.convert_to(claims.inertia_unit / derived_si, base))
    return AuditItem(
        id="inertia-unit",
        location="Table I",
        claim=f"I_xx, I_yy, I_zz in {formula_text(claims.inertia_unit)}",
        derived=f"τ = J ω̇ ⇒ [J] = N·m / (rad/s²) = {formula_text(derived_si)}",
        verdict="holds" if ratio == 1 else "fails",
        evidence=f"claimed / derived unit = {formula_text(ratio)}",
        values={"ratio": str(ratio)},
        claimed_latex=r"[I_{xx}] = [I_{yy}] = [I_{zz}] = " + unit_latex(claims.inertia_unit),
        derived_latex=r"\tau = J \dot{\omega} \Rightarrow [J] = "
        + unit_latex(derived_unit)
        + " = "
        + unit_latex(derived_si),
    )


def _mismatch_item(claims: PaperClaims) -> AuditItem:
    lower, upper = claims.mismatch_interval
    gain = sp.simplify(paper_torque_gain()[0, 0] * sp.Symbol("I_xx", positive=True))
    epsilon = relative_inertia_errors()[0]
    relative = [float(gain.subs(epsilon, v)) for v in (-0.2, 0.2, -0.5, 0.5)]
    valid = lower < upper
    return AuditItem(
        id="mismatch-interval",
        location="Section IV.C, eq. (16)",
        claim=f"ε₁,₂,₃ uniformly distributed on [{_number(lower)}, {_number(upper)}]",
        derived="observer estimates d_lumped = d + gyroscopic model error + (J⁻¹ − Ĵ⁻¹)τ "
        f"with I_xx (J⁻¹ − Ĵ⁻¹)_xx = {formula_text(gain)}",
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
        claimed_latex=", ".join(sp.latex(value) for value in relative_inertia_errors())
        + r" \sim U\left("
        + numbers_latex((lower, upper))
        + r"\right)",
        derived_latex=stacked_latex(
            (
                lumped_disturbance_latex(),
                r"I_{xx} \left(J^{-1} - \hat{J}^{-1}\right)_{xx} = " + sp.latex(gain),
            )
        ),
    )


def _theorem_item(claims: PaperClaims, k1: float, k2: float) -> AuditItem:
    missing = [r for r in claims.referenced_results if r not in claims.stated_results]
    closed_forms = eigenvalues_latex(observer_error_dynamics())
    bandwidth = r"\omega_{\mathrm{BW}} = " + sp.latex(observer_error_dynamics().bandwidth)
    return AuditItem(
        id="theorem-reference",
        location="Section IV.C",
        claim=f"the observer gains follow from {', '.join(claims.referenced_results) or '-'}",
        derived="the toolbox checks the gains directly from the derived closed forms",
        verdict="fails" if missing else "holds",
        evidence=f"cited but not stated: {', '.join(missing) or 'none'}; "
        f"stated results: {len(claims.stated_results)}; k₁ = {_number(k1)}, "
        f"k₂ = {_number(k2)} give ωn = "
        f"{_number(float(bridge.observer_natural_frequency(k1, k2)))} rad/s, ζ = "
        f"{_number(float(bridge.observer_damping_ratio(k1, k2)))}, bandwidth "
        f"{_number(float(bridge.observer_bandwidth(k1, k2)))} rad/s",
        values={"missing": missing},
        derived_latex=stacked_latex(
            (
                joined_latex((closed_forms["natural_frequency"], closed_forms["damping_ratio"])),
                bandwidth,
            )
        ),
    )


def _mass_item(claims: PaperClaims, rotor: tuple[float, float, float]) -> AuditItem:
    coefficient, radius, density = sp.symbols("C_T R rho_a", positive=True)
    mass, gravity, speed = sp.symbols("m g Omega", positive=True)
    hover = sp.Eq(
        4 * coefficient * density * sp.pi * radius**2 * (speed * radius) ** 2, mass * gravity
    )
    # √(m g / (4 π C_T ρ_a R⁴)) as one root (sympy splits roots of positive products)
    speed_formula = sp.Pow(sp.simplify(sp.solve(hover, speed)[0] ** 2), sp.S.Half, evaluate=False)
    thrust_coefficient, rotor_radius, air_density = rotor
    at_rotor = speed_formula.subs(
        {coefficient: thrust_coefficient, radius: rotor_radius, density: air_density}
    ).subs(gravity, GRAVITY)
    given = claims.vehicle_mass is not None
    if given:
        hover_speed = float(at_rotor.subs(mass, claims.vehicle_mass))
        evaluated, evaluated_latex = _number(hover_speed), numbers_latex([hover_speed])
    else:
        per_root_mass = float(at_rotor / sp.sqrt(mass))
        evaluated = f"{_number(per_root_mass)} √m"
        evaluated_latex = numbers_latex([per_root_mass]) + r" \sqrt{m}"
    return AuditItem(
        id="vehicle-mass",
        location="Table I",
        claim="the physical parameters of Table I suffice for the simulation",
        derived=f"hover: {formula_text(hover.lhs)} = {formula_text(hover.rhs)}, so "
        f"Ω = {formula_text(speed_formula)}",
        verdict="holds" if given else "ambiguous",
        evidence=(
            f"Ω_hover = {evaluated} rad/s"
            if given
            else f"Ω_hover = {evaluated} rad/s still depends on m: rotor speeds need a "
            "user-given mass (vehicle.mass)"
        ),
        values={"hover_speed": str(sp.N(at_rotor, 6))},
        derived_latex=stacked_latex(
            (
                sp.latex(hover),
                rf"\Omega_{{\mathrm{{hover}}}} = {sp.latex(speed_formula)} = {evaluated_latex}"
                r"\ \text{rad/s}",
            )
        ),
    )


def document_items(
    claims: PaperClaims, k1: float, k2: float, rotor: tuple[float, float, float]
) -> list[AuditItem]:
    """The items of Table I and section IV.C.

    Parameters
    ----------
    claims : PaperClaims
    k1, k2 : float
        Observer gains in 1/s and 1/s² for the closed-form check of the gains.
    rotor : tuple of float
        (C_T, R in m, ρ_a in kg/m³) of Table I for the hover check.

    Returns
    -------
    list of AuditItem
        ``inertia-unit``, ``mismatch-interval``, ``theorem-reference``, ``vehicle-mass``.
    """
    return [
        _unit_item(claims),
        _mismatch_item(claims),
        _theorem_item(claims, k1, k2),
        _mass_item(claims, rotor),
    ]
