"""The default ``pidob montecarlo paper`` against a ``solve_ivp`` loop at equal accuracy.

1. **Per sample.** ``pidob montecarlo paper --samples N --json`` in fresh processes for
   N = 10 and N = 1000, interleaved round by round with the bare
   ``python -c "import numpy, scipy.linalg"`` so that all see the same machine load. The
   marginal cost per sample is (t₁₀₀₀ − t₁₀) / 990 in CPU time of the child process (user +
   system), the least of :data:`ROUNDS`: start-up, the step choice and the cached kernel's
   loading cancel, and CPU time, unlike wall time, is not inflated by other work on a shared
   machine (the marginal is a few tenths of a second, below the wall-time noise). The
   command runs with its defaults, so it measures whatever step the design resolves to.
2. **Baseline.** One ``scipy.integrate.solve_ivp`` RK45 per sample on the same closed loop,
   written out in plain Python floats (paper eqs. 3, 11–13 and 15 with the paper's
   disturbance), so that numpy's per-call overhead on three-element arrays does not flatter the
   tool. Its tolerances are chosen, not guessed: rtol runs down :data:`BASELINE_RTOLS` (with
   atol = rtol × 1e-2 rad, below every attitude that matters) and the loosest one whose largest
   attitude deviation from a DOP853 reference (rtol 1e-10, atol 1e-12, on the project's numpy
   model) over the check samples is within the tool's tolerance is kept. The loop is timed
   (CPU time, the least of :data:`ROUNDS`) on :data:`LOOP_SAMPLES` of the command's own samples
   and its cost per sample is compared with the tool's marginal cost. Target ≥ 50× (aim 100×).
3. **Accuracy of the tool's samples.** The same samples (ε, disturbance dispersion and noise
   seeds drawn by :func:`pidob_design.sim.montecarlo.run_montecarlo` at the command's default
   seed), integrated by the engine at the step the command used with every step recorded,
   against the DOP853 reference: the largest attitude deviation, to set against the design's
   ``simulation.tolerance``. The JSON of ``pidob montecarlo`` carries summaries, not per-sample
   traces, hence the Python API here. The check samples are the first few and the worst case.
4. **End to end.** The whole ``pidob montecarlo paper --samples 1000`` against the bare
   import (wall, medians; target ≤ 4×), the kernel having been loaded once before timing (it
   is cached on disk, not rebuilt per run).
"""

from __future__ import annotations

import importlib.util
import json
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

from pidob_design.design import load_design
from pidob_design.sim.closedloop import ClosedLoopModel
from pidob_design.sim.engine import simulate_batch
from pidob_design.sim.montecarlo import run_montecarlo

ROOT = Path(__file__).resolve().parents[2]
ROUNDS = 5
SMALL, LARGE = 10, 1000
LOOP_SAMPLES = 8
CHECK_SAMPLES = 5
BASELINE_RTOLS = (1e-4, 3e-5, 1e-5, 3e-6, 1e-6, 3e-7, 1e-7, 3e-8)
PER_SAMPLE_TARGET, END_TO_END_TARGET = 50.0, 4.0
BARE = [sys.executable, "-c", "import numpy, scipy.linalg"]


def _scalar_paper_rhs():
    """The scalar float right-hand side of ``bench_sim`` (one source for both benchmarks)."""
    path = Path(__file__).with_name("bench_sim.py")
    specification = importlib.util.spec_from_file_location("bench_sim", path)
    module = importlib.util.module_from_spec(specification)
    specification.loader.exec_module(module)
    return module._scalar_paper_rhs


def _command(samples: int) -> list[str]:
    return [sys.executable, "-m", "pidob_design", "montecarlo", "paper", "--samples",
            str(samples), "--json"]  # fmt: skip


def _children_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def _run(command: list[str]) -> tuple[dict[str, float], str]:
    """Wall and CPU time of one fresh process in s, and its stdout; a failure stops the bench."""
    cpu, start = _children_cpu(), time.perf_counter()
    completed = subprocess.run(command, cwd=ROOT, capture_output=True, text=True, check=True)
    wall = time.perf_counter() - start
    return {"wall": wall, "cpu": _children_cpu() - cpu}, completed.stdout


def command_times() -> dict[str, object]:
    """Wall medians and least CPU times of the bare import and the two sizes, interleaved."""
    # loads (or, on a fresh checkout, compiles and caches) the kernel
    warm_up = _run(_command(SMALL))[0]["wall"]
    times: dict[str, list[dict[str, float]]] = {"bare": [], "small": [], "large": []}
    output = ""
    for _ in range(ROUNDS):
        times["bare"].append(_run(BARE)[0])
        times["small"].append(_run(_command(SMALL))[0])
        measured, output = _run(_command(LARGE))
        times["large"].append(measured)
    data = json.loads(output)
    walls = {key: [run["wall"] for run in runs] for key, runs in times.items()}
    return {
        "median": {key: statistics.median(values) for key, values in walls.items()},
        "spread": {key: (min(values), max(values)) for key, values in walls.items()},
        "cpu": {key: min(run["cpu"] for run in runs) for key, runs in times.items()},
        "step": float(data["step"]),
        "seed": int(data["seed"]),
        "step_source": data.get("step_choice", {}).get("source", "explicit"),
        "warm_up": warm_up,
    }


def _reference_model(design, result, index: int) -> ClosedLoopModel:
    rows = slice(index, index + 1)
    return ClosedLoopModel(
        design,
        "composite",
        result.samples.epsilon[rows],
        result.samples.disturbance_parameters(rows),
    )


def _dop853(model: ClosedLoopModel, duration: float):
    return solve_ivp(
        model.ode_function(), (0.0, duration), model.initial_state()[0], method="DOP853",
        rtol=1e-10, atol=1e-12, dense_output=True,
    ).sol  # fmt: skip


def main() -> None:
    """Time the command and the baseline, check both against DOP853, print the ratios."""
    design = load_design("paper")
    tolerance = design.simulation.tolerance
    duration = design.simulation.duration
    measured = command_times()
    median, spread = measured["median"], measured["spread"]
    step, seed = measured["step"], measured["seed"]
    cpu = measured["cpu"]
    marginal = (cpu["large"] - cpu["small"]) / (LARGE - SMALL)

    result = run_montecarlo(design, LARGE, seed)
    if not np.isclose(result.step, step, rtol=0.0, atol=1e-15):
        raise RuntimeError(f"the API ran at step {result.step}, the command at {step}")
    worst = result.worst.sample if result.worst is not None else 0
    check = sorted({*range(CHECK_SAMPLES), worst})
    references = {index: _dop853(_reference_model(design, result, index), duration)
                  for index in check}  # fmt: skip

    stepped = load_design("paper", [f"simulation.step={step!r}"])
    rows = np.asarray(check)
    batch = simulate_batch(
        stepped,
        result.samples.epsilon[rows],
        result.samples.noise_seeds[rows],
        result.samples.disturbance_parameters(rows),
        record=("attitude",),
        record_every=1,
    )
    tool_error = max(
        float(np.abs(batch.traces["attitude"][position] - references[index](batch.time)[0:3].T)
              .max())
        for position, index in enumerate(check)
    )  # fmt: skip

    scale, bias = result.samples.disturbance_scale, result.samples.disturbance_bias
    if not (np.all(scale == 1.0) and np.all(bias == 0.0)):
        raise RuntimeError("the scalar baseline models the nominal disturbance only")
    rhs = _scalar_paper_rhs()
    initial = ClosedLoopModel(design, "composite", np.zeros((1, 3))).initial_state()[0]
    grid = batch.time

    def solve(index: int, rtol: float):
        return solve_ivp(
            rhs(result.samples.epsilon[index]), (0.0, duration), initial, method="RK45",
            rtol=rtol, atol=rtol * 1e-2, t_eval=grid,
        )  # fmt: skip

    chosen = None
    for rtol in BASELINE_RTOLS:
        error = max(
            float(np.abs(solve(index, rtol).y[0:3] - references[index](grid)[0:3]).max())
            for index in check
        )
        if error <= tolerance:
            chosen = (rtol, error)
            break
    if chosen is None:
        raise RuntimeError(f"no rtol in {BASELINE_RTOLS} meets {tolerance:g} rad")
    rtol, baseline_error = chosen
    loop_times = []
    for _ in range(ROUNDS):
        start = time.process_time()
        for index in range(LOOP_SAMPLES):
            solve(index, rtol)
        loop_times.append((time.process_time() - start) / LOOP_SAMPLES)
    per_sample = min(loop_times)

    bare = median["bare"]
    print(
        f"   `pidob montecarlo paper` default step {step:g} s ({measured['step_source']}), "
        f"seed {seed}, wall medians of {ROUNDS} fresh runs (min–max); the untimed warm-up run "
        f"took {measured['warm_up']:.1f} s:"
    )
    for key, label in (("bare", "bare import"), ("small", f"--samples {SMALL}"),
                       ("large", f"--samples {LARGE}")):  # fmt: skip
        low, high = spread[key]
        print(f"   {label:<16}{median[key]:>8.2f} s  ({low:.2f}–{high:.2f}), "
              f"least CPU {cpu[key]:.2f} s")  # fmt: skip
    print(
        f"   tool per sample (marginal {SMALL}→{LARGE}, CPU): {marginal * 1e3:.3f} ms; samples "
        f"agree with DOP853 (rtol 1e-10) to {tool_error:.2e} rad over {len(check)} samples "
        f"(tolerance {tolerance:g})"
    )
    print(
        f"   solve_ivp RK45 scalar RHS, rtol {rtol:g}, atol {rtol * 1e-2:g} (max |Δ| "
        f"{baseline_error:.2e} rad): {per_sample * 1e3:.2f} ms per sample "
        f"(CPU, least of {ROUNDS} × {LOOP_SAMPLES} samples)"
    )
    print(
        f"   ratio per sample: {per_sample / marginal:.0f}x (target ≥ {PER_SAMPLE_TARGET:g}x, "
        "aim 100x)"
    )
    print(
        f"   end to end --samples {LARGE}: {median['large']:.2f} s = "
        f"{median['large'] / bare:.1f}x the bare import (target ≤ {END_TO_END_TARGET:g}x)"
    )


if __name__ == "__main__":
    main()
