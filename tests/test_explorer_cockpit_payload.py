"""The data the explorer's cockpit embeds: noise draws, expression trees, the candidate template."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from pidob_design.design import load_design
from pidob_design.design.expression import parse_expression
from pidob_design.explorer.cockpit_payload import (
    candidate_template,
    cockpit_payload,
    expression_tree,
    noise_draws,
    simulation_payload,
)
from pidob_design.sim.closedloop import ClosedLoopModel
from pidob_design.sim.engine import mismatch_epsilon
from pidob_design.sim.integrator import plan_steps
from pidob_design.sim.noise_source import NoiseSource
from pidob_design.sim.step_selection import resolve_step

SMALL_QUAD = str(Path(__file__).resolve().parent.parent / "analysis" / "small-quad.toml")

_FUNCTIONS = {
    "sin": math.sin,
    "cos": math.cos,
    "tan": math.tan,
    "exp": math.exp,
    "tanh": math.tanh,
    "abs": abs,
    "sqrt": math.sqrt,
    "sign": lambda value: float(np.sign(value)),
    "min": min,
    "max": max,
}
_OPERATORS = {
    "+": lambda a, b: a + b,
    "-": lambda a, b: a - b,
    "*": lambda a, b: a * b,
    "/": lambda a, b: a / b,
    "**": lambda a, b: a**b,
}


def _evaluate(node: list, values: dict[str, float]) -> float:
    """The page's tree evaluator, written again from the node list of expression_tree."""
    kind = node[0]
    if kind == "num":
        return node[1]
    if kind == "var":
        return values[node[1]]
    if kind == "neg":
        return -_evaluate(node[1], values)
    if kind == "bin":
        return _OPERATORS[node[1]](_evaluate(node[2], values), _evaluate(node[3], values))
    return _FUNCTIONS[node[1]](*(_evaluate(item, values) for item in node[2]))


EXPRESSIONS = [
    "0.5 + sin(phi + theta) + 0.2*sin(t)",
    "-p*q + 3*r**2 - exp(-t/2) + (1 + phi)**-2",
    "max(abs(phi), theta, 0.1) * tanh(q) / sqrt(2 + cos(psi))",
    "min(1, 2*t) * sign(p - 0.3) + pi",
]


@pytest.mark.parametrize("text", EXPRESSIONS, ids=["paper-form", "powers", "variadic", "sign"])
def test_expression_tree_evaluates_as_the_safe_expression(text):
    compiled = parse_expression(text)
    tree = expression_tree(text)
    rng = np.random.default_rng(11)
    for _ in range(20):
        values = dict(
            zip(("t", "phi", "theta", "psi", "p", "q", "r"), rng.uniform(-1.0, 1.0, 7), strict=True)
        )
        values["t"] = abs(values["t"]) * 5.0
        expected = float(compiled(**{name: values[name] for name in compiled.variables}))
        assert _evaluate(tree, values) == pytest.approx(expected, rel=1e-14, abs=1e-15)


def test_expression_tree_refuses_anything_outside_the_grammar():
    with pytest.raises(ValueError, match="not part of the expression grammar"):
        expression_tree("[1, 2]")


def test_noise_draws_are_the_engines_whatever_its_block_size():
    design = load_design(SMALL_QUAD)
    draws = noise_draws(design, 600)
    source = NoiseSource([design.simulation.seed], 0.0, design.simulation.noise.gyro)
    engine = np.array([np.concatenate(source.draw(), axis=1)[0] for _ in range(600)])
    np.testing.assert_array_equal(draws, engine)  # the same float64 values, bit for bit


def test_simulation_payload_is_the_engines_loop():
    design = load_design(SMALL_QUAD)
    payload = simulation_payload(design)
    plan = plan_steps(design.simulation.duration, resolve_step(design).step, 250.0)
    assert (payload["step"], payload["steps"], payload["substeps"]) == (
        plan.step,
        plan.steps,
        plan.substeps,
    )
    model = ClosedLoopModel(design, "composite", np.zeros((1, 3)), sampled=True)
    assert payload["initial_state"] == model.initial_state()[0].tolist()
    assert payload["lag_mode"] == "rotor" and payload["mixer"]["hover_speed"] == pytest.approx(
        model.mixer.hover_speed, rel=1e-15
    )
    assert payload["noise"]["count"] == plan.steps // plan.substeps
    assert payload["mismatch_epsilon"] == mismatch_epsilon(design).tolist()


@pytest.mark.parametrize("name", ["paper", SMALL_QUAD], ids=["paper", "small-quad"])
def test_candidate_template_with_an_observer_table_is_the_design(tmp_path, name):
    design = load_design(name)
    template = candidate_template(design)
    text = (
        f'name = "{template["name"]} candidate"\n{template["body"]}\n[observer]\n'
        "k1 = [12.5, 12.5, 9.0]\nk2 = [110.0, 110.0, 64.0]\n"
    )
    path = tmp_path / "candidate.toml"
    path.write_text(text, encoding="utf-8")
    candidate = load_design(path)
    assert candidate.observer.k1 == (12.5, 12.5, 9.0)
    for part in ("vehicle", "controller", "disturbance", "simulation", "requirements"):
        assert getattr(candidate, part) == getattr(design, part), part


def test_cockpit_payload_carries_the_loop_of_each_axis():
    design = load_design(SMALL_QUAD, ("requirements.epsilon_interval_stable=[-0.25, 0.3]",))
    loop = cockpit_payload(design)["loop"]
    assert loop["sample_period"] == pytest.approx(0.004, rel=1e-15)
    assert loop["motor_time_constant"] == 0.03
    assert loop["required_epsilon"] == [-0.25, 0.3]
    assert loop["alpha_odd"] == [5.0, 5.0, 4.0] and loop["alpha_even"] == [8.0, 8.0, 6.0]


@pytest.mark.parametrize(
    "overrides",
    [(), ("simulation.step=0.0007", "simulation.duration=6.3")],
    ids=["auto-step", "step-not-dividing-the-period"],
)
@pytest.mark.parametrize("name", ["paper", SMALL_QUAD], ids=["paper", "small-quad"])
def test_loop_noise_step_is_the_simulations_planned_step(name, overrides):
    # reference: the engine's plan of the same run (plan_steps), not the raw design step
    design = load_design(name, overrides)
    simulation = design.simulation
    plan = plan_steps(simulation.duration, resolve_step(design).step, simulation.sample_rate)
    payload = cockpit_payload(design)
    assert payload["loop"]["noise_step"] == payload["simulation"]["step"] == plan.step
