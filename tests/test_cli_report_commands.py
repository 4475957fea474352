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
    assert not stderr.startswith("warning")  # like designs: nothing to warn about
    folder = Path(json.loads(stdout)["folder"])
    assert folder.name == "paper-vs-high-gain"
    assert "report paper-vs-high-gain [A]: simulation + Monte Carlo" in stderr
    assert "report paper-vs-high-gain [B]: simulation + Monte Carlo" in stderr
    results = json.loads((folder / "results.json").read_text(encoding="utf-8"))
    assert results["kind"] == "comparison" and results["labels"] == ["A", "B"]
    assert results["comparison"]["differences"] == []
    differences = {row["key"]: row for row in results["comparison"]["parameters"]}
    assert differences["observer.k1"]["differs"] is True
    assert differences["observer.k1"]["values"]["B"] == [30.0, 30.0, 30.0]
    assert differences["vehicle.inertia"]["differs"] is False
    for row in results["comparison"]["requirements"]:
        verdicts = {label: entry["verdict"] for label, entry in row["entries"].items()}
        if set(verdicts.values()) == {"pass", "fail"}:
            assert row["better"] == [k for k, v in verdicts.items() if v == "pass"], row["id"]
        else:  # nothing separates them: no winner, the signed difference B − A instead
            assert row["better"] == [], row["id"]
            a, b = (row["entries"][label]["value"] for label in ("A", "B"))
            if isinstance(a, float) and isinstance(b, float):
                assert row["difference"]["B"] == pytest.approx(b - a, rel=1e-12), row["id"]
    html = (folder / "index.html").read_text(encoding="utf-8")
    for heading in ("What the designs share", "Requirements", "Loop margins", "Guarantees"):
        assert heading in html
    assert "Monte Carlo and divergence" in html
    assert html.count("<img ") == 3  # overlaid poles, Bode and time responses
    reader = pypdf.PdfReader(folder / "paper-vs-high-gain.pdf")
    text = " ".join(page.extract_text() for page in reader.pages)
    assert "paper vs high-gain" in " ".join(text.split())
    assert "Separation or signed difference" in " ".join(text.split())


@pytest.mark.slow
def test_compare_of_unlike_designs_warns_in_its_first_lines(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """paper (0.177 kg·m², continuous, no noise) against the small quadrotor (250 Hz, noise),
    and a third candidate: forced, the comparison warns before anything else and holds N
    columns."""
    small_quad = str(REPOSITORY / "analysis" / "small-quad.toml")
    high_gain = str(REPOSITORY / "analysis" / "high-gain.toml")
    arguments = ("compare", "paper", small_quad, high_gain, *SMALL, "--out", str(tmp_path))
    code, _, stderr = _run(capsys, *arguments, "--force", "--no-pdf")
    assert code == 0
    lines = stderr.splitlines()
    assert lines[0].startswith("warning: the designs differ in vehicle")
    warnings = [line for line in lines if line.startswith("warning:")]
    assert lines[: len(warnings)] == warnings  # every warning comes before any progress line
    assert any("sampling" in line for line in warnings)
    assert any("noise" in line for line in warnings)
    folder = tmp_path / "paper-vs-small-quad-vs-high-gain"
    results = json.loads((folder / "results.json").read_text(encoding="utf-8"))
    assert results["labels"] == ["A", "B", "C"]
    montecarlo = results["comparison"]["montecarlo"]["campaigns"]
    assert set(montecarlo) == {"A", "B", "C"}
    for label, document in results["designs"].items():
        campaign = document["verification"]["montecarlo"]
        assert montecarlo[label]["montecarlo"]["diverged"] == campaign["diverged_count"]
    html = (folder / "index.html").read_text(encoding="utf-8")
    assert "These designs do not share every condition" in html
