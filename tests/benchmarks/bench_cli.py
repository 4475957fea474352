"""Command latency against the bare numerical import, and ``pidob report paper`` stage by stage.

1. ``pidob validate``, ``analyze``, ``bounds``, ``design --wn 10 --zeta 0.5`` and ``loop`` on
   the paper and small-quad designs, and ``python -c "import pidob_design"``, each in a fresh
   process, interleaved round by round with ``python -c "import numpy, scipy.linalg"`` so that
   all see the same machine load; median wall time of :data:`ROUNDS` (with the spread), and
   its ratio to the bare import's median (target ≤ 2× for the commands, 0.3 s for the
   import). A separate probe process names the heavy libraries each command loads.
2. ``pidob report paper --json`` in a fresh process: the wall time of every stage the report
   builder times (from its JSON) with the CPU time of the report process (from its progress
   lines on stderr; wall above CPU is time spent waiting, for the disk or for other processes on
   the machine), each stage's share, the time outside the stages (start-up, imports) and the
   whole run against the bare import measured just before it.
"""

from __future__ import annotations

import json
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
ROUNDS = 5
TARGET = 2.0
BARE = [sys.executable, "-c", "import numpy, scipy.linalg"]
DESIGNS = ("paper", "analysis/small-quad.toml")
COMMANDS = {
    "validate": ["validate"],
    "analyze": ["analyze"],
    "bounds": ["bounds"],
    "design": ["design", "--wn", "10", "--zeta", "0.5"],
    "loop": ["loop"],
}
IMPORT = [sys.executable, "-c", "import pidob_design"]
IMPORT_TARGET = 0.3
HEAVY = ("control", "scipy.signal", "scipy.optimize", "sympy", "matplotlib", "numba")
PROGRESS = re.compile(r"^report \S+: (?P<stage>.+?)\s+[\d.]+ s  \(cpu\s+(?P<cpu>[\d.]+) s\)$")
PROBE = """
import contextlib, io, sys
from pidob_design.cli import main
from pidob_design.lazy import is_loaded
with contextlib.redirect_stdout(io.StringIO()):
    status = main({arguments!r})
print(status, " ".join(name for name in {heavy!r} if is_loaded(name)))
"""


def _wall(command: list[str]) -> float:
    """Wall time of one fresh process, in s; a failing command stops the benchmark."""
    start = time.perf_counter()
    subprocess.run(command, cwd=ROOT, capture_output=True, check=True)
    return time.perf_counter() - start


def _command_line(name: str, design: str) -> list[str]:
    words = COMMANDS[name]
    return [sys.executable, "-m", "pidob_design", words[0], design, *words[1:]]


def _heavy_libraries(name: str, design: str) -> str:
    words = COMMANDS[name]
    code = PROBE.format(arguments=[words[0], design, *words[1:]], heavy=HEAVY)
    completed = subprocess.run(
        [sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=True
    )
    status, _, loaded = completed.stdout.strip().splitlines()[-1].partition(" ")
    if status != "0":
        raise RuntimeError(f"pidob {name} {design} exited with {status}")
    return loaded or "—"


def command_latency() -> None:
    """Print median wall times of the commands and the import, and their ratio to the bare one."""
    keys = [(name, design) for design in DESIGNS for name in COMMANDS]
    times: dict[object, list[float]] = {"bare": [], "import": [], **{key: [] for key in keys}}
    for _ in range(ROUNDS):
        times["bare"].append(_wall(BARE))
        times["import"].append(_wall(IMPORT))
        for key in keys:
            times[key].append(_wall(_command_line(*key)))
    median = {key: statistics.median(values) for key, values in times.items()}
    bare = median["bare"]

    def spread(key: object) -> str:
        return f"{min(times[key]):.2f}–{max(times[key]):.2f}"

    print(
        f'   bare `python -c "import numpy, scipy.linalg"`: {bare:.3f} s (median of {ROUNDS}, '
        f"{spread('bare')})"
    )
    print(
        f"   `import pidob_design`: {median['import']:.3f} s ({spread('import')}; "
        f"target < {IMPORT_TARGET:g} s)"
    )
    print(
        f"   {'command':<34}{'median s':>9}{'ratio':>8}  {'min–max s':<11} heavy libraries loaded"
    )
    for name, design in keys:
        seconds = median[(name, design)]
        label = f"pidob {name} {Path(design).stem}"
        print(
            f"   {label:<34}{seconds:>9.3f}{seconds / bare:>7.2f}x  {spread((name, design)):<11} "
            f"{_heavy_libraries(name, design)}"
        )
    print(f"   target: each ≤ {TARGET:g}x the bare import")


def report_stages() -> None:
    """Print the stage timings of ``pidob report paper`` and its total against the bare import."""
    bare = statistics.median(_wall(BARE) for _ in range(3))
    with tempfile.TemporaryDirectory() as folder:
        start = time.perf_counter()
        completed = subprocess.run(
            [sys.executable, "-m", "pidob_design", "report", "paper", "--out", folder, "--json"],
            cwd=ROOT,
            capture_output=True,
            text=True,
            check=True,
        )
        wall = time.perf_counter() - start
    (output,) = json.loads(completed.stdout)
    timings: dict[str, float] = output["timings"]
    cpu = {
        match["stage"]: float(match["cpu"])
        for match in map(PROGRESS.match, completed.stderr.splitlines())
        if match
    }
    print(f"   {'pidob report paper, stage':<34}{'wall s':>8}{'cpu s':>8}{'share':>8}")
    for stage, seconds in timings.items():
        cpu_text = f"{cpu[stage]:>8.2f}" if stage in cpu else f"{'—':>8}"
        print(f"   {stage:<34}{seconds:>8.2f}{cpu_text}{seconds / wall:>8.0%}")
    # a stage "… (in parallel)" ran in another process beside the others: not on this path
    outside = wall - sum(
        seconds for stage, seconds in timings.items() if not stage.endswith("(in parallel)")
    )
    print(f"   {'outside the stages (start-up)':<34}{outside:>8.2f}{'':>8}{outside / wall:>8.0%}")
    print(f"   whole command: {wall:.1f} s wall, {wall / bare:.0f}x the bare import ({bare:.3f} s)")


def main() -> None:
    """Both measurements, in this order."""
    command_latency()
    report_stages()


if __name__ == "__main__":
    main()
