"""The expressions the numeric bridge evaluates, and the generator of its numpy module.

Each entry of :func:`bridge_expressions` is one expression of the derivation (:mod:`.observer`,
:mod:`.scaling`, :mod:`.backstepping`) with the symbols it is a function of. The generator
lambdifies every entry with :func:`sympy.lambdify` (numpy printer, common subexpressions) and
writes the printed functions to :mod:`pidob_design.symbolic.bridge_generated`, so that numbers
come from the derivation without importing sympy at run time. A test regenerates the module
and requires it to match the stored file character for character; after a change to the
derivation run ``python -m pidob_design.symbolic.bridge_source`` to rewrite it.
"""

from __future__ import annotations

import ast
import builtins
import inspect
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import sympy as sp
from sympy.utilities.lambdify import MODULES

from pidob_design.symbolic import backstepping
from pidob_design.symbolic.backstepping import backstepping_error_dynamics, switching_law_dynamics
from pidob_design.symbolic.observer import (
    TRANSFER_FUNCTION_NAMES,
    gain_1,
    gain_2,
    observer_error_dynamics,
)
from pidob_design.symbolic.observer import laplace_variable as s
from pidob_design.symbolic.scaling import (
    SCALING_LAWS,
    base_gain_1,
    base_gain_2,
    scale,
    scaling_law_gains,
)

__all__ = ["GENERATED_PATH", "BridgeExpression", "bridge_expressions", "render_bridge_module"]

GENERATED_PATH = Path(__file__).with_name("bridge_generated.py")

_ALPHAS = (backstepping.alpha_odd, backstepping.alpha_even)
_GAINS = (gain_1, gain_2)


@dataclass(frozen=True)
class BridgeExpression:
    """One function of the bridge: ``name(*parameters) = expression(arguments)``.

    Attributes
    ----------
    name : str
        Python name of the generated function.
    arguments : tuple of sympy.Symbol
        The symbols, in call order.
    parameters : tuple of str
        Their Python parameter names.
    expression : object
        A sympy expression, or a list or matrix of them.
    """

    name: str
    arguments: tuple[sp.Symbol, ...]
    parameters: tuple[str, ...]
    expression: object


def _coefficients(polynomial: sp.Poly) -> list[sp.Expr]:
    return [sp.sympify(coefficient) for coefficient in polynomial.all_coeffs()]


def _identifier(text: str) -> str:
    return text.replace("-", "_")


def _observer_expressions() -> list[BridgeExpression]:
    derivation = observer_error_dynamics()
    far = derivation.eigenvalues[0]
    # Vieta, λ1 λ2 = c0, gives the second pole without the cancellation in −k1/2 + √(…)/2.
    near = derivation.characteristic_polynomial.coeff_monomial(1) / far
    names = ("k1", "k2")
    entries = [
        BridgeExpression("observer_poles", _GAINS, names, [far, near]),
        BridgeExpression("natural_frequency", _GAINS, names, derivation.natural_frequency),
        BridgeExpression("damping_ratio", _GAINS, names, derivation.damping_ratio),
        BridgeExpression(
            "observer_matrices", _GAINS, names, [derivation.A_axis, derivation.B_axis]
        ),
        BridgeExpression("bandwidth", _GAINS, names, derivation.bandwidth_stable),
        BridgeExpression(
            "noise_peak",
            _GAINS,
            names,
            [derivation.noise_peak_frequency, derivation.noise_peak_gain],
        ),
        BridgeExpression(
            "ramp_error",
            (*_GAINS, derivation.ramp_slope),
            (*names, "slope"),
            derivation.ramp_steady_error,
        ),
    ]
    for name in TRANSFER_FUNCTION_NAMES:
        transfer_function = derivation.transfer_functions[name]
        entries.append(
            BridgeExpression(
                f"{name}_numerator", _GAINS, names, _coefficients(transfer_function.numerator)
            )
        )
        entries.append(
            BridgeExpression(
                f"{name}_denominator", _GAINS, names, _coefficients(transfer_function.denominator)
            )
        )
    return entries


def _scaling_expressions() -> list[BridgeExpression]:
    return [
        BridgeExpression(
            f"scaling_{_identifier(law)}",
            (scale, base_gain_1, base_gain_2),
            ("rho", "k1_base", "k2_base"),
            list(scaling_law_gains(law)),
        )
        for law in SCALING_LAWS
    ]


def _backstepping_expressions() -> list[BridgeExpression]:
    derivation = backstepping_error_dynamics()
    numerator, denominator = sp.fraction(sp.cancel(derivation.error_to_z1))
    numerator_poly = sp.Poly(numerator, s)
    denominator_poly = sp.Poly(denominator, s)
    leading = denominator_poly.LC()
    names = ("alpha_odd", "alpha_even")
    radius = switching_law_dynamics().attraction_radius
    return [
        BridgeExpression("backstepping_matrices", _ALPHAS, names, [derivation.A_z, derivation.B_z]),
        BridgeExpression(
            "backstepping_numerator",
            _ALPHAS,
            names,
            [sp.simplify(c / leading) for c in numerator_poly.all_coeffs()],
        ),
        BridgeExpression(
            "backstepping_denominator",
            _ALPHAS,
            names,
            [sp.expand(c / leading) for c in denominator_poly.all_coeffs()],
        ),
        BridgeExpression("backstepping_poles", _ALPHAS, names, list(derivation.eigenvalues)),
        BridgeExpression("backstepping_l1_norm", _ALPHAS, names, derivation.error_to_z1_l1_norm),
        BridgeExpression(
            "attraction_radius",
            (backstepping.alpha_odd, backstepping.switching_gain, backstepping.error_bound),
            ("alpha_odd", "beta", "error_bound"),
            radius,
        ),
    ]


def bridge_expressions() -> tuple[BridgeExpression, ...]:
    """Every expression the numeric bridge evaluates, in the order of the generated module."""
    return (*_observer_expressions(), *_scaling_expressions(), *_backstepping_expressions())


def _function_source(entry: BridgeExpression) -> str:
    plain = [sp.Symbol(f"_argument_{index}") for index in range(len(entry.arguments))]
    replacement = dict(zip(entry.arguments, plain, strict=True))
    expression = (
        [sp.sympify(item).xreplace(replacement) for item in entry.expression]
        if isinstance(entry.expression, list)
        else sp.sympify(entry.expression).xreplace(replacement)
    )
    function = sp.lambdify(plain, expression, modules="numpy", cse=True)
    source = inspect.getsource(function)
    for symbol, parameter in zip(plain, entry.parameters, strict=True):
        source = source.replace(symbol.name, parameter)
    return source.replace("def _lambdifygenerated(", f"def {entry.name}(", 1)


def _free_names(source: str) -> set[str]:
    tree = ast.parse(source)
    assigned = {
        node.id
        for node in ast.walk(tree)
        if isinstance(node, ast.Name) and isinstance(node.ctx, ast.Store)
    }
    assigned |= {
        arg.arg for node in ast.walk(tree) if isinstance(node, ast.arguments) for arg in node.args
    }
    assigned |= {node.name for node in ast.walk(tree) if isinstance(node, ast.FunctionDef)}
    loaded = {
        node.id
        for node in ast.walk(tree)
        if isinstance(node, ast.Name) and isinstance(node.ctx, ast.Load)
    }
    return loaded - assigned - set(dir(builtins))


def _imports(names: set[str]) -> str:
    constants = MODULES["numpy"][1]
    lines = [f"{name} = {constants[name]!r}" for name in sorted(names) if name in constants]
    numpy_names = sorted(name for name in names if name not in constants)
    unknown = [name for name in numpy_names if not hasattr(np, name)]
    if unknown:
        raise RuntimeError(f"generated bridge uses names numpy does not provide: {unknown}")
    return "\n".join([f"from numpy import {', '.join(numpy_names)}", "", *lines]).rstrip()


def render_bridge_module() -> str:
    """Return the source of :mod:`pidob_design.symbolic.bridge_generated`."""
    functions = [_function_source(entry) for entry in bridge_expressions()]
    body = "\n\n".join(functions)
    header = (
        '"""Numeric functions of the derivation, printed by sympy.lambdify (numpy, cse).\n\n'
        "Generated by :mod:`pidob_design.symbolic.bridge_source`; do not edit. Rewrite with\n"
        "``python -m pidob_design.symbolic.bridge_source`` after changing the derivation; a\n"
        'test checks that this file matches it.\n"""\n\n'
        "# ruff: noqa\n\n"
    )
    constants = (
        f"TRANSFER_FUNCTION_NAMES = {tuple(TRANSFER_FUNCTION_NAMES)!r}\n"
        f"SCALING_LAWS = {tuple(SCALING_LAWS)!r}\n"
    )
    return f"{header}{_imports(_free_names(body))}\n\n{constants}\n\n{body}"


if __name__ == "__main__":
    GENERATED_PATH.write_text(render_bridge_module(), encoding="utf-8")
    sys.stdout.write(f"wrote {GENERATED_PATH}\n")
