"""Campaigns that are interrupted, oversized or left without workers: old results stay whole,
planning never hangs, workers die with their client, and a cluster without workers stops."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from pidob_design.campaign import load_campaign, run_campaign
from pidob_design.campaign.executors import DaskExecutor, check_scheduler_address
from pidob_design.design.limits import (
    MAX_CAMPAIGN_CELLS,
    MAX_CAMPAIGN_CHUNKS,
    MAX_CAMPAIGN_SAMPLES,
)
from pidob_design.errors import DesignError, UsageError
from tests.campaign_support import write_tiny_campaign


class StopError(Exception):
    """Stands for a kill in the middle of a campaign."""


def _stop_after(count: int):
    def progress(done: int, total: int) -> None:
        if done == count:
            raise StopError

    return progress


def _chunks(folder: Path) -> int:
    return len(list((folder / "chunks").glob("chunk-*.parquet")))


@pytest.fixture(scope="module")
def campaign_file(tmp_path_factory):
    return write_tiny_campaign(tmp_path_factory.mktemp("campaign"), samples=5, chunk_size=2)


def test_interrupted_rerun_leaves_old_results_whole_then_resumes(campaign_file, tmp_path):
    out = tmp_path / "out"
    first = run_campaign(load_campaign(campaign_file), out)
    old_results = (out / "results.json").read_text()
    assert _chunks(out) == 12
    changed = load_campaign(campaign_file, ("random.seed=12",))
    with pytest.raises(StopError):
        run_campaign(changed, out, progress=_stop_after(3))
    # The previous campaign is untouched: every chunk and the results that describe them.
    assert (out / "results.json").read_text() == old_results
    assert _chunks(out) == 12
    rerun = tmp_path / ".out.rerun"
    assert _chunks(rerun) == 3
    resumed = run_campaign(changed, out, resume=True)
    assert resumed.statistics.chunks_reused == 3 and resumed.statistics.chunks_run == 9
    assert sorted(path.name for path in tmp_path.iterdir()) == ["out"]
    stored = json.loads((out / "results.json").read_text())
    assert stored["fingerprint"] == resumed.fingerprint != first.fingerprint
    fresh = run_campaign(changed, tmp_path / "fresh")
    for name in fresh.columns:
        np.testing.assert_array_equal(resumed.columns[name], fresh.columns[name], err_msg=name)


def test_finished_rerun_replaces_the_folder_at_the_end(campaign_file, tmp_path):
    out = tmp_path / "out"
    spec = load_campaign(campaign_file)
    run_campaign(spec, out)
    (out / "notes.txt").write_text("from the previous run\n")
    again = run_campaign(spec, out)
    assert again.statistics.chunks_run == 12
    assert not (out / "notes.txt").exists() and _chunks(out) == 12
    assert sorted(path.name for path in tmp_path.iterdir()) == ["out"]


def test_resume_of_a_different_campaign_is_refused(campaign_file, tmp_path):
    out = tmp_path / "out"
    run_campaign(load_campaign(campaign_file), out)
    with pytest.raises(UsageError, match="different campaign"):
        run_campaign(load_campaign(campaign_file, ("random.seed=99",)), out, resume=True)
    assert _chunks(out) == 12


SIZE_CASES = [
    ("samples-1e12", ["random.samples=1000000000000"], "random.samples", "100,000,000"),
    ("samples-float-1e12", ["random.samples=1e12"], "random.samples", "expected an integer"),
    (
        "cells-times-samples",
        [f"random.samples={MAX_CAMPAIGN_SAMPLES // 2}"],
        "random.samples",
        "closed-loop runs",
    ),
    (
        "chunks",
        [f"random.samples={MAX_CAMPAIGN_CHUNKS}", "random.chunk_size=1"],
        "random.chunk_size",
        "use larger chunks",
    ),
    ("seed-2-to-the-128", [f"random.seed={2**128}"], "random.seed", "2^128 − 1"),
]


@pytest.mark.parametrize(
    ("overrides", "key", "fragment"),
    [case[1:] for case in SIZE_CASES],
    ids=[case[0] for case in SIZE_CASES],
)
def test_oversized_campaign_refused_before_planning(campaign_file, overrides, key, fragment):
    with pytest.raises(DesignError) as caught:
        load_campaign(campaign_file, tuple(overrides))
    assert caught.value.key == key
    assert fragment in str(caught.value)


def test_generated_axis_over_the_cell_limit(tmp_path):
    path = write_tiny_campaign(tmp_path)
    text = path.read_text().replace(
        "values = [8.0, 12.0]", f"start = 1.0\nstop = 20.0\ncount = {MAX_CAMPAIGN_CELLS + 1}"
    )
    path.write_text(text)
    with pytest.raises(DesignError) as caught:
        load_campaign(path)
    assert caught.value.key == "axes[0].count" and caught.value.line == 10


ADDRESSES = [
    ("tcp", "tcp://10.0.0.5:8786", True),
    ("bare-host-port", "scheduler.local:8786", True),
    ("tls", "tls://[::1]:8786", True),
    ("no-port", "notanaddress", False),
    ("port-zero", "tcp://h:0", False),
    ("port-too-large", "tcp://h:70000", False),
    ("spaces", "tcp://h h:1", False),
    ("path", "tcp://h:1/x", False),
]


@pytest.mark.parametrize(
    ("address", "valid"),
    [case[1:] for case in ADDRESSES],
    ids=[case[0] for case in ADDRESSES],
)
def test_scheduler_address(address, valid):
    if valid:
        assert check_scheduler_address(address) == address
    else:
        with pytest.raises(UsageError, match="--scheduler"):
            check_scheduler_address(address)


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (FileNotFoundError, ProcessLookupError):
        return False
    return state not in ("Z", "X")


_CLIENT = """
import os, sys, time
from pidob_design.campaign.executors import ProcessExecutor

if __name__ == "__main__":
    executor = ProcessExecutor(2)
    futures = [executor._pool.submit(time.sleep, 600) for _ in range(2)]
    while len(executor._pool._processes) < 2:
        time.sleep(0.05)
    print(" ".join(str(pid) for pid in executor._pool._processes), flush=True)
    time.sleep(600)
"""


@pytest.mark.slow
def test_process_workers_die_with_a_killed_client(tmp_path):
    script = tmp_path / "client.py"
    script.write_text(_CLIENT)
    client = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE, text=True)
    assert client.stdout is not None
    workers = [int(word) for word in client.stdout.readline().split()]
    assert len(workers) == 2 and all(_alive(pid) for pid in workers)
    client.send_signal(signal.SIGKILL)
    client.wait()
    deadline = time.monotonic() + 60
    while any(_alive(pid) for pid in workers) and time.monotonic() < deadline:
        time.sleep(0.1)
    survivors = [pid for pid in workers if _alive(pid)]
    for pid in survivors:
        os.kill(pid, signal.SIGKILL)
    assert survivors == []


@pytest.mark.slow
def test_cluster_without_workers_stops_with_one_line():
    distributed = pytest.importorskip("distributed")
    with (
        distributed.LocalCluster(n_workers=0, processes=False, dashboard_address=None) as cluster,
        distributed.Client(cluster) as client,
    ):
        executor = DaskExecutor(client=client, worker_timeout=0.5)
        with pytest.raises(UsageError) as caught:
            list(executor.run(abs, [-1, -2, -3]))
    message = str(caught.value)
    assert "no workers for 0.5 s" in message and "--resume" in message and "\n" not in message


def test_worker_timeout_must_be_positive():
    pytest.importorskip("distributed")
    with pytest.raises(UsageError, match="--worker-timeout"):
        DaskExecutor(client=object(), worker_timeout=0.0)
