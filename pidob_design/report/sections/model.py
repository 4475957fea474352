"""Section 2, model and assumptions: the equations, units, and the readings of the paper's typos.

The equations here are the *model statement* (paper eqs. 1, 3, 11, 15, 16), the input of the
derivation; nothing derived is typed in. The values shown are the design's, from
``results.json``.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from markupsafe import Markup

from pidob_design.display import format_number, format_quantity, format_vector
from pidob_design.report.blocks import BulletList, Cell, Paragraph, SectionContext, Subsection
from pidob_design.report.context import RenderContext
from pidob_design.report.sections import Section, SectionInputs, SectionOutcome
from pidob_design.sim.engine import load_kernel
from pidob_design.sim.step_choice import describe_step
from pidob_design.sim.step_selection import resolve_step

__all__ = ["SECTION"]

_PLANT = r"\dot{\omega} = -J^{-1}\left(\omega \times J\omega\right) + J^{-1}\tau + d"
_OBSERVER_RATE = (
    r"\dot{\hat{\omega}} = -\hat{J}^{-1}\left(\omega \times \hat{J}\omega\right) "
    r"+ \hat{J}^{-1}\tau + L_1\eta + \hat{d}"
)
_OBSERVER_ESTIMATE = r"\dot{\hat{d}} = L_2\eta,\qquad \eta = \omega - \hat{\omega}"
_ERRORS = (
    r"e = d - \hat{d},\qquad \zeta = \dot{d},\qquad |\zeta_i| \le b_{\zeta,i}"
    r",\qquad L_1 = \mathrm{diag}(k_1),\quad L_2 = \mathrm{diag}(k_2)"
)
_CONTROLLER = (
    r"u_1 = (I_{zz} - I_{yy})\,x_4 x_6"
    r" + I_{xx}\left(\alpha_2 z_2 - \alpha_1^2 z_1 - \hat{d}_x\right)"
)
_TRACKING = r"z_1 = x_1^d - x_1,\qquad x_2^d = \alpha_1 z_1 + \dot{x}_1^d,\qquad z_2 = x_2^d - x_2"
_MISMATCH = (
    r"\hat{J} = J\left(I + \mathrm{diag}(\varepsilon_1, \varepsilon_2, \varepsilon_3)\right)"
)
_DISTURBANCE = (
    r"d = \begin{bmatrix} 0.5 + \sin(\phi + \theta) + 0.2\sin t \\ "
    r"0.5 + \sin\left(\frac{\phi + \theta}{2}\right) + 0.2\sin 2t \\ 0.25 \end{bmatrix}"
)


def compute(inputs: SectionInputs) -> SectionOutcome:
    """Record the modelling choices of the design that the text states."""
    design = inputs.design
    return SectionOutcome(
        {
            "kinematics": design.simulation.kinematics,
            "sample_rate": design.simulation.sample_rate,
            "disturbance_model": design.disturbance.model,
            "disturbance_terms": len(design.disturbance.terms),
            "disturbance_expression": design.disturbance.expression is not None,
            "mass_given": design.vehicle.mass is not None,
            "actuator_model": design.vehicle.rotor is not None,
            "controller_law": design.controller.law,
            "step_choice": resolve_step(design).to_dict(),
        }
    )


def _units_table(
    parameters: Mapping[str, Any], context: RenderContext, choice: Mapping[str, Any] | None
):
    vehicle, observer, controller = (
        parameters["vehicle"],
        parameters["observer"],
        parameters["controller"],
    )
    alpha = controller["alpha"]
    rows = [
        (
            "J = diag(Iₓₓ, I_yy, I_zz)",
            "inertia (diagonal)",
            "kg·m²",
            format_vector(vehicle["inertia"]),
        ),
        ("ω = (p, q, r)", "body angular rates", "rad/s", "state"),
        ("τ", "control torque", "N·m", "input"),
        ("d", "disturbance (angular acceleration)", "rad/s²", "unknown"),
        ("ζ = ḋ", "disturbance rate (Assumption 1)", "rad/s³", "bounded by b_ζ"),
        (
            "k₁ (per axis)",
            "observer proportional gain, L₁ = diag(k₁)",
            "1/s",
            format_vector(observer["k1"]),
        ),
        (
            "k₂ (per axis)",
            "observer integral gain, L₂ = diag(k₂)",
            "1/s²",
            format_vector(observer["k2"]),
        ),
        (
            "α₁, α₃, α₅",
            "backstepping position gains",
            "1/s",
            ", ".join(format_number(alpha[i]) for i in (0, 2, 4)),
        ),
        (
            "α₂, α₄, α₆",
            "backstepping rate gains",
            "1/s",
            ", ".join(format_number(alpha[i]) for i in (1, 3, 5)),
        ),
        ("β", "switching gain (switching law only)", "rad/s²", format_vector(controller["beta"])),
        (
            "ε",
            "relative inertia error of the observer (Monte Carlo range)",
            "—",
            "U({}, {})".format(*(format_number(v) for v in parameters["mismatch"]["interval"])),
        ),
    ]
    rotor = vehicle.get("rotor") or {}
    simulation = parameters["simulation"]
    rate = simulation.get("sample_rate")
    rows += [
        (
            "T_m",
            "motor time constant (first-order lag on the torque)",
            "s",
            format_number(rotor["motor_time_constant"])
            if rotor.get("motor_time_constant")
            else "none (torque acts at once)",
        ),
        (
            "f_s",
            "controller and observer rate (zero-order hold)",
            "Hz",
            format_number(rate) if rate else "continuous",
        ),
        (
            "h",
            "RK4 integration step",
            "s",
            describe_step(choice, format_quantity) if choice else format_number(simulation["step"]),
        ),
        (
            "σ_gyro",
            "gyro noise, standard deviation per sample",
            "rad/s",
            format_number(simulation["noise"]["gyro"]) if simulation["noise"]["gyro"] else "none",
        ),
    ]
    return context.table(
        "Symbols, units and this design's values.",
        ("Symbol", "Quantity", "Unit", "This design"),
        [(Cell(a), Cell(b), Cell(c), Cell(d, numeric=True)) for a, b, c, d in rows],
        widths=("21%", "41%", "12%", "26%"),
        compact=True,
    )


def _interpretations(
    results: Mapping[str, Any], parameters: Mapping[str, Any], context: RenderContext
):
    model = results["model"]
    mismatch = parameters["mismatch"]
    interval = mismatch["interval"]
    envelope = mismatch["envelope_interval"]
    observer = parameters["observer"]
    law = model["controller_law"]
    mass = parameters["vehicle"].get("mass")
    rows = [
        (
            "Table I gives the inertias in kg/m².",
            "A moment of inertia is in kg·m²; the values are used as kg·m².",
            "J = " + format_vector(parameters["vehicle"]["inertia"], "kg·m²"),
        ),
        (
            "ε₁,₂,₃ “uniformly distributed on [0.5, 0.2]” (eq. 16).",
            "[0.5, 0.2] is not an interval (min > max). Read as U(−0.2, 0.2); the Monte "
            "Carlo envelope is also shown up to ±0.5.",
            f"ε ~ U({format_number(interval[0])}, {format_number(interval[1])}); envelope "
            f"U({format_number(envelope[0])}, {format_number(envelope[1])})",
        ),
        (
            "“From Theorem 1, the gain parameters of PI observer is tuned at …” (section IV.C).",
            "The paper contains no Theorem 1. The gains are treated as a design choice and "
            "judged by the analysis in this report, not by the missing theorem.",
            f"k₁ = {format_vector(observer['k1'], '1/s')}, "
            f"k₂ = {format_vector(observer['k2'], '1/s²')}",
        ),
        (
            "The simulation uses a constant α₂; the stability proof uses α₂ = β₁/|z₂| "
            "(section IV.B).",
            "These are two different laws. The design file chooses: “constant” (the "
            "simulation's α) or “switching” (the proof's β/|z₂|, only locally stable).",
            f"controller.law = “{law}”",
        ),
        (
            "No vehicle mass is given.",
            "Hover thrust, and so the rotor speeds, need a mass; without one the rotor-speed "
            "checks are skipped and only torques are reported.",
            "mass = " + format_quantity(mass, "kg")
            if mass is not None
            else "no mass: rotor speeds skipped",
        ),
    ]
    return context.table(
        "The paper's typos and ambiguities, and how this report reads them.",
        ("The paper says", "Reading used here", "In this design"),
        rows,
        widths=("32%", "42%", "26%"),
    )


def _actuator_text(model: Mapping[str, Any], parameters: Mapping[str, Any]) -> str:
    lag = (parameters["vehicle"].get("rotor") or {}).get("motor_time_constant")
    if lag:
        lag_text = (
            f" The motors lag the commanded torque with a first-order time constant of "
            f"{format_quantity(lag, 's')}, which the observer does not model (it is told the "
            "commanded torque)."
        )
    else:
        lag_text = " No motor lag: the commanded torque acts at once."
    return _mixer_text(model) + lag_text


def _mixer_text(model: Mapping[str, Any]) -> str:
    if not model["actuator_model"]:
        return "No actuator model: the torques act directly."
    if not model["mass_given"]:
        return (
            "Rotor data are given but no vehicle mass: the hover thrust is unknown, so the "
            "torques act directly and rotor speeds and their limits are not simulated."
        )
    return "A rotor mixer converts the torques to rotor speeds, with their limits."


def render(results: Mapping[str, Any], context: RenderContext) -> SectionContext:
    """Equations, units, assumptions and interpretations."""
    parameters = results["design"]["parameters"]
    model = results["model"]
    simulation = parameters["simulation"]
    kinematics = (
        "Euler-angle rates are taken equal to the body rates, as in the paper's state vector "
        "(eq. 6)."
        if model["kinematics"] == "paper"
        else "Full ZYX Euler kinematics relate the attitude rates to the body rates."
    )
    sampling = (
        "Observer and controller run in continuous time."
        if model["sample_rate"] is None
        else f"Observer and controller run at {format_quantity(model['sample_rate'], 'Hz')} "
        "with a zero-order hold on the torque."
    )
    noise = simulation["noise"]
    noise_text = (
        "No sensor noise."
        if not (noise["gyro"] or noise["attitude"])
        else f"White sensor noise: gyro σ = {format_quantity(noise['gyro'], 'rad/s')}, attitude "
        f"σ = {format_quantity(noise['attitude'], 'rad')} (seed {simulation['seed']})."
    )
    disturbance_text = {
        "paper": "The disturbance is the paper's eq. 15 (below).",
        "none": "No model disturbance; only the terms and expressions of the design file act.",
    }[model["disturbance_model"]]
    extras = []
    if model["disturbance_terms"]:
        extras.append(
            f"{model['disturbance_terms']} additional disturbance term(s) from the design file."
        )
    if model["disturbance_expression"]:
        extras.append("A per-axis disturbance expression from the design file is added.")
    assumptions = [
        "Rigid body with diagonal inertia J; the disturbance d is an angular acceleration.",
        "Assumption 1 of the paper: each component of ζ = ḋ is bounded, |ζᵢ| ≤ b_ζ,ᵢ.",
        "The observer's inertia model is Ĵ = J(I + diag ε); with ε ≠ 0 it estimates a lumped "
        "disturbance (derived in the next section).",
        kinematics,
        sampling,
        noise_text,
        disturbance_text,
        *extras,
        _actuator_text(model, parameters),
    ]
    equations = [
        Paragraph("Plant (rigid-body rotation with disturbance), paper eq. 1:"),
        context.equation(_PLANT, "(1)"),
        Paragraph("PI disturbance observer, paper eq. 3, with its own inertia model Ĵ:"),
        context.equation(_OBSERVER_RATE, "(3a)"),
        context.equation(_OBSERVER_ESTIMATE, "(3b)"),
        context.equation(_ERRORS),
        Paragraph("Composite backstepping law for roll, paper eq. 11 (pitch and yaw alike):"),
        context.equation(_TRACKING),
        context.equation(_CONTROLLER, "(11)"),
        Paragraph("Observer model error, paper eq. 16:"),
        context.equation(_MISMATCH, "(16)"),
    ]
    if model["disturbance_model"] == "paper":
        equations += [
            Paragraph("Disturbance, paper eq. 15:"),
            context.equation(_DISTURBANCE, "(15)"),
        ]
    return SectionContext(
        key="model",
        title="Model and assumptions",
        lead="The equations this toolbox analyses and simulates, their units and the "
        "assumptions of the model.",
        blocks=(
            Subsection("Equations", tuple(equations), anchor="sec-model-equations"),
            Subsection(
                "Units and assumptions",
                (
                    _units_table(parameters, context, model.get("step_choice")),
                    Paragraph(Markup("<strong>Assumptions.</strong>")),
                    BulletList(tuple(assumptions)),
                ),
                anchor="sec-model-units",
            ),
            *(
                [
                    Subsection(
                        "Interpretation of the paper's typos",
                        (_interpretations(results, parameters, context),),
                        anchor="sec-model-typos",
                    )
                ]
                if "typos" in parameters.get("report", {}).get("sections", ())
                else []
            ),
        ),
    )


SECTION = Section(
    key="model",
    title="Model and assumptions",
    compute=compute,
    render=render,
    stage="model",
    shared=load_kernel,
)
