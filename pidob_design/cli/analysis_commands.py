"""``pidob analyze``, ``pidob sweep`` and ``pidob design``: the observer's numerical core.

- ``analyze`` prints poles, bandwidths, ramp error, noise gain, ‖h‖₁, settling time and the
  separation ratio per axis (and a discrete check with ``--ts``).
- ``sweep`` evaluates a ρ sweep under one scaling law (JSON, CSV or a table).
- ``design`` turns a pair of specifications into the ``[observer]`` block of a design file.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
import unicodedata
from collections.abc import Sequence

import numpy as np

from pidob_design.cli.common import (
    add_design_argument,
    add_json_flag,
    load_design_from_args,
    print_json,
)
from pidob_design.cli.outputs import count, output_file
from pidob_design.design.limits import MAX_SWEEP_POINTS
from pidob_design.design.schema import AXES, SCALING_LAWS, Observer
from pidob_design.display import format_cell
from pidob_design.errors import UsageError
from pidob_design.lti.gain_design import SPECIFICATION_PAIRS, SpecificationError, design_gains
from pidob_design.lti.loop import LoopAnalysis
from pidob_design.lti.observer_analysis import analyze_observer
from pidob_design.lti.sweep import rho_values, sweep_design

__all__ = ["register"]

_SPECIFICATION_FLAGS = {
    "natural_frequency": "--wn",
    "bandwidth": "--bandwidth",
    "rejection_bandwidth": "--rejection-bandwidth",
    "noise_ceiling": "--noise-ceiling",
    "ramp_error_ceiling": "--ramp-ceiling",
    "separation_ratio": "--separation",
    "damping_ratio": "--zeta",
}
_SWEEP_ROWS = 21


def _width(text: str) -> int:
    """Display width: combining marks (the hat of d̂) take no column."""
    return sum(1 for character in text if not unicodedata.combining(character))


def _table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    """Left-aligned text columns separated by two spaces."""
    table = [header, *rows]
    widths = [max(_width(row[index]) for row in table) for index in range(len(header))]
    lines = [
        "  ".join(
            cell + " " * (width - _width(cell)) for cell, width in zip(row, widths, strict=True)
        )
        for row in table
    ]
    lines.insert(1, "  ".join("-" * width for width in widths))
    return "\n".join(line.rstrip() for line in lines) + "\n"


def _finite(value: float | None, flag: str, *, positive: bool = False) -> float | None:
    if value is None:
        return None
    if not math.isfinite(value) or (positive and value <= 0.0):
        kind = "a finite positive number" if positive else "a finite number"
        raise UsageError(f"{flag}: expected {kind}, got {value}")
    return value


def analyze(arguments: argparse.Namespace) -> int:
    """Analyse the observer of a design (optionally with overridden gains)."""
    design = load_design_from_args(arguments)
    k1 = _finite(arguments.k1, "--k1")
    k2 = _finite(arguments.k2, "--k2")
    sample_period = _finite(arguments.ts, "--ts", positive=True)
    intensity = _finite(arguments.noise_intensity, "--noise-intensity", positive=True)
    if k1 is not None or k2 is not None:
        observer = Observer(
            k1=(k1,) * 3 if k1 is not None else design.observer.k1,
            k2=(k2,) * 3 if k2 is not None else design.observer.k2,
        )
        design = dataclasses.replace(design, observer=observer)
    analysis = analyze_observer(design, sample_period=sample_period, noise_intensity=intensity)
    if arguments.json:
        print_json(analysis.to_dict())
        return 0
    title = f"observer analysis of design {design.name!r}"
    if analysis.sample_period is not None:
        title += f", Ts = {analysis.sample_period:g} s"
    sys.stdout.write(title + "\n\n")
    rows = [[label, unit, *cells] for label, unit, cells in analysis.table_rows()]
    sys.stdout.write(_table(["quantity", "unit", *AXES], rows))
    sys.stdout.write(
        f"\nnoise variance for white rate noise of intensity {analysis.noise_intensity:g} "
        "(rad/s)²·s; d̂ peaking per unit initial rate error ω(0) − ω̂(0).\n"
    )
    if not analysis.stable:
        sys.stdout.write("— : undefined because the axis is not asymptotically stable.\n")
    return 0


def _parse_range(text: str) -> tuple[float, float]:
    parts = text.split(":")
    try:
        if len(parts) != 2:
            raise ValueError
        return float(parts[0]), float(parts[1])
    except ValueError:
        raise UsageError(f"--rho: expected MIN:MAX, e.g. 0.1:100, got {text!r}") from None


def sweep(arguments: argparse.Namespace) -> int:
    """Sweep ρ under one scaling law for a design's axes."""
    design = load_design_from_args(arguments)
    minimum, maximum = _parse_range(arguments.rho)
    try:
        rho = rho_values(minimum, maximum, arguments.points, spacing=arguments.spacing)
    except UsageError as error:
        raise UsageError(f"--{error}") from None
    axes = AXES if arguments.axis == "all" else (arguments.axis,)
    result = sweep_design(design, arguments.law, rho, axes=axes)
    if arguments.csv:
        text = result.to_csv(arguments.csv)
        rows = text.count("\n") - 1
        print(f"wrote {arguments.csv} ({rows} rows, {len(result.axes)} axes)")
        return 0
    if arguments.json:
        print_json(result.to_dict())
        return 0
    shown = np.unique(np.linspace(0, rho.size - 1, min(rho.size, _SWEEP_ROWS)).round().astype(int))
    sys.stdout.write(f"ρ sweep of design {design.name!r} under the {arguments.law} law\n")
    for axis_sweep in result.axes:
        metrics = axis_sweep.metrics
        sys.stdout.write(
            f"\n{axis_sweep.axis}: k1⁰ = {axis_sweep.k1_base:g} 1/s, "
            f"k2⁰ = {axis_sweep.k2_base:g} 1/s²\n"
        )
        rows = []
        for index in shown:
            poles = tuple(complex(pole) for pole in metrics.poles[index])

            def cell(values: np.ndarray, index: int = index) -> str:
                value = float(values[index])
                return format_cell(value if math.isfinite(value) else None, 6, plain=True)

            rows.append(
                [cell(axis_sweep.rho), cell(metrics.k1), cell(metrics.k2),
                 format_cell(poles, 6, plain=True), cell(metrics.damping_ratio),
                 cell(metrics.bandwidth), cell(metrics.ramp_error),
                 cell(metrics.noise_peak_gain), cell(metrics.peak_gain_zeta_to_e),
                 cell(metrics.settling_time)]
            )  # fmt: skip
        header = ["ρ", "k1 1/s", "k2 1/s²", "poles rad/s", "ζ", "bandwidth rad/s",
                  "ramp error s", "noise peak 1/s", "‖h‖₁ s", "settling s"]  # fmt: skip
        sys.stdout.write(_table(header, rows))
        limits = axis_sweep.asymptotes

        def limit(value: float) -> str:
            return "unbounded" if math.isinf(value) else f"{value:.6g}"

        sys.stdout.write(
            f"ρ → ∞: slow pole → {limit(limits.slow_pole)} rad/s, bandwidth → "
            f"{limit(limits.bandwidth)} rad/s, ramp error → {limit(limits.ramp_error)} s, "
            f"‖h‖₁ → {limit(limits.peak_gain_zeta_to_e)} s\n"
        )
    if len(shown) < rho.size:
        sys.stdout.write(
            f"\n(showing {len(shown)} of {rho.size} points; --json or --csv FILE give all)\n"
        )
    return 0


def design(arguments: argparse.Namespace) -> int:
    """Design k1, k2 from a pair of specifications and print the ``[observer]`` block."""
    given = {
        name
        for name, flag in _SPECIFICATION_FLAGS.items()
        if getattr(arguments, flag.removeprefix("--").replace("-", "_")) is not None
    }
    if frozenset(given) not in SPECIFICATION_PAIRS:
        order = list(_SPECIFICATION_FLAGS)

        def flags(names: frozenset[str] | set[str]) -> list[str]:
            return [_SPECIFICATION_FLAGS[name] for name in sorted(names, key=order.index)]

        pairs = ", ".join("/".join(flags(pair)) for pair in SPECIFICATION_PAIRS)
        named = " ".join(flags(given)) or "none"
        flag = flags(given)[-1] if given else "--zeta"
        raise UsageError(f"{flag}: got {named}; give exactly one pair of: {pairs}")
    source = load_design_from_args(arguments)
    try:
        result = design_gains(
            natural_frequency=arguments.wn,
            damping_ratio=arguments.zeta,
            bandwidth=arguments.bandwidth,
            noise_ceiling=arguments.noise_ceiling,
            ramp_error_ceiling=arguments.ramp_ceiling,
            separation_ratio=arguments.separation,
            rejection_bandwidth=arguments.rejection_bandwidth,
            controller=source,
            noise_intensity=_finite(arguments.noise_intensity, "--noise-intensity", positive=True),
            sample_period=_finite(arguments.ts, "--ts", positive=True),
        )
    except SpecificationError as error:
        flag = _SPECIFICATION_FLAGS.get(error.argument, error.argument)
        raise UsageError(f"{flag}: {error.message}") from None
    if arguments.json:
        data = result.to_dict()
        data["controller_design"] = source.name
        print_json(data)
        return 0
    sys.stdout.write(result.to_toml())
    rows = [
        [label, unit, *cells]
        for label, unit, cells in result.achieved.table_rows()
        if label not in ("k1", "k2")
    ]
    sys.stdout.write(f"\nachieved (separation ratio against the controller of {source.name!r}):\n")
    sys.stdout.write(_table(["quantity", "unit", *AXES], rows))
    sys.stdout.write(
        f"\nnoise variance for white rate noise of intensity "
        f"{result.achieved.noise_intensity:g} (rad/s)²·s, as `pidob analyze` uses.\n"
    )
    for note in result.notes:
        sys.stdout.write(f"note: {note}\n")
    if result.loop is not None:
        _write_loop(result.loop, source.name)
    return 0


def _write_loop(analysis: LoopAnalysis, name: str) -> None:
    """The loop checks of the designed gains: the table of ``pidob loop`` and its verdicts."""
    timing = (
        "continuous time"
        if analysis.sample_period is None
        else f"sampled at T = {analysis.sample_period:g} s"
    )
    sys.stdout.write(
        f"\nloop checks on design {name!r} with these gains ({timing}, as `pidob loop`):\n"
    )
    rows = [[label, unit, *cells] for label, unit, cells in analysis.table_rows()]
    sys.stdout.write(_table(["quantity", "unit", *AXES], rows))
    verdict = "stable" if analysis.stable else "UNSTABLE"
    sys.stdout.write(f"closed loop: {verdict}; limiting factor: {analysis.limiting_text()}\n")
    for note in analysis.notes:
        sys.stdout.write(f"loop note: {note}\n")


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``analyze``, ``sweep`` and ``design``."""
    parser = subparsers.add_parser(
        "analyze",
        help="analyse the observer per axis",
        description="Poles, bandwidths, ramp error, noise gain, ‖h‖₁, settling time and "
        "separation ratio of the observer of each axis.",
    )
    add_design_argument(parser)
    parser.add_argument("--k1", type=float, metavar="K", help="override k1 on every axis, 1/s")
    parser.add_argument("--k2", type=float, metavar="K", help="override k2 on every axis, 1/s²")
    parser.add_argument(
        "--ts", type=float, metavar="SECONDS", help="sample period of the discrete check, s"
    )
    parser.add_argument(
        "--noise-intensity",
        type=float,
        metavar="W",
        help="white rate-noise intensity for the d̂ variance, (rad/s)²·s",
    )
    add_json_flag(parser)
    parser.set_defaults(handler=analyze)

    parser = subparsers.add_parser(
        "sweep",
        help="sweep the observer gains along a ρ-scaling law",
        description="Root locus and metrics along ρ under the linear (paper eq. 5), "
        "high-gain or bandwidth scaling law.",
    )
    add_design_argument(parser)
    parser.add_argument("--law", required=True, choices=SCALING_LAWS, help="scaling law")
    parser.add_argument(
        "--rho", default="0.1:100", metavar="MIN:MAX", help="range of ρ (default 0.1:100)"
    )
    parser.add_argument(
        "--points",
        type=count(MAX_SWEEP_POINTS, "points"),
        default=50,
        metavar="N",
        help=f"points (default 50, at most {MAX_SWEEP_POINTS:,})",
    )
    parser.add_argument(
        "--spacing", choices=("log", "linear"), default="log", help="ρ spacing (default log)"
    )
    parser.add_argument(
        "--axis", choices=(*AXES, "all"), default="all", help="axis to sweep (default all)"
    )
    output = parser.add_mutually_exclusive_group()
    output.add_argument("--json", action="store_true", help="print machine-readable JSON")
    output.add_argument(
        "--csv", type=output_file, metavar="FILE", help="write the sweep as CSV (atomically)"
    )
    parser.set_defaults(handler=sweep)

    parser = subparsers.add_parser(
        "design",
        help="design k1, k2 from two specifications",
        description="Design the observer gains from one pair: --wn/--zeta, --bandwidth/--zeta, "
        "--rejection-bandwidth/--zeta, --bandwidth/--noise-ceiling, --ramp-ceiling/--zeta or "
        "--separation/--zeta. Prints the [observer] block to paste into a design file, what "
        "the gains achieve (with the discrete check at --ts or DESIGN's sample rate) and the "
        "loop checks of DESIGN with them (as `pidob loop`).",
    )
    add_design_argument(parser)
    parser.add_argument("--wn", type=float, metavar="W", help="natural frequency ωn, rad/s")
    parser.add_argument("--zeta", type=float, metavar="Z", help="damping ratio ζ")
    parser.add_argument("--bandwidth", type=float, metavar="W", help="d→d̂ bandwidth, rad/s")
    parser.add_argument(
        "--rejection-bandwidth",
        type=float,
        metavar="W",
        help="disturbance-rejection bandwidth (|e/d| at −3 dB), rad/s",
    )
    parser.add_argument(
        "--ts",
        type=float,
        metavar="SECONDS",
        help="sample period of the discrete check and the loop checks, s (default: DESIGN's "
        "simulation.sample_rate, if any)",
    )
    parser.add_argument(
        "--noise-ceiling", type=float, metavar="G", help="largest noise peak gain k2/k1, 1/s"
    )
    parser.add_argument(
        "--ramp-ceiling", type=float, metavar="S", help="largest ramp error per unit slope, s"
    )
    parser.add_argument(
        "--separation",
        type=float,
        metavar="R",
        help="observer bandwidth over the backstepping bandwidth of DESIGN's controller",
    )
    parser.add_argument(
        "--noise-intensity",
        type=float,
        metavar="W",
        help="white rate-noise intensity for the d̂ variance, (rad/s)²·s (default: from "
        "DESIGN's gyro noise, as analyze)",
    )
    add_json_flag(parser)
    parser.set_defaults(handler=design)
