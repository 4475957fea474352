"""``make bench``: every benchmark compares the toolbox with a named baseline in one run.

Each ``bench_*.py`` module beside this file defines ``main() -> None``, which times the tool and
its baseline on the same inputs and prints the ratio (and the accuracy where it applies).
Benchmarks measure; they never assert on time.

Usage: ``python tests/benchmarks/run.py [NAME ...]`` runs all, or the named modules only.
"""

from __future__ import annotations

import importlib.util
import sys
import time
from pathlib import Path


def main(names: list[str]) -> int:
    """Run the benchmark modules (all, or those named) and return an exit status."""
    folder = Path(__file__).parent
    modules = sorted(folder.glob("bench_*.py"))
    if names:
        modules = [path for path in modules if path.stem.removeprefix("bench_") in names]
    for path in modules:
        specification = importlib.util.spec_from_file_location(path.stem, path)
        module = importlib.util.module_from_spec(specification)
        specification.loader.exec_module(module)
        print(f"== {path.stem.removeprefix('bench_')} ==", flush=True)
        start = time.perf_counter()
        module.main()
        print(f"   ({time.perf_counter() - start:.1f} s)\n", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
