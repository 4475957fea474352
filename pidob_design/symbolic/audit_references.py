"""Audit of the paper's cross-references: cited equations that do not exist or are not what
the text says they are.

The role of a numbered equation is read from its left-hand side (sympy atoms): it is the
*observer* when it differentiates the estimates ω̂, d̂ (eq. 3), the *observer error dynamics*
when it differentiates η, e (eq. 4), the *plant* when it differentiates ω (eq. 1), the
*disturbance* when it defines d (eq. 15) and the *input vector* when it defines u (eq. 7).
"""

from __future__ import annotations

import sympy as sp

from pidob_design.symbolic.audit_items import AuditItem
from pidob_design.symbolic.audit_latex import stacked_latex
from pidob_design.symbolic.paper_claims import PaperClaims

__all__ = ["equation_reference_item", "equation_role"]

_DERIVATIVE_ROLES = (
    (("omegahat", "dhat"), "observer"),
    (("eta", "e"), "observer error dynamics"),
    (("omega",), "plant"),
)
_DEFINITION_ROLES = ((("d",), "disturbance"), (("u",), "input vector"))


def _stem(name: str) -> str:
    return name.split("_", 1)[0]


def _left_items(equation: sp.Eq) -> list[sp.Basic]:
    """The entries of an equation's left-hand side (one, or those of a column)."""
    if isinstance(equation.lhs, sp.MatrixBase):
        return list(sp.Matrix(equation.lhs))
    return [equation.lhs]


def equation_role(equation: sp.Eq | None) -> str | None:
    """What a typed equation is, from its left-hand side; None when untyped or unknown."""
    if equation is None:
        return None
    left = _left_items(equation)
    if all(isinstance(item, sp.Derivative) for item in left):
        stems = {_stem(item.expr.func.__name__) for item in left}
        for names, role in _DERIVATIVE_ROLES:
            if stems <= set(names):
                return role
        return None
    if all(isinstance(item, sp.Symbol) for item in left):
        stems = {_stem(item.name) for item in left}
        for names, role in _DEFINITION_ROLES:
            if stems <= set(names):
                return role
    return None


def _left_side_latex(equation: sp.Eq) -> str:
    """What a typed equation's left-hand side holds: ``\\dot{\\hat{\\omega}}, \\dot{\\hat{d}}``."""
    names = [
        _stem(item.expr.func.__name__) + "dot"
        if isinstance(item, sp.Derivative)
        else _stem(getattr(item, "name", str(item)))
        for item in _left_items(equation)
    ]
    return ", ".join(sp.latex(sp.Symbol(name)) for name in dict.fromkeys(names))


def equation_reference_item(claims: PaperClaims) -> AuditItem:
    """Every reference to a numbered equation: does it exist, and is it what the text says."""
    numbers = [number for number, _ in claims.equations]
    roles = {number: equation_role(equation) for number, equation in claims.equations}
    checked = []
    for location, number, cited_as in claims.equation_references:
        matching = [n for n, role in roles.items() if role == cited_as]
        exists = number in numbers
        correct = exists and roles.get(number) == cited_as
        checked.append(
            {
                "location": location,
                "cited": number,
                "cited_as": cited_as,
                "exists": exists,
                "role": roles.get(number),
                "correct": correct,
                "matching": matching,
            }
        )
    wrong = [item for item in checked if not item["correct"]]

    def explain(item: dict) -> str:
        where = ", ".join(f"({n})" for n in item["matching"]) or "none"
        if not item["exists"]:
            span = f"({min(numbers)})–({max(numbers)})"
            what = f"the paper numbers equations {span}: no ({item['cited']})"
        else:
            what = f"({item['cited']}) is the {item['role'] or 'untyped equation'}"
        return f"{item['location']}: {what}; the {item['cited_as']} is {where}"

    return AuditItem(
        id="equation-references",
        location="Sections III–IV",
        claim="the text's references to numbered equations: "
        + ", ".join(
            f"({number}) as the {cited_as}" for _, number, cited_as in claims.equation_references
        ),
        derived="roles read from each equation's left-hand side: "
        + ", ".join(f"({n}) {role}" for n, role in roles.items() if role is not None),
        verdict="fails" if wrong else "holds",
        evidence="; ".join(explain(item) for item in wrong)
        if wrong
        else f"all {len(checked)} references name the equation they describe",
        values={"references": checked},
        derived_latex=stacked_latex(
            rf"({number})\ {_left_side_latex(equation)} = \ldots\ \text{{({roles[number]})}}"
            for number, equation in claims.equations
            if equation is not None and roles[number] is not None
        ),
    )
