"""``pidob report`` and ``pidob compare``: errors, progress, atomic writes, the comparison.

The runs use the paper design shortened (1.5 s, 6 Monte Carlo samples) so that the command
line is exercised end to end in seconds; the full report is checked in test_report_builder.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pypdf
import pytest

from pidob_design.cli import main
from pidob_design.report.builder import write_folder
from tests.conftest import REPOSITORY

SMALL = [
    "--set",
    "simulation.duration=1.5",
    "--set",
    "simulation.transient=1.0",
    "--set",
    "montecarlo.samples=6",
]


def _run(capsys: pytest.CaptureFixture[str], *arguments: str) -> tuple[int, str, str]:
    code = main(list(arguments))
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def test_missing_design_is_one_line_error_and_nothing_is_written(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "out"
    code, stdout, stderr = _run(capsys, "report", "paper", "no-such.toml", "--out", str(out))
    assert code == 2
    assert stderr.strip().splitlines() == ["error: no-such.toml: no such design file"]
    assert stdout == ""
    assert not out.exists()  # the valid first design was not written either


def test_bad_override_names_the_key(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, _, stderr = _run(
        capsys, "report", "paper", "--set", "observer.k1=[1, 2]", "--out", str(tmp_path)
    )
    assert code == 2
    assert stderr.startswith("error: ") and "observer.k1" in stderr
    assert list(tmp_path.iterdir()) == []


def test_two_designs_with_one_folder_are_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    code, _, stderr = _run(capsys, "report", "paper", "paper", "--out", str(tmp_path))
    assert code == 2
    assert "same folder 'paper'" in stderr
    assert list(tmp_path.iterdir()) == []


def test_jobs_must_be_positive(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exit_info:
        main(["report", "paper", "--jobs", "0"])
    assert exit_info.value.code == 2
    assert "--jobs" in capsys.readouterr().err


def test_failed_write_keeps_the_previous_folder(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    folder = tmp_path / "design"
    write_folder(folder, {"index.html": b"old", "results.json": b"{}"})
    real = Path.write_bytes
    calls = []

    def failing(self: Path, data: bytes) -> int:
        calls.append(self.name)
        if len(calls) == 2:
            raise OSError("disk full")
        return real(self, data)

    monkeypatch.setattr(Path, "write_bytes", failing)
    with pytest.raises(OSError, match="disk full"):
        write_folder(folder, {"index.html": b"new", "results.json": b"{1}"})
    monkeypatch.undo()
    assert (folder / "index.html").read_bytes() == b"old"
    assert sorted(path.name for path in tmp_path.iterdir()) == ["design"]  # no staging left


@pytest.mark.slow
def test_interrupted_report_leaves_the_previous_one_intact(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "reports"
    code, stdout, stderr = _run(
        capsys, "report", "paper", *SMALL, "--out", str(out), "--no-pdf", "--json"
    )
    assert code == 0
    written = json.loads(stdout)
    assert [item["name"] for item in written] == ["paper"]
    assert "index.html" in written[0]["files"] and "paper.pdf" not in written[0]["files"]
    assert "report paper: symbolic derivation" in stderr  # one progress line per stage
    folder = out / "paper"
    before = {
        path.relative_to(folder): path.read_bytes() for path in folder.rglob("*") if path.is_file()
    }

    process = subprocess.Popen(
        [sys.executable, "-m", "pidob_design", "report", "paper", *SMALL, "--out", str(out)],
        cwd=REPOSITORY,
        stderr=subprocess.PIPE,
        stdout=subprocess.DEVNULL,
        text=True,
    )
    try:
        for line in process.stderr:
            if "observer analysis" in line:  # mid-run: the analysis has started
                break
        process.kill()
    finally:
        process.wait(timeout=60)
        process.stderr.close()
    assert process.returncode != 0
    after = {
        path.relative_to(folder): path.read_bytes() for path in folder.rglob("*") if path.is_file()
    }
    assert after == before
    visible = [path.name for path in out.iterdir() if not path.name.startswith(".")]
    assert visible == ["paper"]


@pytest.mark.slow
def test_compare_writes_one_side_by_side_report(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    high_gain = str(REPOSITORY / "analysis" / "high-gain.toml")
    code, stdout, stderr = _run(
        capsys, "compare", "paper", high_gain, *SMALL, "--out", str(tmp_path), "--json"
    )
    assert code == 0
    folder = Path(json.loads(stdout)["folder"])
    assert folder.name == "paper-vs-high-gain"
    assert "report paper-vs-high-gain [A]: simulation + Monte Carlo" in stderr
    assert "report paper-vs-high-gain [B]: simulation + Monte Carlo" in stderr
    results = json.loads((folder / "results.json").read_text(encoding="utf-8"))
    assert results["kind"] == "comparison"
    differences = {row["key"]: row for row in results["comparison"]["parameters"]}
    assert differences["observer.k1"]["differs"] is True
    assert differences["observer.k1"]["B"] == [30.0, 30.0, 30.0]
    assert differences["vehicle.inertia"]["differs"] is False
    for row in results["comparison"]["requirements"]:
        a, b = row["A"]["value"], row["B"]["value"]
        if a is None or b is None or a == b:
            continue
        larger = "A" if a > b else "B"
        expected = larger if row["direction"] == "min" else ("B" if larger == "A" else "A")
        assert row["winner"] == expected, row["id"]
    bandwidth = next(
        r for r in results["comparison"]["requirements"] if r["id"] == "min_observer_bandwidth"
    )
    assert bandwidth["winner"] == "B"  # k1 = 30, k2 = 900 tracks faster than k1 = 10, k2 = 100
    html = (folder / "index.html").read_text(encoding="utf-8")
    for heading in ("Parameter differences", "Verdicts side by side", "Observer analysis"):
        assert heading in html
    assert html.count("<img ") == 3  # overlaid poles, Bode and time responses
    reader = pypdf.PdfReader(folder / "paper-vs-high-gain.pdf")
    text = " ".join(page.extract_text() for page in reader.pages)
    assert "paper vs high-gain" in " ".join(text.split())
    assert "Winner" in text
