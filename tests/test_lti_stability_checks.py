"""Stability warnings of a design (pidob_design.lti.stability_checks).

References: the Routh conditions of docs/theory.md §3 (s² + k1 s + k2: k1 > 0 and k2 > 0) and
§8 (poles −α1, −(α2 − α1): α1 > 0 and α2 > α1); for the lagged, sampled loop the nonlinear
simulation itself (an unstable linearisation diverges, a stable one settles) and the poles of
python-control's ``feedback`` of the loop assembled independently from transfer-function blocks
(tests/test_lti_loop.py ``independent_loop``: ``tf2ss``, ``interconnect``, ``c2d``).
"""

from __future__ import annotations

from dataclasses import replace

import control
import numpy as np
import pytest

from pidob_design.design import AXES, load_design
from pidob_design.lti.loop import axis_loops
from pidob_design.lti.stability_checks import stability_warnings
from pidob_design.sim.engine import simulate
from tests.conftest import REPOSITORY
from tests.test_lazy import HEAVY, _loaded_after
from tests.test_lti_loop import independent_loop

SMALL_QUADROTOR = REPOSITORY / "tests" / "fixtures" / "small_quadrotor.toml"

LAGGED = (
    "vehicle.inertia=[0.0123, 0.0123, 0.0224]",
    "vehicle.rotor.motor_time_constant=0.03",
    "simulation.sample_rate=250",
    "simulation.duration=3",
    "simulation.transient=1",
)


@pytest.mark.parametrize(
    ("overrides", "keys"),
    [
        ((), []),
        (("observer.k2=[100, 0, 100]",), ["observer.k2"]),
        (("observer.k1=-1",), ["observer.k1"] * 3),
        (("controller.alpha=[5, 5, 5, 8, 4, 6]",), ["controller.alpha"]),
        (("controller.alpha=[-1, 8, 5, 8, 4, 6]",), ["controller.alpha"]),
        (("observer.k1=1e-9", "observer.k2=1e-9"), []),
    ],
    ids=["paper", "k2-zero", "k1-negative", "alpha2-equals-alpha1", "alpha1-negative", "tiny"],
)
def test_routh_boundaries(overrides, keys):
    warnings = stability_warnings(load_design("paper", overrides))
    assert [item.split(":")[0] for item in warnings] == keys


@pytest.mark.parametrize(
    ("alpha", "unstable"),
    [("[5, 8, 5, 8, 4, 6]", False), ("[100, 150, 100, 150, 100, 150]", True)],
    ids=["paper-gains", "fast-gains"],
)
def test_lagged_sampled_loop_warning_matches_the_simulation(alpha, unstable):
    design = load_design("paper", (*LAGGED, f"controller.alpha={alpha}"))
    warnings = stability_warnings(design)
    assert bool(warnings) is unstable
    if unstable:
        assert "motor lag 0.03 s and sampled at 250 Hz" in warnings[0]
    run = simulate(design)
    assert run.diverged is unstable
    if not unstable:
        late = np.abs(run.attitude[run.time >= 2.0])
        assert np.all(late < 0.05)


def _alpha_times(factor: int) -> str:
    return f"controller.alpha=[{5 * factor}, {8 * factor}, {5 * factor}, {8 * factor}, " + (
        f"{4 * factor}, {6 * factor}]"
    )


@pytest.mark.parametrize(
    ("reference", "overrides", "continuous"),
    [
        ("paper", (), False),
        ("paper", LAGGED, False),
        ("paper", (*LAGGED, _alpha_times(20)), False),
        (SMALL_QUADROTOR, (), False),
        (SMALL_QUADROTOR, (_alpha_times(10),), False),
        (SMALL_QUADROTOR, (_alpha_times(12),), False),
        (SMALL_QUADROTOR, (_alpha_times(15),), False),
        (SMALL_QUADROTOR, (_alpha_times(10),), True),
        (SMALL_QUADROTOR, (_alpha_times(20),), True),
        (SMALL_QUADROTOR, (_alpha_times(40),), True),
    ],
    ids=[
        "paper",
        "paper-lag-250Hz",
        "paper-lag-250Hz-alpha-x20",
        "quadrotor-250Hz",
        "quadrotor-250Hz-alpha-x10",
        "quadrotor-250Hz-alpha-x12",
        "quadrotor-250Hz-alpha-x15",
        "quadrotor-continuous-alpha-x10",
        "quadrotor-continuous-alpha-x20",
        "quadrotor-continuous-alpha-x40",
    ],
)
def test_closed_loop_warning_matches_python_control_poles(reference, overrides, continuous):
    design = load_design(reference, overrides)
    if continuous:
        # continuous-time noise needs a numeric step (docs/theory.md section 14)
        pinned = replace(design.simulation, step=1e-3)
        design = replace(design, simulation=pinned.with_sample_rate(None))
    warned = {
        item.split(":")[1].split()[0]
        for item in stability_warnings(design)
        if item.startswith("observer, controller:")
    }
    expected = set()
    loops, _ = axis_loops(design)
    for axis, loop in zip(AXES, loops, strict=True):
        poles = control.feedback(independent_loop(loop), 1).poles()
        measure = np.max(np.abs(poles)) - 1.0 if loop.sampled else np.max(poles.real)
        # far enough from the stability boundary that the verdict is not a rounding matter
        assert abs(measure) > 1e-4
        if measure > 0.0:
            expected.add(axis)
    assert warned == expected


def test_warnings_of_a_sampled_lagged_design_load_no_python_control():
    setup = (
        "from pidob_design.design import load_design\n"
        "from pidob_design.lti.stability_checks import stability_warnings\n"
        f"design = load_design({str(SMALL_QUADROTOR)!r}, [{_alpha_times(15)!r}])\n"
        "assert len(stability_warnings(design)) == 3"
    )
    assert _loaded_after(setup) == dict.fromkeys(HEAVY, False)
