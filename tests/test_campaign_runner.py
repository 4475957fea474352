"""Campaign runs with the real engine: chunking and executor independence, resume, replay."""

from __future__ import annotations

import json
import shlex
from dataclasses import replace

import numpy as np
import pytest

from pidob_design.campaign import (
    ProcessExecutor,
    load_campaign,
    plan_campaign,
    run_campaign,
    runner,
)
from pidob_design.campaign.runner import run_chunk
from pidob_design.campaign.steps import STEP_FIELDS, step_record
from pidob_design.campaign.store import ChunkStore
from pidob_design.cli import main
from pidob_design.design import design_from_dict, load_design
from pidob_design.design.schema import AXES
from pidob_design.errors import UsageError
from pidob_design.sim.step_selection import clear_step_cache, resolve_step
from tests.campaign_support import write_step_campaign, write_tiny_campaign


def assert_same_columns(first: dict, second: dict) -> None:
    """Every column equal bit for bit (NaN where NaN)."""
    assert set(first) == set(second)
    for name in first:
        np.testing.assert_array_equal(first[name], second[name], err_msg=name)


@pytest.fixture(scope="module")
def campaign_file(tmp_path_factory):
    return write_tiny_campaign(tmp_path_factory.mktemp("campaign"), samples=5, chunk_size=2)


@pytest.fixture(scope="module")
def reference(campaign_file, tmp_path_factory):
    """The campaign run in-process, chunks of two samples."""
    return run_campaign(load_campaign(campaign_file), tmp_path_factory.mktemp("reference"))


def test_plan_cuts_every_cell_into_chunks(campaign_file):
    plan = plan_campaign(load_campaign(campaign_file))
    assert [(t.cell, t.start, t.stop) for t in plan.tasks[:3]] == [(0, 0, 2), (0, 2, 4), (0, 4, 5)]
    assert len(plan.tasks) == 4 * 3
    # 4 cells × 5 samples × 0.6 s
    assert plan.sample_seconds == pytest.approx(12.0, rel=1e-12)


def test_result_is_written_and_plausible(reference, tmp_path):
    assert reference.statistics.chunks_run == 12
    assert reference.columns["cell"].size == 20
    assert not reference.columns["diverged"].any()
    # 0 < pass rate < 1 somewhere, so the limit discriminates (tiny campaign's limit 0.355 rad)
    assert 0.0 < reference.pass_rate.mean() < 1.0


@pytest.mark.parametrize("chunk_size", [1, 3, 5], ids=["one", "three", "whole-cell"])
def test_results_do_not_depend_on_the_chunking(campaign_file, reference, tmp_path, chunk_size):
    spec = load_campaign(campaign_file, [f"random.chunk_size={chunk_size}"])
    result = run_campaign(spec, tmp_path)
    assert_same_columns(result.columns, reference.columns)
    np.testing.assert_array_equal(result.pass_rate, reference.pass_rate)


def test_noisy_runs_do_not_depend_on_the_chunking_either(campaign_file, reference, tmp_path):
    noisy = (
        'overrides=["simulation.duration=0.6", "simulation.transient=0.3", '
        '"simulation.step=0.002", "simulation.noise.gyro=0.02", "simulation.noise.attitude=0.002"]'
    )
    whole = run_campaign(
        load_campaign(campaign_file, [noisy, "random.chunk_size=5"]), tmp_path / "a"
    )
    single = run_campaign(
        load_campaign(campaign_file, [noisy, "random.chunk_size=1"]), tmp_path / "b"
    )
    assert_same_columns(whole.columns, single.columns)
    # the noise seeds reach the engine: the noisy runs differ from the noiseless reference
    assert not np.array_equal(whole.columns["rms_error.roll"], reference.columns["rms_error.roll"])


def test_processes_give_the_same_results_as_local(campaign_file, reference, tmp_path):
    with ProcessExecutor(2) as executor:
        result = run_campaign(load_campaign(campaign_file), tmp_path, executor)
    assert result.statistics.executor == "processes"
    assert_same_columns(result.columns, reference.columns)


class SimulatedInterruptError(Exception):
    """Stands in for Ctrl-C in the middle of a campaign."""


def test_resume_after_an_interruption_runs_only_the_rest(campaign_file, reference, tmp_path):
    spec = load_campaign(campaign_file)

    def stop_after_five(done, total):
        if done == 5:
            raise SimulatedInterruptError

    with pytest.raises(SimulatedInterruptError):
        run_campaign(spec, tmp_path, progress=stop_after_five)
    assert len(list((tmp_path / "chunks").glob("chunk-*.parquet"))) == 5
    seen = []
    result = run_campaign(spec, tmp_path, resume=True, progress=lambda d, t: seen.append(d))
    assert seen[0] == 5 and seen[-1] == 12
    assert result.statistics.chunks_reused == 5 and result.statistics.chunks_run == 7
    assert_same_columns(result.columns, reference.columns)
    stored = json.loads((tmp_path / "results.json").read_text())
    expected = reference.to_dict()
    for data in (stored, expected):
        data.pop("statistics")
    assert stored == expected


def test_resume_of_a_finished_campaign_runs_nothing(campaign_file, reference, tmp_path):
    spec = load_campaign(campaign_file)
    run_campaign(spec, tmp_path)
    again = run_campaign(spec, tmp_path, resume=True)
    assert again.statistics.chunks_run == 0 and again.statistics.throughput is None
    assert_same_columns(again.columns, reference.columns)


def test_replay_command_reproduces_the_worst_sample(reference, capsys):
    summary = reference.metrics[0]
    cell = int(np.argmax(summary.worst))
    record = summary.worst_records[cell]
    arguments = shlex.split(record.replay)
    assert arguments[:2] == ["pidob", "simulate"]
    assert main([*arguments[1:], "--no-baseline", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    late = max(data["axes"][axis]["max_error_after_transient"] for axis in AXES)
    assert late == summary.worst[cell]
    row = cell * reference.spec.random.samples + record.sample
    for name in AXES:
        # the single run sums the RMS over time in another order: equal to a few ulp
        np.testing.assert_allclose(
            data["axes"][name]["rms_error"],
            reference.columns[f"rms_error.{name}"][row],
            rtol=1e-14,
            atol=0,
        )


def test_replay_command_reproduces_a_dispersed_worst_sample(tmp_path, capsys):
    # three samples in chunks of two, so the last sample of each cell runs as a batch of one
    path = write_tiny_campaign(
        tmp_path,
        samples=3,
        chunk_size=2,
        extra_random="disturbance_scale = [0.5, 1.5]\ndisturbance_bias = [-0.2, 0.2]\n",
    )
    result = run_campaign(load_campaign(path), tmp_path / "run")
    summary = result.metrics[0]
    cell = int(np.argmax(summary.worst))
    record = summary.worst_records[cell]
    assert record.sample == 2  # this campaign's worst case is one of those one-sample chunks
    assert record.replay_exact
    arguments = shlex.split(record.replay)
    row = cell * result.spec.random.samples + record.sample
    for flag, label in (
        ("--disturbance-scale", "disturbance_scale"),
        ("--disturbance-bias", "disturbance_bias"),
    ):
        at = arguments.index(flag)
        written = [float(value) for value in arguments[at + 1 : at + 4]]
        stored = [result.columns[f"{label}.{axis}"][row] for axis in AXES]
        assert written == stored  # repr round-trips every float bit for bit
    assert main([*arguments[1:], "--no-baseline", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    late = max(data["axes"][axis]["max_error_after_transient"] for axis in AXES)
    np.testing.assert_allclose(late, summary.worst[cell], rtol=1e-12, atol=0)
    # a run alone sums its RMS like a run inside a chunk (sim.metrics): equal bit for bit
    np.testing.assert_array_equal(
        [data["axes"][axis]["rms_error"] for axis in AXES],
        [result.columns[f"rms_error.{axis}"][row] for axis in AXES],
    )


def test_independent_streams_differ_between_cells(campaign_file, reference, tmp_path):
    epsilon = reference.columns["epsilon.roll"].reshape(4, 5)
    assert all(np.array_equal(epsilon[0], row) for row in epsilon)
    spec = load_campaign(campaign_file, ['random.streams="independent"', "random.samples=2"])
    result = run_campaign(spec, tmp_path)
    independent = result.columns["epsilon.roll"].reshape(4, 2)
    assert len({tuple(row) for row in independent}) == 4


def test_disturbance_dispersion_reaches_the_engine(campaign_file):
    spec = load_campaign(
        campaign_file,
        ["random.disturbance_scale=[0.5, 1.5]", "random.disturbance_bias=[-0.2, 0.2]"],
    )
    plan = plan_campaign(spec)
    dispersed = run_chunk(plan.tasks[0])
    nominal = run_chunk(plan_campaign(load_campaign(campaign_file)).tasks[0])
    np.testing.assert_array_equal(dispersed["epsilon.roll"], nominal["epsilon.roll"])
    assert {"disturbance_scale.roll", "disturbance_bias.yaw"} <= set(dispersed)
    assert not np.array_equal(
        dispersed["max_estimation_error_after_te.roll"],
        nominal["max_estimation_error_after_te.roll"],
    )


def test_an_improvement_metric_runs_the_baseline(campaign_file, tmp_path):
    path = tmp_path / "improvement.toml"
    path.write_text(
        campaign_file.read_text()
        + '\n[[metrics]]\nname = "improvement"\naxis = "roll"\nlower = 1.0\n'
    )
    plan = plan_campaign(load_campaign(path))
    assert all(task.baseline for task in plan.tasks)
    columns = run_chunk(plan.tasks[0])
    # improvement = baseline late error / compensated late error (sim.metrics docstring)
    np.testing.assert_allclose(
        columns["improvement.roll"],
        columns["baseline_max_error_after_transient.roll"]
        / columns["max_error_after_transient.roll"],
        rtol=1e-15,
        atol=0,
    )


@pytest.fixture(scope="module")
def step_files(tmp_path_factory):
    """The 2 × 2 step campaign (auto at 1e-6 and 1e-8 rad, explicit 1 ms) over two designs."""
    folder = tmp_path_factory.mktemp("steps")
    return {
        name: write_step_campaign(folder, design=name, filename=f"{name}.toml")
        for name in ("small-quad", "paper")
    }


@pytest.mark.parametrize("design", ["small-quad", "paper"])
def test_each_cell_records_the_step_its_design_resolves(step_files, design):
    spec = load_campaign(step_files[design])
    plan = plan_campaign(spec)
    clear_step_cache()
    for cell, recorded in zip(plan.cells, plan.steps, strict=True):
        # reference: the cell's design loaded afresh from its overrides, its step searched anew
        fresh = resolve_step(load_design(spec.design_reference, cell.overrides))
        assert recorded == step_record(fresh)
        assert tuple(recorded) == STEP_FIELDS
    steps = [step["step"] for step in plan.steps]
    # cells (auto, 1e-6), (auto, 1e-8), (1 ms, 1e-6), (1 ms, 1e-8): a tighter tolerance, a
    # smaller automatic step; the explicit cells keep 1 ms
    assert steps[1] < steps[0] and steps[2:] == [0.001, 0.001]
    assert [step["source"] for step in plan.steps] == ["auto", "auto", "explicit", "explicit"]
    for task in plan.tasks:
        assert task.step == plan.steps[task.cell]
        assert task.metadata(plan.fingerprint)["step"] == plan.steps[task.cell]
        pinned = design_from_dict(task.design).simulation
        assert pinned.explicit_step == plan.steps[task.cell]["step"]


def test_the_small_quads_automatic_step_is_its_sample_period(step_files):
    first, second = plan_campaign(load_campaign(step_files["small-quad"])).steps[:2]
    # 250 Hz: the first candidate is the period T = 1/250 s, and at 1e-6 rad it is accepted
    assert first["step"] == 1.0 / 250.0
    assert first["limited_by"].startswith("sampling")
    assert 0.0 < first["estimated_error"] <= first["tolerance"] == 1e-6
    # at 1e-8 rad the period is too coarse and the accuracy sets the step, T/2^k
    assert second["limited_by"].startswith("accuracy")
    assert second["estimated_error"] <= second["tolerance"] == 1e-8
    ratio = first["step"] / second["step"]
    assert ratio >= 2.0 and ratio == 2.0 ** round(np.log2(ratio))


def test_a_chunk_runs_at_its_recorded_step(step_files):
    plan = plan_campaign(load_campaign(step_files["small-quad"]))
    task = plan.tasks[0]
    design = plan.cells[task.cell].design
    pinned = run_chunk(task)
    # the design with step = "auto" resolves the same step: the same runs, bit for bit
    assert_same_columns(pinned, run_chunk(replace(task, design=design.to_dict())))
    # and the step matters: at half the step the late error moves
    half = replace(design, simulation=replace(design.simulation, step=task.step["step"] / 2))
    halved = run_chunk(replace(task, design=half.to_dict()))
    name = "max_error_after_transient.roll"
    assert not np.array_equal(halved[name], pinned[name])


@pytest.fixture(scope="module")
def step_run(step_files, tmp_path_factory):
    folder = tmp_path_factory.mktemp("step-run")
    return run_campaign(load_campaign(step_files["small-quad"]), folder), folder


def test_chunks_and_results_record_each_cells_step(step_files, step_run):
    result, folder = step_run
    plan = plan_campaign(load_campaign(step_files["small-quad"]))
    assert result.steps == plan.steps
    store = ChunkStore(folder)
    for task in plan.tasks:
        metadata, _ = store.read_chunk(task.index)
        assert metadata["step"] == plan.steps[metadata["cell"]]
    stored = json.loads((folder / "results.json").read_text())
    assert [cell["step"] for cell in stored["cells"]] == list(plan.steps)


def test_resume_reruns_only_the_chunks_recorded_at_another_step(
    step_files, step_run, tmp_path, monkeypatch
):
    first, _ = step_run
    spec = load_campaign(step_files["small-quad"])
    run_campaign(spec, tmp_path)
    real = runner.resolve_step

    def changed_search(design):
        # a changed step search (same designs, so the same fingerprint) for the 1e-8 cell
        choice = real(design)
        tight = design.simulation.explicit_step is None and design.simulation.tolerance == 1e-8
        return replace(choice, step=choice.step / 2) if tight else choice

    monkeypatch.setattr(runner, "resolve_step", changed_search)
    again = run_campaign(spec, tmp_path, resume=True)
    assert again.fingerprint == first.fingerprint
    # cell 1 (auto, 1e-8) has chunks 2 and 3 of 8: only they run again
    assert again.statistics.chunks_run == 2 and again.statistics.chunks_reused == 6
    assert again.steps[1]["step"] == first.steps[1]["step"] / 2
    assert again.steps[:1] + again.steps[2:] == first.steps[:1] + first.steps[2:]
    rows = again.columns["cell"] == 1
    name = "max_error_after_transient.roll"
    assert not np.array_equal(again.columns[name][rows], first.columns[name][rows])
    np.testing.assert_array_equal(again.columns[name][~rows], first.columns[name][~rows])


def test_resume_refuses_a_changed_tolerance(step_files, tmp_path):
    run_campaign(load_campaign(step_files["small-quad"]), tmp_path / "out")
    # 1e-7 rad instead of 1e-8: the cell's design, so the fingerprint, and its step change
    changed = load_campaign(write_step_campaign(tmp_path, tolerances=(1e-6, 1e-7)))
    with pytest.raises(UsageError, match="holds results of a different campaign"):
        run_campaign(changed, tmp_path / "out", resume=True)


def test_a_replay_pins_the_step_the_cells_search_chose(step_run, capsys):
    """Reference: the campaign's own stored worst value, reproduced by running the replay
    command; a searched step goes in as an explicit ``simulation.step``, a given one does not."""
    result, _ = step_run
    summary = result.metrics[0]
    for cell, record in enumerate(summary.worst_records):
        arguments = shlex.split(record.replay)
        pinned = [item for item in arguments if item.startswith("simulation.step=")]
        step = result.steps[cell]
        if step["source"] == "auto":
            assert pinned == [f"simulation.step={step['step']!r}"]
        else:
            assert pinned == ["simulation.step=0.001"]  # the cell's own override, once
    cell = 1  # automatic step at 1e-8 rad, limited by accuracy
    record = summary.worst_records[cell]
    assert main([*shlex.split(record.replay)[1:], "--no-baseline", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["step_choice"]["step"] == result.steps[cell]["step"]
    late = max(data["axes"][axis]["max_error_after_transient"] for axis in AXES)
    assert late == summary.worst[cell]
