"""``pidob campaign``: output, progress, one-line errors, and a killed run finished by --resume."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time

import pytest

from pidob_design.campaign.store import STORE_FORMAT
from pidob_design.cli import main
from tests.campaign_support import write_step_campaign, write_tiny_campaign
from tests.conftest import REPOSITORY, run_cli


def _without_statistics(data: dict) -> dict:
    data = dict(data)
    data.pop("statistics")
    data.pop("out", None)
    data.pop("report", None)
    return data


def test_json_run_with_progress_and_report(tmp_path):
    campaign = write_tiny_campaign(tmp_path, samples=2, chunk_size=1)
    out = tmp_path / "out"
    result = run_cli("campaign", str(campaign), "--out", str(out), "--json")
    assert result.returncode == 0, result.stderr
    data = json.loads(result.stdout)
    assert data["shape"] == [2, 2] and data["samples_per_cell"] == 2
    assert data["statistics"]["chunks_run"] == 8
    assert "[" in result.stderr and "8/8 chunks" in result.stderr
    assert {"index.html", "tiny.pdf", "results.json"} <= {
        p.name for p in (out / "report").iterdir()
    }
    assert json.loads((out / "results.json").read_text())["fingerprint"] == data["fingerprint"]


def test_text_summary_names_the_best_cells_and_replay(tmp_path, capsys):
    campaign = write_tiny_campaign(tmp_path, samples=2, chunk_size=2)
    status = main(["campaign", str(campaign), "--out", str(tmp_path / "o"), "--no-report"])
    assert status == 0
    out = capsys.readouterr().out
    assert "best cells" in out
    assert "pidob simulate paper --set simulation.duration=0.6" in out
    assert "--epsilon" in out and "--noise-seed" in out
    # the tiny campaign's cells share its explicit 2 ms step
    expected = "step 0.002 s (explicit: simulation.step given in the design)"
    assert f"integration step, every cell: {expected}" in out.splitlines()


@pytest.mark.parametrize(
    ("arguments", "expected"),
    [
        (
            ["--set", "random.samples=0"],
            "error: --set random.samples: random.samples: must be at least 1, got 0",
        ),
        (
            ["--executor", "local", "--scheduler", "tcp://127.0.0.1:1"],
            "error: --scheduler needs --executor dask",
        ),
        (["--workers", "0"], "error: --workers: must be at least 1, got 0"),
    ],
    ids=["bad-entry", "scheduler-without-dask", "workers"],
)
def test_bad_input_is_one_line_and_status_2(tmp_path, capsys, arguments, expected):
    campaign = write_tiny_campaign(tmp_path)
    assert main(["campaign", str(campaign), "--out", str(tmp_path / "o"), *arguments]) == 2
    error = capsys.readouterr().err.strip().splitlines()
    assert error[-1] == expected


def test_a_file_error_names_file_line_and_key(tmp_path, capsys):
    campaign = write_tiny_campaign(tmp_path)
    text = campaign.read_text().replace("seed = 11", "seed = -4")
    campaign.write_text(text)
    line = next(n for n, item in enumerate(text.splitlines(), 1) if item.startswith("seed = -4"))
    assert main(["campaign", str(campaign), "--out", str(tmp_path / "o")]) == 2
    message = capsys.readouterr().err.strip().splitlines()[-1]
    assert message == f"error: {campaign}:{line}: random.seed: must be at least 0, got -4"


def test_resume_refuses_another_campaigns_folder(tmp_path, capsys):
    campaign = write_tiny_campaign(tmp_path, samples=2, chunk_size=2)
    out = str(tmp_path / "o")
    assert main(["campaign", str(campaign), "--out", out, "--no-report", "--json"]) == 0
    capsys.readouterr()
    arguments = ["campaign", str(campaign), "--out", out, "--resume", "--set", "random.seed=3"]
    assert main(arguments) == 2
    assert "holds results of a different campaign" in capsys.readouterr().err


def test_text_summary_lists_the_cells_of_each_step(tmp_path, capsys):
    campaign = write_step_campaign(tmp_path)
    status = main(["campaign", str(campaign), "--out", str(tmp_path / "o"), "--no-report"])
    assert status == 0
    lines = capsys.readouterr().out.splitlines()
    at = lines.index("integration steps (3 distinct):")
    listed = lines[at + 1 : at + 4]
    # small-quad (250 Hz) at 1e-6 rad: the sample period; the explicit cells 2 and 3 share 1 ms
    assert listed[0].startswith("  cell 0: step 0.004 s (auto: estimated attitude error ")
    assert listed[0].endswith("sampling: the step divides the sample period 0.004 s (250 Hz))")
    assert listed[1].startswith("  cell 1: step 0.002 s (auto: ")
    assert listed[2] == "  cells 2, 3: step 0.001 s (explicit: simulation.step given in the design)"


def test_resume_of_an_older_store_format_is_one_line_and_status_2(tmp_path, capsys):
    campaign = write_tiny_campaign(tmp_path, samples=2, chunk_size=2)
    out = tmp_path / "o"
    assert main(["campaign", str(campaign), "--out", str(out), "--no-report", "--json"]) == 0
    capsys.readouterr()
    manifest = json.loads((out / "manifest.json").read_text())
    manifest["format"] = 1  # a folder written before chunks recorded their step
    (out / "manifest.json").write_text(json.dumps(manifest))
    chunks = sorted(path.read_bytes() for path in (out / "chunks").iterdir())
    assert main(["campaign", str(campaign), "--out", str(out), "--resume"]) == 2
    error = capsys.readouterr().err.strip().splitlines()
    assert error[-1] == (
        f"error: --resume: {out} was written in store format 1, this version writes format "
        f"{STORE_FORMAT} (its chunks record their integration step); run without --resume to "
        "start over"
    )
    assert json.loads((out / "manifest.json").read_text())["format"] == 1
    assert sorted(path.read_bytes() for path in (out / "chunks").iterdir()) == chunks


@pytest.mark.slow
def test_a_killed_run_finished_with_resume_gives_identical_results(tmp_path, capsys):
    campaign = write_tiny_campaign(tmp_path, samples=6, chunk_size=1)
    out = tmp_path / "killed"
    process = subprocess.Popen(
        [sys.executable, "-m", "pidob_design", "campaign", str(campaign), "--out", str(out)],
        cwd=REPOSITORY,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    deadline = time.monotonic() + 120
    chunks = out / "chunks"
    while time.monotonic() < deadline and process.poll() is None:
        if chunks.is_dir() and len(list(chunks.glob("chunk-*.parquet"))) >= 3:
            break
        time.sleep(0.02)
    process.send_signal(signal.SIGKILL)
    process.wait(timeout=30)
    stored = len(list(chunks.glob("chunk-*.parquet")))
    assert 3 <= stored < 24, "the run was not killed mid-campaign"

    assert (
        main(["campaign", str(campaign), "--out", str(out), "--resume", "--json", "--no-report"])
        == 0
    )
    resumed = json.loads(capsys.readouterr().out)
    assert resumed["statistics"]["chunks_reused"] >= stored - 1
    assert resumed["statistics"]["chunks_run"] + resumed["statistics"]["chunks_reused"] == 24

    fresh = tmp_path / "fresh"
    assert main(["campaign", str(campaign), "--out", str(fresh), "--json", "--no-report"]) == 0
    undisturbed = json.loads(capsys.readouterr().out)
    assert _without_statistics(resumed) == _without_statistics(undisturbed)
