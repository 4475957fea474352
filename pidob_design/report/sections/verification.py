"""Section 7, time-domain verification: the paper's Fig. 3 and Fig. 4 recomputed, torques and
rotor speeds, Monte Carlo envelopes and the worst case, and simulated peaks against the
guaranteed bounds.

Every run is made by :mod:`pidob_design.sim` (``simulate``, ``paper_figures``,
``run_montecarlo``); the figures are drawn by :mod:`pidob_design.report.verification_figures`.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import replace
from typing import Any

import numpy as np
from markupsafe import Markup

from pidob_design.design import Design
from pidob_design.design.requirements import (
    Verdict,
    combine_verdicts,
    judge,
    judge_condition,
    not_applicable,
    not_evaluated,
    requirements_of_basis,
)
from pidob_design.display import format_number, format_quantity
from pidob_design.report.blocks import (
    BulletList,
    Callout,
    Paragraph,
    SectionContext,
    Subsection,
)
from pidob_design.report.checks import check_item, requirement_checks
from pidob_design.report.context import RenderContext
from pidob_design.report.figures import AXIS_NAMES
from pidob_design.report.sections import (
    Section,
    SectionInputs,
    SectionOutcome,
    includes_paper_sections,
)
from pidob_design.report.verification_figures import VerificationArtifacts, verification_figures
from pidob_design.report.verification_tables import (
    LISTED_DIVERGENCES,
    bounds_table,
    metrics_table,
    montecarlo_table,
    validation_rows,
)
from pidob_design.serialisation import csv_text
from pidob_design.sim.bound_check import validate_bounds
from pidob_design.sim.engine import mismatch_epsilon, simulate
from pidob_design.sim.montecarlo import divergence_summary, run_montecarlo
from pidob_design.sim.paper import paper_figures
from pidob_design.sim.results import SimulationResult
from pidob_design.sim.step_selection import resolve_step

__all__ = ["SECTION", "switching_variant"]


def switching_variant(design: Design) -> Design:
    """The design with the paper's proof law α2 = β/|z2| (pure sign), everything else equal.

    The step stays the design's own (explicit, or chosen for the design's law): in continuous
    time RK4 is first order across the sign law's switchings, so no affordable step meets
    ``simulation.tolerance`` there (docs/theory.md section 14); the run shows whether and when
    the loop leaves the region of attraction, which does not hinge on 1e-6 rad accuracy.
    """
    controller = replace(design.controller, law="switching", switching="sign", boundary_layer=0.0)
    simulation = replace(design.simulation, step=resolve_step(design).step)
    return replace(design, controller=controller, simulation=simulation)


def _run_label(name: str, epsilon: Any) -> str:
    """How a verdict names a simulated run: ``"nominal run (Ĵ = J)"``, ``"mismatch run (ε = …)"``.

    ``name`` is ``"nominal"`` or ``"mismatch"``; ``epsilon`` the run's ε (eq. 16).
    """
    if name == "nominal":
        return "nominal run (Ĵ = J)"
    return "mismatch run (ε = [{}])".format(", ".join(format_number(v, 3) for v in epsilon))


def _divergence_check(runs: Mapping[str, SimulationResult]) -> dict[str, Any]:
    diverged = {
        name: f"{name} run diverged at t = {result.diverged_at:.3g} s"
        for name, result in runs.items()
        if result.diverged
    }
    return check_item(
        "simulation_no_divergence",
        "Closed loop stays bounded on every run the design defines",
        judge_condition(
            not diverged,
            "; ".join(diverged.values()) or f"{' and '.join(runs)} runs stay bounded",
        ),
        source="verification",
        basis="simulation",
    )


def _simulation_requirements(
    design: Design, runs: Mapping[str, dict[str, Any]]
) -> tuple[dict[str, dict[str, list[float | None]]], list[dict[str, Any]]]:
    """Per simulation requirement, the per-axis values of every run, and their verdicts."""
    values = {
        requirement.key: {
            label: [data["axes"][axis][requirement.metric] for axis in AXIS_NAMES]
            for label, data in runs.items()
        }
        for requirement in requirements_of_basis("simulation")
    }
    diverged = [label for label, data in runs.items() if data["diverged"]]
    reason = f"no finite value: {', '.join(diverged)} diverged" if diverged else "no finite value"
    checks = requirement_checks(
        values,
        design.requirements.active(),
        AXIS_NAMES,
        source="verification",
        reasons=dict.fromkeys(values, reason),
    )
    return values, checks


def compute(inputs: SectionInputs) -> SectionOutcome:
    """Run the nominal scenario, the design's mismatch run, the paper's figures, two Monte
    Carlo campaigns, and the proof's switching law from the same initial state."""
    design = inputs.design
    nominal = simulate(design)
    epsilon = mismatch_epsilon(design)
    mismatch = None
    if np.any(epsilon != 0.0):
        mismatch = simulate(design, epsilon=epsilon, baseline=False)
    paper = paper_figures(design, epsilon=epsilon)
    montecarlo = run_montecarlo(design)
    envelope = run_montecarlo(design, epsilon_interval=design.mismatch.envelope_interval)
    switching = None
    if design.controller.law == "constant":
        switching = simulate(switching_variant(design), baseline=False)
    nominal_data = nominal.to_dict()
    mismatch_data = None if mismatch is None else mismatch.to_dict()
    runs = {"nominal": nominal}
    run_data = {_run_label("nominal", nominal.epsilon): nominal_data}
    if mismatch is not None and mismatch_data is not None:
        runs["mismatch"] = mismatch
        run_data[_run_label("mismatch", epsilon)] = mismatch_data
    checks = [
        _divergence_check(runs),
        check_item(
            "montecarlo_no_divergence",
            f"Monte Carlo: no divergence in the design interval ({montecarlo.samples.count} "
            "samples)",
            judge_condition(
                not bool(montecarlo.diverged.any()),
                divergence_summary(montecarlo.to_dict())
                + "".join(
                    f"; sample {entry['sample']} {entry['cause']} at t = {entry['at']:.3g} s"
                    for entry in montecarlo.divergences()[:LISTED_DIVERGENCES]
                ),
            ),
            source="verification",
            basis="monte carlo",
        ),
    ]
    requirements = design.requirements.active()
    values, requirement_items = _simulation_requirements(design, run_data)
    checks += requirement_items
    montecarlo_data = montecarlo.to_dict()
    if "max_attitude_error" in requirements:
        p95 = {
            axis: montecarlo_data["axes"][axis]["max_error_after_transient"]["p95"]
            for axis in AXIS_NAMES
        }
        finite = {axis: value for axis, value in p95.items() if value is not None}
        worst_axis = max(finite, key=lambda axis: finite[axis]) if finite else None
        judgement = (
            judge(finite[worst_axis], requirements["max_attitude_error"], "max", unit="rad")
            if worst_axis is not None
            else not_evaluated("no finite 95th percentile")
        )
        checks.append(
            check_item(
                "montecarlo_attitude_error_p95",
                "Monte Carlo 95th percentile of the late attitude error ≤ max_attitude_error",
                judgement,
                direction="max",
                unit="rad",
                axis=worst_axis,
                source="verification",
                basis="monte carlo",
                note="ε ~ U({}, {})".format(
                    *(format_number(value) for value in montecarlo.samples.epsilon_interval)
                ),
            )
        )
    validation = validate_bounds(design, nominal=nominal)
    scenario = validation.scenarios[0].to_dict(include_bounds=False)
    shown = validation_rows(scenario)
    failed = [item["name"] for item in shown if item["verdict"] == Verdict.FAIL.value]
    if not shown:
        within = not_evaluated(
            f"nothing to compare: {scenario['a_priori_statement']}"
            if scenario["a_priori_statement"]
            else "nothing to compare: no a-priori bound applies"
        )
    else:
        verdict = combine_verdicts(Verdict(item["verdict"]) for item in shown)
        passed = len(shown) - len(failed)
        within = judge_condition(
            None if verdict is Verdict.NOT_EVALUATED else verdict is Verdict.PASS,
            f"{passed} of {len(shown)} comparisons within their bound"
            + (f"; exceeded: {', '.join(failed)}" if failed else ""),
        )
    checks.append(
        check_item(
            "simulation_within_bounds",
            "Simulated peaks within every a-priori bound (closed-loop check)",
            within,
            source="verification",
            basis="simulation",
            note="nominal run (Ĵ = J), transient tails included",
        )
    )
    switching_data = None
    if switching is not None:
        switching_data = {
            "diverged": switching.diverged,
            "diverged_at": switching.diverged_at,
            "diverged_axis": switching.diverged_axis,
            "divergence_reason": switching.divergence_reason,
            "peak_roll": float(np.nanmax(np.abs(switching.attitude[:, 0]))),
        }
        checks.append(
            check_item(
                "switching_law_simulation",
                "Proof's switching law α₂ = β/|z₂| from the same initial state",
                not_applicable("not used by this design (constant law)"),
                source="verification",
                basis="simulation",
                note=(
                    f"diverges ({switching.diverged_axis}) at t = {switching.diverged_at:.3g} s"
                    if switching.diverged
                    else "does not reach the divergence limit within the run"
                ),
            )
        )
    results = {
        "nominal": nominal_data,
        "mismatch": mismatch_data,
        "paper_figures": paper.to_dict(),
        "montecarlo": montecarlo_data,
        "montecarlo_envelope": envelope.to_dict(),
        "switching_demo": switching_data,
        "bound_validation": {"scenario": scenario, "notes": list(validation.notes)},
        "requirement_values": values,
        "checks": checks,
    }
    artifacts = VerificationArtifacts(nominal, mismatch, paper, montecarlo, envelope, switching)
    return SectionOutcome(results, artifacts)


def _csv(names: list[str], table: np.ndarray) -> bytes:
    return csv_text(names, table).encode("utf-8")


def attachments(results: Mapping[str, Any], artifacts: VerificationArtifacts) -> dict[str, bytes]:
    """Traces of the runs behind the figures, as CSV."""
    names, table = artifacts.nominal.trace_table()
    files = {"traces/nominal.csv": _csv(names, table)}
    if artifacts.mismatch is not None:
        names, table = artifacts.mismatch.trace_table()
        files["traces/mismatch.csv"] = _csv(names, table)
    paper = artifacts.paper
    columns = ["time"]
    blocks = [paper.time[:, None]]
    for name in (
        "disturbance_mismatch",
        "disturbance_estimate_mismatch",
        "estimation_error_mismatch",
        "disturbance_nominal",
        "disturbance_estimate_nominal",
        "estimation_error_nominal",
        "attitude_mismatch",
        "attitude_nominal",
        "attitude_no_compensation",
        "attitude_ideal",
    ):
        columns += [f"{name}_{axis}" for axis in AXIS_NAMES]
        blocks.append(getattr(paper, name))
    files["traces/paper-figures.csv"] = _csv(columns, np.hstack(blocks))
    campaigns = (("montecarlo", artifacts.montecarlo), ("montecarlo-wide", artifacts.envelope))
    for key, result in campaigns:
        columns = ["time"]
        blocks = [result.time[:, None]]
        for index, percentile in enumerate(result.percentiles):
            columns += [f"attitude_p{percentile:g}_{axis}" for axis in AXIS_NAMES]
            blocks.append(result.attitude_envelope[index])
        files[f"traces/{key}-envelope.csv"] = _csv(columns, np.hstack(blocks))
    if artifacts.switching is not None:
        names, table = artifacts.switching.trace_table()
        files["traces/switching-law.csv"] = _csv(names, table)
    return files


def render(results: Mapping[str, Any], context: RenderContext) -> SectionContext:
    """Fig. 3, Fig. 4, torques, Monte Carlo, bounds against simulation."""
    data = results["verification"]
    late = data["paper_figures"]["late_error"]
    fig3 = context.figure("verification-fig3")
    fig4 = context.figure("verification-fig4")
    epsilon = data["paper_figures"]["epsilon"]
    paper_facing = includes_paper_sections(results["design"]["parameters"])
    scenario = (
        "The paper's section IV.C scenario, simulated with its model"
        if paper_facing
        else "This design's scenario, simulated with the rigid-body model of eq. (1)"
    )
    reproduction = Paragraph(
        Markup(
            "{} (Euler rates equal to body rates). The mismatched observer uses ε = ({}). "
            "Without compensation the roll error after the transient stays at {}; the composite "
            "controller brings it to {} with Ĵ = J and {} with the mismatch (Figure {})."
        ).format(
            scenario,
            ", ".join(format_number(v, 3) for v in epsilon),
            format_quantity(late["no_compensation"]["roll"], "rad"),
            format_quantity(late["nominal"]["roll"], "rad"),
            format_quantity(late["mismatch"]["roll"], "rad"),
            fig4.number,
        )
    )
    blocks: list[Any] = [
        Subsection(
            "Disturbance estimation" + (" (the paper's Fig. 3)" if paper_facing else ""),
            (fig3,),
            anchor="sec-verification-fig3",
        ),
        Subsection(
            "Attitude" + (" (the paper's Fig. 4)" if paper_facing else ""),
            (reproduction, fig4, metrics_table(data, context)),
            anchor="sec-verification-fig4",
        ),
    ]
    rotors = data["nominal"]["rotors"]
    actuator_notes = [note for note in data["nominal"]["notes"]]
    torque_blocks: list[Any] = [context.figure("verification-torque")]
    if not rotors["available"]:
        torque_blocks.append(Paragraph("Rotor speeds are not shown: " + "; ".join(actuator_notes)))
    elif actuator_notes:
        torque_blocks.append(BulletList(tuple(actuator_notes)))
    blocks.append(
        Subsection(
            "Torques and rotor speeds", tuple(torque_blocks), anchor="sec-verification-torque"
        )
    )
    worst = data["montecarlo"]["worst_case"]
    mc_blocks: list[Any] = [
        context.figure("verification-montecarlo"),
        montecarlo_table(data, context),
    ]
    if worst:
        mc_blocks.append(
            Paragraph(
                Markup(
                    "Worst surviving sample of the design interval: sample {} (noise seed {}), "
                    "ε = ({}), late {} error {}."
                ).format(
                    worst["sample"],
                    worst["noise_seed"],
                    ", ".join(format_number(v, 3) for v in worst["epsilon"]),
                    worst["axis"],
                    format_quantity(worst["max_error_after_transient"], "rad"),
                )
            )
        )
    diverged = data["montecarlo"]["divergence"]
    if diverged:
        shown = diverged[:LISTED_DIVERGENCES]
        mc_blocks.append(
            Callout(
                Markup("{} of the design interval: {}{}").format(
                    divergence_summary(data["montecarlo"]).capitalize(),
                    "; ".join(
                        "sample {} at t = {} ({})".format(
                            entry["sample"], format_quantity(entry["at"], "s"), entry["reason"]
                        )
                        for entry in shown
                    ),
                    "" if len(diverged) == len(shown) else "; … (all in results.json)",
                ),
                "warning",
            )
        )
    blocks.append(
        Subsection(
            "Monte Carlo envelopes and the worst case",
            tuple(mc_blocks),
            anchor="sec-verification-mc",
        )
    )
    if data["bound_validation"] is not None:
        scenario = data["bound_validation"]["scenario"]
        content: Any = (
            bounds_table(data, context)
            if validation_rows(scenario)
            else Paragraph(
                Markup("Not evaluated, nothing to compare: {}.").format(
                    scenario["a_priori_statement"] or "no a-priori bound applies"
                )
            )
        )
        blocks.append(
            Subsection(
                "Simulated peaks against the a-priori bounds",
                (content,),
                anchor="sec-verification-bounds",
            )
        )
    demo = data["switching_demo"]
    if demo is not None and context.has_figure("verification-switching"):
        figure = context.figure("verification-switching")
        text = (
            Markup(
                "With the proof's law α₂ = β/|z₂| instead of the constant α₂, the same initial "
                "state leads to divergence: {} exceeds the limit at t = {} ({})."
            ).format(
                demo["diverged_axis"],
                format_quantity(demo["diverged_at"], "s"),
                demo["divergence_reason"],
            )
            if demo["diverged"]
            else Markup(
                "With the proof's law α₂ = β/|z₂| the run does not reach the divergence limit "
                "within its duration (peak |roll| {})."
            ).format(format_quantity(demo["peak_roll"], "rad"))
        )
        blocks.append(
            Subsection(
                "The proof's switching law in simulation",
                (Callout(text, "warning" if demo["diverged"] else "note"), figure),
                anchor="sec-verification-switching",
            )
        )
    return SectionContext(
        key="verification",
        title="Time-domain verification",
        lead="The nonlinear closed loop, simulated: "
        + ("the paper's figures recomputed" if paper_facing else "estimate and attitude")
        + ", the actuators, Monte Carlo over the observer's model error, and the bounds put to "
        "the test.",
        blocks=tuple(blocks),
    )


def findings(results: Mapping[str, Any]) -> list[Markup]:
    """Simulation headlines for the summary."""
    data = results["verification"]
    late = data["paper_figures"]["late_error"]
    items = [
        Markup(
            "Simulated late roll error: {} without compensation, {} with the observer (Ĵ = J), "
            "{} with the design's mismatch; Monte Carlo 95th percentile {} over the {} "
            "samples that did not diverge ({})."
        ).format(
            format_quantity(late["no_compensation"]["roll"], "rad"),
            format_quantity(late["nominal"]["roll"], "rad"),
            format_quantity(late["mismatch"]["roll"], "rad"),
            format_quantity(
                data["montecarlo"]["axes"]["roll"]["max_error_after_transient"]["p95"], "rad"
            ),
            data["montecarlo"]["survivor_count"],
            divergence_summary(data["montecarlo"]),
        )
    ]
    demo = data["switching_demo"]
    if demo is not None and demo["diverged"]:
        items.append(
            Markup(
                "The proof's switching law diverges in simulation from the same initial state "
                "(t = {})."
            ).format(format_quantity(demo["diverged_at"], "s"))
        )
    return items


SECTION = Section(
    key="verification",
    title="Time-domain verification",
    compute=compute,
    render=render,
    figures=verification_figures,
    attachments=attachments,
    stage="simulation + Monte Carlo",
    findings=findings,
)
