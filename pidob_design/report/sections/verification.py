"""Section 7, time-domain verification: the paper's Fig. 3 and Fig. 4 recomputed, torques and
rotor speeds, Monte Carlo envelopes and the worst case, and simulated peaks against the
guaranteed bounds.

Every run is made by :mod:`pidob_design.sim` (``simulate``, ``paper_figures``,
``run_montecarlo``); the figures are drawn by :mod:`pidob_design.report.verification_figures`.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from markupsafe import Markup

from pidob_design.design import Design
from pidob_design.report.blocks import (
    BulletList,
    Callout,
    Cell,
    Paragraph,
    SectionContext,
    Status,
    Subsection,
)
from pidob_design.report.checks import check_item, requirement_checks
from pidob_design.report.context import RenderContext
from pidob_design.report.figures import AXIS_NAMES
from pidob_design.report.formatting import format_number, format_quantity
from pidob_design.report.sections import Section, SectionInputs, SectionOutcome
from pidob_design.report.verification_figures import verification_figures
from pidob_design.sim.bound_check import validate_bounds
from pidob_design.sim.engine import simulate
from pidob_design.sim.montecarlo import MonteCarloResult, run_montecarlo
from pidob_design.sim.paper import PaperFigureData, paper_figures
from pidob_design.sim.results import SimulationResult

__all__ = ["SECTION", "VerificationArtifacts", "switching_variant"]

_SIM_REQUIREMENTS = {
    "max_attitude_error": "max_error_after_transient",
    "max_settling_time": "settling_time",
    "max_peak_torque": "peak_torque",
}


@dataclass(frozen=True)
class VerificationArtifacts:
    """The runs, for the figures and the trace files."""

    nominal: SimulationResult
    paper: PaperFigureData
    montecarlo: MonteCarloResult
    envelope: MonteCarloResult
    switching: SimulationResult | None


def switching_variant(design: Design) -> Design:
    """The design with the paper's proof law α2 = β/|z2| (pure sign), everything else equal."""
    controller = replace(design.controller, law="switching", switching="sign", boundary_layer=0.0)
    return replace(design, controller=controller)


_SHOWN_KINDS = ("guaranteed", "assumption")
"""Comparisons of the closed-loop bound check shown in the table (empirical ones stay in JSON)."""


def _validation_rows(scenario: Mapping[str, Any]) -> list[dict[str, Any]]:
    """The guaranteed comparisons of every axis, then the envelope assumptions."""
    rows = [
        item
        for axis in AXIS_NAMES
        for item in scenario["axes"][axis]["comparisons"]
        if item["kind"] in _SHOWN_KINDS
    ]
    return rows + [item for item in scenario["envelope"] if item["kind"] in _SHOWN_KINDS]


def compute(inputs: SectionInputs) -> SectionOutcome:
    """Run the nominal scenario, the paper's figures, two Monte Carlo campaigns, and the
    proof's switching law from the same initial state."""
    design = inputs.design
    nominal = simulate(design)
    paper = paper_figures(design)
    montecarlo = run_montecarlo(design)
    envelope = run_montecarlo(design, epsilon_interval=design.mismatch.envelope_interval)
    switching = None
    if design.controller.law == "constant":
        switching = simulate(switching_variant(design), baseline=False)
    nominal_data = nominal.to_dict()
    checks = [
        check_item(
            "simulation_no_divergence",
            "Nominal closed loop stays bounded",
            None,
            None,
            None,
            passed=not nominal.diverged,
            source="verification",
            basis="simulation",
            note="" if not nominal.diverged else f"diverged at t = {nominal.diverged_at:.3g} s",
        ),
        check_item(
            "montecarlo_no_divergence",
            f"Monte Carlo: no divergence in {montecarlo.samples.count} samples",
            None,
            None,
            None,
            passed=not bool(montecarlo.diverged.any()),
            source="verification",
            basis="simulation",
            note=f"{int(montecarlo.diverged.sum())} diverged",
        ),
    ]
    requirements = design.requirements.active()
    values = {
        name: [nominal_data[axis][key] for axis in AXIS_NAMES]
        for name, key in _SIM_REQUIREMENTS.items()
    }
    checks += requirement_checks(values, requirements, AXIS_NAMES, source="verification")
    montecarlo_data = montecarlo.to_dict()
    if "max_attitude_error" in requirements:
        p95 = [montecarlo_data[axis]["max_error_after_transient"]["p95"] for axis in AXIS_NAMES]
        worst = max((value for value in p95 if value is not None), default=None)
        checks.append(
            check_item(
                "montecarlo_attitude_error_p95",
                "Monte Carlo 95th percentile of the late attitude error ≤ max_attitude_error",
                worst,
                requirements["max_attitude_error"],
                "max",
                unit="rad",
                source="verification",
                basis="simulation",
                note="ε ~ U({}, {})".format(
                    *(format_number(value) for value in montecarlo.samples.epsilon_interval)
                ),
            )
        )
    validation = validate_bounds(design, nominal=nominal)
    scenario = validation.scenarios[0].to_dict(include_bounds=False)
    shown = _validation_rows(scenario)
    failed = [item["name"] for item in shown if not item["passed"]]
    checks.append(
        check_item(
            "simulation_within_bounds",
            "Simulated peaks within every guaranteed bound (closed-loop check)",
            None,
            None,
            None,
            passed=not failed,
            source="verification",
            basis="simulation",
            note="nominal run (Ĵ = J), transient tails included"
            + (f"; exceeded: {', '.join(failed)}" if failed else ""),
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
                None,
                None,
                None,
                passed=None,
                source="verification",
                basis="simulation",
                note=(
                    f"diverges ({switching.diverged_axis}) at t = {switching.diverged_at:.3g} s"
                    if switching.diverged
                    else "does not reach the divergence limit within the run"
                )
                + "; not used by this design",
            )
        )
    results = {
        "nominal": nominal_data,
        "paper_figures": paper.to_dict(),
        "montecarlo": montecarlo_data,
        "montecarlo_envelope": envelope.to_dict(),
        "switching_demo": switching_data,
        "bound_validation": {"scenario": scenario, "notes": list(validation.notes)},
        "requirement_values": values,
        "checks": checks,
    }
    artifacts = VerificationArtifacts(nominal, paper, montecarlo, envelope, switching)
    return SectionOutcome(results, artifacts)


def _csv(names: list[str], table: np.ndarray) -> bytes:
    lines = [",".join(names)]
    lines += [",".join(f"{value:.12g}" for value in row) for row in table]
    return ("\n".join(lines) + "\n").encode("utf-8")


def attachments(results: Mapping[str, Any], artifacts: VerificationArtifacts) -> dict[str, bytes]:
    """Traces of the runs behind the figures, as CSV."""
    names, table = artifacts.nominal.trace_table()
    files = {"traces/nominal.csv": _csv(names, table)}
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


def _metrics_table(data: Mapping[str, Any], context: RenderContext):
    nominal = data["nominal"]
    late = data["paper_figures"]["late_error"]
    rows = [
        (
            "Late attitude error, no compensation",
            "rad",
            [late["no_compensation"][a] for a in AXIS_NAMES],
        ),
        (
            "Late attitude error, composite (Ĵ = J)",
            "rad",
            [nominal[a]["max_error_after_transient"] for a in AXIS_NAMES],
        ),
        (
            "Late attitude error, composite with mismatch",
            "rad",
            [late["mismatch"][a] for a in AXIS_NAMES],
        ),
        ("Late attitude error, ideal (knows d)", "rad", [late["ideal"][a] for a in AXIS_NAMES]),
        ("Improvement over no compensation", "×", [nominal[a]["improvement"] for a in AXIS_NAMES]),
        ("2 % settling time", "s", [nominal[a]["settling_time"] for a in AXIS_NAMES]),
        ("RMS attitude error", "rad", [nominal[a]["rms_error"] for a in AXIS_NAMES]),
        ("Peak torque", "N·m", [nominal[a]["peak_torque"] for a in AXIS_NAMES]),
        (
            "Max |d − d̂| after t_e",
            "rad/s²",
            [nominal[a]["max_estimation_error_after_te"] for a in AXIS_NAMES],
        ),
    ]
    return context.table(
        Markup("Simulated metrics per axis (late = after t = {}).").format(
            format_quantity(nominal["transient"], "s")
        ),
        ("Metric", "Unit", "Roll", "Pitch", "Yaw"),
        [
            (Cell(label), Cell(unit), *(Cell(format_number(v), numeric=True) for v in values))
            for label, unit, values in rows
        ],
        widths=("40%", "9%", "17%", "17%", "17%"),
        compact=True,
    )


def _montecarlo_table(data: Mapping[str, Any], context: RenderContext):
    rows = []
    for key, label in (("montecarlo", "design interval"), ("montecarlo_envelope", "envelope")):
        campaign = data[key]
        interval = "U({}, {})".format(*(format_number(v) for v in campaign["epsilon_interval"]))
        for axis in AXIS_NAMES:
            late = campaign[axis]["max_error_after_transient"]
            rows.append(
                (
                    Cell(f"{interval}, {label}"),
                    Cell(axis),
                    *(
                        Cell(format_number(late[p]), numeric=True)
                        for p in ("p5", "p50", "p95", "p100")
                    ),
                )
            )
    return context.table(
        "Monte Carlo: late attitude error over the samples (rad), by mismatch interval and axis.",
        ("ε interval", "Axis", "5 %", "Median", "95 %", "Worst"),
        rows,
        widths=("32%", "12%", "14%", "14%", "14%", "14%"),
        compact=True,
        notes=Markup("{} samples per campaign, seed {}; {} and {} samples diverged.").format(
            data["montecarlo"]["samples"],
            data["montecarlo"]["seed"],
            data["montecarlo"]["diverged_count"],
            data["montecarlo_envelope"]["diverged_count"],
        ),
    )


def _bounds_table(data: Mapping[str, Any], context: RenderContext):
    scenario = data["bound_validation"]["scenario"]
    rows = [
        (
            Cell(item["name"]),
            Cell(item["kind"]),
            Cell(format_quantity(item["simulated"], item["unit"]), numeric=True),
            Cell(format_quantity(item["bound"], item["unit"]), numeric=True),
            Cell(Status("within", "pass") if item["passed"] else Status("exceeds", "fail")),
        )
        for item in _validation_rows(scenario)
    ]
    return context.table(
        "Closed-loop check: simulated peaks of the nominal run against the guaranteed bounds "
        "(sim.bound_check).",
        ("Comparison", "Kind", "Simulated", "Bound", "Verdict"),
        rows,
        widths=("38%", "12%", "19%", "19%", "12%"),
        compact=True,
        notes=Markup(
            "{} Bounds recomputed with the rate measured along the run (empirical, not "
            "guarantees) are in results.json."
        ).format("; ".join(data["bound_validation"]["notes"][:2]).capitalize() + "."),
    )


def render(results: Mapping[str, Any], context: RenderContext) -> SectionContext:
    """Fig. 3, Fig. 4, torques, Monte Carlo, bounds against simulation."""
    data = results["verification"]
    late = data["paper_figures"]["late_error"]
    fig3 = context.figure("verification-fig3")
    fig4 = context.figure("verification-fig4")
    epsilon = data["paper_figures"]["epsilon"]
    reproduction = Paragraph(
        Markup(
            "The paper's section IV.C scenario, simulated with its model (Euler rates equal to "
            "body rates). The mismatched observer uses ε = ({}). Without compensation the roll "
            "error after the transient stays at {}; the composite controller brings it to {} "
            "with Ĵ = J and {} with the mismatch (Figure {})."
        ).format(
            ", ".join(format_number(v, 3) for v in epsilon),
            format_quantity(late["no_compensation"]["roll"], "rad"),
            format_quantity(late["nominal"]["roll"], "rad"),
            format_quantity(late["mismatch"]["roll"], "rad"),
            fig4.number,
        )
    )
    blocks: list[Any] = [
        Subsection(
            "Disturbance estimation (the paper's Fig. 3)", (fig3,), anchor="sec-verification-fig3"
        ),
        Subsection(
            "Attitude (the paper's Fig. 4)",
            (reproduction, fig4, _metrics_table(data, context)),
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
        _montecarlo_table(data, context),
    ]
    if worst:
        mc_blocks.append(
            Paragraph(
                Markup(
                    "Worst case of the design interval: sample {} (noise seed {}), ε = ({}), "
                    "late {} error {}."
                ).format(
                    worst["sample"],
                    worst["noise_seed"],
                    ", ".join(format_number(v, 3) for v in worst["epsilon"]),
                    worst["axis"],
                    format_quantity(worst["max_error_after_transient"], "rad"),
                )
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
        blocks.append(
            Subsection(
                "Simulated peaks against the guaranteed bounds",
                (_bounds_table(data, context),),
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
        lead="The nonlinear closed loop, simulated: the paper's figures recomputed, the actuators, "
        "Monte Carlo over the observer's model error, and the bounds put to the test.",
        blocks=tuple(blocks),
    )


def findings(results: Mapping[str, Any]) -> list[Markup]:
    """Simulation headlines for the summary."""
    data = results["verification"]
    late = data["paper_figures"]["late_error"]
    items = [
        Markup(
            "Simulated late roll error: {} without compensation, {} with the observer (Ĵ = J), "
            "{} with the paper's mismatch; Monte Carlo 95th percentile {}."
        ).format(
            format_quantity(late["no_compensation"]["roll"], "rad"),
            format_quantity(late["nominal"]["roll"], "rad"),
            format_quantity(late["mismatch"]["roll"], "rad"),
            format_quantity(data["montecarlo"]["roll"]["max_error_after_transient"]["p95"], "rad"),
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
