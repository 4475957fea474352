"""Deferred imports (pidob_design.lazy) and what each entry point loads.

Each start-up check runs in a fresh interpreter, so that modules imported by other tests do
not hide an eager import. Speed itself is measured by ``make bench``, not here.
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

import pidob_design
from pidob_design.lazy import lazy_exports, lazy_import
from tests.conftest import REPOSITORY

HEAVY = ("control", "scipy.signal", "sympy", "matplotlib", "jinja2", "weasyprint", "pandas")

PROBE = """
import contextlib, io, json, sys
{setup}
from pidob_design.lazy import is_loaded
print(json.dumps({{name: is_loaded(name) for name in {names!r}}}))
"""


def _loaded_after(setup: str, names: tuple[str, ...] = HEAVY) -> dict[str, bool]:
    code = PROBE.format(setup=setup, names=names)
    completed = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, cwd=REPOSITORY, check=True
    )
    return json.loads(completed.stdout.strip().splitlines()[-1])


def test_import_pidob_design_loads_no_numerics() -> None:
    loaded = _loaded_after("import pidob_design", ("numpy", "scipy", *HEAVY))
    assert loaded == dict.fromkeys(("numpy", "scipy", *HEAVY), False)


@pytest.mark.parametrize(
    "arguments",
    [
        ["validate", "paper"],
        ["analyze", "paper"],
        ["analyze", "paper", "--json"],
        ["bounds", "paper"],
        ["design", "paper", "--wn", "20", "--zeta", "0.7"],
        ["loop", "paper"],
        ["loop", "analysis/small-quad.toml", "--delay", "0.004"],
    ],
    ids=lambda arguments: "-".join(arguments).replace("--", ""),
)
def test_fast_commands_load_no_heavy_library(arguments: list[str]) -> None:
    setup = (
        "from pidob_design.cli import main\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n"
        f"    assert main({arguments!r}) == 0"
    )
    assert _loaded_after(setup) == dict.fromkeys(HEAVY, False)


@pytest.mark.parametrize(
    "arguments",
    [
        ["validate", "paper"],
        ["analyze", "paper"],
        ["bounds", "paper"],
        ["design", "paper", "--wn", "20", "--zeta", "0.7"],
        ["loop", "paper"],
    ],
    ids=lambda arguments: arguments[0],
)
def test_fast_commands_compute_without_scipy_optimize_or_special(arguments: list[str]) -> None:
    # the scalar searches and roots are pidob_design.lti.scalar_search and root_search, and the
    # loop margins are numpy frequency responses, not python-control or scipy.optimize
    setup = (
        "from pidob_design.cli import main\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n"
        f"    assert main({arguments!r}) == 0"
    )
    names = ("scipy.optimize", "scipy.special")
    assert _loaded_after(setup, names) == dict.fromkeys(names, False)


def test_import_pidob_design_defers_the_version_lookup() -> None:
    names = ("importlib.metadata",)
    assert _loaded_after("import pidob_design", names) == {"importlib.metadata": False}
    asked = "import pidob_design\nassert pidob_design.__version__"
    assert _loaded_after(asked, names) == {"importlib.metadata": True}


def test_library_analysis_loads_no_heavy_library_until_asked() -> None:
    setup = (
        "import pidob_design as pd\n"
        "analysis = pd.analyze(pd.load_design('paper'))\n"
        "assert analysis.axes[0].k1 == 10.0"
    )
    assert _loaded_after(setup) == dict.fromkeys(HEAVY, False)
    # asking for a python-control object loads python-control, and only then
    setup += "\nanalysis.to_statespace()"
    assert _loaded_after(setup, ("control",)) == {"control": True}


@pytest.mark.parametrize("name", pidob_design.__all__)
def test_every_top_level_name_resolves(name: str) -> None:
    assert getattr(pidob_design, name) is not None
    assert name in dir(pidob_design)


def test_top_level_names_are_the_library_functions() -> None:
    from pidob_design.lti.bounds import compute_bounds
    from pidob_design.lti.observer_analysis import analyze_observer
    from pidob_design.report.builder import build_report
    from pidob_design.sim.montecarlo import run_montecarlo

    assert pidob_design.analyze is analyze_observer
    assert pidob_design.bounds is compute_bounds
    assert pidob_design.montecarlo is run_montecarlo
    assert callable(pidob_design.report)
    assert pidob_design.report.build_report is build_report
    with pytest.raises(AttributeError, match="no attribute 'analyse'"):
        _ = pidob_design.analyse


def test_lazy_import_defers_execution() -> None:
    bound = "from pidob_design.lazy import lazy_import\ncolorsys = lazy_import('colorsys')"
    assert _loaded_after(bound, ("colorsys",)) == {"colorsys": False}
    used = bound + "\nassert colorsys.rgb_to_hsv(1.0, 0.0, 0.0) == (0.0, 1.0, 1.0)"
    assert _loaded_after(used, ("colorsys",)) == {"colorsys": True}
    with pytest.raises(ModuleNotFoundError, match="no_such_module_here"):
        lazy_import("no_such_module_here")


def test_lazy_exports_cache_and_reject_unknown_names() -> None:
    getter, lister = lazy_exports("pidob_design.lti", {"sweep_design": "pidob_design.lti.sweep"})
    from pidob_design.lti.sweep import sweep_design

    assert getter("sweep_design") is sweep_design
    assert "sweep_design" in lister()
    with pytest.raises(AttributeError, match="no attribute 'missing'"):
        getter("missing")
