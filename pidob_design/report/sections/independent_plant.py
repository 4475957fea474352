"""The independent-plant section: the design's discrete controller flown in rotorpy.

:func:`pidob_design.sim.rotorpy_comparison.compare_flight` flies the composite controller and its
no-compensation baseline in rotorpy's Multirotor (quaternion 6-DoF dynamics, motors,
aerodynamics) and simulates the same discrete controller in the toolbox; the section sets the
metrics side by side with their ratio. Without the optional extra the section says which
command installs it (the compute step raises the one-line reason).
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from functools import lru_cache, partial
from typing import Any

import numpy as np
from markupsafe import Markup

from pidob_design.design.requirements import METRIC_UNITS
from pidob_design.design.schema import Design
from pidob_design.display import format_number, format_quantity
from pidob_design.report.blocks import BulletList, Cell, Paragraph, SectionContext, Subsection
from pidob_design.report.context import RenderContext
from pidob_design.report.disk_cache import cached_object, library_versions, package_source
from pidob_design.report.figures import (
    AXIS_COLOURS,
    AXIS_NAMES,
    Figure,
    decimate,
    finish,
    legend_outside,
    new_figure,
)
from pidob_design.report.sections import Section, SectionInputs, SectionOutcome
from pidob_design.serialisation import csv_text, to_jsonable
from pidob_design.sim.metrics import Metrics
from pidob_design.sim.rotorpy_comparison import FlightComparison, compare_flight
from pidob_design.sim.rotorpy_flight import (
    FlightResult,
    flight_rate,
    fly,
    uncompensated_inputs,
)
from pidob_design.sim.rotorpy_vehicle import (
    FlightVehicle,
    RotorpyUnavailableError,
    rotorpy_available,
)

__all__ = ["SECTION", "cached_fly"]

_FIGURE = "independent-plant-attitude"
_ROWS = (
    ("max_error_after_transient", "Late attitude error"),
    ("settling_time", "2 % settling time"),
    ("rms_error", "RMS attitude error"),
    ("peak_torque", "Peak torque"),
    ("max_estimation_error_after_te", "Max |d − d̂| after t_e"),
    ("improvement", "Improvement over no compensation"),
)
"""Rows of the flight table: metric (its unit from METRIC_UNITS) and label."""


@lru_cache(maxsize=1)
def _flight_code() -> tuple[str, ...]:
    """What besides the design decides a flight: the libraries' versions and the toolbox code.

    The flight runs the design and simulation packages' code (and the package's top-level
    modules) in rotorpy on numpy and scipy.
    """
    return (*library_versions(("rotorpy", "numpy", "scipy")), package_source(("design", "sim")))


def cached_fly(design: Design, controller: str, **options: Any) -> FlightResult:
    """:func:`~pidob_design.sim.rotorpy_flight.fly`, read from the disk cache when flown before.

    A flight takes seconds and is a function of its inputs alone (its noise is seeded by the
    design), so an entry keyed on the whole design, the arguments, the library versions and
    the toolbox's code is the flight this call would fly, array for array (the wall time it
    records is that of the first flight).

    The baseline a flight flies (``"none"``, ``baseline=False``) is read the same way, keyed
    on :func:`~pidob_design.sim.rotorpy_flight.uncompensated_inputs` instead of the whole
    design, and without ε: designs that differ in their observer alone (the paper's and its
    high-gain variant, or a design whose k₁ was edited) share it. Its estimate traces are
    those of the design first flown, and :func:`~pidob_design.sim.rotorpy_flight.fly` reads
    only its late attitude error, which they share.
    """
    if controller == "none" and options.get("baseline") is False:
        inputs = uncompensated_inputs(design)
        options = {key: value for key, value in options.items() if key != "epsilon"}
        flown = partial(fly, design, controller, **options)
    else:
        inputs = to_jsonable(design.to_dict())
        flown = partial(fly, design, controller, baseline_flyer=cached_fly, **options)
    parts = (
        *_flight_code(),
        json.dumps(inputs, sort_keys=True),
        controller,
        json.dumps(to_jsonable(options), sort_keys=True),
    )
    return cached_object(
        "flights",
        parts,
        flown,
        expected=FlightResult,
        classes=(FlightVehicle, Metrics),
    )


def fly_baseline(design: Design) -> None:
    """Fly (or read) the baseline :func:`compute`'s flight will read, into the disk cache.

    The section's prefetch: the no-compensation flight that
    :func:`~pidob_design.sim.rotorpy_flight.fly` flies after the composite one, flown beside it
    instead, with the arguments ``fly`` passes (so under the same key, see :func:`cached_fly`).
    """
    if rotorpy_available():
        rate, _ = flight_rate(design)
        cached_fly(design, "none", sample_rate=rate, aerodynamics=True, baseline=False)


def compute(inputs: SectionInputs) -> SectionOutcome:
    """Fly the composite controller and its baseline in rotorpy; simulate them in the toolbox."""
    if not rotorpy_available():
        raise RotorpyUnavailableError()
    comparison = compare_flight(inputs.design, "composite", baseline=True, flyer=cached_fly)
    return SectionOutcome(comparison.to_dict(), comparison)


def figures(results: Mapping[str, Any], artifacts: FlightComparison) -> list[Figure]:
    """Attitude per axis in rotorpy and in the toolbox, and |error| on a log scale."""
    flight, toolbox = artifacts.flight, artifacts.toolbox
    figure, grid = new_figure(2, 3, height=3.8, sharex=True)
    flown_time, flown = decimate(flight.time, np.asarray(flight.attitude))
    own_time, own = decimate(toolbox.time, np.asarray(toolbox.attitude))
    floor = 1e-7
    for column, axis in enumerate(AXIS_NAMES):
        top, bottom = grid[0, column], grid[1, column]
        colour = AXIS_COLOURS[axis]
        top.plot(own_time, own[:, column], color="#8a929c", label="toolbox")
        top.plot(flown_time, flown[:, column], color=colour, linestyle=(0, (4, 2)), label="rotorpy")
        top.set_title(axis)
        target = float(toolbox.target[column])
        bottom.semilogy(
            own_time, np.maximum(np.abs(target - own[:, column]), floor), color="#8a929c"
        )
        bottom.semilogy(
            flown_time,
            np.maximum(np.abs(target - flown[:, column]), floor),
            color=colour,
            linestyle=(0, (4, 2)),
        )
        bottom.axvline(toolbox.metrics.transient, color="#b9c0c9", linewidth=0.7)
        bottom.set_xlabel("t  [s]")
    grid[0, 0].set_ylabel("attitude  [rad]")
    grid[1, 0].set_ylabel("|error|  [rad]")
    legend_outside(figure, grid)
    return [
        finish(
            figure,
            _FIGURE,
            f"The composite controller at {flight.sample_rate:g} Hz in the toolbox (grey) and "
            "flown in rotorpy (dashed): attitude (top) and |attitude error| (bottom, log "
            "scale; the grey line marks the end of the transient).",
            "Attitude and attitude error per axis, toolbox and rotorpy",
        )
    ]


def attachments(results: Mapping[str, Any], artifacts: FlightComparison) -> dict[str, bytes]:
    """The rotorpy flight's traces."""
    text = csv_text(*artifacts.flight.trace_table())
    return {"traces/independent-plant-flight.csv": text.encode("utf-8")}


def render(results: Mapping[str, Any], context: RenderContext) -> SectionContext:
    """Vehicle and assumptions, the figure, and the metrics side by side."""
    data = results["independent_plant"]
    flight, toolbox, ratio = data["flight"], data["toolbox"], data["ratio"]
    vehicle = flight["vehicle"]
    figure = context.figure(_FIGURE)
    intro = Paragraph(
        Markup(
            "The design's discrete controller (backstepping law, eqs. 11–13, with the PI "
            "observer of eq. 3) flown at {} in {}, a simulator written outside this toolbox. "
            "It models what the toolbox's plant does not: quaternion attitude kinematics, "
            "translation under gravity with a thrust loop holding altitude, rotor speeds with "
            "first-order motors ({}), rotorpy's own allocation{}. The disturbance enters as "
            "the body torque J·d. Vehicle: m = {}, J = diag({}), l = {} ({}), "
            "k_T = {}, k_M = {}. Figure {} sets the two runs side by side."
        ).format(
            format_quantity(flight["sample_rate"], "Hz"),
            flight["simulator"],
            Markup("τ<sub>m</sub> = {}").format(
                format_quantity(vehicle["motor_time_constant"], "s")
            ),
            ", frame and rotor drag, induced inflow and translational lift"
            if vehicle["aerodynamics"]
            else "",
            format_quantity(vehicle["mass"], "kg"),
            ", ".join(format_number(value) for value in vehicle["inertia"]),
            format_quantity(vehicle["arm_length"], "m"),
            vehicle["configuration"],
            format_quantity(vehicle["thrust_constant"], "N·s²/rad²"),
            format_quantity(vehicle["torque_constant"], "N·m·s²/rad²"),
            figure.number,
        )
    )
    rows = []
    for key, label in _ROWS:
        for axis in AXIS_NAMES:
            rows.append(
                (
                    Cell(label if axis == "roll" else ""),
                    Cell(METRIC_UNITS[key] if axis == "roll" else ""),
                    Cell(axis),
                    Cell(format_number(flight["axes"][axis][key]), numeric=True),
                    Cell(format_number(toolbox["axes"][axis][key]), numeric=True),
                    Cell(format_number(ratio[axis][key], 3), numeric=True),
                )
            )
    table = context.table(
        Markup(
            "Metrics of the composite controller in rotorpy and in the toolbox (late = after "
            "t = {}); ratio = rotorpy / toolbox."
        ).format(format_quantity(flight["transient"], "s")),
        ("Metric", "Unit", "Axis", "rotorpy", "Toolbox", "Ratio"),
        rows,
        widths=("34%", "9%", "11%", "16%", "16%", "14%"),
        compact=True,
    )
    blocks: list[Any] = [intro, figure, table]
    if flight["diverged"]:
        blocks.append(
            Paragraph(
                Markup("The flight diverged at t = {}: {}.").format(
                    format_quantity(flight["diverged_at"], "s"), flight["divergence_reason"]
                )
            )
        )
    blocks.append(BulletList(tuple(data["notes"])))
    return SectionContext(
        key="independent_plant",
        title="Independent plant",
        lead="The same discrete controller flown in rotorpy, a 6-DoF multirotor simulator "
        "written outside this toolbox, with its metrics set against the toolbox's own run.",
        blocks=(Subsection("Flight in rotorpy", tuple(blocks), anchor="sec-independent-plant"),),
    )


SECTION = Section(
    key="independent_plant",
    title="Independent plant",
    compute=compute,
    render=render,
    figures=figures,
    attachments=attachments,
    stage="rotorpy flight",
    background=True,
    prefetch=fly_baseline,
)
