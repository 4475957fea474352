"""``make bench``: time every stage of ``make report`` against a 60 s budget.

Builds the reports of every design in ``analysis/`` exactly as ``make report`` does (one worker
process per CPU), prints the wall and CPU time of each stage per design, and the total wall
time as a ratio of the budget (the bundled designs, Monte Carlo included, within 60 s on a
2-core machine). It measures; it asserts nothing.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

from pidob_design.design import load_design
from pidob_design.report import build_reports

BUDGET = 60.0  # s, for the bundled designs on a 2-core machine
ANALYSIS = Path(__file__).resolve().parents[2] / "analysis"


def main() -> None:
    """Build the analysis/ reports into a temporary folder and print the stage timings."""
    designs = [load_design(path) for path in sorted(ANALYSIS.glob("*.toml"))]
    with tempfile.TemporaryDirectory() as folder:
        start = time.perf_counter()
        outputs = build_reports(designs, folder)
        wall = time.perf_counter() - start
    stages = list(dict.fromkeys(item.stage for output in outputs for item in output.timings))
    print(f"{'stage':<28}" + "".join(f"{output.slug:>26}" for output in outputs))
    print(f"{'':<28}" + "".join(f"{'wall s':>14}{'cpu s':>12}" for _ in outputs))
    for stage in stages:
        cells = []
        for output in outputs:
            timing = next((item for item in output.timings if item.stage == stage), None)
            cells.append(
                f"{'—':>14}{'—':>12}"
                if timing is None
                else f"{timing.seconds:>14.2f}{timing.cpu_seconds:>12.2f}"
            )
        print(f"{stage:<28}" + "".join(cells))
    print(
        f"make report (analysis/*.toml, {len(designs)} designs, parallel): {wall:.1f} s wall; "
        f"budget {BUDGET:.0f} s; ratio {wall / BUDGET:.2f} of the budget"
    )


if __name__ == "__main__":
    main()
