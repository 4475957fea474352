"""``pidob loop``: margins, poles and robustness intervals of the whole closed loop, per axis."""

from __future__ import annotations

import argparse
import math
import sys

from pidob_design.cli.common import (
    add_design_argument,
    add_epsilon_arguments,
    add_json_flag,
    epsilon_from_args,
    load_design_from_args,
    print_json,
)
from pidob_design.design.schema import AXES
from pidob_design.errors import UsageError
from pidob_design.lti.loop import analyze_loop
from pidob_design.sim import mismatch_epsilon

__all__ = ["register"]


def _finite(value: float | None, flag: str, *, nonnegative: bool = False) -> float | None:
    if value is None:
        return None
    if not math.isfinite(value) or (nonnegative and value < 0.0):
        kind = "a finite number ≥ 0" if nonnegative else "a finite number"
        raise UsageError(f"{flag}: expected {kind}, got {value}")
    return value


def _table(header: list[str], rows: list[list[str]]) -> str:
    widths = [max(len(row[index]) for row in [header, *rows]) for index in range(len(header))]
    lines = ["  ".join(cell.ljust(width) for cell, width in zip(row, widths, strict=True))
             for row in [header, *rows]]  # fmt: skip
    lines.insert(1, "  ".join("-" * width for width in widths))
    return "\n".join(line.rstrip() for line in lines) + "\n"


def loop(arguments: argparse.Namespace) -> int:
    """Analyse the linearised closed loop of a design (optionally with other observer gains)."""
    epsilon = epsilon_from_args(arguments)
    design = load_design_from_args(arguments)
    k1 = _finite(arguments.k1, "--k1")
    k2 = _finite(arguments.k2, "--k2")
    delay = _finite(arguments.delay, "--delay", nonnegative=True) or 0.0
    if epsilon == "design":
        epsilon = mismatch_epsilon(design).tolist()
    try:
        analysis = analyze_loop(design, k1=k1, k2=k2, epsilon=epsilon, computation_delay=delay)
    except UsageError as error:
        message = str(error)
        if message.startswith("computation_delay:"):
            raise UsageError("--delay:" + message.removeprefix("computation_delay:")) from None
        raise
    if arguments.json:
        print_json(analysis.to_dict())
        return 0
    timing = (
        "continuous time"
        if analysis.sample_period is None
        else f"sampled at T = {analysis.sample_period:g} s"
    )
    if delay > 0.0:
        timing += f", computation delay {delay:g} s"
    if epsilon is not None:
        errors = ", ".join(f"{item.loop.epsilon:g}" for item in analysis.axes)
        timing += f", observer inertia error ε = [{errors}]"
    sys.stdout.write(
        f"loop analysis of design {design.name!r} ({timing}), broken at the torque input\n\n"
    )
    rows = [[label, unit, *cells] for label, unit, cells in analysis.table_rows()]
    sys.stdout.write(_table(["quantity", "unit", *AXES], rows))
    sys.stdout.write("\nclosed-loop poles (" + analysis.axes[0].pole_plane + "-plane):\n")
    for item in analysis.axes:
        poles = ", ".join(
            f"{pole.real:.6g}{pole.imag:+.6g}j" if abs(pole.imag) > 0 else f"{pole.real:.6g}"
            for pole in sorted(item.poles, key=lambda pole: (pole.real, pole.imag))
        )
        sys.stdout.write(f"  {item.axis}: {poles}\n")
    sys.stdout.write(f"\nlimiting factor: {analysis.limiting_text()}\n")
    sys.stdout.write(
        "gain margin as python-control's stability_margins gives it (below 1: the loop goes "
        "unstable when its gain is lowered by that factor); intervals are open, their ends "
        "put a pole on the stability boundary.\n"
    )
    for note in analysis.notes:
        sys.stdout.write(f"note: {note}\n")
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``loop``."""
    parser = subparsers.add_parser(
        "loop",
        help="margins and robustness of the whole closed loop",
        description="Gain, phase and delay margins, Ms and Mt (loop broken at the torque "
        "input), closed-loop poles, disturbance rejection, and the intervals of inertia-model "
        "error ε, motor lag and sample period with a stable loop, per axis; the factor with "
        "the least headroom is the design's limiting factor.",
    )
    add_design_argument(parser)
    parser.add_argument("--k1", type=float, metavar="K", help="override k1 on every axis, 1/s")
    parser.add_argument("--k2", type=float, metavar="K", help="override k2 on every axis, 1/s²")
    add_epsilon_arguments(parser)
    parser.add_argument(
        "--delay",
        type=float,
        metavar="SECONDS",
        help="computation delay from a tick to its torque, s (sampled designs only)",
    )
    add_json_flag(parser)
    parser.set_defaults(handler=loop)
