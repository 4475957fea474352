"""What the explorer page needs to simulate and analyse the closed loop live.

The page integrates the closed loop in JavaScript (``static/explorer_sim.js``) with the
simulator's semantics (:mod:`pidob_design.sim.closedloop`, :mod:`pidob_design.sim.engine`) and
linearises it per axis as :mod:`pidob_design.lti.loop_model` does (``static/explorer_loop.js``).
This module gathers the data that cannot be recomputed from the gains: the step plan, the
initial state, the mixer's matrices, the disturbance (paper eq. 15, the additive terms, and the
expressions as a tree of whitelisted operations, never as text to execute), the sensor-noise
draws of the design's seed, the divergence rule, and the design as TOML for the candidates the
page downloads.
"""

from __future__ import annotations

import ast
import base64
import math
from typing import Any

import numpy as np
import tomli_w

from pidob_design.design.schema import AXES, Design
from pidob_design.explorer.readouts import LOOP_READOUTS, readout_rows
from pidob_design.sim.closedloop import ClosedLoopModel
from pidob_design.sim.divergence import DivergenceRule
from pidob_design.sim.engine import mismatch_epsilon
from pidob_design.sim.integrator import plan_steps
from pidob_design.sim.metrics import settling_band
from pidob_design.sim.step_selection import resolve_step

__all__ = [
    "NOISE_DRAW_LIMIT",
    "candidate_template",
    "cockpit_payload",
    "expression_tree",
    "noise_draws",
    "simulation_payload",
]

NOISE_DRAW_LIMIT: int = 200_000
"""Most noise draws the page embeds (a draw is six float64 values); a longer noisy run is
simulated without noise in the page, and the page says so."""

_OPERATORS = {ast.Add: "+", ast.Sub: "-", ast.Mult: "*", ast.Div: "/", ast.Pow: "**"}
_CONSTANTS = {"pi": math.pi, "e": math.e}


def _encode_float64(values: np.ndarray) -> str:
    """Base64 of little-endian float64 values, row-major."""
    return base64.b64encode(np.ascontiguousarray(values, dtype="<f8").tobytes()).decode("ascii")


def expression_tree(text: str) -> list[Any]:
    """The tree of a disturbance expression for the page's evaluator, as nested lists.

    Nodes: ``["num", value]``, ``["var", name]``, ``["neg", node]``,
    ``["bin", operator, left, right]`` and ``["call", function, [arguments]]``. The text has
    already passed :func:`pidob_design.design.expression.parse_expression`'s whitelist; this
    walk accepts the same node types only and raises ``ValueError`` on anything else.

    Examples
    --------
    >>> expression_tree("0.5 + sin(t)")
    ['bin', '+', ['num', 0.5], ['call', 'sin', [['var', 't']]]]
    """

    def walk(node: ast.AST) -> list[Any]:
        if isinstance(node, ast.Constant) and isinstance(node.value, int | float):
            return ["num", float(node.value)]
        if isinstance(node, ast.Name):
            if node.id in _CONSTANTS:
                return ["num", _CONSTANTS[node.id]]
            return ["var", node.id]
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub | ast.UAdd):
            operand = walk(node.operand)
            return ["neg", operand] if isinstance(node.op, ast.USub) else operand
        if isinstance(node, ast.BinOp) and type(node.op) in _OPERATORS:
            return ["bin", _OPERATORS[type(node.op)], walk(node.left), walk(node.right)]
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name):
            return ["call", node.func.id, [walk(argument) for argument in node.args]]
        raise ValueError(f"{type(node).__name__} is not part of the expression grammar")

    return walk(ast.parse(text.strip(), mode="eval").body)


def noise_draws(design: Design, count: int) -> np.ndarray:
    """The first ``count`` noise draws of a run of ``design``, shape (count, 6).

    The same values the engine holds (:class:`pidob_design.sim.noise_source.NoiseSource`):
    consecutive ``standard_normal(6)`` of ``numpy.random.default_rng(simulation.seed)``, times
    the attitude (columns 0–2, rad) and gyro (3–5, rad/s) standard deviations.
    """
    noise = design.simulation.noise
    scale = np.array([noise.attitude] * 3 + [noise.gyro] * 3)
    draws = np.random.default_rng(int(design.simulation.seed)).standard_normal((count, 6))
    return draws * scale


def _disturbance(design: Design) -> dict[str, Any]:
    disturbance = design.disturbance
    constant = np.zeros(3)
    timed = []
    for term in disturbance.terms:
        if term.kind == "constant":
            constant = constant + np.asarray(term.value)
        else:
            timed.append(
                {
                    "kind": term.kind,
                    "value": list(term.value),
                    "start": term.start,
                    "frequency": list(term.frequency),
                    "phase": list(term.phase),
                }
            )
    expressions = None
    if disturbance.expression is not None:
        expressions = [
            {"text": item.text, "tree": expression_tree(item.text)}
            for item in disturbance.expression
        ]
    return {
        "model": disturbance.model,
        "constant": constant.tolist(),
        "has_constant": bool(constant.any()),
        "terms": timed,
        "expressions": expressions,
    }


def _mixer(model: ClosedLoopModel) -> dict[str, Any] | None:
    mixer = model.mixer
    if mixer is None:
        return None
    low, high = mixer.thrust_limits
    return {
        "wrench_to_thrusts": np.linalg.inv(mixer.mixing_matrix).tolist(),
        "thrusts_to_torque": mixer.mixing_matrix[1:].tolist(),
        "thrust_constant": mixer.thrust_constant,
        "hover_thrust": mixer.hover_thrust,
        "thrust_low": low,
        "thrust_high": high if math.isfinite(high) else None,
        "hover_speed": mixer.hover_speed,
    }


def simulation_payload(design: Design) -> dict[str, Any]:
    """The closed loop of ``design`` as ``explorer_sim.js`` integrates it.

    Parameters
    ----------
    design : Design

    Returns
    -------
    dict
        Plan, vehicle and law, disturbance, mixer and lag, noise draws, divergence rule,
        metric windows and the design's mismatch ε (:func:`mismatch_epsilon`).
    """
    simulation = design.simulation
    plan = plan_steps(simulation.duration, resolve_step(design).step, simulation.sample_rate)
    sampled = simulation.sample_rate is not None
    model = ClosedLoopModel(design, "composite", np.zeros((1, 3)), sampled=sampled)
    initial = model.initial_state()[0]
    law = model.law
    noisy = simulation.noise.gyro > 0 or simulation.noise.attitude > 0
    draws = plan.steps // plan.substeps
    noise: dict[str, Any] | None = None
    noise_note = None
    if noisy and draws <= NOISE_DRAW_LIMIT:
        values = noise_draws(design, draws)
        noise = {
            "count": draws,
            "attitude_std": simulation.noise.attitude,
            "gyro_std": simulation.noise.gyro,
            "values": _encode_float64(values),
        }
    elif noisy:
        noise_note = (
            f"the run needs {draws} noise draws, more than the page embeds "
            f"({NOISE_DRAW_LIMIT}): the page simulates it without sensor noise"
        )
    rule = DivergenceRule.from_design(design)
    target = np.asarray(simulation.target, dtype=float)
    return {
        "step": plan.step,
        "steps": plan.steps,
        "substeps": plan.substeps,
        "sample_period": plan.sample_period,
        "duration": plan.duration,
        "kinematics": simulation.kinematics,
        "inertia": list(design.vehicle.inertia),
        "max_torque": None
        if getattr(design.vehicle, "max_torque", None) is None
        else list(design.vehicle.max_torque),
        "alpha_odd": list(law.alpha_odd),
        "alpha_even": list(law.alpha_even),
        "law": law.law,
        "beta": list(law.beta),
        "switching": law.switching,
        "boundary_layer": law.boundary_layer,
        "target": target.tolist(),
        "initial_state": initial.tolist(),
        "initial_rate_estimate": list(simulation.initial_rate_estimate),
        "initial_disturbance_estimate": list(simulation.initial_disturbance_estimate),
        "band": float(settling_band(target - initial[0:3])),
        "transient": simulation.transient,
        "estimation_start": simulation.transient,
        "disturbance": _disturbance(design),
        "mixer": _mixer(model),
        "lag_mode": model.lag_mode,
        "lag": model.lag,
        "noise": noise,
        "noise_note": noise_note,
        "notes": list(model.notes),
        "divergence": {
            **rule.to_dict(),
            "torque_tolerance": 1e-9,
        },
        "mismatch_epsilon": mismatch_epsilon(design).tolist(),
    }


def candidate_template(design: Design) -> dict[str, str]:
    """The design as TOML without its name, description and ``[observer]`` table.

    The page writes a candidate's file as its own name and description, this text, and the
    candidate's ``[observer]`` table: a complete design that ``pidob validate``, ``report`` and
    ``compare`` read.
    """
    data = design.to_dict()
    for key in ("name", "description", "observer"):
        data.pop(key, None)
    return {"body": tomli_w.dumps(data), "name": design.name, "slug": design.slug}


def _loop(design: Design, noise_step: float) -> dict[str, Any]:
    """Per-axis parameters of the linearised loop (:func:`pidob_design.lti.loop.axis_loops`);
    ``noise_step`` is the integration step of the run's plan, s (:func:`simulation_payload`)."""
    rotor = design.vehicle.rotor
    controller = design.controller
    alpha_even = []
    for index in range(3):
        gain = controller.axis_gains(index)[1]
        if controller.law == "switching":
            gain = (
                controller.beta[index] / controller.boundary_layer
                if controller.boundary_layer
                else None
            )
        alpha_even.append(gain)
    rate = design.simulation.sample_rate
    required = design.requirements.epsilon_interval_stable
    return {
        "inertia": list(design.vehicle.inertia),
        "alpha_odd": [controller.axis_gains(index)[0] for index in range(3)],
        "alpha_even": alpha_even,
        "motor_time_constant": rotor.motor_time_constant if rotor is not None else 0.0,
        "sample_period": None if rate is None else 1.0 / rate,
        "linearisable": not (controller.law == "switching" and controller.switching == "sign"),
        "required_epsilon": list(required) if required is not None else None,
        "required_epsilon_source": "requirements.epsilon_interval_stable"
        if required is not None
        else "mismatch.interval",
        "mismatch_interval": list(design.mismatch.interval),
        "gyro_std": design.simulation.noise.gyro,
        "noise_period": None if rate is None else 1.0 / rate,
        "noise_step": noise_step,
    }


def cockpit_payload(design: Design) -> dict[str, Any]:
    """Everything the live simulation, loop readouts and candidates of the page embed.

    Returns
    -------
    dict
        ``simulation`` (:func:`simulation_payload`), ``loop`` (the per-axis loop parameters)
        and ``candidate`` (:func:`candidate_template`); ``axes`` names the axes.
    """
    simulation = simulation_payload(design)
    return {
        "axes": list(AXES),
        "simulation": simulation,
        "loop": _loop(design, simulation["step"]),
        "candidate": candidate_template(design),
    }


COCKPIT_SCRIPTS: tuple[str, ...] = (
    "explorer_linalg.js",
    "explorer_polynomial.js",
    "explorer_divergence.js",
    "explorer_sim.js",
    "explorer_loop.js",
    "explorer_regions.js",
    "explorer_cockpit_charts.js",
    "explorer_candidates.js",
    "explorer_cockpit.js",
)
"""The cockpit's scripts, in the order the page loads them (before ``explorer_app.js``)."""


def cockpit_context(design: Design, cockpit: dict[str, Any]) -> dict[str, Any]:
    """Template values of the cockpit section (``templates/cockpit.html.j2``)."""
    simulation = cockpit["simulation"]
    loop = cockpit["loop"]
    period = loop["sample_period"]
    timing = "continuous time" if period is None else f"sampled at Tₛ = {period:.4g} s"
    if loop["motor_time_constant"] > 0:
        timing += f", motor lag {loop['motor_time_constant']:.4g} s"
    if simulation["mixer"] is not None:
        actuator = "the rotor mixer with its speed limits"
        if simulation["lag_mode"] == "rotor":
            actuator += " and the first-order lag of each rotor speed"
    elif simulation["lag_mode"] == "torque":
        actuator = "the first-order motor lag on the torque"
    else:
        actuator = "no actuator model"
    notes = [*simulation["notes"]]
    choice = resolve_step(design)
    if choice.source == "auto":
        notes.append(
            f"The page integrates every gain pair at h = {simulation['step']:g} s, the step "
            f"chosen for the design's own gains at simulation.tolerance = {choice.tolerance:g} "
            "rad; pidob simulate chooses the step anew for other gains, so its late errors "
            "may differ from the page's by about that tolerance."
        )
    if simulation["noise_note"]:
        notes.append(simulation["noise_note"])
    if simulation["noise"] is not None:
        notes.append(
            "Sensor noise: the draws of simulation.seed, as in pidob simulate "
            f"(gyro σ = {simulation['noise']['gyro_std']:g} rad/s, attitude σ = "
            f"{simulation['noise']['attitude_std']:g} rad per sample)."
        )
    if simulation["disturbance"]["expressions"]:
        notes.append("The disturbance expressions are evaluated from their parsed form.")
    source = (
        "mismatch.epsilon"
        if design.mismatch.epsilon is not None
        else f"drawn from mismatch.interval with simulation.seed = {design.simulation.seed}"
    )
    return {
        "loop_readouts": readout_rows(LOOP_READOUTS),
        "loop_timing": timing,
        "actuator_note": actuator,
        "sim_notes": " ".join(
            note[0].upper() + note[1:] + ("" if note.endswith(".") else ".") for note in notes
        ),
        "epsilon_source": source,
        "pole_caption": "z-plane, every axis; the unit circle bounds stability"
        if period is not None
        else "s-plane, every axis",
    }
