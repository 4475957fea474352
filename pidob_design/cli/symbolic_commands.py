"""``pidob derive`` and ``pidob audit``: the symbolic derivation and the paper audit."""

from __future__ import annotations

import argparse

from pidob_design.cli.common import (
    add_design_argument,
    add_json_flag,
    load_design_from_args,
    print_json,
)
from pidob_design.lti.bounds import compute_bounds
from pidob_design.symbolic.latex import derivation_latex
from pidob_design.symbolic.summary import design_audit, design_derivation_summary

__all__ = ["register"]

_AXES = ("roll", "pitch", "yaw")


def _polynomial(coefficients: list[str]) -> str:
    """Write coefficients (descending powers of s) as ``s**2 + k_1*s + k_2``."""
    degree = len(coefficients) - 1
    terms = []
    for power, coefficient in zip(range(degree, -1, -1), coefficients, strict=True):
        if coefficient == "0":
            continue
        monomial = {0: "", 1: "s"}.get(power, f"s**{power}")
        if not monomial:
            terms.append(coefficient)
        elif coefficient == "1":
            terms.append(monomial)
        else:
            terms.append(f"{coefficient}*{monomial}")
    return " + ".join(terms) or "0"


def derive(arguments: argparse.Namespace) -> int:
    """Print the derived error dynamics, eigenvalues, transfer functions and ρ limits."""
    design = load_design_from_args(arguments)
    if arguments.latex:
        for name, text in derivation_latex().items():
            print(f"% {name}\n{text}\n")
        return 0
    summary = design_derivation_summary(design)
    if arguments.json:
        print_json({"design": design.name, **summary})
        return 0
    print(f"symbolic derivation (design {design.name!r})\n")
    print("per-axis error dynamics  ẋ = A x + B ζ,  x = (η, e)  (paper eq. 4)")
    print(f"  A = {summary['A_axis']}   B = {summary['B_axis']}")
    print(f"  characteristic polynomial: {summary['char_poly']}")
    print(f"  eigenvalues: {',  '.join(summary['eigenvalues'])}")
    print(f"  ωn = {summary['natural_frequency']},  ζ = {summary['damping_ratio']}\n")
    print("transfer functions")
    for name, entry in summary["transfer_functions"].items():
        numerator = _polynomial(entry["numerator"])
        denominator = _polynomial(entry["denominator"])
        print(f"  {name:<14} ({numerator}) / ({denominator})")
    print("\nlimits as ρ → ∞")
    for law, entry in summary["rho_limits"].items():
        limits = entry.get("eigenvalue_limits", entry.get("limits", ""))
        print(f"  {law:<10} {limits}")
    print("\nvalues at the design's gains")
    for axis in _AXES:
        values = summary["values"][axis]
        poles = ", ".join(f"{re:.6g}{im:+.6g}j" for re, im in values["eigenvalues"])
        print(f"  {axis:<6} poles {poles}")
    return 0


def audit(arguments: argparse.Namespace) -> int:
    """Print the paper audit: each claim, what is derived, the verdict and the evidence."""
    design = load_design_from_args(arguments)
    bounds = compute_bounds(design)
    report = design_audit(
        design,
        error_bound=bounds.error_bounds,
        settling_time=[item.observer.settling_time for item in bounds.axes],
    )
    items = report.to_dict()["items"]
    if arguments.json:
        print_json(items)
        return 0
    for item in items:
        print(f"[{item['verdict'].upper():>9}] {item['id']}  ({item['location']})")
        print(f"            claim:    {item['claim']}")
        print(f"            derived:  {item['derived']}")
        print(f"            evidence: {item['evidence']}")
    counts = ", ".join(f"{count} {verdict}" for verdict, count in report.counts.items())
    print(f"\n{len(items)} claims: {counts}")
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``derive`` and ``audit``."""
    parser = subparsers.add_parser(
        "derive",
        help="symbolic error dynamics, eigenvalues, transfer functions, ρ limits",
        description="Derive the observer and backstepping dynamics symbolically (sympy).",
    )
    add_design_argument(parser)
    output = parser.add_mutually_exclusive_group()
    output.add_argument("--json", action="store_true", help="print machine-readable JSON")
    output.add_argument("--latex", action="store_true", help="print the LaTeX of each result")
    parser.set_defaults(handler=derive)

    parser = subparsers.add_parser(
        "audit",
        help="audit the paper's claims",
        description="Check each claim of the paper against the derivation: holds, fails or "
        "ambiguous, with computed evidence.",
    )
    add_design_argument(parser)
    add_json_flag(parser)
    parser.set_defaults(handler=audit)
