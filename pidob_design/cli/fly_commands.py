"""``pidob fly``: the design's discrete controller flown in rotorpy, an independent simulator."""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

from pidob_design.atomic import atomic_directory, atomic_write_text
from pidob_design.cli.common import (
    add_design_argument,
    add_epsilon_arguments,
    add_json_flag,
    epsilon_from_args,
    load_design_from_args,
    print_json,
)
from pidob_design.cli.outputs import output_folder
from pidob_design.design.requirements import METRIC_UNITS
from pidob_design.design.schema import AXES
from pidob_design.display import format_number
from pidob_design.errors import UsageError
from pidob_design.serialisation import csv_text, to_jsonable
from pidob_design.sim.metrics import METRIC_LABELS
from pidob_design.sim.rotorpy_comparison import FlightComparison, compare_flight
from pidob_design.sim.rotorpy_flight import (
    COMPARED_METRICS,
    DEFAULT_FLIGHT_RATE,
    FLIGHT_CONTROLLERS,
)
from pidob_design.sim.rotorpy_vehicle import RotorpyUnavailableError, rotorpy_available

__all__ = ["register"]


def _write(comparison: FlightComparison, folder: Path) -> None:
    with atomic_directory(folder) as staging:
        atomic_write_text(staging / "flight.csv", csv_text(*comparison.flight.trace_table()))
        atomic_write_text(staging / "toolbox.csv", csv_text(*comparison.toolbox.trace_table()))
        text = json.dumps(to_jsonable(comparison.to_dict()), indent=2, allow_nan=False)
        atomic_write_text(staging / "comparison.json", text + "\n")


def _print(comparison: FlightComparison, folder: Path | None) -> None:
    flight = comparison.flight
    vehicle = flight.vehicle
    print(
        f"{flight.design_name}: flown in rotorpy {flight.rotorpy_version} Multirotor, controller "
        f"{flight.controller} at {flight.sample_rate:g} Hz for {flight.time[-1]:g} s, "
        f"ε = [{', '.join(f'{value:g}' for value in flight.epsilon)}] "
        f"(wall time {flight.elapsed:.1f} s)"
    )
    inertia = ", ".join(f"{value:g}" for value in vehicle.inertia)
    print(
        f"vehicle: m = {vehicle.mass:g} kg, J = diag({inertia}) kg·m², l = {vehicle.arm_length:g}"
        f" m ({vehicle.configuration}), k_T = {vehicle.thrust_constant:.4g} N·s²/rad², "
        f"k_M = {vehicle.torque_constant:.4g} N·m·s²/rad², τ_m = "
        f"{vehicle.motor_time_constant:g} s, hover {vehicle.hover_speed:.1f} rad/s"
    )
    if flight.diverged:
        print(f"DIVERGED at t = {flight.diverged_at:.4g} s: {flight.divergence_reason}")
    if comparison.toolbox.diverged:
        print(
            f"toolbox run DIVERGED at t = {comparison.toolbox.diverged_at:.4g} s: "
            f"{comparison.toolbox.divergence_reason}"
        )
    flown = flight.metrics.to_dict()["axes"]
    toolbox = comparison.toolbox.metrics.to_dict()["axes"]
    ratios = comparison.ratios
    print(f"{'':36s}{'axis':>7s}{'rotorpy':>12s}{'toolbox':>12s}{'ratio':>9s}")
    for key in COMPARED_METRICS:
        for index, axis in enumerate(AXES):
            name = METRIC_LABELS[key] + " [" + METRIC_UNITS[key] + "]" if index == 0 else ""
            print(
                f"{name:36s}{axis:>7s}{format_number(flown[axis][key], plain=True):>12s}"
                f"{format_number(toolbox[axis][key], plain=True):>12s}"
                f"{format_number(ratios[axis][key], 3, plain=True):>9s}"
            )
    speeds = ", ".join(f"{value:.1f}" for value in flight.metrics.peak_rotor_speed)
    end = ", ".join(f"{value:.3g}" for value in flight.position[-1])
    print(f"peak rotor speed [rad/s]: {speeds}; position at the end [m, z up]: {end}")
    for note in comparison.notes:
        print(f"note: {note}")
    if folder is not None:
        print(f"wrote {folder}/flight.csv, toolbox.csv, comparison.json")


def fly_command(arguments: argparse.Namespace) -> int:
    """Fly the design in rotorpy, simulate it in the toolbox, print both and their ratio."""
    rate = arguments.sample_rate
    if rate is not None and not (math.isfinite(rate) and rate > 0):
        raise UsageError(f"--sample-rate: must be a positive number of Hz, got {rate:g}")
    if not rotorpy_available():
        raise RotorpyUnavailableError()
    epsilon = epsilon_from_args(arguments)
    design = load_design_from_args(arguments)
    comparison = compare_flight(
        design,
        arguments.controller,
        sample_rate=arguments.sample_rate,
        aerodynamics=not arguments.no_aero,
        baseline=not arguments.no_baseline,
        epsilon=epsilon,
    )
    if arguments.out is not None:
        _write(comparison, arguments.out)
    if arguments.json:
        print_json(comparison.to_dict())
        return 0
    _print(comparison, arguments.out)
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``fly``."""
    parser = subparsers.add_parser(
        "fly",
        help="fly the controller in rotorpy, an independent 6-DoF simulator",
        description=(
            "Fly the design's discrete controller (eqs. 3, 11–13) in rotorpy's Multirotor: "
            "quaternion 6-DoF dynamics, motors, aerodynamics; the disturbance is applied as the "
            "body torque J·d. Prints the metrics of `pidob simulate` for the flight and for the "
            "toolbox's run of the same controller, and their ratio. Needs the optional extra: "
            "pip install 'pidob-design[rotorpy]'."
        ),
    )
    add_design_argument(parser)
    parser.add_argument(
        "--controller",
        choices=FLIGHT_CONTROLLERS,
        default="composite",
        help="composite (observer) or none (baseline); default composite",
    )
    add_epsilon_arguments(parser)
    parser.add_argument(
        "--sample-rate",
        type=float,
        metavar="HZ",
        help="controller rate in Hz (default simulation.sample_rate, else "
        f"{DEFAULT_FLIGHT_RATE:g} Hz for a continuous-time design)",
    )
    parser.add_argument(
        "--no-aero", action="store_true", help="fly without rotorpy's aerodynamic model"
    )
    parser.add_argument(
        "--no-baseline", action="store_true", help="skip the no-compensation flights"
    )
    parser.add_argument(
        "--out",
        type=output_folder,
        metavar="DIR",
        help="write flight.csv, toolbox.csv and comparison.json here",
    )
    add_json_flag(parser)
    parser.set_defaults(handler=fly_command)
