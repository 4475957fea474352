"""``pidob derive`` and ``pidob audit``: the symbolic derivation and the paper audit."""

from __future__ import annotations

import argparse

from pidob_design.cli.common import (
    add_design_argument,
    add_json_flag,
    load_design_from_args,
    print_json,
)
from pidob_design.display import format_pole_pair
from pidob_design.lti.bounds import compute_bounds
from pidob_design.symbolic.latex import derivation_latex
from pidob_design.symbolic.observer import observer_error_dynamics
from pidob_design.symbolic.scaling import SCALING_LAWS, scaling_law
from pidob_design.symbolic.summary import design_audit, design_derivation_summary
from pidob_design.symbolic.text import formula_text

__all__ = ["register"]

_AXES = ("roll", "pitch", "yaw")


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
    observer = observer_error_dynamics()
    print(f"symbolic derivation (design {design.name!r})\n")
    print("per-axis error dynamics  ẋ = A x + B ζ,  x = (η, e)  (paper eq. 4)")
    print(f"  A = {formula_text(observer.A_axis)}   B = {formula_text(observer.B_axis)}")
    print(f"  characteristic polynomial: {formula_text(observer.characteristic_polynomial)}")
    print(f"  eigenvalues: {',  '.join(formula_text(v) for v in observer.eigenvalues)}")
    print(
        f"  ωn = {formula_text(observer.natural_frequency)},  "
        f"ζ = {formula_text(observer.damping_ratio)}\n"
    )
    print("transfer functions")
    for name, function in observer.transfer_functions.items():
        numerator = formula_text(function.numerator)
        denominator = formula_text(function.denominator)
        print(f"  {name:<14} ({numerator}) / ({denominator})")
    print("\nlimits of the eigenvalues as ρ → ∞")
    for law in SCALING_LAWS:
        print(f"  {law:<10} {formula_text(scaling_law(law).limits)}")
    print("\nvalues at the design's gains")
    for axis in _AXES:
        poles = format_pole_pair(summary["values"][axis]["eigenvalues"], digits=6)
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
