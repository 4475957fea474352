"""A safe expression language for custom disturbances.

The text is parsed with :mod:`ast` and checked against a whitelist; it is then compiled into
a tree of numpy closures. Nothing is passed to ``eval``, ``exec`` or ``sympify``.

Grammar: numbers, the variables ``t, phi, theta, psi, p, q, r``, the constants ``pi`` and
``e``, the operators ``+ - * / **`` (with a literal exponent of magnitude at most 16) and the
functions ``sin, cos, tan, exp, tanh, abs, sqrt, min, max, sign``.
"""

from __future__ import annotations

import ast
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from functools import reduce

import numpy as np

from pidob_design.design.limits import MAX_MAGNITUDE

__all__ = ["EXPRESSION_VARIABLES", "ExpressionError", "SafeExpression", "parse_expression"]

EXPRESSION_VARIABLES: tuple[str, ...] = ("t", "phi", "theta", "psi", "p", "q", "r")
_CONSTANTS = {"pi": np.pi, "e": np.e}
_UNARY_FUNCTIONS: dict[str, Callable[[np.ndarray], np.ndarray]] = {
    "sin": np.sin,
    "cos": np.cos,
    "tan": np.tan,
    "exp": np.exp,
    "tanh": np.tanh,
    "abs": np.abs,
    "sqrt": np.sqrt,
    "sign": np.sign,
}
_VARIADIC_FUNCTIONS = {"min": np.minimum, "max": np.maximum}
_BINARY_OPERATORS: dict[type, Callable[[np.ndarray, np.ndarray], np.ndarray]] = {
    ast.Add: np.add,
    ast.Sub: np.subtract,
    ast.Mult: np.multiply,
    ast.Div: np.divide,
    ast.Pow: np.power,
}
_MAX_LENGTH = 2000
_MAX_DEPTH = 60
_MAX_EXPONENT = 16.0

Evaluator = Callable[[Mapping[str, np.ndarray]], np.ndarray]


class ExpressionError(ValueError):
    """Raised for text outside the grammar; the message says what was refused."""


@dataclass(frozen=True)
class SafeExpression:
    """A validated expression, compiled to numpy.

    Attributes
    ----------
    text : str
        The expression as written.
    variables : tuple of str
        The variables it uses, in grammar order.
    """

    text: str
    variables: tuple[str, ...]
    _evaluate: Evaluator = field(repr=False, compare=False)

    def __call__(self, **values: np.ndarray | float) -> np.ndarray:
        """Evaluate with the given variables (arrays broadcast); missing ones are an error."""
        missing = [name for name in self.variables if name not in values]
        if missing:
            raise ExpressionError(f"missing value for {', '.join(missing)}")
        arrays = {name: np.asarray(values[name], dtype=float) for name in self.variables}
        with np.errstate(all="ignore"):
            result = self._evaluate(arrays)
        shape = np.broadcast_shapes(*(np.shape(v) for v in arrays.values())) if arrays else ()
        return np.broadcast_to(np.asarray(result, dtype=float), shape).copy()


def _compile(node: ast.AST, used: set[str], depth: int = 0) -> Evaluator:
    if depth > _MAX_DEPTH:
        raise ExpressionError("expression is nested too deeply")
    if isinstance(node, ast.Constant):
        if isinstance(node.value, bool) or not isinstance(node.value, int | float):
            raise ExpressionError(f"only numbers are allowed, got {node.value!r}")
        try:
            constant = float(node.value)
        except OverflowError:
            raise ExpressionError(f"the {len(str(node.value))}-digit number is too large") from None
        if not np.isfinite(constant) or abs(constant) > MAX_MAGNITUDE:
            raise ExpressionError(f"{constant:g} is beyond the limit of {MAX_MAGNITUDE:g}")
        return lambda values: np.float64(constant)
    if isinstance(node, ast.Name):
        if node.id in EXPRESSION_VARIABLES:
            used.add(node.id)
            name = node.id
            return lambda values: values[name]
        if node.id in _CONSTANTS:
            constant = _CONSTANTS[node.id]
            return lambda values: np.float64(constant)
        raise ExpressionError(
            f"unknown name {node.id!r} (allowed: {', '.join(EXPRESSION_VARIABLES)}, pi, e)"
        )
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub | ast.UAdd):
        operand = _compile(node.operand, used, depth + 1)
        if isinstance(node.op, ast.USub):
            return lambda values: np.negative(operand(values))
        return operand
    if isinstance(node, ast.BinOp) and type(node.op) in _BINARY_OPERATORS:
        if isinstance(node.op, ast.Pow):
            _check_exponent(node.right)
        left = _compile(node.left, used, depth + 1)
        right = _compile(node.right, used, depth + 1)
        operator = _BINARY_OPERATORS[type(node.op)]
        return lambda values: operator(left(values), right(values))
    if isinstance(node, ast.Call):
        return _compile_call(node, used, depth)
    raise ExpressionError(f"{type(node).__name__} is not allowed")


def _check_exponent(node: ast.AST) -> None:
    sign = 1.0
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub | ast.UAdd):
        sign = -1.0 if isinstance(node.op, ast.USub) else 1.0
        node = node.operand
    if not (isinstance(node, ast.Constant) and isinstance(node.value, int | float)):
        raise ExpressionError("exponents must be numbers")
    if isinstance(node.value, bool) or abs(sign * float(node.value)) > _MAX_EXPONENT:
        raise ExpressionError(f"exponent {node.value!r} exceeds {_MAX_EXPONENT:g} in magnitude")


def _compile_call(node: ast.Call, used: set[str], depth: int) -> Evaluator:
    if not isinstance(node.func, ast.Name):
        raise ExpressionError("only plain function calls are allowed")
    name = node.func.id
    if node.keywords:
        raise ExpressionError(f"{name}() takes no keyword arguments")
    if name not in _UNARY_FUNCTIONS and name not in _VARIADIC_FUNCTIONS:
        allowed = ", ".join([*_UNARY_FUNCTIONS, *_VARIADIC_FUNCTIONS])
        raise ExpressionError(f"unknown function {name!r} (allowed: {allowed})")
    arguments = [_compile(argument, used, depth + 1) for argument in node.args]
    if name in _UNARY_FUNCTIONS:
        if len(arguments) != 1:
            raise ExpressionError(f"{name}() takes exactly one argument")
        function, (argument,) = _UNARY_FUNCTIONS[name], arguments
        return lambda values: function(argument(values))
    if len(arguments) < 2:
        raise ExpressionError(f"{name}() takes at least two arguments")
    combine = _VARIADIC_FUNCTIONS[name]
    return lambda values: reduce(combine, (argument(values) for argument in arguments))


def parse_expression(text: str) -> SafeExpression:
    """Parse and compile ``text``; nothing in it is executed.

    Parameters
    ----------
    text : str
        The expression, for example ``"0.5 + sin(phi + theta) + 0.2*sin(t)"``.

    Returns
    -------
    SafeExpression

    Raises
    ------
    ExpressionError
        For anything outside the grammar.
    """
    if not isinstance(text, str):
        raise ExpressionError(f"expected an expression string, got {text!r}")
    if len(text) > _MAX_LENGTH:
        raise ExpressionError(f"expression longer than {_MAX_LENGTH} characters")
    try:
        tree = ast.parse(text.strip(), mode="eval")
    except SyntaxError as error:
        raise ExpressionError(f"invalid syntax in {text!r}: {error.msg}") from None
    used: set[str] = set()
    evaluate = _compile(tree.body, used)
    ordered = tuple(name for name in EXPRESSION_VARIABLES if name in used)
    return SafeExpression(text=text, variables=ordered, _evaluate=evaluate)
