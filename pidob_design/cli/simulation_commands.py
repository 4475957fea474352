"""``pidob simulate`` and ``pidob montecarlo``: the time-domain verification engine."""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np

from pidob_design.atomic import atomic_directory, atomic_write_text
from pidob_design.cli.common import (
    add_design_argument,
    add_epsilon_arguments,
    add_json_flag,
    epsilon_from_args,
    load_design_from_args,
    print_json,
)
from pidob_design.cli.outputs import count, output_folder
from pidob_design.design.limits import MAX_SAMPLES, check_run_size
from pidob_design.design.requirements import METRIC_UNITS
from pidob_design.design.schema import AXES
from pidob_design.display import format_number
from pidob_design.errors import DesignError, UsageError
from pidob_design.serialisation import to_jsonable
from pidob_design.sim.controllers import COMPENSATIONS
from pidob_design.sim.disturbances import DisturbanceParameters
from pidob_design.sim.engine import simulate
from pidob_design.sim.metrics import METRIC_LABELS, SUMMARY_METRICS
from pidob_design.sim.montecarlo import MonteCarloResult, divergence_summary, run_montecarlo
from pidob_design.sim.step_selection import resolve_step

__all__ = ["register"]

_ROWS: tuple[str, ...] = (*SUMMARY_METRICS, "chattering_rate")
"""Per-axis metrics of the ``pidob simulate`` table (labels and units from the catalogues)."""


def _per_axis(values: list[float] | None, option: str, default: float) -> list[float]:
    if values is None:
        return [default] * 3
    if len(values) not in (1, 3):
        raise UsageError(f"{option}: expected 1 or 3 values, got {len(values)}")
    if not all(math.isfinite(value) for value in values):
        raise UsageError(f"{option}: each value must be finite, got {values}")
    return values * 3 if len(values) == 1 else values


def _disturbance(arguments: argparse.Namespace) -> DisturbanceParameters | None:
    """One sample's disturbance dispersion, d = scale ⊙ d_design + bias (None: nominal)."""
    if arguments.disturbance_scale is None and arguments.disturbance_bias is None:
        return None
    scale = _per_axis(arguments.disturbance_scale, "--disturbance-scale", 1.0)
    bias = _per_axis(arguments.disturbance_bias, "--disturbance-bias", 0.0)
    return DisturbanceParameters(scale=np.array([scale]), bias=np.array([bias]))


def _output_folder(value: str | None, option: str) -> Path | None:
    if value is None:
        return None
    folder = Path(value)
    if folder.exists() and not folder.is_dir():
        raise UsageError(f"{option}: {value} exists and is not a folder")
    return folder


def simulate_command(arguments: argparse.Namespace) -> int:
    """Simulate one run and print its metrics (text or JSON), optionally writing traces."""
    folder = _output_folder(arguments.out, "--out")
    if arguments.noise_seed is not None and arguments.noise_seed < 0:
        raise UsageError(f"--noise-seed: must be non-negative, got {arguments.noise_seed}")
    epsilon = epsilon_from_args(arguments)
    dispersion = _disturbance(arguments)
    design = load_design_from_args(arguments)
    result = simulate(
        design,
        arguments.controller,
        epsilon=epsilon,
        noise_seed=arguments.noise_seed,
        disturbance_parameters=dispersion,
        baseline=not arguments.no_baseline,
    )
    if folder is not None:
        with atomic_directory(folder) as staging:
            result.to_csv(staging)
    data = result.to_dict()
    if arguments.json:
        print_json(data)
        return 0
    print(
        f"{design.name}: controller {result.controller}, {result.kinematics} kinematics, "
        f"ε = [{', '.join(f'{value:g}' for value in result.epsilon)}]"
        + (f", {result.sample_rate:g} Hz" if result.sample_rate else ", continuous")
    )
    if result.step_choice is not None:
        print(result.step_choice.describe())
    if dispersion is not None:
        print(
            "disturbance d = scale ⊙ d + bias: scale "
            f"[{', '.join(f'{value:g}' for value in dispersion.scale[0])}], bias "
            f"[{', '.join(f'{value:g}' for value in dispersion.bias[0])}] rad/s²"
        )
    if result.diverged:
        print(
            f"DIVERGED at t = {result.diverged_at:.4g} s on {result.diverged_axis}: "
            f"{result.divergence_reason}; attitude then "
            f"[{', '.join(f'{value:.3g}' for value in result.attitude[-1])}] rad"
        )
    print(f"{'':36s}" + "".join(f"{axis:>12s}" for axis in AXES))
    for key in _ROWS:
        cells = "".join(
            f"{format_number(data['axes'][axis][key], plain=True):>12s}" for axis in AXES
        )
        print(f"{METRIC_LABELS[key] + ' [' + METRIC_UNITS[key] + ']':36s}{cells}")
    rotors = data["rotors"]
    if rotors["available"]:
        speeds = ", ".join(f"{value:.1f}" for value in rotors["peak_speed"])
        saturated = ", ".join(f"{value:.3f}" for value in rotors["time_saturated"])
        print(f"peak rotor speed [rad/s]: {speeds}; time saturated [s]: {saturated}")
    for note in result.notes:
        print(f"note: {note}")
    if folder is not None:
        print(f"wrote {folder / 'traces.csv'} and {folder / 'metrics.json'}")
    return 0


def _interval(values: list[float] | None, option: str) -> tuple[float, float] | None:
    if values is None:
        return None
    low, high = values
    if not (math.isfinite(low) and math.isfinite(high)) or low > high:
        raise UsageError(f"{option}: expected finite LOW ≤ HIGH, got {low:g} {high:g}")
    return low, high


def _write_montecarlo(result: MonteCarloResult, folder: Path) -> None:
    with atomic_directory(folder) as staging:
        text = json.dumps(to_jsonable(result.to_dict()), indent=2, allow_nan=False)
        atomic_write_text(staging / "montecarlo.json", text + "\n")
        header = ["sample", "noise_seed", "diverged", "diverged_at", "divergence_cause"]
        header += [f"epsilon_{axis}" for axis in AXES]
        header += [f"max_error_after_transient_{axis}" for axis in AXES]
        header += [f"settling_time_{axis}" for axis in AXES]
        lines = [",".join(header)]
        late = np.asarray(result.metrics.max_error_after_transient)
        settling = np.asarray(result.metrics.settling_time)
        for index in range(result.samples.count):
            row = [
                str(index),
                str(int(result.samples.noise_seeds[index])),
                str(int(result.diverged[index])),
                f"{result.diverged_at[index]:.6g}",
                result.divergence_cause[index] or "",
            ]
            row += [f"{value:.12g}" for value in result.samples.epsilon[index]]
            row += [f"{value:.12g}" for value in late[index]]
            row += [f"{value:.12g}" for value in settling[index]]
            lines.append(",".join(row))
        atomic_write_text(staging / "samples.csv", "\n".join(lines) + "\n")
        names = ["time"] + [
            f"attitude_{axis}_p{value:g}" for value in result.percentiles for axis in AXES
        ]
        rows = [",".join(names)]
        envelope = result.attitude_envelope
        for point, t in enumerate(result.time):
            values = [f"{t:.12g}"] + [
                f"{envelope[level, point, axis]:.12g}"
                for level in range(len(result.percentiles))
                for axis in range(3)
            ]
            rows.append(",".join(values))
        atomic_write_text(staging / "envelope.csv", "\n".join(rows) + "\n")


_LISTED_DIVERGENCES = 10
"""Diverged samples listed one per line in the text output (all of them are in --json)."""


def _print_divergence(data: dict) -> None:
    """The divergence count, its causes and the first diverged samples, one line each."""
    count = data["diverged_count"]
    if count == 0:
        print(divergence_summary(data))
        return
    print(
        f"{divergence_summary(data)}; statistics below are over the "
        f"{data['survivor_count']} survivors"
    )
    for entry in data["divergence"][:_LISTED_DIVERGENCES]:
        print(f"  sample {entry['sample']} at t = {entry['at']:.4g} s: {entry['reason']}")
    if count > _LISTED_DIVERGENCES:
        print(f"  … and {count - _LISTED_DIVERGENCES} more (all are listed by --json)")


def montecarlo_command(arguments: argparse.Namespace) -> int:
    """Run the Monte Carlo campaign and print its summary (text or JSON)."""
    folder = _output_folder(arguments.out, "--out")
    if arguments.samples is not None and arguments.samples < 1:
        raise UsageError(f"--samples: must be at least 1, got {arguments.samples}")
    if arguments.seed is not None and arguments.seed < 0:
        raise UsageError(f"--seed: must be non-negative, got {arguments.seed}")
    if arguments.envelope and arguments.epsilon_interval is not None:
        raise UsageError("--envelope: give either --envelope or --epsilon-interval, not both")
    interval = _interval(arguments.epsilon_interval, "--epsilon-interval")
    if interval is not None and interval[0] <= -1.0:
        raise UsageError("--epsilon-interval: ε ≤ −1 makes the observer inertia non-positive")
    scale = _interval(arguments.disturbance_scale, "--disturbance-scale")
    bias = _interval(arguments.disturbance_bias, "--disturbance-bias")
    design = load_design_from_args(arguments)
    if arguments.samples is not None:
        simulation = design.simulation
        automatic = simulation.explicit_step is None
        try:
            # the largest step first: a count no step can serve is refused before the search
            check_run_size(simulation.duration, simulation.largest_step, simulation.sample_rate,
                           arguments.samples, automatic=automatic)  # fmt: skip
            if automatic:
                step = resolve_step(design).step
                check_run_size(simulation.duration, step, simulation.sample_rate,
                               arguments.samples)  # fmt: skip
        except DesignError as error:
            if error.key != "montecarlo.samples":
                raise
            raise UsageError(f"--samples: {error.message}") from None
    if arguments.envelope:
        interval = design.mismatch.envelope_interval
    result = run_montecarlo(
        design,
        arguments.samples,
        arguments.seed,
        controller=arguments.controller,
        epsilon_interval=interval,
        disturbance_scale=scale,
        disturbance_bias=bias,
        progress=not arguments.json and not arguments.no_progress,
    )
    if folder is not None:
        _write_montecarlo(result, folder)
    data = result.to_dict()
    if arguments.json:
        print_json(data)
        return 0
    low, high = result.samples.epsilon_interval
    print(
        f"{design.name}: {result.samples.count} samples, seed {result.samples.seed}, "
        f"ε ~ U({low:g}, {high:g}), controller {result.controller}, "
        f"{result.elapsed:.2f} s"
    )
    if result.step_choice is not None:
        print(result.step_choice.describe())
    _print_divergence(data)
    labels = [f"p{value:g}" for value in result.percentiles]
    title = (
        f"max |error| after transient [rad], {data['survivor_count']} survivors "
        f"({data['diverged_count']} diverged)"
    )
    print(title)
    print(f"{'':36s}" + "".join(f"{lab:>11s}" for lab in labels))
    for axis in AXES:
        cells = "".join(
            f"{format_number(value, plain=True):>11s}"
            for value in data["axes"][axis]["max_error_after_transient"].values()
        )
        print(f"  {axis:34s}{cells}")
    if result.worst is not None:
        worst = result.worst
        print(
            f"worst: sample {worst.sample} (noise seed {worst.noise_seed}), {worst.axis} "
            f"{worst.max_error_after_transient:.4g} rad, "
            f"ε = [{', '.join(f'{value:.4f}' for value in worst.epsilon)}]"
        )
    for note in result.notes:
        print(f"note: {note}")
    if folder is not None:
        print(f"wrote {folder}/montecarlo.json, samples.csv, envelope.csv")
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``simulate`` and ``montecarlo``."""
    parser = subparsers.add_parser(
        "simulate",
        help="simulate the nonlinear closed loop",
        description="Simulate one closed-loop run (paper eqs. 1, 3, 11–13) and report metrics.",
    )
    add_design_argument(parser)
    parser.add_argument(
        "--controller",
        choices=COMPENSATIONS,
        default="composite",
        help="composite (observer), none (baseline) or ideal (knows d); default composite",
    )
    add_epsilon_arguments(parser)
    parser.add_argument(
        "--noise-seed", type=int, help="sensor-noise seed (default simulation.seed)"
    )
    parser.add_argument(
        "--disturbance-scale",
        type=float,
        nargs="+",
        metavar="S",
        help="disturbance scale per axis (1 or 3 values, dimensionless; default 1): "
        "d = scale ⊙ d + bias, as one Monte Carlo or campaign sample",
    )
    parser.add_argument(
        "--disturbance-bias",
        type=float,
        nargs="+",
        metavar="B",
        help="disturbance bias per axis (1 or 3 values) in rad/s² (default 0)",
    )
    parser.add_argument(
        "--no-baseline", action="store_true", help="skip the no-compensation comparison run"
    )
    parser.add_argument(
        "--out", type=output_folder, metavar="DIR", help="write traces.csv and metrics.json here"
    )
    add_json_flag(parser)
    parser.set_defaults(handler=simulate_command)

    parser = subparsers.add_parser(
        "montecarlo",
        help="Monte Carlo over mismatch, disturbance and noise",
        description="Run N closed-loop samples in one batched integration and summarise them.",
    )
    add_design_argument(parser)
    parser.add_argument(
        "--samples",
        type=count(MAX_SAMPLES, "samples"),
        metavar="N",
        help=f"default montecarlo.samples (at most {MAX_SAMPLES:,})",
    )
    parser.add_argument("--seed", type=int, metavar="S", help="default montecarlo.seed")
    parser.add_argument("--controller", choices=COMPENSATIONS, default="composite")
    parser.add_argument(
        "--epsilon-interval",
        type=float,
        nargs=2,
        metavar=("LOW", "HIGH"),
        help="range of ε (default mismatch.interval)",
    )
    parser.add_argument(
        "--envelope", action="store_true", help="draw ε from mismatch.envelope_interval"
    )
    parser.add_argument(
        "--disturbance-scale",
        type=float,
        nargs=2,
        metavar=("LOW", "HIGH"),
        help="range of the per-axis disturbance scale (default 1 1)",
    )
    parser.add_argument(
        "--disturbance-bias",
        type=float,
        nargs=2,
        metavar=("LOW", "HIGH"),
        help="range of the per-axis disturbance bias in rad/s² (default 0 0)",
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument(
        "--out",
        type=output_folder,
        metavar="DIR",
        help="write montecarlo.json, samples.csv, envelope.csv here",
    )
    add_json_flag(parser)
    parser.set_defaults(handler=montecarlo_command)
