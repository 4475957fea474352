"""Stage timing (pidob_design.report.stopwatch): one write per progress line, CPU with wall."""

from __future__ import annotations

import sys
import time

import pytest

from pidob_design.report.stopwatch import Stopwatch, stderr_progress


def test_a_stage_records_its_wall_and_cpu_time_and_announces_it() -> None:
    lines: list[str] = []
    watch = Stopwatch("paper", lines.append)
    with watch.stage("busy"):
        end = time.process_time() + 0.05
        while time.process_time() < end:
            pass
    with watch.stage("asleep"):
        time.sleep(0.05)
    busy, asleep = watch.timings
    assert busy.cpu_seconds >= 0.05 and busy.seconds >= busy.cpu_seconds * 0.5
    assert asleep.seconds >= 0.05 and asleep.cpu_seconds < 0.03
    assert lines[0].startswith("report paper: busy") and lines[0].endswith("s)")
    watch.record("flight (in parallel)", 2.0, 1.5, in_parallel=True)
    assert watch.timings[-1].in_parallel and "2.00 s  (cpu  1.50 s)" in lines[-1]


def test_a_progress_line_is_one_write(monkeypatch: pytest.MonkeyPatch) -> None:
    """Reports building in parallel share stderr: each line and its newline must be a single
    write, or two workers' lines run into each other (reference: the writes themselves)."""

    class Recorder:
        def __init__(self):
            self.writes = []

        def write(self, text):
            self.writes.append(text)
            return len(text)

        def flush(self):
            pass

    recorder = Recorder()
    monkeypatch.setattr(sys, "stderr", recorder)
    stderr_progress("report paper: figures  1.00 s  (cpu  1.00 s)")
    assert recorder.writes == ["report paper: figures  1.00 s  (cpu  1.00 s)\n"]
