"""Campaign throughput: local vs processes (2) vs dask LocalCluster (2 workers), one campaign.

Throughput is closed-loop sample-seconds per wall-second: samples × simulated duration divided
by the wall time of the chunk runs (executor already started and warmed up; start-up is
printed separately; best of two runs). The baseline is the ``local`` executor: the ratios are
the speed-up of each parallel executor over it, its parallel efficiency (speed-up / workers)
and its overhead per chunk against a perfect split of the local time over 2 workers. All
three must give bit-identical results; the benchmark checks and prints that.

A second measurement times one chunk at several chunk sizes in-process, because the batched
engine's cost per chunk is mostly per time step (numpy call overhead) rather than per sample:
it shows how much throughput one worker gains from larger chunks.
"""

from __future__ import annotations

import logging
import os
import tempfile
import time
from pathlib import Path

import numpy as np

from pidob_design.campaign import (
    DaskExecutor,
    LocalExecutor,
    ProcessExecutor,
    load_campaign,
    plan_campaign,
    run_campaign,
)
from pidob_design.campaign.runner import run_chunk

CAMPAIGN = """\
name = "bench"
design = "paper"
overrides = [
    "simulation.duration={duration}", "simulation.transient={transient}", "simulation.step=0.002"
]

[[axes]]
key = "observer.k1"
values = [6.0, 10.0, 15.0, 22.0]

[[axes]]
key = "observer.k2"
values = [50.0, 100.0, 200.0, 400.0]

[random]
samples = {samples}
seed = 5
chunk_size = {chunk_size}

[[metrics]]
name = "max_error_after_transient"
requirement = "max_attitude_error"
"""

WORKERS = 2
REPEATS = 2


def _campaign(folder: Path, *, duration: float, samples: int, chunk_size: int) -> Path:
    path = folder / f"bench-{samples}-{chunk_size}-{duration:g}.toml"
    path.write_text(
        CAMPAIGN.format(
            duration=duration, transient=duration / 2, samples=samples, chunk_size=chunk_size
        )
    )
    return path


def _measure(executor, began: float, plan, warm_plan, folder: Path) -> tuple:
    """Warm the executor up (its workers import the package), then time the campaign.

    The campaign runs :data:`REPEATS` times and the shortest wall time counts (the machine
    may be shared; the minimum is the least disturbed run).
    """
    run_campaign(warm_plan, folder / f"warm-{executor.name}", executor)
    started = time.perf_counter() - began
    walls = []
    for repeat in range(REPEATS):
        result = run_campaign(plan, folder / f"{executor.name}-{repeat}", executor)
        walls.append(result.statistics.wall_time)
    return executor.name, executor.workers, started, min(walls), result.columns


def _chunk_sizes(folder: Path) -> None:
    print("   one chunk in-process, 2 s simulated per sample, by chunk size:")
    for samples in (10, 50, 200, 800):
        plan = plan_campaign(
            load_campaign(_campaign(folder, duration=2.0, samples=samples, chunk_size=samples))
        )
        run_chunk(plan.tasks[0])
        start = time.perf_counter()
        run_chunk(plan.tasks[0])
        wall = time.perf_counter() - start
        print(
            f"     {samples:4d} samples: {wall:6.3f} s per chunk, "
            f"{samples * 2.0 / wall:8.0f} sample-s/s"
        )


def main() -> None:
    """Time the same campaign on the three executors and print throughputs and ratios."""
    with tempfile.TemporaryDirectory(prefix="pidob-bench-campaign-") as name:
        folder = Path(name)
        spec = load_campaign(_campaign(folder, duration=3.0, samples=200, chunk_size=100))
        plan = plan_campaign(spec)
        warm_plan = plan_campaign(
            load_campaign(
                _campaign(folder, duration=0.4, samples=2, chunk_size=1), ["random.seed=6"]
            )
        )
        sample_seconds = plan.sample_seconds
        load = os.getloadavg()[0]
        print(f"   machine: {os.cpu_count()} CPUs, 1-minute load average {load:.2f} before the run")
        print(
            f"   campaign: {spec.cell_count} cells × {spec.random.samples} samples × "
            f"3 s = {sample_seconds:.0f} closed-loop s in {len(plan.tasks)} chunks of "
            f"{spec.random.chunk_size}"
        )
        rows = []
        began = time.perf_counter()
        rows.append(_measure(LocalExecutor(), began, plan, warm_plan, folder))
        began = time.perf_counter()
        with ProcessExecutor(WORKERS) as pool:
            rows.append(_measure(pool, began, plan, warm_plan, folder))
        logging.getLogger("distributed").setLevel(logging.ERROR)
        began = time.perf_counter()
        with DaskExecutor(workers=WORKERS) as cluster:
            rows.append(_measure(cluster, began, plan, warm_plan, folder))
        local_wall, reference = rows[0][3], rows[0][4]
        for executor, workers, started, wall, columns in rows:
            identical = all(
                np.array_equal(columns[key], reference[key], equal_nan=True) for key in reference
            )
            speedup = local_wall / wall
            overhead = (wall - local_wall / workers) / len(plan.tasks)
            print(
                f"   {executor:9s} ({workers} worker{'s' if workers > 1 else ' '}): "
                f"{sample_seconds / wall:6.0f} sample-s/s, wall {wall:6.2f} s "
                f"(start-up + warm-up {started:4.1f} s); ×{speedup:4.2f} vs local, "
                f"efficiency {speedup / workers:4.0%}, overhead {1e3 * overhead:6.1f} ms/chunk;"
                f" identical to local: {'yes' if identical else 'NO'}"
            )
        dask_wall = rows[2][3]
        print(
            f"   dask vs local at {WORKERS} workers: wall ratio dask/local = "
            f"{dask_wall / local_wall:.2f} (ideal {1 / WORKERS:.2f}); dask/processes = "
            f"{dask_wall / rows[1][3]:.2f}"
        )
        _chunk_sizes(folder)


if __name__ == "__main__":
    main()
