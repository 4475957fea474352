"""The compiled kernel against the numpy engine, the chosen step, and Monte Carlo end to end.

1. Cost per sample-step of one 1000-sample batch, paper and small-quad designs, 2 s at
   h = 1e-3 s: the numpy loop (``engine._integrate``) and the compiled kernel
   (``compiled_engine.integrate_compiled``, samples 16 lanes at a time) on the same model, CPU
   time of this process on one core, best of three, both in this run. Their traces agree to
   1e-12 (tests/test_sim_kernel.py).
2. The step :func:`~pidob_design.sim.step_selection.select_step` picks for 1e-6 rad on each
   bundled design.
3. ``pidob montecarlo paper`` in fresh processes, 10 and 1000 samples, at the default step and
   at the chosen one: wall time, the marginal cost per sample between them, and the ratio of the
   1000-sample run to a bare ``python -c "import numpy, scipy.linalg"``.
"""

from __future__ import annotations

import math
import subprocess
import sys
import time
from pathlib import Path

from pidob_design.design import load_design
from pidob_design.sim import engine
from pidob_design.sim.closedloop import ClosedLoopModel
from pidob_design.sim.compiled_engine import integrate_compiled
from pidob_design.sim.integrator import plan_steps
from pidob_design.sim.noise_source import NoiseSource
from pidob_design.sim.sampling import draw_samples
from pidob_design.sim.step_selection import select_step

ROOT = Path(__file__).resolve().parents[2]
SAMPLES = 1000
SHORT = ["simulation.duration=2.0", "simulation.transient=1.0", "simulation.step=1e-3"]
DESIGNS = ("paper", "analysis/high-gain.toml", "analysis/small-quad.toml")


def _cpu(function, repeats: int = 3) -> float:
    best = math.inf
    for _ in range(repeats):
        start = time.process_time()
        function()
        best = min(best, time.process_time() - start)
    return best


def _per_sample_step(source: str) -> tuple[float, float]:
    design = load_design(source, SHORT)
    simulation = design.simulation
    drawn = draw_samples(3, 0, SAMPLES, epsilon=design.mismatch.interval)
    plan = plan_steps(simulation.duration, simulation.explicit_step, simulation.sample_rate)
    noisy = simulation.noise.gyro > 0 or simulation.noise.attitude > 0

    def run(integrate) -> None:
        model = ClosedLoopModel(
            design, "composite", drawn.epsilon, sampled=simulation.sample_rate is not None
        )
        noise = (
            NoiseSource(drawn.noise_seeds, simulation.noise.attitude, simulation.noise.gyro)
            if noisy
            else None
        )
        integrate(model, plan, noise, ("attitude",), 10, simulation.transient, 1e10, None)

    run(integrate_compiled)  # loads (or compiles once) the cached kernel
    count = SAMPLES * plan.steps
    return _cpu(lambda: run(engine._integrate)) / count, _cpu(
        lambda: run(integrate_compiled)
    ) / count


def _wall(command: list[str], repeats: int = 3) -> float:
    best = math.inf
    for _ in range(repeats):
        start = time.perf_counter()
        subprocess.run(command, cwd=ROOT, check=True, capture_output=True)
        best = min(best, time.perf_counter() - start)
    return best


def main() -> None:
    print("cost per sample-step, 1000 samples, CPU time (best of 3):")
    for source in ("paper", "analysis/small-quad.toml"):
        numpy_cost, compiled_cost = _per_sample_step(source)
        print(
            f"  {source:28s} numpy {numpy_cost * 1e6:.3f} µs   "
            f"compiled {compiled_cost * 1e6:.3f} µs   ratio {numpy_cost / compiled_cost:.1f}x"
        )
    print("step for 1e-6 rad (step doubling, RK4):")
    chosen = {}
    for source in DESIGNS:
        choice = select_step(load_design(source), tolerance=1e-6)
        chosen[source] = choice.step
        print(
            f"  {source:28s} h = {choice.step:g} s (estimated error {choice.estimated_error:.1e}"
            f" rad; default 0.001 s)"
        )
    pidob = str(Path(sys.executable).with_name("pidob"))
    bare = _wall([sys.executable, "-c", "import numpy, scipy.linalg"])
    print(f"bare python -c 'import numpy, scipy.linalg': {bare:.2f} s (wall, best of 3)")
    for label, extra in (
        ("default step", []),
        (f"h = {chosen['paper']:g} s", ["--set", f"simulation.step={chosen['paper']!r}"]),
    ):
        times = {}
        for samples in (10, 1000):
            command = [pidob, "montecarlo", "paper", "--samples", str(samples), "--seed", "3"]
            times[samples] = _wall([*command, "--no-progress", *extra])
        marginal = (times[1000] - times[10]) / 990
        print(
            f"  pidob montecarlo paper, {label}: 10 samples {times[10]:.2f} s, 1000 samples "
            f"{times[1000]:.2f} s ({times[1000] / bare:.1f}x the bare import), "
            f"{marginal * 1e3:.2f} ms per sample"
        )


if __name__ == "__main__":
    main()
