"""``pidob campaign``: run a Monte Carlo / gain-grid campaign and write its report."""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path
from typing import TextIO

from pidob_design.campaign import (
    EXECUTOR_NAMES,
    load_campaign,
    make_executor,
    plan_campaign,
    run_campaign,
)
from pidob_design.campaign.aggregate import CampaignResult
from pidob_design.campaign.executors import WORKER_TIMEOUT, check_scheduler_address
from pidob_design.campaign.report import write_campaign_report
from pidob_design.cli.common import add_json_flag, print_json
from pidob_design.cli.outputs import check_output, output_folder
from pidob_design.errors import UsageError

__all__ = ["ChunkProgress", "register"]


def _duration(seconds: float) -> str:
    seconds = max(0, round(seconds))
    if seconds < 60:
        return f"{seconds}s"
    minutes, seconds = divmod(seconds, 60)
    if minutes < 60:
        return f"{minutes}m{seconds:02d}s"
    hours, minutes = divmod(minutes, 60)
    return f"{hours}h{minutes:02d}m"


class ChunkProgress:
    """A progress bar over chunks on a stream (stderr): redrawn in place on a terminal,
    one line per tenth of the campaign otherwise.

    Parameters
    ----------
    stream : text stream
        Where the bar goes.
    width : int
        Bar width in characters.
    """

    def __init__(self, stream: TextIO = sys.stderr, width: int = 28) -> None:
        self.stream = stream
        self.width = width
        self.interactive = bool(getattr(stream, "isatty", lambda: False)())
        self.started = time.perf_counter()
        self.first_done: int | None = None
        self.last_tenth = -1
        self.done = 0
        self.total = 0

    def __call__(self, done: int, total: int) -> None:
        """Show ``done`` of ``total`` chunks."""
        if self.first_done is None:
            self.first_done = done
            self.started = time.perf_counter()
        self.done, self.total = done, total
        elapsed = time.perf_counter() - self.started
        fraction = done / total if total else 1.0
        filled = int(self.width * fraction)
        bar = "#" * filled + "-" * (self.width - filled)
        fresh = done - self.first_done
        remaining = ""
        if fresh > 0 and done < total:
            remaining = f"  ~{_duration(elapsed / fresh * (total - done))} left"
        line = f"[{bar}] {done}/{total} chunks  {_duration(elapsed)}{remaining}"
        if self.interactive:
            self.stream.write("\r" + line.ljust(72))
            if done == total:
                self.stream.write("\n")
        else:
            tenth = math.floor(10 * fraction)
            if tenth == self.last_tenth and done != total:
                return
            self.last_tenth = tenth
            self.stream.write(line + "\n")
        self.stream.flush()


def _scheduler_address(text: str) -> str:
    """argparse type of ``--scheduler``: ``[tcp://]HOST:PORT``."""
    try:
        return check_scheduler_address(text)
    except UsageError as error:
        raise argparse.ArgumentTypeError(str(error).removeprefix("--scheduler: ")) from None


def campaign(arguments: argparse.Namespace) -> int:
    """Run the campaign, store every chunk, aggregate, and write the report."""
    if arguments.workers is not None and arguments.workers < 1:
        raise UsageError(f"--workers: must be at least 1, got {arguments.workers}")
    spec = load_campaign(arguments.campaign, tuple(arguments.overrides))
    out = Path(arguments.out) if arguments.out else Path("reports") / "campaigns" / spec.slug
    check_output(out, "--out", folder=True)
    plan = plan_campaign(spec)
    name = arguments.executor or ("dask" if arguments.scheduler else "local")
    executor = make_executor(
        name,
        workers=arguments.workers,
        scheduler=arguments.scheduler,
        worker_timeout=arguments.worker_timeout,
    )
    progress = ChunkProgress(sys.stderr)
    print(
        f"campaign {spec.name}: {spec.cell_count} cells × {spec.random.samples} samples in "
        f"{len(plan.tasks)} chunks on {executor.name} ({executor.workers} worker"
        f"{'s' if executor.workers != 1 else ''}) → {out}",
        file=sys.stderr,
    )
    try:
        with executor:
            result = run_campaign(plan, out, executor, resume=arguments.resume, progress=progress)
    except KeyboardInterrupt:
        print(
            f"\n{progress.done} of {progress.total} chunks are stored in {out}; "
            "rerun with --resume to finish",
            file=sys.stderr,
        )
        raise
    report = None
    if not arguments.no_report:
        report = write_campaign_report(result, out / "report")
    if arguments.json:
        data = result.to_dict()
        data["out"] = str(out)
        data["report"] = None if report is None else [str(out / "report" / f) for f in report]
        print_json(data)
        return 0
    _print_summary(result, out, report)
    return 0


def _print_summary(result: CampaignResult, out: Path, report: tuple[str, ...] | None) -> None:
    statistics = result.statistics
    primary = result.primary
    best = result.best_cells()
    print(f"campaign {result.spec.name}: {result.pass_rate.size} cells, results in {out}")
    rate = statistics.throughput
    if rate is not None:
        print(
            f"ran {statistics.chunks_run} chunks ({statistics.chunks_reused} reused) in "
            f"{statistics.wall_time:.1f} s: {rate:.0f} closed-loop s per wall s"
        )
    else:
        print(f"all {statistics.chunks} chunks reused from the store")
    print(f"pass rate: {result.pass_rate.min():.1%} to {result.pass_rate.max():.1%} over the grid")
    _print_steps(result)
    print(f"best cells (pass rate, worst {primary.metric.title}):")
    for cell in best:
        values = ", ".join(f"{key}={value}" for key, value in result.cell_values(cell).items())
        worst = primary.worst[cell]
        print(f"  {cell:>5}  {values}: {result.pass_rate[cell]:.1%}, {worst:.4g}")
    print(f"replay the worst sample of the best cell ({best[0]}):")
    print(f"  {primary.worst_records[best[0]].replay}")
    ranked = primary.worst if primary.metric.lower_is_better else -primary.worst
    worst_cell = int(ranked.argmax())
    print(f"replay the worst sample of the grid (cell {worst_cell}):")
    print(f"  {primary.worst_records[worst_cell].replay}")
    if report is not None:
        print(f"report: {out / 'report' / 'index.html'}")


def _print_steps(result: CampaignResult) -> None:
    """The integration step of every cell: one line when they share it, else one per step."""
    groups = result.step_groups()
    if len(groups) == 1:
        print(f"integration step, every cell: {groups[0].describe()}")
        return
    print(f"integration steps ({len(groups)} distinct):")
    for group in groups:
        noun = "cell" if len(group.cells) == 1 else "cells"
        print(f"  {noun} {_cell_list(group.cells)}: {group.describe()}")


def _cell_list(cells: tuple[int, ...], shown: int = 12) -> str:
    """Cell indices as text, the first ``shown`` of them: "0, 2, 5 (+3 more)"."""
    text = ", ".join(str(cell) for cell in cells[:shown])
    return text + (f" (+{len(cells) - shown} more)" if len(cells) > shown else "")


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``campaign``."""
    parser = subparsers.add_parser(
        "campaign",
        help="run a Monte Carlo / gain-grid campaign",
        description=(
            "Run a campaign file: every grid cell × Monte Carlo sample, cut into chunks, on "
            "the local process, local cores or a dask.distributed cluster. Each chunk is "
            "stored as it completes; --resume finishes an interrupted run with identical "
            "results. Writes results.json and an HTML+PDF report."
        ),
    )
    parser.add_argument("campaign", metavar="CAMPAIGN.toml", help="campaign file")
    parser.add_argument(
        "--executor",
        choices=EXECUTOR_NAMES,
        help="where chunks run (default: local, in this process; dask with --scheduler)",
    )
    parser.add_argument(
        "--scheduler",
        type=_scheduler_address,
        metavar="ADDR",
        help="address of an existing dask scheduler, e.g. tcp://10.0.0.5:8786 (dask only)",
    )
    parser.add_argument(
        "--workers",
        type=int,
        metavar="N",
        help="worker processes for processes / a dask LocalCluster (default: all CPUs)",
    )
    parser.add_argument(
        "--resume", action="store_true", help="reuse the chunks already stored in --out"
    )
    parser.add_argument(
        "--out",
        type=output_folder,
        metavar="DIR",
        help="output folder (default: reports/campaigns/<name>)",
    )
    parser.add_argument(
        "--worker-timeout",
        type=float,
        default=WORKER_TIMEOUT,
        metavar="SECONDS",
        help="stop when the dask cluster has had no workers this long "
        f"(default {WORKER_TIMEOUT:g}; the stored chunks are kept for --resume)",
    )
    parser.add_argument(
        "--set",
        dest="overrides",
        metavar="KEY=VALUE",
        action="append",
        default=[],
        help="override a campaign entry, e.g. --set random.samples=20 (repeatable)",
    )
    parser.add_argument(
        "--no-report", action="store_true", help="store and aggregate only (no HTML/PDF)"
    )
    parser.add_argument("--debug", dest="sub_debug", action="store_true", help=argparse.SUPPRESS)
    add_json_flag(parser)
    parser.set_defaults(handler=campaign)
