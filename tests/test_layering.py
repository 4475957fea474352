"""The house rule on imports: design → symbolic → lti → sim → explorer → report → campaign → cli.

A module may import its own layer or any layer below it, never one above. matplotlib, jinja2
and WeasyPrint belong to the presentation layers only. The one exception: a result's ``plot()``
method may import :mod:`pidob_design.report.result_plots` inside its body (lazily), so that
``import pidob_design.sim`` never loads matplotlib.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parent.parent / "pidob_design"

LAYERS = {
    "errors": 0,
    "atomic": 0,
    "lazy": 0,
    "version": 0,
    "serialisation": 0,
    "display": 0,
    "design": 0,
    "symbolic": 1,
    "lti": 2,
    "sim": 3,
    "explorer": 4,
    "report": 5,
    "campaign": 6,
    "cli": 7,
    "__init__": 7,
    "__main__": 7,
}
PRESENTATION_ONLY = {"matplotlib", "jinja2", "weasyprint", "ziamath"}
PRESENTATION_LAYERS = {"explorer", "report", "campaign"}


def _layer_of(relative: Path) -> str:
    return relative.parts[0].removesuffix(".py")


LAZY_PLOTS = "pidob_design.report.result_plots"
"""The one upward edge: a result's ``plot()`` imports the report's plotting inside the method."""


def _lazy_plot_imports(tree: ast.Module) -> set[ast.ImportFrom]:
    return {
        node
        for function in ast.walk(tree)
        if isinstance(function, ast.FunctionDef) and function.name == "plot"
        for node in ast.walk(function)
        if isinstance(node, ast.ImportFrom) and node.module == LAZY_PLOTS
    }


def _imports(path: Path) -> list[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    lazy = _lazy_plot_imports(tree)
    names = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.extend(alias.name for alias in node.names)
        elif (
            isinstance(node, ast.ImportFrom)
            and node.module
            and node.level == 0
            and node not in lazy
        ):
            names.append(node.module)
    return names


MODULES = sorted(path.relative_to(PACKAGE) for path in PACKAGE.rglob("*.py"))


@pytest.mark.parametrize("relative", MODULES, ids=[str(path) for path in MODULES])
def test_imports_flow_one_way(relative):
    layer = _layer_of(relative)
    assert layer in LAYERS, f"{relative}: unknown layer {layer!r}"
    for name in _imports(PACKAGE / relative):
        parts = name.split(".")
        if parts[0] == "pidob_design" and len(parts) > 1:
            target = parts[1]
            assert LAYERS[target] <= LAYERS[layer], f"{relative} imports {name} (a higher layer)"
        if parts[0] in PRESENTATION_ONLY:
            assert layer in PRESENTATION_LAYERS, f"{relative} imports {name}"
