"""Executors: local, processes and dask.distributed (LocalCluster, an address, a killed worker)."""

from __future__ import annotations

import importlib
import json
import logging
import operator
import os
import signal

import numpy as np
import pytest

from pidob_design.campaign import (
    DaskExecutor,
    LocalExecutor,
    ProcessExecutor,
    load_campaign,
    make_executor,
    run_campaign,
)
from pidob_design.campaign.executors import in_flight
from pidob_design.cli import main
from pidob_design.errors import UsageError
from tests.campaign_support import write_tiny_campaign


@pytest.mark.parametrize(
    ("name", "options", "message"),
    [
        ("threads", {}, "expected one of local, processes, dask"),
        ("local", {"scheduler": "tcp://127.0.0.1:1"}, "--scheduler needs --executor dask"),
        ("processes", {"workers": 0}, "--workers: must be at least 1"),
    ],
    ids=["unknown", "scheduler-without-dask", "no-workers"],
)
def test_bad_executor_arguments_are_usage_errors(name, options, message):
    with pytest.raises(UsageError, match=message):
        make_executor(name, **options)


def test_local_runs_in_order_and_processes_return_every_result():
    # more tasks than the in-flight window (8 for 2 workers), so the pool is refilled
    tasks = list(range(-20, 30))
    assert in_flight(2) == 8 and in_flight(16) == 64
    with LocalExecutor() as local:
        assert list(local.run(operator.neg, tasks)) == [(t, -t) for t in tasks]
    with ProcessExecutor(2) as pool:
        assert pool.workers == 2
        assert sorted(pool.run(operator.neg, tasks)) == [(t, -t) for t in tasks]


@pytest.fixture(scope="module")
def campaign_file(tmp_path_factory):
    return write_tiny_campaign(tmp_path_factory.mktemp("dask"), samples=4, chunk_size=1)


@pytest.fixture(scope="module")
def reference(campaign_file, tmp_path_factory):
    return run_campaign(load_campaign(campaign_file), tmp_path_factory.mktemp("local"))


@pytest.fixture(scope="module")
def cluster():
    """A LocalCluster of two single-threaded worker processes (it tolerates lost workers)."""
    dask = importlib.import_module("dask")
    distributed = importlib.import_module("distributed")
    with dask.config.set({"distributed.scheduler.allowed-failures": 6}):
        local = distributed.LocalCluster(
            n_workers=2,
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
            silence_logs=logging.ERROR,
        )
    yield local
    local.close()


def _assert_same(result, reference):
    assert set(result.columns) == set(reference.columns)
    for name, values in reference.columns.items():
        np.testing.assert_array_equal(result.columns[name], values, err_msg=name)


@pytest.mark.slow
def test_dask_gives_the_same_results_as_local(cluster, campaign_file, reference, tmp_path):
    distributed = importlib.import_module("distributed")
    with distributed.Client(cluster) as client, DaskExecutor(client=client) as executor:
        assert executor.workers == 2
        result = run_campaign(load_campaign(campaign_file), tmp_path, executor)
    assert result.statistics.executor == "dask"
    _assert_same(result, reference)


@pytest.mark.slow
def test_a_worker_killed_mid_campaign_changes_nothing(cluster, tmp_path_factory, tmp_path):
    # chunks long enough (60,000 steps each) that a worker is still busy when one completes
    campaign_file = write_tiny_campaign(
        tmp_path_factory.mktemp("slow"), samples=4, chunk_size=1, step=1e-5
    )
    reference = run_campaign(load_campaign(campaign_file), tmp_path_factory.mktemp("reference"))
    distributed = importlib.import_module("distributed")
    killed: dict[str, int] = {}
    with distributed.Client(cluster) as client, DaskExecutor(client=client) as executor:
        pids = client.run(os.getpid)

        def kill_a_busy_worker(done: int, total: int) -> None:
            if killed or done < 1:
                return
            busy = [address for address, keys in client.processing().items() if keys]
            if not busy:
                return
            killed["pid"], killed["done"] = pids[busy[0]], done
            os.kill(pids[busy[0]], signal.SIGKILL)

        result = run_campaign(
            load_campaign(campaign_file), tmp_path, executor, progress=kill_a_busy_worker
        )
        assert killed, "no worker was busy when a chunk completed"
        assert killed["done"] < result.statistics.chunks
        assert killed["pid"] not in client.run(os.getpid).values()
    _assert_same(result, reference)


@pytest.mark.slow
def test_cli_runs_on_an_existing_scheduler(cluster, campaign_file, reference, tmp_path, capsys):
    status = main(
        [
            "campaign",
            str(campaign_file),
            "--scheduler",
            cluster.scheduler_address,
            "--out",
            str(tmp_path),
            "--no-report",
            "--json",
        ]
    )
    assert status == 0
    data = json.loads(capsys.readouterr().out)
    assert data["statistics"]["executor"] == "dask"
    expected = reference.to_dict()
    assert data["metrics"] == expected["metrics"]
    assert [cell["pass_rate"] for cell in data["cells"]] == reference.pass_rate.tolist()


@pytest.mark.slow
def test_an_unreachable_scheduler_is_a_usage_error():
    importlib.import_module("distributed")
    with pytest.raises(UsageError, match="cannot connect"):
        DaskExecutor("tcp://127.0.0.1:9", connect_timeout="1s")
