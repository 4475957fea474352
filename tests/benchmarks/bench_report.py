"""``make bench``: ``make report`` wall time, stage by stage, against the bare numpy import.

Runs the report command as a user does (``pidob report ... --out DIR`` in a fresh process, one
worker per CPU) four times in one go:

1. the two bundled designs (``analysis/paper.toml``, ``analysis/high-gain.toml``) with an empty
   disk cache, as on a fresh machine;
2. the same two again, the typeset equations, the PDF drawings and the rotorpy flights now in
   the cache;
3. the two again, the paper's design edited (its observer gain k₁ changed, as a user changes
   a design and builds again): that design's flight, figures and drawings are new;
4. every design in ``analysis/`` (what ``make report`` builds), cache warm.

For each run it prints the wall and CPU time of every stage of every design (read from the
progress lines on stderr, the stage list of :mod:`pidob_design.report.builder`), the wall time
of the whole command, its ratio to the bare ``python -c "import numpy, scipy.linalg"`` measured
in the same run, and its ratio to the 15 s target for the two bundled designs (runs 1–3). It
measures; it asserts nothing.
"""

from __future__ import annotations

import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPOSITORY = Path(__file__).resolve().parents[2]
ANALYSIS = REPOSITORY / "analysis"
BUNDLED = ("paper.toml", "high-gain.toml")
EDITED = 'preset = "paper"\n\n[observer]\nk1 = 12.0\n'
"""The paper's design with k₁ = 12 1/s instead of 10 1/s (the edit of run 3)."""
TARGET = 15.0  # s, the two bundled designs on a 2-core machine
CACHE_ENVIRONMENT = "PIDOB_CACHE_DIR"  # pidob_design.report.disk_cache.CACHE_ENVIRONMENT
PROGRESS = re.compile(
    r"^report (?P<label>.+?): (?P<stage>.+?)\s+(?P<wall>[0-9.]+) s  \(cpu\s+(?P<cpu>[0-9.]+) s\)$"
)


def _bare_import() -> float:
    """Median wall time (s) of ``python -c "import numpy, scipy.linalg"`` over five runs."""
    times = []
    for _ in range(5):
        start = time.perf_counter()
        subprocess.run([sys.executable, "-c", "import numpy, scipy.linalg"], check=True)
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def _report(designs: list[Path], cache: Path) -> tuple[float, dict[str, dict[str, tuple]]]:
    """Wall time (s) of one ``pidob report`` and its stages: label → stage → (wall, cpu)."""
    environment = dict(os.environ, **{CACHE_ENVIRONMENT: str(cache)})
    with tempfile.TemporaryDirectory() as out:
        command = [sys.executable, "-m", "pidob_design", "report", *map(str, designs)]
        start = time.perf_counter()
        finished = subprocess.run(
            [*command, "--out", out],
            capture_output=True,
            text=True,
            env=environment,
            cwd=REPOSITORY,
        )
        wall = time.perf_counter() - start
    if finished.returncode != 0:
        raise RuntimeError(f"pidob report failed:\n{finished.stderr}")
    stages: dict[str, dict[str, tuple]] = {}
    for line in finished.stderr.splitlines():
        match = PROGRESS.match(line.strip())
        if match:
            stage = stages.setdefault(match["label"], {})
            stage[match["stage"].strip()] = (float(match["wall"]), float(match["cpu"]))
    return wall, stages


def _print(title: str, wall: float, stages: dict[str, dict[str, tuple]], bare: float) -> None:
    labels = list(stages)
    names = list(dict.fromkeys(name for label in labels for name in stages[label]))
    print(f"-- {title}")
    print(f"{'stage':<34}" + "".join(f"{label:>22}" for label in labels))
    print(f"{'':<34}" + "".join(f"{'wall s':>12}{'cpu s':>10}" for _ in labels))
    for name in names:
        cells = [stages[label].get(name) for label in labels]
        print(
            f"{name:<34}"
            + "".join(
                f"{'—':>12}{'—':>10}" if cell is None else f"{cell[0]:>12.2f}{cell[1]:>10.2f}"
                for cell in cells
            )
        )
    cpu = sum(cell[1] for label in labels for cell in stages[label].values())
    print(
        f"wall {wall:.1f} s (stages' CPU {cpu:.1f} s on {os.cpu_count()} CPUs); "
        f"{wall / bare:.0f}× the bare import ({bare:.2f} s)"
    )


def main() -> None:
    """Time the four report builds and print their stages."""
    bare = _bare_import()
    bundled = [ANALYSIS / name for name in BUNDLED]
    every = sorted(ANALYSIS.glob("*.toml"))
    with tempfile.TemporaryDirectory() as cache:
        cold, cold_stages = _report(bundled, Path(cache))
        _print("bundled designs, empty cache", cold, cold_stages, bare)
        print(f"   {cold / TARGET:.2f} of the {TARGET:.0f} s target")
        warm, warm_stages = _report(bundled, Path(cache))
        _print("bundled designs, cache warm", warm, warm_stages, bare)
        print(f"   {warm / TARGET:.2f} of the {TARGET:.0f} s target")
        with tempfile.TemporaryDirectory() as scratch:
            edited = Path(scratch) / "paper.toml"
            edited.write_text(EDITED, encoding="utf-8")
            changed, changed_stages = _report([edited, bundled[1]], Path(cache))
        _print(
            "bundled designs, the paper's edited (k1 = 12), cache warm",
            changed,
            changed_stages,
            bare,
        )
        print(f"   {changed / TARGET:.2f} of the {TARGET:.0f} s target")
        whole, whole_stages = _report(every, Path(cache))
        _print(
            f"make report: analysis/*.toml ({len(every)} designs), cache warm",
            whole,
            whole_stages,
            bare,
        )
    print(f"load average at the end: {os.getloadavg()[0]:.1f} (other work inflates the wall times)")


if __name__ == "__main__":
    main()
